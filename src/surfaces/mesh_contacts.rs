//! Sphere–triangle-mesh contacts: the mesh BVH queried with the sphere's box, the closest
//! point on each triangle, and the local-minimum rule that makes a flat edge or vertex one
//! contact, a concave corner two and a convex ridge one
//! (`notes/parry-surface-contacts.md` §3).

use super::SurfaceContact;
use crate::math::DVec3;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::TriMesh;

/// Reusable buffers for [`sphere_mesh_contacts`].
#[derive(Clone, Debug, Default)]
pub struct MeshScratch {
    cand: Vec<(u32, DVec3, f64)>,
    cluster: Vec<u32>,
}

/// Appends to `out` one contact per locally closest patch of `mesh` within `r` of the
/// centre `c` (both in the mesh's local frame). The normal points from the sphere into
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
    if s.cand.is_empty() {
        return;
    }
    if s.cand.len() == 1 {
        let (tri, q, d) = s.cand[0];
        if d > 0.0 {
            out.push(SurfaceContact { normal: (q - c) / d, delta: r - d, point: q, curvature: 0.0, feature: tri });
        }
        return;
    }
    let tol2 = (1e-7 * r).powi(2);
    let n = s.cand.len();
    s.cluster.clear();
    s.cluster.resize(n, u32::MAX);
    let mut nclu = 0u32;
    for i in 0..n {
        if s.cluster[i] != u32::MAX {
            continue;
        }
        s.cluster[i] = nclu;
        for j in i + 1..n {
            if s.cluster[j] == u32::MAX && (s.cand[j].1 - s.cand[i].1).length_squared() < tol2 {
                s.cluster[j] = nclu;
            }
        }
        nclu += 1;
    }
    'k: for k in 0..nclu {
        let mut rep = usize::MAX;
        for i in 0..n {
            if s.cluster[i] == k && (rep == usize::MAX || s.cand[i].2 < s.cand[rep].2) {
                rep = i;
            }
        }
        let (tri, q, d) = s.cand[rep];
        for j in 0..n {
            if s.cluster[j] != k {
                let pj = mesh.triangle(s.cand[j].0).project_local_point(q, false).point;
                if (pj - q).length_squared() < tol2 {
                    continue 'k;
                }
            }
        }
        if d > 0.0 {
            out.push(SurfaceContact { normal: (q - c) / d, delta: r - d, point: q, curvature: 0.0, feature: tri });
        }
    }
}
