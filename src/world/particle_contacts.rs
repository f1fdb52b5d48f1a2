//! The particle–particle stage: the Verlet list, the contact histories aligned with its
//! entries, the contact law on each entry and the per-particle sums.
//!
//! Sum order, the same for any number of threads and whatever the rebuild schedule:
//! particle q's force is (m_q g + the entries of q's own row, partners ascending) +
//! (0 + the entries naming q as partner, rows ascending), each sum taken left to right
//! (torques alike, from 0). One thread adds the partner sums as it goes (into arrays zeroed
//! first); several threads evaluate blocks of rows in parallel, keep what each entry exerts
//! on its partner, and then let every particle gather those in row order.

use super::World;
use crate::contact::{Body, ContactForces, ContactGeometry, ContactHistory, ContactLaw, PairTable};
use crate::math::DVec3;
use crate::neighbours::row_starts;
use rayon::prelude::*;

/// Rows per block of the parallel force pass.
const ROW_BLOCK: usize = 512;

/// The particle–particle contact histories, one per Verlet-list entry, and the buffers of
/// the parallel pass.
#[derive(Clone, Debug, Default)]
pub(super) struct PairHistories {
    /// History of each list entry (default when the pair is apart).
    pub state: Vec<ContactHistory>,
    /// Threads only: each entry's force on its row particle and torque on its partner (0 when apart).
    partner_out: Vec<[DVec3; 2]>,
    /// Threads only: per particle, the entries naming it as partner, ascending (CSR).
    as_partner_start: Vec<u32>,
    as_partner: Vec<u32>,
    /// The list build `as_partner` was made for.
    as_partner_build: u64,
}

/// The particles as the contact kernel reads them: every slice cut to the same length,
/// so that one bounds check per partner covers them all.
pub(super) struct View<'a> {
    x: &'a [DVec3],
    v: &'a [DVec3],
    w: &'a [DVec3],
    r: &'a [f64],
    m: &'a [f64],
    inertia: &'a [f64],
    material: &'a [u16],
    patch: &'a [f64],
    pairs: &'a PairTable,
}

impl<'a> View<'a> {
    pub(super) fn of(world: &'a World) -> Self {
        let p = &world.particles;
        let n = p.len();
        View {
            x: &p.position[..n],
            v: &p.velocity[..n],
            w: &p.angular_velocity[..n],
            r: &p.radius[..n],
            m: &p.mass[..n],
            inertia: &p.inertia[..n],
            material: &p.material[..n],
            patch: &world.patch_factor,
            pairs: &world.pairs,
        }
    }

    /// Particle i as a contact body (a sphere's curvature is not read: K = 1/R); `patch`
    /// whether its ν/G is needed.
    #[inline(always)]
    pub(super) fn body(&self, i: usize, patch: bool) -> Body {
        Body {
            velocity: self.v[i],
            angular_velocity: self.w[i],
            radius: self.r[i],
            curvature: 0.0,
            mass: self.m[i],
            inertia: self.inertia[i],
            patch_shift: if patch { self.patch[self.material[i] as usize] } else { 0.0 },
        }
    }

