//! Recorders: where a run's frames and statistics go (setup / frame / stats / finish).
//! `mcap` writes MCAP (every topic and JSON schema in [`topics`]), `inspect` reads it back;
//! `memory` keeps everything for tests.

mod colors;
mod frame;
pub mod inspect;
mod layout;
mod live;
mod mcap;
mod memory;
mod recorder;

pub use colors::{category, id_color, ramp, ColorBy};
pub use frame::{BeltLoop, Frame, Style, SurfaceGeometry, SurfacePose};
pub use layout::{layout_json, scene_bounds, Measured};
pub use mcap::{topics, wear_values, McapRecorder};
pub use memory::MemoryRecorder;
pub use recorder::{RecordError, Recorder};
