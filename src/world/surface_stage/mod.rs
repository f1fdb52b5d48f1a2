//! The particle–surface stage: per-particle candidate surfaces (refreshed with the
//! Verlet list, [`candidates`]), the contacts through parry, seams and history matching
//! ([`seams`]), histories in flat buffers ([`histories`]), and the loads and wear of each
//! surface.

mod candidates;
mod histories;
mod seams;

pub use candidates::SurfaceCandidates;
pub use histories::{HistoryPart, Run, SurfaceHistories};
pub use seams::continuations;

use super::stats::Overlap;
use super::{SurfaceLoad, TriangleWear, World};
use crate::contact::{Body, ContactHistory, ContactLaw, Geometry, RollingModel, SurfaceHistory, Velocities};
use crate::math::{tangential, DVec3};
use crate::surfaces::{MeshScratch, SurfaceContact};
use crossbeam_utils::CachePadded;
use parry3d_f64::either::Either;

/// What the surface stage keeps from step to step.
#[derive(Clone, Debug, Default)]
pub struct SurfaceStage {
    /// Per particle, the surfaces it may touch until the list's next rebuild.
    pub candidates: SurfaceCandidates,
    /// The particles' surface-contact histories.
    pub history: SurfaceHistories,
    /// Each thread range's buffers.
    pub scratch: Vec<CachePadded<SurfaceScratch>>,
}

impl World {
    /// Readies the surface stage for this step: load and wear slots, candidate lists.
    pub(in crate::world) fn prepare_surfaces(&mut self) {
        let first = self.first_own();
        self.chunks.fit(&self.particles.member[first..]);
        let ns = self.surfaces.len();
        self.surface_loads.resize(ns, SurfaceLoad::default());
        let (list, p) = (&self.neighbours, &self.particles);
        self.surface_stage.candidates.refresh(list.version, list.half_skins(), &self.surfaces, p);
        // One slot per liner triangle of each surface (a checkpoint may hold none).
        self.surface_wear.resize_with(ns, Vec::new);
        for (w, s) in self.surface_wear.iter_mut().zip(&self.surfaces.surfaces) {
            let n = s.shape.liner_len();
            if w.len() != n {
                w.resize(n, TriangleWear::default());
            }
        }
    }

    /// The surface contacts of the particles of `part` (from `part.first`), chunk by chunk
    /// (`bounds`: the world's chunk bounds, absolute rows; the range holds whole chunks), so
    /// that loads sum alike for any split: each chunk's loads and statistics into
    /// `scratch.chunks`, and the force and torque of every particle that has contacts into
    /// `scratch.forces`.
    pub(in crate::world) fn surface_range<const LAW: usize>(&self, part: HistoryPart, bounds: &[usize], scratch: &mut SurfaceScratch) {
        let ns = self.surfaces.len();
        let HistoryPart { first, mut runs, done, new, buf } = part;
        new.clear();
        let (a, b) = (bounds.partition_point(|&x| x < first), bounds.partition_point(|&x| x <= first + runs.len()));
        let spans = &bounds[a..b];
        assert!(runs.is_empty() || (spans.first() == Some(&first) && spans.last() == Some(&(first + runs.len()))));
        let chunks = if ns == 0 { 0 } else { spans.len().saturating_sub(1) };
        scratch.chunks.resize_with(chunks, SurfaceChunk::default);
        scratch.forces.clear();
        let margin = self.surface_margin();
        for (w, out) in spans.windows(2).zip(&mut scratch.chunks) {
            out.clear(ns);
            let (these, rest) = std::mem::take(&mut runs).split_at_mut(w[1] - w[0]);
            runs = rest;
            for (k, run) in these.iter_mut().enumerate() {
                let i = w[0] + k;
                if run.len == 0 && self.surface_stage.candidates.surely_clear(self.neighbours.version, self.particles.len(), i) {
                    continue;
                }
                let start = new.len();
                let found = self.surface_contacts_of::<LAW>(i, margin, run.of(done), new, &mut scratch.contact, out);
                *run = Run { start: start as u32, buf, len: (new.len() - start) as u16 };
                if let Some((fi, ti, li)) = found {
                    scratch.forces.push(SurfaceForce { particle: i as u32, force: fi, torque: ti, load: li });
                }
            }
        }
    }