    /// Row i (entries `a..b`, `state` their histories): evaluates the touching entries in
    /// ascending order and calls `each(k, j, forces)` for each (k the entry, j the
    /// partner); resets the histories of entries that came apart. Returns the row sums
    /// (force from `f0`, torque from 0) and adds to `stats`.
    ///
    /// The entries are first filtered 16 at a time by distance without a branch per
    /// entry (a third of them are apart, at random), then the touching ones evaluated.
    #[inline(always)]
    fn row<const LAW: usize>(
        &self,
        i: usize,
        (a, b): (usize, usize),
        partner: &[u32],
        state: &mut [ContactHistory],
        dt: f64,
        f0: DVec3,
        stats: &mut RowStats,
        mut each: impl FnMut(usize, usize, &ContactForces),
    ) -> (DVec3, DVec3) {
        let bi = self.body(i, true);
        let (xi, mi) = (self.x[i], self.material[i] as usize);
        let (mut f_i, mut t_i) = (f0, DVec3::ZERO);
        let partner = &partner[a..b];
        for first in (0..partner.len()).step_by(FILTER) {
            let (mut touch, mut count) = ([0u8; FILTER], 0);
            let last = (first + FILTER).min(partner.len());
            for (e, &j) in partner[first..last].iter().enumerate() {
                let j = j as usize;
                let s = bi.radius + self.r[j];
                let d2 = (self.x[j] - xi).length_squared();
                let touching = (d2 < s * s) & (d2 > 0.0);
                touch[count] = e as u8;
                count += touching as usize;
                // Almost never true, so the branch is predicted.
                if !touching & state[first + e].is_active() {
                    state[first + e] = ContactHistory::default();
                }
            }
            for &e in &touch[..count] {
                let k = first + e as usize;
                let j = partner[k] as usize;
                let h = &mut state[k];
                let Some(pair) = self.pairs.get(mi, self.material[j] as usize) else {
                    *h = ContactHistory::default();
                    continue;
                };
                let d_vec = self.x[j] - xi;
                let d = d_vec.length();
                let delta = bi.radius + self.r[j] - d;
                let law = ContactLaw::for_kernel::<LAW>(pair.law);
                let bj = self.body(j, law.patch_shift);
                let g = ContactGeometry::new(d_vec * (1.0 / d), delta, &bi, &bj);
                let c = law.evaluate(&g, pair, h, dt);
                f_i += c.force;
                t_i += c.torque_i;
                stats.0 += 1;
                note_overlap(&mut stats.1, delta, bi.radius.min(bj.radius), i);
                each(a + k, j, &c);
            }
        }
        (f_i, t_i)
    }
}

/// Entries filtered by distance at a time (at most 256: a `u8` indexes them).
const FILTER: usize = 16;

/// Count of touching entries and the largest overlap ratio with its particle.
type RowStats = (usize, (f64, usize));

#[inline]
fn worse(a: (f64, usize), b: (f64, usize)) -> (f64, usize) {
    if b.0 > a.0 { b } else { a }
}

/// Keeps the largest overlap ratio δ/r_min (dividing only when it may be larger).
#[inline(always)]
fn note_overlap(worst: &mut (f64, usize), delta: f64, r_min: f64, i: usize) {
    if delta > worst.0 * r_min {
        *worst = worse(*worst, (delta / r_min, i));
    }
}

impl World {
    /// Particle–particle contacts: writes every particle's force (starting from m g) and
    /// torque; the surface stage adds to them.
    pub(super) fn particle_contacts(&mut self) {
        let n = self.particles.len();
        self.refresh_neighbours();
        let serial = rayon::current_num_threads() == 1 || n < 2 * ROW_BLOCK;
        let (count, worst) = match (self.pairs.kernel_law(), serial) {
            (1, true) => self.pair_pass_serial::<1>(),
            (1, false) => self.pair_pass_parallel::<1>(),
            (2, true) => self.pair_pass_serial::<2>(),
            (2, false) => self.pair_pass_parallel::<2>(),
            (_, true) => self.pair_pass_serial::<0>(),
            (_, false) => self.pair_pass_parallel::<0>(),
        };
        self.stats.particle_contacts = count;
        if worst.0 > self.stats.max_overlap_ratio {
            self.stats.max_overlap_ratio = worst.0;
            self.stats.worst_particle = worst.1;
        }
    }

    /// One thread: partner sums are added as they come, into arrays zeroed first.
    fn pair_pass_serial<const LAW: usize>(&mut self) -> RowStats {
        let (dt, g) = (self.dt, self.gravity);
        let mut force = std::mem::take(&mut self.particles.force);
        let mut torque = std::mem::take(&mut self.particles.torque);
        let mut state = std::mem::take(&mut self.pair_history.state);
        force.iter_mut().for_each(|f| *f = DVec3::ZERO);
        torque.iter_mut().for_each(|t| *t = DVec3::ZERO);
        let (view, list) = (View::of(self), &self.neighbours);
        let mut stats: RowStats = (0, (0.0, usize::MAX));
        for i in 0..view.x.len() {
            let (a, b) = (list.start[i] as usize, list.start[i + 1] as usize);
            let (f_i, t_i) = view.row::<LAW>(i, (a, b), &list.partner, &mut state[a..b], dt, g * view.m[i], &mut stats, |_, j, c| {
                force[j] -= c.force;
                torque[j] += c.torque_j;
            });
            force[i] += f_i;
            torque[i] += t_i;
        }
        self.particles.force = force;
        self.particles.torque = torque;
        self.pair_history.state = state;
        stats
    }

