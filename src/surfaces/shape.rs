//! Working-surface shapes and their analytic sphere contacts, in the shape's local frame.

use super::liner_grid::{BoxGrid, CylinderGrid};
use super::{sphere_mesh_contacts, MeshScratch, SurfaceContact};
use crate::math::DVec3;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Cuboid, SharedShape};

/// A working surface's geometry in its local frame (the pose is held by rapier).
///
/// Lengths in m. `Plane`: the solid half-space z < 0, free side +z. `Box`: a solid cuboid
/// of `half_extents`. `Cylinder`: axis along local +z from z = 0 to `height`; `inside`
/// makes it a container wall (particles inside, open ends), otherwise a solid drum or
/// pulley with flat end caps. `Mesh`: a two-sided triangle mesh.
#[derive(Clone)]
pub enum SurfaceShape {
    /// The half-space below local z = 0.
    Plane,
    /// A solid box.
    Box {
        /// Half extents, m.
        half_extents: DVec3,
    },
    /// A cylinder along local z.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Height, m.
        height: f64,
        /// True: a container wall, particles inside.
        inside: bool,
    },
    /// A triangle mesh: the rapier collider's parry `TriMesh` (shared, BVH built once in
    /// the local frame).
    Mesh(SharedShape),
}

impl SurfaceShape {
    /// Appends the contacts of a sphere (centre `c` local, radius `r`) to `out`.
    ///
    /// # Example
    /// ```
    /// use sypka::{surfaces::{SurfaceShape, MeshScratch}, math::DVec3};
    /// let mut out = Vec::new();
    /// SurfaceShape::Plane.contacts(DVec3::new(0.0, 0.0, 0.009), 0.01, &mut MeshScratch::default(), &mut out);
    /// assert_eq!(out.len(), 1);
    /// assert!((out[0].delta - 0.001).abs() < 1e-15 && out[0].normal == -DVec3::Z);
    /// ```
    pub fn contacts(&self, c: DVec3, r: f64, scratch: &mut MeshScratch, out: &mut Vec<SurfaceContact>) {
        let start = out.len();
        match self {
            SurfaceShape::Plane => {
                if c.z < r {
                    out.push(SurfaceContact {
                        normal: -DVec3::Z,
                        delta: r - c.z,
                        point: DVec3::new(c.x, c.y, 0.0),
                        curvature: 0.0,
                        feature: 0,
                    });
                }
            }
            SurfaceShape::Box { half_extents } => {
                let cub = Cuboid::new(*half_extents);
                let proj = cub.project_local_point(c, false);
                let d_vec = proj.point - c;
                let d = d_vec.length();
                if proj.is_inside {
                    // Centre inside the solid: the particle leaves through the nearest face
                    // (towards proj.point), so the normal into the surface is the opposite way.
                    let n = if d > 0.0 { -d_vec / d } else { -DVec3::Z };
                    out.push(SurfaceContact { normal: n, delta: r + d, point: proj.point, curvature: 0.0, feature: 0 });
                } else if d < r && d > 0.0 {
                    out.push(SurfaceContact { normal: d_vec / d, delta: r - d, point: proj.point, curvature: 0.0, feature: 0 });
                }
            }
            SurfaceShape::Cylinder { radius, height, inside } => cylinder_contacts(c, r, *radius, *height, *inside, out),
            SurfaceShape::Mesh(mesh) => {
                if let Some(m) = mesh.as_trimesh() {
                    sphere_mesh_contacts(m, c, r, scratch, out)
                }
            }
        }
        // A box's or cylinder's contacts name the liner grid's triangle they fall in.
        match self {
            SurfaceShape::Box { half_extents } => {
                let grid = BoxGrid::new(*half_extents);
                out[start..].iter_mut().for_each(|k| k.feature = grid.triangle(k.point));
            }
            SurfaceShape::Cylinder { radius, height, inside } => {
                let grid = CylinderGrid::new(*radius, *height, !*inside);
                out[start..].iter_mut().for_each(|k| k.feature = grid.triangle(k.point));
            }
            _ => {}
        }
    }

    /// The surface's liner map triangles in its local frame (vertices m, triangles), which
    /// contacts' `feature` numbers: a mesh's own, a box's or cylinder's grid; `None` for the
    /// unbounded plane.
    pub fn liner(&self) -> Option<(Vec<DVec3>, Vec<[u32; 3]>)> {
        match self {
            SurfaceShape::Plane => None,
            SurfaceShape::Box { half_extents } => Some(BoxGrid::new(*half_extents).mesh()),
            SurfaceShape::Cylinder { radius, height, inside } => Some(CylinderGrid::new(*radius, *height, !*inside).mesh()),
            SurfaceShape::Mesh(m) => m.as_trimesh().map(|t| (t.vertices().to_vec(), t.indices().to_vec())),
        }
    }

    /// How many liner triangles [`Self::liner`] gives, without making them.
    pub fn liner_len(&self) -> usize {
        match self {
            SurfaceShape::Plane => 0,
            SurfaceShape::Box { half_extents } => BoxGrid::new(*half_extents).triangles(),
            SurfaceShape::Cylinder { radius, height, inside } => CylinderGrid::new(*radius, *height, !*inside).triangles(),
            SurfaceShape::Mesh(m) => m.as_trimesh().map_or(0, |t| t.num_triangles()),
        }
    }

