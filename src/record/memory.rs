//! A recorder that keeps everything in memory (for tests).

use super::{Frame, RecordError, Recorder, SurfaceGeometry, SurfacePose};
use crate::analysis::Stats;

/// Keeps every surface, frame and statistics sample.
#[derive(Clone, Debug, Default)]
pub struct MemoryRecorder {
    /// The surfaces given at setup.
    pub surfaces: Vec<SurfaceGeometry>,
    /// All frames.
    pub frames: Vec<Frame>,
    /// All statistics samples.
    pub stats: Vec<Stats>,
    /// Whether `finish` was called.
    pub finished: bool,
    /// JSON samples: topic, time, decoded value.
    pub samples: Vec<(String, f64, serde_json::Value)>,
}

impl Recorder for MemoryRecorder {
    fn setup(&mut self, _time: f64, surfaces: &[SurfaceGeometry], _poses: &[SurfacePose]) -> Result<(), RecordError> {
        self.surfaces = surfaces.to_vec();
        Ok(())
    }
    fn frame(&mut self, frame: Frame) -> Result<(), RecordError> {
        self.frames.push(frame);
        Ok(())
    }
    fn stats(&mut self, stats: &Stats) -> Result<(), RecordError> {
        self.stats.push(*stats);
        Ok(())
    }
    fn sample(&mut self, topic: &str, _: &'static str, _: &'static str, time: f64, json: Vec<u8>) -> Result<(), RecordError> {
        let v = serde_json::from_slice(&json).map_err(|e| RecordError(e.to_string()))?;
        self.samples.push((topic.to_string(), time, v));
        Ok(())
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        self.finished = true;
        Ok(())
    }
}
