//! The particle–surface stage: per-particle candidate surfaces (refreshed with the
//! Verlet list), the contacts through parry, histories matched by normal, and the loads
//! and wear of each surface.

use super::particle_contacts::note_overlap;
use super::{SurfaceLoad, World};
use crate::contact::{Body, ContactHistory, ContactLaw, Geometry, RollingModel, SurfaceHistory};
use crate::math::{tangential, DVec3};
use crate::surfaces::{MeshScratch, SurfaceContact};
use parry3d_f64::either::Either;

/// cos 30°: the widest normal turn over which a surface contact keeps its history.
const COS_MATCH: f64 = 0.866_025_403_784_438_6;

impl World {
    /// Readies the surface stage for this step: load and wear slots, candidate lists.
    pub(super) fn prepare_surfaces(&mut self) {
        let ns = self.surfaces.len();
        self.surface_loads.resize(ns, SurfaceLoad::default());
        self.refresh_surface_candidates();
        if self.surface_wear.len() != ns {
            self.surface_wear = self
                .surfaces
                .surfaces
                .iter()
                .map(|s| match &s.shape {
                    crate::surfaces::SurfaceShape::Mesh(m) => vec![[0.0; 2]; m.as_trimesh().map_or(0, |t| t.num_triangles())],
                    _ => Vec::new(),
                })
                .collect();
        }
    }

    /// The surface contacts of particles `first..` (one history list each in `history`), in
    /// fixed chunks of [`SURFACE_CHUNK`] counted from particle 0 (`first` starts one), so
    /// that loads sum alike for any split: each chunk's loads and statistics, and the force
    /// and torque of every particle that has contacts.
    pub(super) fn surface_range<const LAW: usize>(&self, first: usize, history: &mut [Vec<SurfaceHistory>]) -> (Vec<SurfaceChunk>, Vec<(u32, DVec3, DVec3)>) {
        let ns = self.surfaces.len();
        let (mut chunks, mut forces) = (Vec::new(), Vec::new());
        if ns == 0 {
            return (chunks, forces);
        }
        let mut scratch = (Vec::new(), MeshScratch::default(), Vec::new());
        for (c, hist) in history.chunks_mut(SURFACE_CHUNK).enumerate() {
            let mut out = SurfaceChunk { loads: vec![SurfaceLoad::default(); ns], ..Default::default() };
            for (k, h) in hist.iter_mut().enumerate() {
                let i = first + c * SURFACE_CHUNK + k;
                if h.is_empty() && self.surely_clear(i) {
                    continue;
                }
                if let Some((fi, ti)) = self.surface_contacts_of::<LAW>(i, h, &mut scratch, &mut out) {
                    forces.push((i as u32, fi, ti));
                }
            }
            chunks.push(out);
        }
        (chunks, forces)
    }

    /// Adds the chunks' loads, wear and statistics, in chunk order.
    pub(super) fn merge_surface_chunks(&mut self, chunks: Vec<SurfaceChunk>) {
        for l in &mut self.surface_loads {
            l.normal_force = 0.0;
            l.tangential_force = 0.0;
        }
        for ch in chunks {
            for (l, x) in self.surface_loads.iter_mut().zip(&ch.loads) {
                l.normal_force += x.normal_force;
                l.tangential_force += x.tangential_force;
                l.impact_energy += x.impact_energy;
                l.shear_work += x.shear_work;
            }
            for (sf, tri, shear, impact) in ch.wear {
                if let Some(w) = self.surface_wear[sf as usize].get_mut(tri as usize) {
                    w[0] += shear;
                    w[1] += impact;
                }
            }
            self.stats.surface_contacts += ch.count;
            if ch.worst.0 > self.stats.max_overlap_ratio {
                self.stats.max_overlap_ratio = ch.worst.0;
                self.stats.worst_particle = ch.worst.1;
            }
        }
    }

