//! Rigid multi-sphere particles (clumps) for angular ore. Landed so far: templates and the
//! mass properties of their union (`template.rs`) and the rigid-body rotation step
//! (`rotation.rs`); their store, contacts, factories and scenario section come next
//! (docs/clumps.md).

mod rotation;
mod template;

pub use rotation::Rotation;
pub use template::{Member, Template};
