//! Rigid multi-sphere particles (clumps) for angular ore: templates and the mass
//! properties of their union (`template.rs`), templates filled from a mesh (`mesh_fill.rs`), the shipped ones (`shipped.rs`), the
//! rigid-body rotation step (`rotation.rs`) and the table of the bodies in a world
//! (`bodies.rs`); the world's clump
//! stage (`world/clump_stage.rs`) sums their members' forces and moves them
//! (docs/clumps.md).

mod bodies;
mod mesh_fill;
mod rotation;
mod shipped;
mod template;

pub use crate::particles::{FREE, GHOST};
pub use bodies::{principal_frame, Body, Clumps, InverseInertia, Placement};
pub use mesh_fill::{fill, fill_file, Fill, FillQuality, MAX_FILL_TRIANGLES, SMALLEST_DEFAULT};
pub use rotation::Rotation;
pub use shipped::shipped;
pub use template::{Member, Template, MAX_SPHERES};
