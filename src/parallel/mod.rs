//! Running on several threads at once, and the only `unsafe` code of the crate (each block
//! with its SAFETY note): the team of threads, the thread ranges and their balancing, the
//! ghost copies read across ranges, and the choice of instructions for the CPU at hand.

mod cpu;
pub mod ghosts;
pub mod ranges;
mod team;

pub use cpu::{with_best_cpu, CpuTask};
pub use ghosts::Ghosts;
pub use ranges::ThreadRanges;
pub use team::{member, on_threads, wait_for};
