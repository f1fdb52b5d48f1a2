//! `sypka bench`: the settled bed built or loaded, dealt among the ranks when `mpirun`
//! started several, timed, and its result line printed (by rank 0).

use sypka::error::Error;
use sypka::scenario;

/// Runs the bench; returns the exit code.
pub fn bench(particles: usize, shape: Option<&str>, steps: u64, force: bool) -> i32 {
    let sypka::cluster::Place { rank, ranks } = sypka::cluster::place();
    if let Some(launched) = sypka::cluster::launched_as().filter(|p| p.ranks > ranks) {
        if launched.rank == 0 {
            tell!(
                "error: mpirun started {} ranks, but this sypka was built without the mpi feature: build it with --features mpi",
                launched.ranks
            );
        }
        return 2;
    }
    // The estimate `run` makes (5 M particles reached 4 GB unasked), on rank 0, which
    // holds the whole bed before it is dealt and at every re-sort; its answer is everyone's.
    let need = particles as f64 * scenario::BYTES_PER_PARTICLE;
    let short = (rank == 0).then(scenario::available_memory).flatten().filter(|&a| need > 0.8 * a && !force);
    if let Some(avail) = short {
        tell!(
            "error: a bed of {particles} particles needs about {:.1} GB on rank 0; the machine has {:.1} GB available: use fewer --particles, or pass --force",
            need / 1e9,
            avail / 1e9
        );
    }
    let short = sypka::cluster::with(|c| c.reduce(&[short.is_some() as u8 as f64], sypka::cluster::Reduce::Max)[0] > 0.0);
    if short {
        return 2;
    }
    // Rank 0 builds or loads the bed and deals it out.
    let built = match shape {
        None if rank > 0 => Ok(sypka::bench::empty_bed(particles)),
        None => Ok(sypka::bench::settled_bed(particles, &mut |l| tell!("{l}"))),
        Some(name) if rank > 0 => sypka::bench::empty_clump_bed(name, particles),
        Some(name) => sypka::bench::settled_clump_bed(name, particles, &mut |l| tell!("{l}")),
    };
    // Rank 0 may fail alone (its bed unstable): the others must not wait for the deal.
    let everywhere = sypka::cluster::agree(built.is_ok());
    let mut w = match built {
        Ok(w) if everywhere => w,
        Ok(_) => return 2,
        Err(e) => {
            tell!("error: {e}");
            return 2;
        }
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
