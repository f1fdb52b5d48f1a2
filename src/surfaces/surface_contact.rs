//! One contact between a particle and a working surface.

use crate::math::DVec3;

/// A sphere–surface contact: `normal` unit, from the particle into the surface; `delta`
/// overlap (m); `point` the closest surface point (m); `curvature` of the surface there
/// (1/m: 0 flat, −1/R inside a drum, +1/R on a pulley).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceContact {
    /// Unit normal from the particle into the surface.
    pub normal: DVec3,
    /// Overlap, m.
    pub delta: f64,
    /// Contact point on the surface, m.
    pub point: DVec3,
    /// Surface curvature at the contact, 1/m.
    pub curvature: f64,
    /// The mesh triangle the contact lies on (0 for analytic shapes).
    pub feature: u32,
}