    /// Adds the ranges' chunks' loads, wear and statistics, in chunk order; on a world cut
    /// among ranks, rank 0 then adds the other ranks' chunks, ranks ascending (the order
    /// one process adds them in), and holds the world's loads and wear.
    pub(in crate::world) fn merge_surface_chunks(&mut self) {
        for l in &mut self.surface_loads {
            (l.normal_force, l.tangential_force) = (0.0, 0.0);
            (l.force, l.moment, l.power) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        }
        let scratch = std::mem::take(&mut self.surface_stage.scratch);
        for ch in scratch.iter().flat_map(|s| &s.chunks) {
            self.add_chunk(ch);
            self.stats.surface_contacts += ch.count;
            self.stats.note_worst(ch.worst);
        }
        if self.share.is_some() {
            let ns = self.surfaces.len();
            let mut mine = Vec::new();
            for ch in scratch.iter().flat_map(|s| &s.chunks).filter(|c| !c.is_empty()) {
                ch.write(&mut mine);
            }
            for data in self.chunks_to_rank0(mine) {
                let mut rest = &data[..];
                while !rest.is_empty() {
                    let (ch, used) = SurfaceChunk::read(rest, ns);
                    self.add_chunk(&ch);
                    rest = &rest[used..];
                }
            }
        }
        self.surface_stage.scratch = scratch;
    }

    /// Adds one chunk's loads and wear.
    fn add_chunk(&mut self, ch: &SurfaceChunk) {
        // The impulse of a force evaluation acts over Δt (two half kicks), that of a run's
        // first over its first half kick alone: the power's work counts it so.
        let kicked = if self.velocities == Velocities::AtState { 0.5 * self.dt } else { self.dt };
        for (l, x) in self.surface_loads.iter_mut().zip(&ch.loads) {
            l.normal_force += x.normal_force;
            l.tangential_force += x.tangential_force;
            l.impact_energy += x.impact_energy;
            l.shear_work += x.shear_work;
            l.force += x.force;
            l.moment += x.moment;
            l.power += x.power;
            l.work += x.power * kicked;
        }
        for hit in &ch.wear {
            if let Some(w) = self.surface_wear[hit.surface as usize].get_mut(hit.triangle as usize) {
                w.shear_work += hit.shear;
                w.impact_energy += hit.impact;
                w.normal_impulse += hit.normal_impulse;
            }
        }
    }

    /// The margin (m) beyond particle i's reach to a surface: 0.625 Δt times the fastest
    /// surface speed (0 without step means).
    fn surface_margin(&self) -> f64 {
        if self.pairs.has_step_means() {
            0.625 * self.dt * self.surfaces.fastest_speed()
        } else {
            0.0
        }
    }

