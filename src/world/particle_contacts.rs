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
use crate::contact::{
    Body, BodyLanes, ContactHistory, ContactLaw, Geometry, HistoryLanes, PairLanes, PairProperties, PairTable, RollingModel,
    TangentialModel, TwistingModel,
};
use crate::lanes::{Real, F2, V3};

/// The lanes the compiled laws evaluate contacts in.
type Lanes = F2;
use crate::neighbours::VerletList;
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

    /// Evaluates the touching entries of `rows` in row order, entries ascending, and calls
    /// `sink.add(i, k, j, forces)` for each (i the row, k the entry, j the partner); resets the
    /// histories of entries that came apart. `state` holds the histories of the rows'
    /// entries (entry k at `k - base`). Adds to `stats`.
    ///
    /// The entries are filtered by distance without a branch per entry (a third of them
    /// are apart, at random) into a queue; the queue is evaluated `T::LANES` contacts at a
    /// time, the last group padded with copies of its last contact.
    #[inline(always)]
    fn rows<const LAW: usize, T: Real>(
        &self,
        rows: std::ops::Range<usize>,
        list: &VerletList,
        (state, base): (&mut [ContactHistory], usize),
        dt: f64,
        stats: &mut RowStats,
        sink: &mut impl Sink,
    ) {
        let Some(first_pair) = self.pairs.first() else { return };
        let mut queue = [Queued { i: 0, k: 0, pair: first_pair }; QUEUE];
        let mut len = 0;
        for i in rows {
            let (xi, ri, mi) = (self.x[i], self.r[i], self.material[i] as usize);
            let (a, b) = (list.start[i] as usize, list.start[i + 1] as usize);
            for first in (a..b).step_by(FILTER) {
                for k in first..(first + FILTER).min(b) {
                    let j = list.partner[k] as usize;
                    let s = ri + self.r[j];
                    let d2 = (self.x[j] - xi).length_squared();
                    let pair = self.pairs.get(mi, self.material[j] as usize);
                    let touching = (d2 < s * s) & (d2 > 0.0) & pair.is_some();
                    queue[len] = Queued { i: i as u32, k: k as u32, pair: pair.unwrap_or(first_pair) };
                    len += touching as usize;
                    // Almost never true, so the branch is predicted.
                    if !touching & state[k - base].is_active() {
                        state[k - base] = ContactHistory::default();
                    }
                }
                if len >= FILTER {
                    let done = len - len % T::LANES;
                    for g in (0..done).step_by(T::LANES) {
                        self.group::<LAW, T>(&queue[g..g + T::LANES], list, (state, base), dt, stats, sink);
                    }
                    queue.copy_within(done..len, 0);
                    len -= done;
                }
            }
        }
        for g in (0..len).step_by(T::LANES) {
            self.group::<LAW, T>(&queue[g..len.min(g + T::LANES)], list, (state, base), dt, stats, sink);
        }
    }

    /// Particles `idx` as lanes; ν/G only when `patch`, the inertia only when `rolling`.
    #[inline(always)]
    fn bodies<T: Real>(&self, idx: &[usize; 4], patch: bool, rolling: bool) -> BodyLanes<T> {
        let zero = T::splat(0.0);
        BodyLanes {
            velocity: V3::gather_from(self.v, idx),
            angular_velocity: V3::gather_from(self.w, idx),
            radius: T::gather(|l| self.r[idx[l]]),
            curvature: zero,
            mass: T::gather(|l| self.m[idx[l]]),
            inertia: if rolling { T::gather(|l| self.inertia[idx[l]]) } else { zero },
            patch_shift: if patch { T::gather(|l| self.patch[self.material[idx[l]] as usize]) } else { zero },
        }
    }

    /// Evaluates the contacts `q` (at most `T::LANES`) together and reports each, in order.
    #[inline(always)]
    fn group<const LAW: usize, T: Real>(
        &self,
        q: &[Queued],
        list: &VerletList,
        (state, base): (&mut [ContactHistory], usize),
        dt: f64,
        stats: &mut RowStats,
        sink: &mut impl Sink,
    ) {
        // Lane l holds q[l], the missing lanes copies of the last one.
        let last = q.len() - 1;
        let e: [Queued; 4] = [q[0], q[1.min(last)], q[2.min(last)], q[3.min(last)]];
        let ii: [usize; 4] = e.map(|e| e.i as usize);
        let kk: [usize; 4] = e.map(|e| e.k as usize);
        let jj: [usize; 4] = kk.map(|k| list.partner[k] as usize);
        let law = ContactLaw::for_kernel::<LAW>(e[0].pair.law);
        let (rolling, zero) = (law.rolling == RollingModel::Epsd, T::splat(0.0));
        let (bi, bj) = (self.bodies::<T>(&ii, law.patch_shift, rolling), self.bodies::<T>(&jj, law.patch_shift, rolling));
        let d_vec = V3::<T>::gather_from(self.x, &jj) - V3::gather_from(self.x, &ii);
        let d = d_vec.length();
        let delta = bi.radius + bj.radius - d;
        let g = Geometry::between_spheres(d_vec * (T::splat(1.0) / d), delta, &bi, &bj, rolling);
        // Most scenes have one or two materials: the lanes usually share their pair.
        let same = e.iter().all(|c| std::ptr::eq(c.pair, e[0].pair));
        let pair = if same {
            let p = e[0].pair;
            PairLanes {
                friction: T::splat(p.friction),
                rolling_friction: T::splat(p.rolling_friction),
                e_star: T::splat(p.e_star),
                g_star: T::splat(p.g_star),
                alpha: T::splat(p.alpha),
                tangential_damping: T::splat(p.tangential_damping),
                rolling_damping: T::splat(p.rolling_damping),
            }
        } else {
            PairLanes {
                friction: T::gather(|l| e[l].pair.friction),
                rolling_friction: T::gather(|l| e[l].pair.rolling_friction),
                e_star: T::gather(|l| e[l].pair.e_star),
                g_star: T::gather(|l| e[l].pair.g_star),
                alpha: T::gather(|l| e[l].pair.alpha),
                tangential_damping: T::gather(|l| e[l].pair.tangential_damping),
                rolling_damping: T::gather(|l| e[l].pair.rolling_damping),
            }
        };
        // Only the history slots the law reads and writes are moved.
        let spring = law.tangential != TangentialModel::None;
        let twist = law.twisting != TwistingModel::None;
        let hist = |l: usize| &state[kk[l] - base];
        let arr = |v: fn(&ContactHistory) -> [f64; 3]| V3 {
            x: T::gather(|l| v(hist(l))[0]),
            y: T::gather(|l| v(hist(l))[1]),
            z: T::gather(|l| v(hist(l))[2]),
        };
        let mut h = HistoryLanes {
            spring: if spring { arr(|h| h.spring) } else { V3::zero() },
            twist: if twist { T::gather(|l| hist(l).twist) } else { zero },
            rolling: if rolling { arr(|h| h.rolling) } else { V3::zero() },
            contact_radius: if law.tangential == TangentialModel::MindlinRescaled { T::gather(|l| hist(l).contact_radius) } else { zero },
        };
        let f = law.evaluate_lanes(&g, &pair, &mut h, dt);
        let r_min = bi.radius.min(bj.radius);
        for (l, c) in q.iter().enumerate() {
            let k = c.k as usize;
            let s = &mut state[k - base];
            if spring {
                s.spring = h.spring.lane_array(l);
            }
            if twist {
                s.twist = h.twist.lane(l);
            }
            if rolling {
                s.rolling = h.rolling.lane_array(l);
            }
            s.contact_radius = h.contact_radius.lane(l);
            stats.0 += 1;
            note_overlap(&mut stats.1, delta.lane(l), r_min.lane(l), ii[l]);
            sink.add(ii[l], k, jj[l], [f.force.lane(l), f.torque_i.lane(l), f.torque_j.lane(l)]);
        }
    }
}

