//! The pair kernel: the contact law on the touching entries of a run of Verlet-list rows.
//! The entries are filtered by distance without a branch per entry into a queue, and the
//! queue is evaluated `T::LANES` contacts at a time (two f64 lanes for the compiled laws,
//! one for a law read at run time), in row order, entries ascending.

use super::sums::{ContactSink, Cross, RowSums, Sums};
use super::EntrySlots;
use crate::contact::{
    BodyLanes, ContactHistory, ContactLaw, DampingModel, Geometry, HistoryLanes, PairLanes, PairProperties, PairTable, RollingModel,
    TangentialModel, TwistingModel, Velocities,
};
use crate::lanes::{Lanes, F2, V3};
use crate::math::DVec3;
use crate::neighbours::VerletList;
use crate::parallel::ghosts::CrossEntry;
use crate::parallel::{with_best_cpu, CpuTask, Ghosts};
use crate::world::stats::PairStats;
use crate::world::World;

/// The lanes the compiled laws evaluate contacts in.
type Simd = F2;

/// The particles as the contact kernel reads them: every slice cut to the same length,
/// so that one bounds check per partner covers them all.
pub struct View<'a> {
    x: &'a [DVec3],
    v: &'a [DVec3],
    w: &'a [DVec3],
    r: &'a [f64],
    m: &'a [f64],
    inertia: &'a [f64],
    material: &'a [u16],
    patch: &'a [f64],
    pairs: &'a PairTable,
    /// The ghost copies (read by the cross entries).
    ghost: &'a Ghosts,
    /// Radius plus the reach of the coming half step, m ([`World::fill_reach`]; empty
    /// when no force is a step mean).
    reach: &'a [f64],
    /// 0.625 Δt, s: how soon two particles must meet to be evaluated before they touch.
    soon: f64,
    /// The contact loads of the last evaluation, −.
    load: &'a [f64],
    /// When the velocities were taken.
    velocities: Velocities,
    /// Each row's clump (empty when no row is a clump's member).
    clump: &'a [u32],
    /// The clumps (their masses, centres and inverse inertias).
    clumps: &'a crate::clump::Clumps,
    /// On a world cut among ranks, the bodies of the ghost rows that copy clump members
    /// (by row; empty when none does).
    ghost_bodies: &'a [crate::clump::Body],
}

