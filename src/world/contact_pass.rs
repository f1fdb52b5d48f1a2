//! The contact pass: the pair stage and the surface stage run on the thread ranges, each
//! range on a thread of its own, writing every particle's force (starting from m g),
//! torque and contact load, and the surfaces' loads and wear.

use super::pair_stage::{Cross, EntrySlots, Sums, View};
use super::stats::PairStats;
use super::surface_stage::{HistoryPart, SurfaceForce, SurfaceScratch};
use super::World;
use crate::math::DVec3;
use crate::parallel::{on_threads, wait_for};
use std::sync::OnceLock;

/// One thread range's share of the contact pass.
struct RangeWork<'a> {
    /// Its rows (particles) lo..hi.
    rows: (usize, usize),
    /// Its particles' forces, torques and contact loads.
    sums: Sums<'a>,
    /// Its rows' entries' histories.
    slots: EntrySlots<'a>,
    /// Its particles' surface histories.
    surface: HistoryPart<'a>,
    /// Its cross buffer (kept from the last pass).
    cross: Vec<Cross>,
    /// Its surface-stage buffers.
    scratch: &'a mut SurfaceScratch,
}

/// What a range reports: its pair and surface statistics, and its busy time (s, waits
/// left out), which the balancing reads.
struct RangeDone {
    stats: PairStats,
    busy: f64,
}

/// What the thread ranges of one contact pass share.
struct Pass<'a> {
    world: &'a World,
    view: View<'a>,
    /// Each range's cross entries, once evaluated.
    published: Vec<OnceLock<Vec<Cross>>>,
    dt: f64,
    g: DVec3,
    /// The ghost set's range of range 0 (1 when ghost rows of other ranks come first).
    ghost_range: usize,
    /// The surface forces wait for the other ranks' cross entries ([`World::return_cross`]).
    defer_surface: bool,
    /// The surface chunks' bounds, absolute rows.
    bounds: Vec<usize>,
}

impl Pass<'_> {
    /// Range r: its cross entries (published), its particles' surface contacts, its pair
    /// sums, the wait for the higher ranges' cross entries, those subtracted, then the
    /// surface forces added.
    #[inline(always)]
    fn range<const LAW: usize>(&self, r: usize, work: RangeWork) -> RangeDone {
        let RangeWork { rows: range, sums, slots: EntrySlots { state: s, active: a }, surface, cross: mut buf, scratch } = work;
        let Sums { force: f, torque: t, load: ld } = sums;
        let (view, list, published) = (&self.view, &self.world.neighbours, &self.published);
        let clock = std::time::Instant::now();
        if r + self.ghost_range > 0 {
            self.world.pair_stage.ghosts.prefetch_below(r + self.ghost_range);
        }
        let first = view.cross_rows_best::<LAW>(list, range, EntrySlots { state: &mut *s, active: &mut *a }, &mut buf, self.dt);
        let _ = published[r].set(buf);
        self.world.surface_range::<LAW>(surface, &self.bounds, scratch);
        let own = published[r].get().map_or(&[][..], |v| &v[..]);
        let sums = Sums { force: &mut *f, torque: &mut *t, load: &mut *ld };
        let second = view.own_rows_best::<LAW>(list, range, sums, EntrySlots { state: s, active: a }, own, self.dt, self.g);
        let mut busy = clock.elapsed().as_secs_f64();
        // Each range publishes before it waits, and waits only for higher ones: no cycle
        // (each range on a thread of its own: `on_threads`).
        wait_for(|| published[r + 1..].iter().all(|p| p.get().is_some()));
        let clock = std::time::Instant::now();
        for c in published[r + 1..].iter().filter_map(OnceLock::get).flatten() {
            let j = c.j as usize;
            if (range.0..range.1).contains(&j) {
                f[j - range.0] -= c.c[0];
                t[j - range.0] += c.c[2];
                ld[j - range.0] += c.l[1];
            }
        }
        if !self.defer_surface {
            add_surface_forces(&scratch.forces, range.0, Sums { force: f, torque: t, load: ld });
        }
        busy += clock.elapsed().as_secs_f64();
        RangeDone { stats: first.and(second), busy }
    }
}

/// Adds each particle's surface force, torque and load to `sums`, which start at
/// particle `o`: the last terms of its sums.
fn add_surface_forces(forces: &[SurfaceForce], o: usize, sums: Sums) {
    for s in forces {
        let k = s.particle as usize - o;
        sums.force[k] += s.force;
        sums.torque[k] += s.torque;
        sums.load[k] += s.load;
    }
}

impl World {
    /// All contacts: writes every particle's force (starting from m g) and torque, and the
    /// surfaces' loads and wear. The Verlet list is rebuilt first when stale.
    pub(super) fn contacts(&mut self) {
        let ranges = self.ranges.current(self.first_own(), self.particles.len());
        self.pair_history.refresh(&mut self.neighbours, &self.particles, &ranges, self.dt);
        self.prepare_surfaces();
        let stats = match self.pairs.kernel_law() {
            1 => self.contact_pass::<1>(),
            2 => self.contact_pass::<2>(),
            3 => self.contact_pass::<3>(),
            _ => self.contact_pass::<0>(),
        };
        self.stats.particle_contacts = stats.contacts;
        self.stats.note_worst(stats.worst);
        self.merge_surface_chunks();
    }

