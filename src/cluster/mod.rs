//! Running one world on several processes (MPI ranks): the communicator the world's
//! stages talk through ([`Comm`]; one process alone is [`Solo`], under `mpirun` with the
//! `mpi` feature an MPI communicator), set once per process by [`join`] and used from
//! the thread that set it (MPI's funnelled threading: the thread teams never call it).
//!
//! How the world is cut among the ranks, and why every rank count gives the same bits:
//! `docs/cluster.md`; the world's side: `world/ranks.rs`.

mod comm;
#[cfg(feature = "mpi")]
mod mpi_comm;
pub mod reach;

pub use comm::{Comm, Message, Reduce, Solo};

use std::cell::RefCell;

thread_local! {
    /// This thread's communicator (none: one process alone).
    static COMM: RefCell<Option<Box<dyn Comm>>> = const { RefCell::new(None) };
}

/// Joins the processes `mpirun` started (a process started alone, or built without the
/// `mpi` feature, is rank 0 of 1). Call once, from the thread that steps the worlds, and
/// [`leave`] at the end.
pub fn join() {
    #[cfg(feature = "mpi")]
    {
        if let Some(c) = mpi_comm::MpiComm::start() {
            COMM.with(|s| *s.borrow_mut() = Some(Box::new(c)));
        }
    }
}

/// A process's place among the ranks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Place {
    /// Its rank, 0..ranks.
    pub rank: usize,
    /// How many ranks there are.
    pub ranks: usize,
}

/// The place the launcher (OpenMPI's `mpirun`, or a PMI one such as MPICH's) gave this
/// process in its environment, before MPI is started; none when it was started alone.
pub fn launched_as() -> Option<Place> {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<usize>().ok());
    let place = |r: &str, s: &str| Some(Place { rank: var(r)?, ranks: var(s)? });
    place("OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE").or_else(|| place("PMI_RANK", "PMI_SIZE"))
}

/// Leaves the ranks (MPI's finalize, after every rank has come here); this thread then
/// runs alone.
pub fn leave() {
    COMM.with(|s| s.borrow_mut().take());
}

/// Runs `f` with this thread's communicator ([`Solo`] when none was joined).
pub fn with<R>(f: impl FnOnce(&dyn Comm) -> R) -> R {
    COMM.with(|s| match s.borrow().as_deref() {
        Some(c) => f(c),
        None => f(&Solo),
    })
}

/// This process's place among the ranks it joined (rank 0 of 1 alone).
pub fn place() -> Place {
    with(|c| Place { rank: c.rank(), ranks: c.size() })
}

/// True when every rank says `ok` (collective; `ok` itself alone): what lets the ranks
/// stop together when one of them (rank 0, writing the output) fails.
pub fn agree(ok: bool) -> bool {
    with(|c| c.reduce(&[(!ok) as u8 as f64], Reduce::Max)[0] == 0.0)
}
