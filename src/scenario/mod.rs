//! Scenario files: the one place RON lives. `spec` holds the serde structs, `build`
//! validates them (all problems at once, with field paths and lines) and makes a
//! [`crate::world::World`].

mod build;
mod locate;
mod spec;

pub use build::{build, load, load_with, parse, Built};
pub use locate::{line_of, parse_path, set_value, Seg};
pub use spec::*;