impl<'a> View<'a> {
    /// The particles of `world` as the kernel reads them.
    pub fn of(world: &'a World) -> Self {
        let p = &world.particles;
        let n = p.len();
        let ghost_bodies = world.share.as_ref().map_or(&[][..], |s| &s.ghost_bodies[..]);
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
            ghost: &world.pair_stage.ghosts,
            reach: if world.pair_stage.reach.len() == n { &world.pair_stage.reach[..n] } else { &[] },
            soon: 0.625 * world.dt,
            load: &p.contact_load[..n],
            velocities: world.velocities,
            clump: if world.clumps.is_empty() && ghost_bodies.is_empty() { &[] } else { &p.clump[..n] },
            clumps: &world.clumps,
            ghost_bodies,
        }
    }

    /// Evaluates the touching entries of `rows` whose partner is `from` or above (all when
    /// not `BOUNDED`), in row order, entries ascending, and calls `sink.add(i, k, j,
    /// forces)` for each (i the row, k the entry, j the partner); resets the histories of
    /// entries that came apart. `state` holds the histories of the rows' entries (entry k
    /// at `k - base`). Adds to `stats`.
    ///
    /// The entries are filtered by distance without a branch per entry (a third of them
    /// are apart, at random) into a queue; the queue is evaluated `T::LANES` contacts at a
    /// time, the last group padded with copies of its last contact.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn rows<const LAW: usize, const CLUMPS: bool, T: Lanes, const BOUNDED: bool>(
        &self,
        rows: std::ops::Range<usize>,
        from: u32,
        list: &VerletList,
        (EntrySlots { state, active }, base): (EntrySlots, usize),
        dt: f64,
        stats: &mut PairStats,
        sink: &mut impl ContactSink,
    ) {
        let Some(first_pair) = self.pairs.first() else { return };
        let mut queue = [Queued { i: 0, k: 0, pair: first_pair }; QUEUE];
        let mut len = 0;
        for i in rows {
            let (mut a, b) = (list.start[i] as usize, list.start[i + 1] as usize);
            if BOUNDED && a < b {
                // Partners ascend: those from `from` on are the row's tail (most rows lie
                // wholly above it).
                let row = &list.partner[a..b];
                if row[row.len() - 1] < from {
                    continue;
                }
                if row[0] < from {
                    a += row.partition_point(|&j| j < from);
                }
            }
            let (xi, ri, mi) = (self.x[i], self.r[i], self.material[i] as usize);
            for first in (a..b).step_by(FILTER) {
                for k in first..(first + FILTER).min(b) {
                    let j = list.partner[k] as usize;
                    let s = ri + self.r[j];
                    let d2 = (self.x[j] - xi).length_squared();
                    let pair = self.pairs.get(mi, self.material[j] as usize);
                    let touching = ((d2 < s * s) | self.meet_soon(i, j, self.x[j], self.v[j], d2)) & (d2 > 0.0) & pair.is_some();
                    queue[len] = Queued { i: i as u32, k: k as u32, pair: pair.unwrap_or(first_pair) };
                    len += touching as usize;
                    // Almost never true, so the branch is predicted.
                    let was_active = std::mem::replace(&mut active[k - base], touching as u8) != 0;
                    if !touching & was_active {
                        state[k - base] = ContactHistory::default();
                    }
                }
                if len >= FILTER {
                    let done = len - len % T::LANES;
                    for g in (0..done).step_by(T::LANES) {
                        self.group::<LAW, CLUMPS, T, false>(&queue[g..g + T::LANES], list, (state, base), dt, stats, sink);
                    }
                    queue.copy_within(done..len, 0);
                    len -= done;
                }
            }
        }
        for g in (0..len).step_by(T::LANES) {
            self.group::<LAW, CLUMPS, T, false>(&queue[g..len.min(g + T::LANES)], list, (state, base), dt, stats, sink);
        }
    }

    /// The cross entries `entries` (in row order), as [`View::rows`] does them. Its filter
    /// and queue are written out again here: sharing them slowed two threads
    /// (`docs/performance.md`, "tried, not kept").
    #[inline(always)]
    fn ghost_entries<const LAW: usize, const CLUMPS: bool, T: Lanes>(
        &self,
        entries: &[CrossEntry],
        list: &VerletList,
        (EntrySlots { state, active }, base): (EntrySlots, usize),
        dt: f64,
        stats: &mut PairStats,
        sink: &mut impl ContactSink,
    ) {
        let Some(first_pair) = self.pairs.first() else { return };
        let mut queue = [Queued { i: 0, k: 0, pair: first_pair }; QUEUE];
        let mut len = 0;
        for chunk in entries.chunks(FILTER) {
            for &CrossEntry { row: i, entry: k, slot } in chunk {
                let (i, k) = (i as usize, k as usize);
                let j = list.partner[k] as usize;
                let s = self.r[i] + self.r[j];
                let (xj, vj) = (self.ghost.x[slot as usize], self.ghost.v[slot as usize]);
                let d2 = (xj - self.x[i]).length_squared();
                let pair = self.pairs.get(self.material[i] as usize, self.material[j] as usize);
                let touching = ((d2 < s * s) | self.meet_soon(i, j, xj, vj, d2)) & (d2 > 0.0) & pair.is_some();
                queue[len] = Queued { i: i as u32, k: k as u32, pair: pair.unwrap_or(first_pair) };
                len += touching as usize;
                let was_active = std::mem::replace(&mut active[k - base], touching as u8) != 0;
                if !touching & was_active {
                    state[k - base] = ContactHistory::default();
                }
            }
            if len >= FILTER {
                let done = len - len % T::LANES;
                for g in (0..done).step_by(T::LANES) {
                    self.group::<LAW, CLUMPS, T, true>(&queue[g..g + T::LANES], list, (state, base), dt, stats, sink);
                }
                queue.copy_within(done..len, 0);
                len -= done;
            }
        }
        for g in (0..len).step_by(T::LANES) {
            self.group::<LAW, CLUMPS, T, true>(&queue[g..len.min(g + T::LANES)], list, (state, base), dt, stats, sink);
        }
    }

    /// [`View::rows`] two contacts at a time for a compiled law, one at a time for a law
    /// read at run time (lanes may not mix laws).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn rows_in_lanes<const LAW: usize, const CLUMPS: bool, const BOUNDED: bool>(
        &self,
        rows: std::ops::Range<usize>,
        from: u32,
        list: &VerletList,
        state: (EntrySlots, usize),
        dt: f64,
        stats: &mut PairStats,
        sink: &mut impl ContactSink,
    ) {
        if LAW == 0 {
            self.rows::<LAW, CLUMPS, f64, BOUNDED>(rows, from, list, state, dt, stats, sink)
        } else {
            self.rows::<LAW, CLUMPS, Simd, BOUNDED>(rows, from, list, state, dt, stats, sink)
        }
    }

    /// The cross entries of rows lo..hi (partner < lo) into `cross`, in row order; `state`
    /// holds the rows' histories. They are listed with the ghost set.
    #[inline(always)]
    fn cross_rows<const LAW: usize, const CLUMPS: bool>(
        &self,
        list: &VerletList,
        (lo, hi): (usize, usize),
        state: EntrySlots,
        cross: &mut Vec<Cross>,
        dt: f64,
    ) -> PairStats {
        let mut stats = PairStats::default();
        cross.clear();
        if lo > 0 {
            let s = (state, list.start[lo] as usize);
            let entries = self.ghost.entries_in(lo, hi);
            if LAW == 0 {
                self.ghost_entries::<LAW, CLUMPS, f64>(entries, list, s, dt, &mut stats, cross);
            } else {
                self.ghost_entries::<LAW, CLUMPS, Simd>(entries, list, s, dt, &mut stats, cross);
            }
        }
        stats
    }

    /// Rows lo..hi, writing (force, torque) of particles lo..hi but for the higher ranges'
    /// cross entries naming them: the rows in order, each one's cross entries (`cross`, row
    /// order) taken at its start.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn own_rows<const LAW: usize, const CLUMPS: bool>(
        &self,
        list: &VerletList,
        (lo, hi): (usize, usize),
        sums: Sums,
        state: EntrySlots,
        cross: &[Cross],
        dt: f64,
        g: DVec3,
    ) -> PairStats {
        let mut stats = PairStats::default();
        sums.force.fill(DVec3::ZERO);
        sums.torque.fill(DVec3::ZERO);
        sums.load.fill(0.0);
        if lo == hi {
            return stats;
        }
        let s = (state, list.start[lo] as usize);
        // The first range has no cross entries: its rows are not bounded.
        if lo == 0 {
            let mut sink = RowSums::<false>::new(lo, sums, self.m, g, cross);
            self.rows_in_lanes::<LAW, CLUMPS, false>(lo..hi, 0, list, s, dt, &mut stats, &mut sink);
            sink.finish();
        } else {
            let mut sink = RowSums::<true>::new(lo, sums, self.m, g, cross);
            self.rows_in_lanes::<LAW, CLUMPS, true>(lo..hi, lo as u32, list, s, dt, &mut stats, &mut sink);
            sink.finish();
        }
        stats
    }

    /// The cross entries compiled for the CPU at hand ([`with_best_cpu`]: about 5 % fewer
    /// instructions with AVX). Each part is dispatched on its own: one AVX function around
    /// the whole range task (surface stage and wait included) measured 3 % slower.
    #[inline(always)]
    pub fn cross_rows_best<const LAW: usize>(
        &self,
        list: &VerletList,
        range: (usize, usize),
        state: EntrySlots,
        cross: &mut Vec<Cross>,
        dt: f64,
    ) -> PairStats {
        // A world with clumps reads effective masses: its own kernel, so that a sphere
        // world's has no branch for them (it cost the sphere bench 5 %).
        if self.clump.is_empty() {
            with_best_cpu(CrossRows::<LAW, false> { view: self, list, range, state, cross, dt })
        } else {
            with_best_cpu(CrossRows::<LAW, true> { view: self, list, range, state, cross, dt })
        }
    }

    /// [`View::own_rows`] compiled for the CPU at hand (see [`View::cross_rows_best`]).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn own_rows_best<const LAW: usize>(
        &self,
        list: &VerletList,
        range: (usize, usize),
        sums: Sums,
        state: EntrySlots,
        cross: &[Cross],
        dt: f64,
        g: DVec3,
    ) -> PairStats {
        if self.clump.is_empty() {
            with_best_cpu(OwnRows::<LAW, false> { view: self, list, range, sums, state, cross, dt, g })
        } else {
            with_best_cpu(OwnRows::<LAW, true> { view: self, list, range, sums, state, cross, dt, g })
        }
    }

    /// True when particles i and j (at `xj` with `vj`, `d2` m² apart), not touching, may
    /// touch within the coming half step: their gap closes at their approach rate within
    /// 0.625 Δt (a half step and a quarter to spare). Read only where their reaches
    /// ([`World::fill_reach`]) overlap, which few of a bed's pairs do.
    #[inline(always)]
    fn meet_soon(&self, i: usize, j: usize, xj: DVec3, vj: DVec3, d2: f64) -> bool {
        if self.reach.is_empty() {
            return false;
        }
        let s = self.reach[i] + self.reach[j];
        if d2 >= s * s {
            return false;
        }
        let (d_vec, d) = (xj - self.x[i], d2.sqrt());
        let closing = -(vj - self.v[i]).dot(d_vec) / d;
        d - self.r[i] - self.r[j] < self.soon * closing
    }

    /// Particles `idx` as lanes; ν/G only when `patch`, the inertia only when `rolling`.
    #[inline(always)]
    fn bodies<T: Lanes>(
        &self,
        idx: &[usize; 4],
        (v, w, at): (&[DVec3], &[DVec3], &[usize; 4]),
        patch: bool,
        rolling: bool,
    ) -> BodyLanes<T> {
        let zero = T::splat(0.0);
        BodyLanes {
            velocity: V3::gather_from(v, at),
            angular_velocity: V3::gather_from(w, at),
            radius: T::gather(|l| self.r[idx[l]]),
            curvature: zero,
            mass: T::gather(|l| self.m[idx[l]]),
            inertia: if rolling { T::gather(|l| self.inertia[idx[l]]) } else { zero },
            patch_shift: if patch { T::gather(|l| self.patch[self.material[idx[l]] as usize]) } else { zero },
        }
    }

    /// The masses the contact law reads for rows `idx` (positions `x[at[l]]`) pushed along
    /// `n`: a clump member's is its clump's effective mass at the contact,
    /// [`crate::clump::Clumps::effective_mass`] (the lever x_k − x_c: the contact point's
    /// offset along n adds nothing to (r × n)); a free sphere keeps `mass`.
    #[inline(always)]
    fn effective_masses<T: Lanes>(&self, idx: &[usize; 4], (x, at): (&[DVec3], &[usize; 4]), n: V3<T>, mass: T) -> T {
        T::gather(|l| match self.clump[idx[l]] {
            crate::clump::FREE => mass.lane(l),
            crate::clump::GHOST => {
                let b = &self.ghost_bodies[idx[l]];
                b.effective_mass(x[at[l]] - b.position, DVec3::from(n.lane_array(l)))
            }
            c => {
                let c = c as usize;
                self.clumps.effective_mass(c, x[at[l]] - self.clumps.position[c], DVec3::from(n.lane_array(l)))
            }
        })
    }

    /// Evaluates the contacts `q` (at most `T::LANES`) together and reports each, in order.
    #[inline(always)]
    fn group<const LAW: usize, const CLUMPS: bool, T: Lanes, const GHOST: bool>(
        &self,
        q: &[Queued],
        list: &VerletList,
        (state, base): (&mut [ContactHistory], usize),
        dt: f64,
        stats: &mut PairStats,
        sink: &mut impl ContactSink,
    ) {
        // Lane l holds q[l], the missing lanes copies of the last one.
        let last = q.len() - 1;
        let e: [Queued; 4] = [q[0], q[1.min(last)], q[2.min(last)], q[3.min(last)]];
        let ii: [usize; 4] = e.map(|e| e.i as usize);
        let kk: [usize; 4] = e.map(|e| e.k as usize);
        let jj: [usize; 4] = kk.map(|k| list.partner[k] as usize);
        let law = ContactLaw::for_kernel::<LAW>(e[0].pair.law);
        let (rolling, zero) = (law.rolling == RollingModel::Epsd, T::splat(0.0));
        // The partners' moving state from their ghost copies in the cross entries.
        let (gj, (xj, vj, wj)) = if GHOST {
            (jj.map(|j| self.ghost.slot[j] as usize), (&self.ghost.x[..], &self.ghost.v[..], &self.ghost.w[..]))
        } else {
            (jj, (self.x, self.v, self.w))
        };
        let mut bi = self.bodies::<T>(&ii, (self.v, self.w, &ii), law.patch_shift, rolling);
        let mut bj = self.bodies::<T>(&jj, (vj, wj, &gj), law.patch_shift, rolling);
        let d_vec = V3::<T>::gather_from(xj, &gj) - V3::gather_from(self.x, &ii);
        let d = d_vec.length();
        if CLUMPS {
            let n = d_vec * (T::splat(1.0) / d);
            bi.mass = self.effective_masses(&ii, (self.x, &ii), n, bi.mass);
            bj.mass = self.effective_masses(&jj, (xj, &gj), n, bj.mass);
        }
        let delta = bi.radius + bj.radius - d;
        let g = Geometry::between_spheres(d_vec * (T::splat(1.0) / d), delta, &bi, &bj, rolling);
        let (stepped, shared) = (law.damping != DampingModel::Unclamped, law.damping == DampingModel::Calibrated);
        let g = if shared { g.with_loads(T::gather(|l| self.load[ii[l]]), T::gather(|l| self.load[jj[l]])) } else { g };
        let pair = PairLanes::gather(|l| e[l].pair);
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
            contact_radius: if matches!(law.tangential, TangentialModel::MindlinRescaled | TangentialModel::Incremental) {
                T::gather(|l| hist(l).contact_radius)
            } else {
                zero
            },
            unforced_rate: if stepped { T::gather(|l| hist(l).unforced_rate) } else { zero },
        };
        let f = law.evaluate_lanes(&g, &pair, &mut h, dt, self.velocities);
        // This contact's share of each body's load, where it pushes.
        // (m*/m_i = m_j/(m_i + m_j), and the two add up to 1.)
        let load_i = if shared { T::select(f.normal.gt(zero), bj.mass / (bi.mass + bj.mass), zero) } else { zero };
        let load_j = T::select(load_i.gt(zero), T::splat(1.0) - load_i, zero);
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
            if stepped {
                s.unforced_rate = h.unforced_rate.lane(l);
            }
            stats.contacts += 1;
            stats.worst.note(delta.lane(l), r_min.lane(l), ii[l]);
            let loads = if shared { Some([load_i.lane(l), load_j.lane(l)]) } else { None };
            sink.add(ii[l], k, jj[l], [f.force.lane(l), f.torque_i.lane(l), f.torque_j.lane(l)], loads);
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