    /// Rebuilds the per-particle surface candidates with the Verlet list: the surfaces
    /// that each particle's sphere grown by its skin may touch ([`crate::surfaces::SurfaceSet::candidates`]);
    /// a particle moves less than half its skin until the next rebuild.
    fn refresh_surface_candidates(&mut self) {
        if self.particles.len() < 2 || self.candidates_build == self.neighbours.version {
            return;
        }
        use rayon::prelude::*;
        let (half_skin, surfaces, p) = (self.neighbours.half_skins(), &self.surfaces, &self.particles);
        // In parallel over fixed chunks of particles, joined in order.
        let parts: Vec<(Vec<u16>, Vec<u32>)> = (p.position.par_chunks(SURFACE_CHUNK).zip(p.radius.par_chunks(SURFACE_CHUNK)).zip(half_skin.par_chunks(SURFACE_CHUNK)))
            .map(|((x, r), h)| {
                let (mut scratch, mut found, mut ends) = ((MeshScratch::default(), Vec::new()), Vec::new(), Vec::with_capacity(x.len()));
                for ((&c, &r), &h) in x.iter().zip(r).zip(h) {
                    surfaces.candidates(c, r + 2.0 * h, &mut scratch, &mut found);
                    ends.push(found.len() as u32);
                }
                (found, ends)
            })
            .collect();
        self.candidate_start.clear();
        self.candidates.clear();
        self.candidate_start.push(0);
        for (found, ends) in parts {
            let base = self.candidates.len() as u32;
            self.candidates.extend(found);
            self.candidate_start.extend(ends.into_iter().map(|e| base + e));
        }
        self.candidates_build = self.neighbours.version;
    }

    /// Appends the surface candidates of particles `first..` (just taken into the list by
    /// [`World::extend_neighbours`]) when the others' are those of the list before.
    pub(super) fn append_surface_candidates(&mut self, first: usize) {
        if !self.candidates_one_change_behind(first) {
            return;
        }
        let (h, p, mut scratch) = (self.neighbours.half_skins(), &self.particles, (MeshScratch::default(), Vec::new()));
        for ((&x, &r), &h) in p.position.iter().zip(&p.radius).zip(h).skip(first) {
            self.surfaces.candidates(x, r + 2.0 * h, &mut scratch, &mut self.candidates);
            self.candidate_start.push(self.candidates.len() as u32);
        }
        self.candidates_build = self.neighbours.version;
    }

    /// Drops the candidate lists of removed particles (`keep[i]` false), when the others'
    /// are those of the list before [`World::retain_neighbours`].
    pub(super) fn retain_surface_candidates(&mut self, keep: &[bool]) {
        if !self.candidates_one_change_behind(keep.len()) {
            return;
        }
        let (old_start, old) = (std::mem::take(&mut self.candidate_start), std::mem::take(&mut self.candidates));
        self.candidate_start.push(0);
        for (i, _) in keep.iter().enumerate().filter(|k| *k.1) {
            self.candidates.extend_from_slice(&old[old_start[i] as usize..old_start[i + 1] as usize]);
            self.candidate_start.push(self.candidates.len() as u32);
        }
        self.candidates_build = self.neighbours.version;
    }

    /// True when the candidate lists, for `n` particles, are those of the list before its
    /// last change (what an append or a retain may carry forward).
    fn candidates_one_change_behind(&self, n: usize) -> bool {
        self.neighbours.version.checked_sub(1) == Some(self.candidates_build) && self.candidate_start.len() == n + 1
    }

    /// True when particle i has no candidate surface in the current candidate lists.
    #[inline]
    fn surely_clear(&self, i: usize) -> bool {
        self.candidates_valid() && self.candidate_start[i] == self.candidate_start[i + 1]
    }

    #[inline]
    fn candidates_valid(&self) -> bool {
        self.candidates_build == self.neighbours.version && self.candidate_start.len() == self.particles.len() + 1
    }

