//! Where a particle touches several surfaces or facets: seams between surfaces butted
//! together, and which old history each new contact continues.

use crate::contact::SurfaceHistory;
use crate::math::DVec3;
use crate::surfaces::{MeshScratch, SurfaceContact};
use crate::world::World;

/// cos 30°: the widest normal turn over which a surface contact keeps its history.
const COS_MATCH: f64 = 0.866_025_403_784_438_6;

impl World {
    /// Where two surfaces meet in one plane (two meshes, a mesh and a box, butted together),
    /// one contact, as on an edge inside one mesh (`docs/physics.md` §6): the contacts of a
    /// particle on several surfaces taken closest first, each kept unless an earlier kept
    /// one's surface holds its point (within 1e-7 r). The surface that holds the closest
    /// point carries the contact: its material, motion, load and wear. (Both kept, a
    /// particle on the seam got twice the normal force.)
    pub(in crate::world) fn merge_seams(
        &self,
        found: &mut Vec<(usize, SurfaceContact)>,
        r: f64,
        (mesh, probe): (&mut MeshScratch, &mut Vec<SurfaceContact>),
    ) {
        if found.iter().all(|f| f.0 == found[0].0) {
            return;
        }
        found.sort_by(|a, b| b.1.delta.total_cmp(&a.1.delta).then(a.0.cmp(&b.0)));
        let tol = 1e-7 * r;
        let mut kept = 0;
        for k in 0..found.len() {
            // A probe of radius tol, tol/2 off the point on the particle's side: it touches
            // every surface through the point.
            let (s, q) = (found[k].0, found[k].1.point - found[k].1.normal * (0.5 * tol));
            let held = found[..kept].iter().any(|&(t, _)| {
                t != s && {
                    probe.clear();
                    self.surfaces.contacts(t, q, tol, mesh, probe);
                    !probe.is_empty()
                }
            });
            if !held {
                found[kept] = found[k];
                kept += 1;
            }
        }
        found.truncate(kept);
    }
}

/// The old history each contact of `found` continues (an index into `old`, of whose first
/// 64 entries), in `out`: every pair (contact, old entry) whose normals are within 30°
/// ranked by n·n_old, best first, each side taken once. So a contact that goes on keeps its
/// own spring — across triangles, and across the seam of two surfaces butted together —
/// and a new one at a shallow concave fold (a faceted spoon or hood) starts afresh instead
/// of taking it, which matching in triangle order allowed.
pub fn continuations(
    found: &[(usize, SurfaceContact)],
    old: &[SurfaceHistory],
    ranked: &mut Vec<(f64, u16, u8)>,
    out: &mut Vec<Option<usize>>,
) {
    ranked.clear();
    for (k, (_, c)) in found.iter().enumerate() {
        for (m, h) in old.iter().enumerate().take(64) {
            let cs = c.normal.dot(DVec3::from_array(h.normal));
            if cs > COS_MATCH {
                ranked.push((cs, k as u16, m as u8));
            }
        }
    }
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    out.clear();
    out.resize(found.len(), None);
    let mut used = 0u64;
    for &(_, k, m) in ranked.iter() {
        if out[k as usize].is_none() && used & (1 << m) == 0 {
            out[k as usize] = Some(m as usize);
            used |= 1 << m;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactHistory;

    /// At concave folds of 5°, 15° and 29° a sphere sliding on facet A meets facet B: the
    /// contact on A, found after B's, keeps A's history; B's starts afresh. (Matched in
    /// the order found, B took A's spring at every fold below 30°.)
    #[test]
    fn a_new_contact_at_a_shallow_fold_does_not_take_the_old_spring() {
        for fold in [5f64, 15.0, 29.0] {
            let a = DVec3::Z;
            let b = DVec3::new(fold.to_radians().sin(), 0.0, fold.to_radians().cos());
            let contact = |n: DVec3| SurfaceContact { normal: -n, delta: 1e-6, point: DVec3::ZERO, curvature: 0.0, feature: 0 };
            let spring = ContactHistory { spring: [1e-6, 0.0, 0.0], ..Default::default() };
            let old = [SurfaceHistory { surface: 0, normal: (-a).to_array(), state: spring }];
            let found = [(0, contact(b)), (0, contact(a))];
            let (mut ranked, mut out) = (Vec::new(), Vec::new());
            continuations(&found, &old, &mut ranked, &mut out);
            assert_eq!(out, vec![None, Some(0)], "fold {fold}°");
        }
    }
}