    /// The surface contacts of particle `i`, and those it may make within the coming half
    /// step (up to its reach and `margin` m away, [`World::fill_reach`]): its total force and
    /// torque (`None` without contacts).
    /// Its histories of the last step are `old`; this step's are appended to `fresh`; the
    /// chunk's loads and statistics are updated.
    fn surface_contacts_of<const LAW: usize>(
        &self,
        i: usize,
        margin: f64,
        old: &[SurfaceHistory],
        fresh: &mut Vec<SurfaceHistory>,
        scratch: &mut ContactScratch,
        out: &mut SurfaceChunk,
    ) -> Option<(DVec3, DVec3, f64)> {
        let (c, r) = (self.particles.position[i], self.particles.radius[i]);
        let (mut force, mut torque, mut load) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        let load_before = self.particles.contact_load[i];
        let reach = self.pair_stage.reach.get(i).map_or(0.0, |&x| x - r + margin);
        let first = fresh.len();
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
        let candidates = &self.surface_stage.candidates;
        let list = if candidates.valid(self.neighbours.version, self.particles.len()) {
            Either::Left(candidates.of(i).iter().map(|&s| s as usize))
        } else {
            Either::Right(0..self.surfaces.len())
        };
        let ContactScratch { contacts, mesh, found, ranked, continues } = scratch;
        found.clear();
        for s in list {
            contacts.clear();
            self.surfaces.contacts_within(s, c, r, reach, mesh, contacts);
            found.extend(contacts.iter().map(|&k| (s, k)));
        }
        if found.is_empty() {
            return None;
        }
        self.merge_seams(found, r, (mesh, contacts));
        continuations(found, old, ranked, continues);
        for (&(s, k), &cont) in found.iter().zip(continues.iter()) {
            let surf = &self.surfaces.surfaces[s];
            let Some(pair) = self.pairs.get(self.particles.material[i] as usize, surf.material as usize) else { continue };
            let is_new = cont.is_none();
            let mut h = cont.map_or(ContactHistory::default(), |m| old[m].state);
            let bj = Body {
                // At the particle's contact point, midway into the overlap (where the
                // relative velocity is taken), not on the surface: a drum's Ω δ/2 apart.
                velocity: surf.motion.velocity_at(k.point + k.normal * (0.5 * k.delta), k.normal),
                angular_velocity: surf.motion.angular_velocity_at(k.point),
                radius: 0.0,
                curvature: k.curvature,
                mass: f64::INFINITY,
                inertia: f64::INFINITY,
                patch_shift: 0.0,
            };
            // A patch not touched yet that the particle does not reach within the coming
            // half step (0.625 Δt at its approach rate) is left out.
            if k.delta <= 0.0 && k.delta + 0.625 * dt * (bi.velocity - bj.velocity).dot(k.normal) <= 0.0 {
                continue;
            }
            let law = ContactLaw::for_kernel::<LAW>(pair.law);
            let rolling = law.rolling == RollingModel::Epsd;
            // A clump member pushes with its clump's effective mass at the contact.
            let bi = match p.clump[i] {
                crate::clump::FREE => bi,
                b => Body { mass: self.clumps.effective_mass(b as usize, c - self.clumps.position[b as usize], k.normal), ..bi },
            };
            let g = Geometry::with_surface(k.normal.into(), k.delta, &(&bi).into(), &(&bj).into(), rolling).with_loads(load_before, 0.0);
            let f = law.evaluate(&g, pair, &mut h, dt, self.velocities);
            force += f.force;
            torque += f.torque_i;
            if f.normal > 0.0 {
                load += 0.5;
            }
            let load = &mut out.loads[s];
            load.normal_force += f.normal;
            // The particle's force and couple, seen from the surface.
            load.force -= f.force;
            load.moment -= c.cross(f.force) + f.torque_i;
            load.power += f.force.dot(bj.velocity);
            load.tangential_force += f.tangential;
            let shear = tangential(f.force, g.n.into()).dot(g.v_t.into()).abs() * dt;
            let impact = if is_new && g.v_n < 0.0 { 0.5 * bi.mass * g.v_n * g.v_n } else { 0.0 };
            load.shear_work += shear;
            load.impact_energy += impact;
            if !matches!(surf.shape, crate::surfaces::SurfaceShape::Plane) {
                out.wear.push(WearHit { surface: s as u16, triangle: k.feature, shear, impact, normal_impulse: f.normal * dt });
            }
            out.worst.note(k.delta, r, i);
            out.count += (k.delta > 0.0) as usize;
            fresh.push(SurfaceHistory { surface: s as u16, normal: k.normal.to_array(), state: h });
        }
        (fresh.len() > first).then_some((force, torque, load))
    }
}

#[derive(Clone, Debug, Default)]
pub struct ContactScratch {
    /// One surface's contacts.
    contacts: Vec<SurfaceContact>,
    mesh: MeshScratch,
    /// All surfaces' contacts of the particle: (surface, contact).
    found: Vec<(usize, SurfaceContact)>,
    /// (n·n_old, contact, old entry) pairs within 30°.
    ranked: Vec<(f64, u16, u8)>,
    /// The old entry each contact continues.
    continues: Vec<Option<usize>>,
}

/// Particles per block of the surface candidates' parallel refresh.
pub const SURFACE_CHUNK: usize = crate::parallel::ranges::RANGE_ALIGN;

