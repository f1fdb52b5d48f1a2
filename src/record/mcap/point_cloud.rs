//! The particle state as a point cloud: `/particles/state`, its fields ([`STATE_FIELDS`]) and their packing.

use super::convert::{pose, stamp};
use crate::math::{DQuat, DVec3};
use crate::record::Frame;
use foxglove::messages::{packed_element_field::NumericType, PackedElementField, PointCloud};

/// Field names of `/particles/state`, all float64, followed by uint32 `id` and `material`.
pub const STATE_FIELDS: [&str; 10] = ["x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "radius"];

/// The frame's particles, one point each: the [`STATE_FIELDS`] as little-endian float64 at
/// 8-byte offsets, then `id` and `material` (its index among the scenario's materials,
/// sorted by name) as uint32 (stride 88 bytes).
pub(super) fn point_cloud(f: &Frame) -> PointCloud {
    let stride = 8 * STATE_FIELDS.len() + 8;
    let mut fields: Vec<PackedElementField> = STATE_FIELDS
        .iter()
        .enumerate()
        .map(|(k, n)| PackedElementField { name: (*n).into(), offset: 8 * k as u32, r#type: NumericType::Float64 as i32 })
        .collect();
    fields.push(PackedElementField { name: "id".into(), offset: 8 * STATE_FIELDS.len() as u32, r#type: NumericType::Uint32 as i32 });
    fields.push(PackedElementField {
        name: "material".into(),
        offset: 8 * STATE_FIELDS.len() as u32 + 4,
        r#type: NumericType::Uint32 as i32,
    });
    let mut data = Vec::with_capacity(stride * f.position.len());
    for i in 0..f.position.len() {
        let (p, v, w) = (f.position[i], f.velocity[i], f.angular_velocity[i]);
        for x in [p.x, p.y, p.z, v.x, v.y, v.z, w.x, w.y, w.z, f.radius[i]] {
            data.extend_from_slice(&x.to_le_bytes());
        }
        data.extend_from_slice(&f.id[i].to_le_bytes());
        data.extend_from_slice(&u32::from(f.material.get(i).copied().unwrap_or(0)).to_le_bytes());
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
