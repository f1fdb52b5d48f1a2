//! Sphere–triangle-mesh contacts: the mesh BVH queried with the sphere's box, the closest
//! point on each triangle, and the local-minimum rule that makes a flat edge or vertex one
//! contact, a concave corner two and a convex ridge one
//! (`docs/parry-surface-contacts.md` §3).

use super::SurfaceContact;
use crate::math::DVec3;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::TriMesh;

/// Reusable buffers for [`sphere_mesh_contacts`].
#[derive(Clone, Debug, Default)]
pub struct MeshScratch {
    /// Triangle, its closest point to the centre, distance (m).
    cand: Vec<(u32, DVec3, f64)>,
}

/// Appends to `out` one contact per locally closest patch of `mesh` within `r` of the
/// centre `c` (both in the mesh's local frame): the candidates taken closest first, each
/// kept unless an earlier one's triangle holds its closest point (within 1e-7 r). Clusters
/// of nearby closest points, each skipped when another triangle held its point, lost every
/// contact of a sphere resting 4.5e-10 m off a vertex shared by 8 triangles (each cluster
/// skipped for the other) and dropped it through the plate. The normal points from the sphere into
/// the mesh, `(q − c)/|q − c|`, so the mesh is two-sided; curvature 0 (flat facets).
pub fn sphere_mesh_contacts(mesh: &TriMesh, c: DVec3, r: f64, s: &mut MeshScratch, out: &mut Vec<SurfaceContact>) {
    s.cand.clear();
    let aabb = Aabb::new(c - DVec3::splat(r), c + DVec3::splat(r));
    let ntri = mesh.num_triangles() as u32;
    for id in mesh.bvh().intersect_aabb(&aabb) {
        if id >= ntri {
            continue;
        }
        let proj = mesh.triangle(id).project_local_point(c, false);
        let d2 = (c - proj.point).length_squared();
        if d2 < r * r {
            s.cand.push((id, proj.point, d2.sqrt()));
        }
    }
    // Closest first (ties by triangle): a point on a triangle that an earlier candidate's
    // triangle also holds belongs to that candidate's patch (the distance to a triangle is
    // convex, so a triangle holding q reaches at least as close as q).
    s.cand.sort_unstable_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)));
    let tol2 = (1e-7 * r).powi(2);
    'k: for k in 0..s.cand.len() {
        let (tri, q, d) = s.cand[k];
        for &(earlier, _, _) in &s.cand[..k] {
            if (mesh.triangle(earlier).project_local_point(q, false).point - q).length_squared() < tol2 {
                continue 'k;
            }
        }
        if d > 0.0 {
            out.push(SurfaceContact { normal: (q - c) / d, delta: r - d, point: q, curvature: 0.0, feature: tri });
        }
    }
}