#[derive(Clone, Debug, Default)]
pub struct SurfaceChunk {
    /// Per surface, the chunk's loads.
    loads: Vec<SurfaceLoad>,
    /// The chunk's mesh hits.
    wear: Vec<WearHit>,
    /// Touching contacts.
    count: usize,
    /// The largest overlap.
    worst: Overlap,
}

/// One contact's share of a mesh triangle's wear.
#[derive(Clone, Copy, Debug)]
struct WearHit {
    surface: u16,
    triangle: u32,
    /// Shear work, J.
    shear: f64,
    /// Impact energy, J.
    impact: f64,
    /// Normal impulse P Δt, N·s.
    normal_impulse: f64,
}

/// Doubles per surface load in a chunk sent to rank 0: P, F_t, impact, shear, F, M, power.
const LOAD_DOUBLES: usize = 11;
/// Doubles per mesh hit sent: surface, triangle, shear, impact, impulse.
const HIT_DOUBLES: usize = 5;

impl SurfaceChunk {
    /// True when adding the chunk changes nothing (no contact touched a surface; adding
    /// +0.0 changes no sum's bits, so such chunks need not travel).
    fn is_empty(&self) -> bool {
        self.wear.is_empty() && self.loads.iter().all(|l| *l == SurfaceLoad::default())
    }

    /// The chunk's loads and wear as doubles, appended to `out` (for rank 0).
    fn write(&self, out: &mut Vec<f64>) {
        for l in &self.loads {
            out.extend([l.normal_force, l.tangential_force, l.impact_energy, l.shear_work]);
            out.extend(l.force.to_array().into_iter().chain(l.moment.to_array()));
            out.push(l.power);
        }
        out.push(self.wear.len() as f64);
        for h in &self.wear {
            out.extend([h.surface as f64, h.triangle as f64, h.shear, h.impact, h.normal_impulse]);
        }
    }

    /// A chunk of `ns` surfaces from the front of `d` ([`SurfaceChunk::write`]'s form) and
    /// the doubles it took.
    fn read(d: &[f64], ns: usize) -> (SurfaceChunk, usize) {
        let v3 = |d: &[f64]| DVec3::new(d[0], d[1], d[2]);
        let loads = d[..ns * LOAD_DOUBLES]
            .chunks_exact(LOAD_DOUBLES)
            .map(|l| SurfaceLoad {
                normal_force: l[0],
                tangential_force: l[1],
                impact_energy: l[2],
                shear_work: l[3],
                force: v3(&l[4..]),
                moment: v3(&l[7..]),
                power: l[10],
                work: 0.0,
            })
            .collect();
        let at = ns * LOAD_DOUBLES;
        let hits = d[at] as usize;
        let wear = d[at + 1..at + 1 + hits * HIT_DOUBLES]
            .chunks_exact(HIT_DOUBLES)
            .map(|h| WearHit { surface: h[0] as u16, triangle: h[1] as u32, shear: h[2], impact: h[3], normal_impulse: h[4] })
            .collect();
        (SurfaceChunk { loads, wear, count: 0, worst: Overlap::default() }, at + 1 + hits * HIT_DOUBLES)
    }

    /// Empties the chunk for `ns` surfaces, keeping its buffers.
    fn clear(&mut self, ns: usize) {
        self.loads.clear();
        self.loads.resize(ns, SurfaceLoad::default());
        self.wear.clear();
        (self.count, self.worst) = (0, Overlap::default());
    }
}

/// One thread range's buffers for the surface stage, kept from step to step, so that each
/// is allocated and written by the thread of that range alone (made afresh, they moved
/// between the cores through the allocator: `docs/performance.md`).
#[derive(Clone, Debug, Default)]
pub struct SurfaceScratch {
    contact: ContactScratch,
    /// The range's chunks of particles, in order: loads, wear and statistics.
    chunks: Vec<SurfaceChunk>,
    /// Each particle of the range with contacts and its totals.
    pub forces: Vec<SurfaceForce>,
}

/// A particle's total surface force, for its range's sums.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceForce {
    /// The particle.
    pub particle: u32,
    /// Its total surface force, N.
    pub force: DVec3,
    /// Its total surface torque, N·m.
    pub torque: DVec3,
    /// Its surface contact load, −.
    pub load: f64,
}