    /// Several threads: blocks of rows in parallel (each writes its own particles' row sums
    /// and what its entries exert on their partners), then every particle adds the entries
    /// naming it, in row order.
    fn pair_pass_parallel<const LAW: usize>(&mut self) -> RowStats {
        let (dt, g) = (self.dt, self.gravity);
        self.index_partners();
        let n = self.particles.len();
        let mut force = std::mem::take(&mut self.particles.force);
        let mut torque = std::mem::take(&mut self.particles.torque);
        let mut hist = std::mem::take(&mut self.pair_history);
        hist.partner_out.resize(self.neighbours.len(), [DVec3::ZERO; 2]);
        let (view, list) = (View::of(self), &self.neighbours);
        // Split the per-particle and per-entry arrays into blocks of rows.
        let mut blocks = Vec::with_capacity(n.div_ceil(ROW_BLOCK));
        {
            let (mut f, mut t, mut s, mut o) = (&mut force[..], &mut torque[..], &mut hist.state[..], &mut hist.partner_out[..]);
            for b in 0..n.div_ceil(ROW_BLOCK) {
                let rows = b * ROW_BLOCK..((b + 1) * ROW_BLOCK).min(n);
                let entries = (list.start[rows.end] - list.start[rows.start]) as usize;
                let (f0, f1) = std::mem::take(&mut f).split_at_mut(rows.len());
                let (t0, t1) = std::mem::take(&mut t).split_at_mut(rows.len());
                let (s0, s1) = std::mem::take(&mut s).split_at_mut(entries);
                let (o0, o1) = std::mem::take(&mut o).split_at_mut(entries);
                (f, t, s, o) = (f1, t1, s1, o1);
                blocks.push((rows, f0, t0, s0, o0));
            }
        }
        let per_thread = blocks.len().div_ceil(rayon::current_num_threads()).max(1);
        let stats: Vec<RowStats> = blocks
            .into_par_iter()
            .with_min_len(per_thread)
            .map(|(rows, f, t, s, o)| {
                let mut stats: RowStats = (0, (0.0, usize::MAX));
                let base = list.start[rows.start] as usize;
                o.fill([DVec3::ZERO; 2]);
                for (r, i) in rows.enumerate() {
                    let (a, b) = (list.start[i] as usize, list.start[i + 1] as usize);
                    (f[r], t[r]) = view.row::<LAW>(i, (a, b), &list.partner, &mut s[a - base..b - base], dt, g * view.m[i], &mut stats, |k, _, c| {
                        o[k - base] = [c.force, c.torque_j];
                    });
                }
                stats
            })
            .collect();
        let (start, entries, out) = (&hist.as_partner_start, &hist.as_partner, &hist.partner_out);
        force.par_iter_mut().zip(torque.par_iter_mut()).enumerate().with_min_len(n.div_ceil(rayon::current_num_threads())).for_each(|(q, (f, t))| {
            // As the one-thread pass: the partner sums start from +0. Entries apart hold +0,
            // which changes nothing: a sum started from +0 never becomes −0.
            let (mut fs, mut ts) = (DVec3::ZERO, DVec3::ZERO);
            for &k in &entries[start[q] as usize..start[q + 1] as usize] {
                fs -= out[k as usize][0];
                ts += out[k as usize][1];
            }
            *f += fs;
            *t += ts;
        });
        self.particles.force = force;
        self.particles.torque = torque;
        self.pair_history = hist;
        stats.into_iter().fold((0, (0.0, usize::MAX)), |a, b| (a.0 + b.0, worse(a.1, b.1)))
    }