/// Entries filtered by distance between evaluations of the queue.
const FILTER: usize = 16;
/// Queue length: what a filter round can leave plus one round.
const QUEUE: usize = 2 * FILTER;

/// [`View::cross_rows`] as a task for [`with_best_cpu`].
struct CrossRows<'v, 'a, const LAW: usize, const CLUMPS: bool> {
    view: &'v View<'a>,
    list: &'v VerletList,
    range: (usize, usize),
    state: EntrySlots<'v>,
    cross: &'v mut Vec<Cross>,
    dt: f64,
}

impl<const LAW: usize, const CLUMPS: bool> CpuTask for CrossRows<'_, '_, LAW, CLUMPS> {
    type Output = PairStats;
    #[inline(always)]
    fn run(self) -> PairStats {
        self.view.cross_rows::<LAW, CLUMPS>(self.list, self.range, self.state, self.cross, self.dt)
    }
}

/// [`View::own_rows`] as a task for [`with_best_cpu`].
struct OwnRows<'v, 'a, const LAW: usize, const CLUMPS: bool> {
    view: &'v View<'a>,
    list: &'v VerletList,
    range: (usize, usize),
    sums: Sums<'v>,
    state: EntrySlots<'v>,
    cross: &'v [Cross],
    dt: f64,
    g: DVec3,
}

impl<const LAW: usize, const CLUMPS: bool> CpuTask for OwnRows<'_, '_, LAW, CLUMPS> {
    type Output = PairStats;
    #[inline(always)]
    fn run(self) -> PairStats {
        self.view.own_rows::<LAW, CLUMPS>(self.list, self.range, self.sums, self.state, self.cross, self.dt, self.g)
    }
}
