//! `sypka bench`: the settled bed built or loaded, dealt among the ranks when `mpirun`
//! started several, timed, and its result line printed (by rank 0).

use sypka::error::Error;
use sypka::scenario;

/// Runs the bench; returns the exit code.
pub fn bench(particles: usize, shape: Option<&str>, steps: u64, force: bool) -> i32 {
    let (rank, ranks) = sypka::cluster::rank_and_size();
    // The estimate `run` makes (5 M particles reached 4 GB unasked).
    let need = particles as f64 * scenario::BYTES_PER_PARTICLE / ranks as f64;
    if let Some(avail) = scenario::available_memory().filter(|&a| need > 0.8 * a && !force) {
        tell!(
            "error: a bed of {particles} particles needs about {:.1} GB per rank; the machine has {:.1} GB available: use fewer --particles, or pass --force",
            need / 1e9,
            avail / 1e9
        );
        return 2;
    }
    let mut w = match shape {
        Some(_) if ranks > 1 => {
            if rank == 0 {
                tell!("error: --shape: a bed of clumps does not run on several ranks yet; run it in one process");
            }
            return 2;
        }
        // Rank 0 builds or loads the bed and deals it out.
        None if rank > 0 => sypka::bench::bed_world(particles),
        None => sypka::bench::settled_bed(particles, &mut |l| tell!("{l}")),
        Some(name) => match sypka::bench::settled_clump_bed(name, particles, &mut |l| tell!("{l}")) {
            Ok(w) => w,
            Err(e) => {
                tell!("error: {e}");
                return 2;
            }
        },
    };
    if let Err(e) = w.deal(None) {
        if rank == 0 {
            tell!("error: {e}");
        }
        return 2;
    }
    match sypka::bench::time_steps(&mut w, steps) {
        Ok(r) => {
            if rank == 0 {
                say!("{}", serde_json::to_string(&r).expect("json"));
            }
            0
        }
        Err(e) if ranks > 1 => {
            // The other ranks wait in the step's next exchange: stop them all.
            tell!("error: rank {rank}: {e}");
            sypka::cluster::with(|c| c.abort(Error::Unstable(e).exit_code()))
        }
        Err(e) => {
            tell!("{e}");
            Error::Unstable(e).exit_code()
        }
    }
}