    /// Builds, once per list build, the per-particle index of entries naming it as partner.
    fn index_partners(&mut self) {
        let h = &mut self.pair_history;
        if h.as_partner_build == self.neighbours.builds && h.as_partner_start.len() == self.particles.len() + 1 {
            return;
        }
        let list = &self.neighbours;
        let n = self.particles.len();
        h.as_partner_start = row_starts(n, list.partner.iter().map(|&j| j as usize));
        let mut fill: Vec<u32> = h.as_partner_start[..n].to_vec();
        h.as_partner.clear();
        h.as_partner.resize(list.len(), 0);
        for (k, &j) in list.partner.iter().enumerate() {
            h.as_partner[fill[j as usize] as usize] = k as u32;
            fill[j as usize] += 1;
        }
        h.as_partner_build = list.builds;
    }

    /// Rebuilds the Verlet list when stale and carries the contact histories over to the
    /// new list, row by row (both lists are in the current particle indices).
    pub(super) fn refresh_neighbours(&mut self) {
        if self.neighbours.skin <= 0.0 && !self.particles.is_empty() {
            let r_min = self.particles.radius.iter().cloned().fold(f64::INFINITY, f64::min);
            self.neighbours.skin = 0.4 * r_min;
        }
        if !self.neighbours.stale(&self.particles.position) {
            return;
        }
        let (old_start, old_partner) = (std::mem::take(&mut self.neighbours.start), std::mem::take(&mut self.neighbours.partner));
        let old_state = std::mem::take(&mut self.pair_history.state);
        self.neighbours.build(&self.particles.position, &self.particles.radius);
        let list = &self.neighbours;
        let mut state = vec![ContactHistory::default(); list.len()];
        let old_rows = old_start.len().saturating_sub(1);
        for i in 0..old_rows.min(self.particles.len()) {
            let (mut a, b) = (old_start[i] as usize, old_start[i + 1] as usize);
            for k in list.start[i] as usize..list.start[i + 1] as usize {
                let j = list.partner[k];
                while a < b && old_partner[a] < j {
                    a += 1;
                }
                if a < b && old_partner[a] == j {
                    state[k] = old_state[a];
                }
            }
        }
        self.pair_history.state = state;
    }

    /// Re-expresses the contact histories after the particles were renumbered:
    /// `new_index[old]` is a particle's new index (`u32::MAX` when removed). A pair whose
    /// order turns round has its history seen from the other side (spring and rolling
    /// moment negated; the twist angle is the same from both sides). The list is left stale.
    pub(super) fn renumber_pairs(&mut self, new_index: &[u32]) {
        let entries = self
            .neighbours
            .iter()
            .zip(&self.pair_history.state)
            .filter(|(_, h)| h.is_active())
            .map(|((i, j), h)| (new_index[i], new_index[j], *h))
            .collect();
        self.set_pair_entries(self.particles.len(), entries);
    }

    /// Replaces the list and its histories by `entries` (particle indices and history,
    /// either order; entries naming `u32::MAX` are dropped) and leaves the list stale.
    pub(super) fn set_pair_entries(&mut self, n: usize, mut entries: Vec<(u32, u32, ContactHistory)>) {
        entries.retain(|e| e.0 != u32::MAX && e.1 != u32::MAX && e.0 != e.1 && (e.0 as usize) < n && (e.1 as usize) < n);
        for e in &mut entries {
            if e.0 > e.1 {
                *e = (e.1, e.0, e.2.seen_from_other_side());
            }
        }
        entries.sort_unstable_by_key(|e| (e.0, e.1));
        entries.dedup_by_key(|e| (e.0, e.1));
        let start = row_starts(n, entries.iter().map(|e| e.0 as usize));
        let partner = entries.iter().map(|e| e.1).collect();
        self.pair_history.state = entries.into_iter().map(|e| e.2).collect();
        self.neighbours.set_entries(start, partner);
    }

    /// The active particle–particle histories as (id_i, id_j, history), in list order.
    pub(super) fn pair_entries_by_id(&self) -> Vec<((u32, u32), ContactHistory)> {
        let id = &self.particles.id;
        self.neighbours
            .iter()
            .zip(&self.pair_history.state)
            .filter(|(_, h)| h.is_active())
            .map(|((i, j), h)| ((id[i], id[j]), *h))
            .collect()
    }
}
