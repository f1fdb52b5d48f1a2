//! Particle–particle neighbours: the hashed cell grid, the Verlet list built from it, and
//! the contact histories aligned with the list's entries.

mod grid;
mod histories;
mod verlet;

pub use grid::CellGrid;
pub use histories::{PairEntry, PairHistories};
pub use verlet::{row_starts, VerletList, SKIN_GROWTH, SKIN_STEPS};
