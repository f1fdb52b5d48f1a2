//! A scenario file loaded and run with a recorder of your own: this one prints the
//! statistics samples as CSV on stdout instead of writing an MCAP file.
//!
//! Run: `cargo run --release --example own_recorder [SCENARIO]` (default:
//! `scenarios/rebound.ron`).

use std::path::PathBuf;
use std::sync::atomic::AtomicUsize;
use sypka::analysis::Stats;
use sypka::record::{Frame, RecordError, Recorder};

/// Prints one CSV line per statistics sample and counts the particle frames.
#[derive(Default)]
struct CsvStats {
    frames: usize,
}

impl Recorder for CsvStats {
    fn frame(&mut self, _frame: Frame) -> Result<(), RecordError> {
        self.frames += 1;
        Ok(())
    }

    fn stats(&mut self, s: &Stats) -> Result<(), RecordError> {
        if s.time == 0.0 {
            println!("time_s,kinetic_energy_J,rotational_energy_J,particles,contacts,max_overlap_ratio");
        }
        println!("{},{},{},{},{},{}", s.time, s.kinetic_energy, s.rotational_energy, s.particles, s.contacts, s.max_overlap_ratio);
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).map_or_else(|| PathBuf::from("scenarios/rebound.ron"), PathBuf::from);
    // Read and validate the file (every problem at once, with its line), then make the world.
    let (scenario, source) = sypka::scenario::load(&path)?;
    let mut built = sypka::scenario::build(&scenario, &source, &path)?;
    let mut recorder = CsvStats::default();
    // 0 = no interrupt asked for; `()` = no progress, log or checkpoint hooks.
    let summary = sypka::simulation::run(&mut built.world, &built.plan, &mut recorder, &AtomicUsize::new(0), &mut ())?;
    eprintln!("{}: {} steps, {} frames seen by the recorder", built.name, summary.steps, recorder.frames);
    Ok(())
}
