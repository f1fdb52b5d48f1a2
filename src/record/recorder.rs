//! The recorder lifecycle.

use super::{Frame, SurfaceGeometry, SurfacePose};
use crate::analysis::Stats;

/// An output failure while running (the CLI maps it to exit code 3).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordError(pub String);

impl std::fmt::Display for RecordError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Receives a run's output. Every method has a no-op default; `()` records nothing.
pub trait Recorder {
    /// Called once before the first frame, at simulated time `time` (s: 0, or the time a
    /// resumed run starts from), with the working surfaces as drawn now and their poses
    /// (the reference for later pose updates).
    fn setup(&mut self, _time: f64, _surfaces: &[SurfaceGeometry], _poses: &[SurfacePose]) -> Result<(), RecordError> {
        Ok(())
    }
    /// A particle frame.
    fn frame(&mut self, _frame: Frame) -> Result<(), RecordError> {
        Ok(())
    }
    /// A statistics sample.
    fn stats(&mut self, _stats: &Stats) -> Result<(), RecordError> {
        Ok(())
    }
    /// Everything sent so far is on disk, in closed chunks and synced: called before a
    /// checkpoint is put in place, so the log never falls behind the checkpoint.
    fn sync(&mut self) -> Result<(), RecordError> {
        Ok(())
    }
    /// A JSON sample on a named topic (sensors, surface loads) with its schema name and
    /// JSON schema, stamped with simulated time `time` (s).
    fn sample(
        &mut self,
        _topic: &str,
        _schema: &'static str,
        _json_schema: &'static str,
        _time: f64,
        _json: Vec<u8>,
    ) -> Result<(), RecordError> {
        Ok(())
    }
    /// Called once at the end (also after a failure or an interrupt); closes the output.
    fn finish(&mut self) -> Result<(), RecordError> {
        Ok(())
    }
}

impl Recorder for () {}