    /// The surface contacts of particle `i`: its total force and torque (`None` without
    /// contacts); updates its history list and the chunk's loads and statistics.
    fn surface_contacts_of<const LAW: usize>(
        &self,
        i: usize,
        old: &mut Vec<SurfaceHistory>,
        scratch: &mut (Vec<SurfaceContact>, MeshScratch, Vec<SurfaceHistory>),
        out: &mut SurfaceChunk,
    ) -> Option<(DVec3, DVec3)> {
        let (contacts, mesh, fresh) = scratch;
        let (c, r) = (self.particles.position[i], self.particles.radius[i]);
        let (mut force, mut torque) = (DVec3::ZERO, DVec3::ZERO);
        fresh.clear();
        let dt = self.dt;
        let p = &self.particles;
        let bi = Body {
            velocity: p.velocity[i],
            angular_velocity: p.angular_velocity[i],
            radius: r,
            curvature: 0.0,
            mass: p.mass[i],
            inertia: p.inertia[i],
            patch_shift: self.patch_factor[p.material[i] as usize],
        };
        // This particle's candidate surfaces while the list is valid, else all of them.
        let list = if self.candidates_valid() {
            let k = &self.candidates[self.candidate_start[i] as usize..self.candidate_start[i + 1] as usize];
            Either::Left(k.iter().map(|&s| s as usize))
        } else {
            Either::Right(0..self.surfaces.len())
        };
        for s in list {
            contacts.clear();
            self.surfaces.contacts(s, c, r, mesh, contacts);
            if contacts.is_empty() {
                continue;
            }
            let surf = &self.surfaces.surfaces[s];
            let surf_mat = surf.material as usize;
            let Some(pair) = self.pairs.get(self.particles.material[i] as usize, surf_mat) else { continue };
            for k in contacts.iter() {
                // Match the unused old contact of this surface with the closest normal.
                let mut best: Option<(usize, f64)> = None;
                for (m, h) in old.iter().enumerate() {
                    if h.surface as usize == s {
                        let cs = k.normal.dot(DVec3::from_array(h.normal));
                        if cs > COS_MATCH && best.is_none_or(|(_, bc)| cs > bc) {
                            best = Some((m, cs));
                        }
                    }
                }
                let is_new = best.is_none();
                let mut h = match best {
                    Some((m, _)) => {
                        old[m].surface = u16::MAX; // used
                        old[m].state
                    }
                    None => ContactHistory::default(),
                };
                let bj = Body {
                    velocity: surf.motion.velocity_at(k.point, k.normal),
                    angular_velocity: surf.motion.angular_velocity(),
                    radius: 0.0,
                    curvature: k.curvature,
                    mass: f64::INFINITY,
                    inertia: f64::INFINITY,
                    patch_shift: 0.0,
                };
                let law = ContactLaw::for_kernel::<LAW>(pair.law);
                let rolling = law.rolling == RollingModel::Epsd;
                let g = Geometry::with_surface(k.normal.into(), k.delta, &(&bi).into(), &(&bj).into(), rolling);
                let f = law.evaluate(&g, pair, &mut h, dt);
                force += f.force;
                torque += f.torque_i;
                let load = &mut out.loads[s];
                load.normal_force += f.normal;
                load.tangential_force += f.tangential;
                let shear = tangential(f.force, g.n.into()).dot(g.v_t.into()).abs() * dt;
                let impact = if is_new && g.v_n < 0.0 { 0.5 * self.particles.mass[i] * g.v_n * g.v_n } else { 0.0 };
                load.shear_work += shear;
                load.impact_energy += impact;
                if matches!(surf.shape, crate::surfaces::SurfaceShape::Mesh(_)) {
                    out.wear.push((s as u16, k.feature, shear, impact));
                }
                note_overlap(&mut out.worst, k.delta, r, i);
                out.count += 1;
                fresh.push(SurfaceHistory { surface: s as u16, normal: k.normal.to_array(), state: h });
            }
        }
        std::mem::swap(old, fresh);
        (!old.is_empty()).then_some((force, torque))
    }
}

/// Particles per chunk of the surface-contact stage (fixed, so that sums do not depend on
/// the number of threads).
pub(super) const SURFACE_CHUNK: usize = 256;

#[derive(Default)]
pub(super) struct SurfaceChunk {
    loads: Vec<SurfaceLoad>,
    wear: Vec<(u16, u32, f64, f64)>,
    count: usize,
    worst: (f64, usize),
}
