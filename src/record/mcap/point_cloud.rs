//! The particle state as a point cloud: `/particles/state`, its fields ([`STATE_FIELDS`]) and their packing.

use super::convert::{pose, stamp};
use crate::math::{DQuat, DVec3};
use crate::record::Frame;
use foxglove::messages::{packed_element_field::NumericType, PackedElementField, PointCloud};

/// Field names of `/particles/state`, all float64, followed by the uint32 [`STATE_INTS`].
pub const STATE_FIELDS: [&str; 14] = ["x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "radius", "qw", "qx", "qy", "qz"];

/// The uint32 fields of `/particles/state`: the sphere's id, its material (index among the
/// scenario's materials, sorted by name), its body's shape (0 a free sphere, k the k-th
/// template) and its body's id (a member's clump's).
pub const STATE_INTS: [&str; 4] = ["id", "material", "shape", "body"];

/// The frame's spheres (free ones and clump members), one point each: the [`STATE_FIELDS`]
/// as little-endian float64 at 8-byte offsets (q the body's orientation: its template's
/// frame → world),
/// then the [`STATE_INTS`] as uint32 (stride 128 bytes).
pub(super) fn point_cloud(f: &Frame) -> PointCloud {
    let stride = 8 * STATE_FIELDS.len() + 4 * STATE_INTS.len();
    let mut fields: Vec<PackedElementField> = STATE_FIELDS
        .iter()
        .enumerate()
        .map(|(k, n)| PackedElementField { name: (*n).into(), offset: 8 * k as u32, r#type: NumericType::Float64 as i32 })
        .collect();
    for (k, n) in STATE_INTS.iter().enumerate() {
        let offset = (8 * STATE_FIELDS.len() + 4 * k) as u32;
        fields.push(PackedElementField { name: (*n).into(), offset, r#type: NumericType::Uint32 as i32 });
    }
    let mut data = Vec::with_capacity(stride * f.position.len());
    for i in 0..f.position.len() {
        let (p, v, w) = (f.position[i], f.velocity[i], f.angular_velocity[i]);
        let [qw, qx, qy, qz] = f.orientation.get(i).copied().unwrap_or([1.0, 0.0, 0.0, 0.0]);
        for x in [p.x, p.y, p.z, v.x, v.y, v.z, w.x, w.y, w.z, f.radius[i], qw, qx, qy, qz] {
            data.extend_from_slice(&x.to_le_bytes());
        }
        let material = u32::from(f.material.get(i).copied().unwrap_or(0));
        let (shape, body) = (f.shape.get(i).copied().unwrap_or(0), f.body.get(i).copied().unwrap_or(f.id[i]));
        for x in [f.id[i], material, shape, body] {
            data.extend_from_slice(&x.to_le_bytes());
        }
    }
    PointCloud {
        timestamp: Some(stamp(f.time)),
        frame_id: "world".into(),
        pose: Some(pose(DVec3::ZERO, DQuat::IDENTITY)),
        point_stride: stride as u32,
        fields,
        data: data.into(),
    }
}
