//! Rigid multi-sphere particles (clumps) for angular ore. Landed so far: templates and the
//! mass properties of their union (`template.rs`); their motion, contacts, factories and
//! scenario section come next (docs/clumps.md).

mod template;

pub use template::{Member, Template};
