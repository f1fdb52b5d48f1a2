//! Recorders: where a run's frames and statistics go (setup / frame / stats / finish).
//! `mcap` writes MCAP (every topic and JSON schema in [`topics`]), `inspect` reads it back;
//! `memory` keeps everything for tests.

mod colors;
pub mod export;
mod frame;
pub mod inspect;
mod layout;
mod live;
mod mcap;
mod memory;
pub mod particle_frame;
mod recorder;
pub mod report;
mod svg;
pub mod vtk;

pub use colors::{category, id_color, ramp, ColorBy};
pub use frame::{BeltLoop, Frame, Style, SurfaceGeometry, SurfacePose};
pub use layout::{layout_json, scene_bounds, Bounds, Measured};
pub use mcap::{topics, wear_values, McapRecorder};
pub use memory::MemoryRecorder;
pub use recorder::{RecordError, Recorder};