    /// A local-frame bounding box (min, max), m; `None` for the unbounded plane.
    pub fn local_aabb(&self) -> Option<(DVec3, DVec3)> {
        match self {
            SurfaceShape::Plane => None,
            SurfaceShape::Box { half_extents } => Some((-*half_extents, *half_extents)),
            SurfaceShape::Cylinder { radius, height, .. } => {
                Some((DVec3::new(-radius, -radius, 0.0), DVec3::new(*radius, *radius, *height)))
            }
            SurfaceShape::Mesh(m) => {
                let a = m.as_trimesh()?.local_aabb();
                Some((a.mins, a.maxs))
            }
        }
    }
}

/// Cylinder contacts (axis local z, 0 ≤ z ≤ `height`), written by hand: parry's solid
/// queries give the wrong depth for a particle inside a container (notes §5).
/// Inside wall: overlap ρ + r − R, normal radial outward, curvature −1/(2R). Outside: lateral
/// surface (curvature +1/(2R)), flat end caps, or the rim edge (curvature 0). The curvature
/// is the seed paper's *mean* curvature, the mean of the principal ones ±1/R and 0, so
/// that K_i + K_j is Hertz's A + B (`docs/physics.md` §1).
fn cylinder_contacts(c: DVec3, r: f64, radius: f64, height: f64, inside: bool, out: &mut Vec<SurfaceContact>) {
    let rho = (c.x * c.x + c.y * c.y).sqrt();
    let radial = if rho > 0.0 { DVec3::new(c.x / rho, c.y / rho, 0.0) } else { DVec3::X };
    if inside {
        if c.z >= 0.0 && c.z <= height && rho + r > radius {
            out.push(SurfaceContact {
                normal: radial,
                delta: rho + r - radius,
                point: DVec3::new(radial.x * radius, radial.y * radius, c.z),
                curvature: -0.5 / radius,
                feature: 0,
            });
        }
        return;
    }
    let zc = c.z.clamp(0.0, height);
    if c.z >= 0.0 && c.z <= height {
        if rho >= radius {
            if rho - radius < r {
                out.push(SurfaceContact {
                    normal: -radial,
                    delta: r - (rho - radius),
                    point: DVec3::new(radial.x * radius, radial.y * radius, c.z),
                    curvature: 0.5 / radius,
                    feature: 0,
                });
            }
        } else {
            // Centre inside the solid drum: push out through the nearest of side and caps.
            // n points into the solid (opposite to the nearest exit); the exit point is c − n d.
            let (ds, db, dt) = (radius - rho, c.z, height - c.z);
            let (n, d) = if ds <= db && ds <= dt {
                (-radial, ds)
            } else if db <= dt {
                (DVec3::Z, db)
            } else {
                (-DVec3::Z, dt)
            };
            out.push(SurfaceContact { normal: n, delta: r + d, point: c - n * d, curvature: 0.0, feature: 0 });
        }
        return;
    }
    let q = if rho <= radius { DVec3::new(c.x, c.y, zc) } else { DVec3::new(radial.x * radius, radial.y * radius, zc) };
    let d_vec = q - c;
    let d = d_vec.length();
    if d < r && d > 0.0 {
        out.push(SurfaceContact { normal: d_vec / d, delta: r - d, point: q, curvature: 0.0, feature: 0 });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(shape: &SurfaceShape, c: DVec3, r: f64) -> SurfaceContact {
        let mut out = Vec::new();
        shape.contacts(c, r, &mut MeshScratch::default(), &mut out);
        assert_eq!(out.len(), 1, "{out:?}");
        out[0]
    }

    /// A centre inside a solid is pushed out through the nearest face: the force on the
    /// particle, −P n, points out of the solid, and the contact point lies on that face.
    #[test]
    fn centres_inside_solids_are_pushed_out() {
        let b = SurfaceShape::Box { half_extents: DVec3::new(1.0, 1.0, 0.1) };
        let k = one(&b, DVec3::new(0.0, 0.0, 0.08), 0.05);
        assert!((-k.normal - DVec3::Z).length() < 1e-12 && (k.delta - 0.07).abs() < 1e-12);
        assert!((k.point.z - 0.1).abs() < 1e-12);
        let c = SurfaceShape::Cylinder { radius: 0.5, height: 2.0, inside: false };
        let k = one(&c, DVec3::new(0.45, 0.0, 1.0), 0.1);
        assert!((-k.normal - DVec3::X).length() < 1e-12 && (k.delta - 0.15).abs() < 1e-12);
        assert!((k.point - DVec3::new(0.5, 0.0, 1.0)).length() < 1e-12);
        let k = one(&c, DVec3::new(0.0, 0.0, 0.02), 0.05);
        assert!((-k.normal + DVec3::Z).length() < 1e-12 && k.point.z.abs() < 1e-12);
        let k = one(&c, DVec3::new(0.0, 0.0, 1.97), 0.05);
        assert!((-k.normal - DVec3::Z).length() < 1e-12 && (k.point.z - 2.0).abs() < 1e-12);
    }

    /// Outside contacts: the normal points from the centre into the solid.
    #[test]
    fn outside_contacts_point_into_the_solid() {
        let b = SurfaceShape::Box { half_extents: DVec3::splat(0.1) };
        let k = one(&b, DVec3::new(0.0, 0.0, 0.14), 0.05);
        assert!((k.normal + DVec3::Z).length() < 1e-12 && (k.delta - 0.01).abs() < 1e-12);
        let c = SurfaceShape::Cylinder { radius: 0.5, height: 2.0, inside: true };
        let k = one(&c, DVec3::new(0.46, 0.0, 1.0), 0.05);
        assert!((k.normal - DVec3::X).length() < 1e-12 && (k.delta - 0.01).abs() < 1e-12 && k.curvature < 0.0);
    }
}
