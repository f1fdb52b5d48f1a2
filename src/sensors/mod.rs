//! What watches the particles: flow sensors (mass and motion crossing a surface) and
//! hold-up regions (mass inside a box, with the blockage alarm).

mod flow;
mod region;

pub use flow::{crossings, BeltProfile, BeltSample, Crossed, FlowSample, FlowSensor, SensorShape, SensorState};
pub use region::{Blockage, HoldUpRegion, RegionSample, RegionWatch};