/// One touching entry waiting in the queue: its row, its entry and the pair's properties.
#[derive(Clone, Copy)]
struct Queued<'p> {
    i: u32,
    k: u32,
    pair: &'p PairProperties,
}

/// Where the evaluated contacts go, in row order, entries ascending.
trait Sink {
    /// Entry k of row i, partner j, exerts the force on i and the torques on i and j.
    fn add(&mut self, i: usize, k: usize, j: usize, c: [DVec3; 3]);
}

/// One thread: partner sums added into (force, torque) as they come; row `row`'s own sum
/// (from m g and 0) is kept until the row is finished, the rows before it are.
struct RowSums<'a> {
    force: &'a mut [DVec3],
    torque: &'a mut [DVec3],
    m: &'a [f64],
    g: DVec3,
    row: usize,
    f: DVec3,
    t: DVec3,
}

impl RowSums<'_> {
    /// Finishes the rows before `i`: adds each one's own sum to its partner sums.
    #[inline(always)]
    fn finish_to(&mut self, i: usize) {
        while self.row < i {
            self.force[self.row] += self.f;
            self.torque[self.row] += self.t;
            self.row += 1;
            self.f = self.g * self.m.get(self.row).copied().unwrap_or(0.0);
            self.t = DVec3::ZERO;
        }
    }
}

