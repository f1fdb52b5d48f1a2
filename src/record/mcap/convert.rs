//! Simulated time and poses as foxglove's types (shared by the scene, the point cloud and the writer).

use crate::math::{DQuat, DVec3};
use foxglove::messages::{Pose, Quaternion, Timestamp, Vector3};

/// Simulated seconds to nanoseconds (the MCAP log time).
pub(super) fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// Simulated seconds as a foxglove timestamp.
pub(super) fn stamp(t: f64) -> Timestamp {
    let ns = nanos(t);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

/// A position and rotation as a foxglove pose.
pub(super) fn pose(p: DVec3, q: DQuat) -> Pose {
    Pose { position: Some(Vector3 { x: p.x, y: p.y, z: p.z }), orientation: Some(Quaternion { x: q.x, y: q.y, z: q.z, w: q.w }) }
}