    /// The force pass over the thread ranges (one range: the one-thread pass). Returns the
    /// pair statistics (the surface chunks are left in each range's [`SurfaceScratch`]).
    fn contact_pass<const LAW: usize>(&mut self) -> PairStats {
        let (dt, g) = (self.dt, self.gravity);
        self.fill_reach();
        let first = self.first_own();
        let bounds = self.chunks.bounds_from(first);
        let ranges = self.ranges.for_pass(first, self.particles.len(), &self.neighbours.start, &bounds);
        let ghost_range = (first > 0) as usize;
        if ranges.len() > 1 || first > 0 {
            let (l, p) = (&self.neighbours, &self.particles);
            let list = crate::parallel::ghosts::ListRows { version: l.version, start: &l.start, partner: &l.partner };
            let state = crate::parallel::ghosts::Moving { x: &p.position, v: &p.velocity, w: &p.angular_velocity };
            // Other ranks' ghost rows read as a lower range's particles are.
            let with_ghosts: Vec<(usize, usize)> = std::iter::repeat_n((0, first), ghost_range).chain(ranges.iter().copied()).collect();
            self.pair_stage.ghosts.ready(list, &with_ghosts, state);
        }
        let mut force = std::mem::take(&mut self.particles.force);
        let mut torque = std::mem::take(&mut self.particles.torque);
        let mut load = std::mem::take(&mut self.pair_stage.load_next);
        load.resize(force.len(), 0.0);
        let mut hist = std::mem::take(&mut self.pair_history);
        let mut cross = std::mem::take(&mut self.pair_stage.cross);
        let mut surface_history = std::mem::take(&mut self.surface_stage.history);
        let mut histories = surface_history.split(&ranges).into_iter();
        let mut scratch = std::mem::take(&mut self.surface_stage.scratch);
        scratch.resize_with(ranges.len(), Default::default);
        let (view, list) = (View::of(self), &self.neighbours);
        cross.resize_with(ranges.len(), Vec::new);
        let mut parts = Vec::with_capacity(ranges.len());
        {
            // The own rows and their entries (ghost rows' entries are not evaluated).
            let e = list.start[first] as usize;
            let (mut f, mut t, mut l, mut s, mut a) =
                (&mut force[first..], &mut torque[first..], &mut load[first..], &mut hist.state[e..], &mut hist.active[e..]);
            for ((&(lo, hi), buf), sc) in ranges.iter().zip(cross.drain(..)).zip(&mut scratch) {
                let entries = (list.start[hi] - list.start[lo]) as usize;
                let (f0, f1) = std::mem::take(&mut f).split_at_mut(hi - lo);
                let (t0, t1) = std::mem::take(&mut t).split_at_mut(hi - lo);
                let (l0, l1) = std::mem::take(&mut l).split_at_mut(hi - lo);
                let (s0, s1) = std::mem::take(&mut s).split_at_mut(entries);
                let (a0, a1) = std::mem::take(&mut a).split_at_mut(entries);
                (f, t, l, s, a) = (f1, t1, l1, s1, a1);
                parts.push(RangeWork {
                    rows: (lo, hi),
                    sums: Sums { force: f0, torque: t0, load: l0 },
                    slots: EntrySlots { state: s0, active: a0 },
                    surface: histories.next().expect("one per range"),
                    cross: buf,
                    scratch: sc,
                });
            }
        }
        let defer_surface = self.share.is_some();
        let published = ranges.iter().map(|_| OnceLock::new()).collect();
        let pass = Pass { world: self, view, published, dt, g, ghost_range, defer_surface, bounds };
        let done: Vec<RangeDone> = on_threads(parts, |r, work| pass.range::<LAW>(r, work));
        let (published, pass_bounds) = (pass.published, pass.bounds);
        self.pair_stage.cross = published.into_iter().map(|p| p.into_inner().unwrap_or_default()).collect();
        self.particles.force = force;
        self.particles.torque = torque;
        self.pair_stage.load_next = std::mem::replace(&mut self.particles.contact_load, load);
        self.pair_history = hist;
        surface_history.passed();
        self.surface_stage.history = surface_history;
        self.surface_stage.scratch = scratch;
        if defer_surface {
            let cross = std::mem::take(&mut self.pair_stage.cross);
            self.return_cross(&cross);
            self.pair_stage.cross = cross;
            let p = &mut self.particles;
            for sc in &self.surface_stage.scratch {
                add_surface_forces(&sc.forces, 0, Sums { force: &mut p.force, torque: &mut p.torque, load: &mut p.contact_load });
            }
        }
        let busy: Vec<f64> = done.iter().map(|d| d.busy).collect();
        if let Some(share) = &mut self.share {
            share.busy += busy.iter().sum::<f64>();
        }
        let bounds = pass_bounds;
        self.ranges.rebalance(&self.neighbours.start, &ranges, &busy, &bounds);
        done.iter().fold(PairStats::default(), |s, d| s.and(d.stats))
    }
}