impl Sink for RowSums<'_> {
    #[inline(always)]
    fn add(&mut self, i: usize, _: usize, j: usize, [f, t_i, t_j]: [DVec3; 3]) {
        self.finish_to(i);
        self.f += f;
        self.t += t_i;
        self.force[j] -= f;
        self.torque[j] += t_j;
    }
}

/// A block of rows on one of several threads: its rows' own sums (f, t, from m g and 0,
/// row r0 first) and what each entry exerts on its partner (o, entry `base` first).
struct BlockSums<'a> {
    f: &'a mut [DVec3],
    t: &'a mut [DVec3],
    o: &'a mut [[DVec3; 2]],
    r0: usize,
    base: usize,
}

impl Sink for BlockSums<'_> {
    #[inline(always)]
    fn add(&mut self, i: usize, k: usize, _: usize, [f, t_i, t_j]: [DVec3; 3]) {
        self.f[i - self.r0] += f;
        self.t[i - self.r0] += t_i;
        self.o[k - self.base] = [f, t_j];
    }
}

/// Entries filtered by distance between evaluations of the queue.
const FILTER: usize = 16;
/// Queue length: what a filter round can leave plus one round.
const QUEUE: usize = 2 * FILTER;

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
        let n = view.x.len();
        let mut stats: RowStats = (0, (0.0, usize::MAX));
        let mut sink = RowSums { force: &mut force, torque: &mut torque, m: view.m, g, row: 0, f: g * view.m.first().copied().unwrap_or(0.0), t: DVec3::ZERO };
        if LAW == 0 {
            view.rows::<LAW, f64>(0..n, list, (&mut state, 0), dt, &mut stats, &mut sink);
        } else {
            view.rows::<LAW, Lanes>(0..n, list, (&mut state, 0), dt, &mut stats, &mut sink);
        }
        sink.finish_to(n);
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
                let (r0, base) = (rows.start, list.start[rows.start] as usize);
                o.fill([DVec3::ZERO; 2]);
                for (r, i) in rows.clone().enumerate() {
                    (f[r], t[r]) = (g * view.m[i], DVec3::ZERO);
                }
                let mut sink = BlockSums { f, t, o, r0, base };
                if LAW == 0 {
                    view.rows::<LAW, f64>(rows, list, (s, base), dt, &mut stats, &mut sink);
                } else {
                    view.rows::<LAW, Lanes>(rows, list, (s, base), dt, &mut stats, &mut sink);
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
