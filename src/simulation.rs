//! Running a world for a duration: the step loop with its frame and statistics schedule,
//! interrupt checks and the guarantee that output is closed whatever happens.

use crate::analysis::Stats;
use crate::error::Error;
use crate::record::{Frame, Recorder, SurfaceGeometry};
use crate::world::World;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How long to run and how often to record.
///
/// `duration` s of simulated time; `frame_rate` and `stats_rate` per simulated second.
/// A frame is written at the start, at the first step with t ≥ k/frame_rate (stamped
/// with that step's time) and at the end; statistics likewise at `stats_rate`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunPlan {
    /// Simulated time, s.
    pub duration: f64,
    /// Frames per simulated second.
    pub frame_rate: f64,
    /// Statistics samples per simulated second.
    pub stats_rate: f64,
}

/// What a finished run did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSummary {
    /// Steps taken.
    pub steps: u64,
    /// Frames written.
    pub frames: u64,
    /// Wall-clock seconds of the step loop.
    pub wall_seconds: f64,
    /// Particle-steps per wall second.
    pub particle_steps_per_second: f64,
}

struct Schedule {
    rate: f64,
    next: u64,
}

impl Schedule {
    fn due(&mut self, t: f64) -> bool {
        // Due at the first step with t ≥ k / rate (a tiny tolerance absorbs round-off of t).
        if t * self.rate + 1e-9 >= self.next as f64 {
            self.next = (t * self.rate + 1e-9).floor() as u64 + 1;
            true
        } else {
            false
        }
    }
}

/// Runs `world` for `plan.duration`, recording into `rec`. `interrupt` holds 0, or the
/// number of a signal that asked the run to stop (checked every step). On any ending —
/// done, unstable, interrupted — the last frame and statistics are written and the
/// recorder finished, so the output stays readable.
pub fn run(world: &mut World, plan: &RunPlan, rec: &mut dyn Recorder, interrupt: &AtomicUsize) -> Result<RunSummary, Error> {
    let out = |r: Result<(), crate::record::RecordError>| r.map_err(Error::Output);
    let t_end = world.time + plan.duration;
    let steps = ((plan.duration / world.dt) - 1e-9).ceil().max(0.0) as u64;
    let mut frames = Schedule { rate: plan.frame_rate, next: 0 };
    let mut stats = Schedule { rate: plan.stats_rate, next: 0 };
    let start = std::time::Instant::now();
    let mut n_frames = 0u64;
    let result = (|| -> Result<(), Error> {
        out(rec.setup(&SurfaceGeometry::of(world)))?;
        world.compute_forces();
        frames.due(world.time);
        stats.due(world.time);
        out(rec.frame(Frame::of(world)))?;
        n_frames += 1;
        out(rec.stats(&Stats::of(world)))?;
        for k in 0..steps {
            let sig = interrupt.load(Ordering::Relaxed) as i32;
            if sig != 0 {
                return Err(Error::Interrupted(sig));
            }
            world.step().map_err(Error::Unstable)?;
            let last = k + 1 == steps;
            if frames.due(world.time) || last {
                out(rec.frame(Frame::of(world)))?;
                n_frames += 1;
            }
            if stats.due(world.time) || last {
                out(rec.stats(&Stats::of(world)))?;
            }
        }
        let _ = t_end;
        Ok(())
    })();
    let wall = start.elapsed().as_secs_f64();
    match result {
        Ok(()) => {
            out(rec.finish())?;
            let n = world.particles.len() as f64 * steps as f64;
            Ok(RunSummary { steps, frames: n_frames, wall_seconds: wall, particle_steps_per_second: n / wall.max(1e-12) })
        }
        Err(Error::Output(e)) => {
            let _ = rec.finish();
            Err(Error::Output(e))
        }
        Err(e) => {
            // Unstable or interrupted: save the state we stopped at, then close.
            let _ = rec.frame(Frame::of(world));
            let _ = rec.stats(&Stats::of(world));
            rec.finish().map_err(Error::Output)?;
            Err(e)
        }
    }
}
