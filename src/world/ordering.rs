//! The particles' order in memory: every `sort_interval` steps a re-sort by recursive
//! bisection (a k-d tree's leaf order), histories following their particles. A clump is
//! sorted as one body, at its centre: its members stay consecutive rows in member order
//! and the clumps stay in the order of their rows, so a rank's block of rows holds whole
//! clumps and a contiguous run of the clump table (`ranks.rs`).

use super::chunks::REGROUP_STEPS;
use super::World;
use crate::math::DVec3;
use crate::particles::FREE;

/// Worlds smaller than this are not re-sorted (see [`World::sort_interval`]).
const SORT_MIN_PARTICLES: usize = 2048;

impl World {
    /// True when this step's force evaluation starts with a re-sort: every `sort_interval`
    /// steps, in worlds of at least [`SORT_MIN_PARTICLES`] rows (over all ranks).
    pub(super) fn sort_due(&self) -> bool {
        self.sort_interval > 0 && self.step.is_multiple_of(self.sort_interval) && self.global_rows() >= SORT_MIN_PARTICLES
    }

    /// True when this step's force evaluation regroups the surface chunks (`chunks.rs`):
    /// every `sort_interval` steps, or every [`REGROUP_STEPS`] in a world never re-sorted.
    pub(super) fn regroup_due(&self) -> bool {
        self.step.is_multiple_of(if self.sort_interval > 0 { self.sort_interval } else { REGROUP_STEPS })
    }

    /// Re-sorts the particles in the leaf order of a k-d tree (see [`bisection_order`]), so
    /// that particles close in space are close in memory and the threads' ranges meet along
    /// near-planar surfaces. Histories follow their particles; ids do not change. The order
    /// depends on the state only (not on the skin, the rebuild schedule or the threads), so
    /// results stay bit-identical. Returns the order applied (new row k was row
    /// `order[k]`; none when nothing moved).
    pub(super) fn sort_particles(&mut self) -> Option<Vec<u32>> {
        let order = self.body_order();
        if order.iter().enumerate().all(|(k, &o)| o as usize == k) {
            return None;
        }
        self.reorder(&order);
        Some(order)
    }

    /// Puts the rows in `order` (new row k is row `order[k]`), histories following their
    /// particles, the clump table following its clumps' rows.
    fn reorder(&mut self, order: &[u32]) {
        let mut new_index = vec![0u32; order.len()];
        for (k, &o) in order.iter().enumerate() {
            new_index[o as usize] = k as u32;
        }
        self.particles.permute(order);
        self.surface_stage.history.permute(order);
        let n = self.particles.len();
        self.pair_history.renumber(&mut self.neighbours, &new_index, n);
        self.clumps_in_row_order();
    }

    /// Brings each clump's members together (consecutive rows in member order, where its
    /// first member was) and the clump table into row order when they are not (a
    /// checkpoint written before clumps ran on ranks), and regroups chunks with a bound
    /// inside a clump: what a cut between ranks needs.
    pub(super) fn bodies_together(&mut self) {
        if !self.clumps_whole_in_row_order() {
            self.index_clump_rows();
            let (p, c) = (&self.particles, &self.clumps);
            let (mut seen, mut order) = (vec![false; c.len()], Vec::with_capacity(p.len()));
            for i in 0..p.len() {
                match p.clump[i] {
                    FREE => order.push(i as u32),
                    k if !seen[k as usize] => {
                        seen[k as usize] = true;
                        order.extend_from_slice(c.rows_of(k as usize));
                    }
                    _ => {}
                }
            }
            self.reorder(&order);
        }
        if self.chunks.splits_a_body(&self.particles.member) {
            self.chunks = super::chunks::Chunks::even(&self.particles.member);
        }
    }

    /// The rows in the bisection order of the bodies: a free sphere at its centre, a clump
    /// at its centre of mass followed by the rest of its members (ties between bodies go to
    /// the one whose first row comes first).
    fn body_order(&mut self) -> Vec<u32> {
        if self.clumps.is_empty() {
            return bisection_order(&self.particles.position);
        }
        self.index_clump_rows();
        let (p, c) = (&self.particles, &self.clumps);
        let firsts: Vec<u32> = (0..p.len() as u32).filter(|&i| p.clump[i as usize] == FREE || p.member[i as usize] == 0).collect();
        let centre = |i: u32| match p.clump[i as usize] {
            FREE => p.position[i as usize],
            k => c.position[k as usize],
        };
        let points: Vec<DVec3> = firsts.iter().map(|&i| centre(i)).collect();
        let mut order = Vec::with_capacity(p.len());
        for b in bisection_order(&points) {
            match p.clump[firsts[b as usize] as usize] {
                FREE => order.push(firsts[b as usize]),
                k => order.extend_from_slice(c.rows_of(k as usize)),
            }
        }
        order
    }

    /// Reorders the clump table as its clumps' first rows come, and renumbers the members.
    fn clumps_in_row_order(&mut self) {
        if self.clumps.is_empty() {
            return;
        }
        let p = &mut self.particles;
        let order: Vec<u32> = (0..p.len()).filter(|&i| p.clump[i] != FREE && p.member[i] == 0).map(|i| p.clump[i]).collect();
        let mut new_index = vec![0u32; order.len()];
        for (k, &o) in order.iter().enumerate() {
            new_index[o as usize] = k as u32;
        }
        for c in p.clump.iter_mut().filter(|c| **c != FREE) {
            *c = new_index[*c as usize];
        }
        self.clumps.permute(&order);
        self.index_clump_rows();
    }
}

/// The particles at `x` ordered by recursive bisection: the whole set is halved at the
/// median along its longest extent, each half likewise, down to single particles (ties
/// go to the lower index). Every run of the order that the recursion made is a box holding
/// as many particles as it has index places, and any other run is a few such boxes, so a
/// thread range borders the next one along a near-planar cut (a Z-order curve leaves a
/// staircase between the ranges, with twice the contacts across: `docs/performance.md`).
#[inline(never)]
fn bisection_order(x: &[DVec3]) -> Vec<u32> {
    fn halve(run: &mut [(DVec3, u32)]) {
        if run.len() < 2 {
            return;
        }
        let (lo, hi) = run.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), e| (lo.min(e.0), hi.max(e.0)));
        let axis = (hi - lo).max_position();
        let mid = run.len() / 2;
        run.select_nth_unstable_by(mid, |a, b| a.0[axis].total_cmp(&b.0[axis]).then(a.1.cmp(&b.1)));
        let (a, b) = run.split_at_mut(mid);
        halve(a);
        halve(b);
    }
    let mut run: Vec<(DVec3, u32)> = x.iter().enumerate().map(|(i, &x)| (x, i as u32)).collect();
    halve(&mut run);
    run.into_iter().map(|e| e.1).collect()
}

#[cfg(test)]
mod tests {
    use super::super::chunks::Chunks;
    use super::*;
    use crate::contact::{ContactLaw, PairProperties, PairTable, RollingModel};
    use crate::materials::Material;

    /// The bisection order is a k-d tree's: on a cloud in a 4 × 2 × 1 box, the first half
    /// of the order lies wholly below the second along x (the longest extent), each quarter
    /// below the next along the longest extent of its half, every particle once; and the
    /// order does not depend on the order the particles came in.
    #[test]
    fn bisection_order_halves_along_the_longest_extent() {
        let mut rng = crate::rng::Rng::new(7);
        let x: Vec<DVec3> = (0..1001).map(|_| DVec3::new(4.0 * rng.uniform(), 2.0 * rng.uniform(), rng.uniform())).collect();
        let order = bisection_order(&x);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert!(seen.iter().enumerate().all(|(k, &i)| i as usize == k));
        let along = |run: &[u32], axis: usize| {
            run.iter().map(|&i| x[i as usize][axis]).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
        };
        let (a, b) = order.split_at(500);
        assert!(along(a, 0).1 <= along(b, 0).0, "halves overlap along x");
        for half in [a, b] {
            // A 2 × 2 × 1 half: split along x or y, whichever is longer in the sample.
            let e = (0..3).map(|d| along(half, d).1 - along(half, d).0).collect::<Vec<_>>();
            let axis = if e[0] >= e[1] { 0 } else { 1 };
            let (p, q) = half.split_at(half.len() / 2);
            assert!(along(p, axis).1 <= along(q, axis).0, "quarters overlap along axis {axis}");
        }
        let reversed: Vec<DVec3> = x.iter().rev().copied().collect();
        let back: Vec<u32> = bisection_order(&reversed).iter().map(|&i| 1000 - i).collect();
        assert_eq!(back, order, "the order must follow the positions, not the input order");
    }

    /// A checkpoint written before clumps ran on ranks may hold a clump's members apart
    /// or out of member order (that re-sort ordered spheres): restoring brings each
    /// clump's members together in member order, the table in row order, and moves chunk
    /// bounds out of the clumps, without changing any particle's state. One free sphere
    /// and 100 four-sphere clumps in reverse row order: the chunk bound at row 256 falls on
    /// a clump's last member until then.
    #[test]
    fn a_restore_brings_scattered_clumps_together() {
        let m = Material::new("m", 2500.0, 1e7, 0.3);
        let mut pairs = PairTable::new(1);
        pairs.set(0, 0, PairProperties::new(&m, &m, 0.5, 0.5, 0.0, ContactLaw::COMPLETE));
        let mut w = World::new(vec![m], pairs, 1e-6, DVec3::ZERO);
        let members = &crate::clump::shipped()["grain4"];
        let template = w.add_template(crate::clump::Template::new(members).expect("a template"));
        w.add_particle(0, 0.004, DVec3::splat(-1.0), DVec3::ZERO, DVec3::ZERO);
        let mut rng = crate::rng::Rng::new(5);
        for k in 0..100 {
            let (position, orientation) = (DVec3::new(0.05 * k as f64, 0.0, 0.0), rng.orientation());
            let (velocity, angular_velocity) = (DVec3::new(0.0, 0.1 * k as f64, 0.0), DVec3::new(1.0, 0.0, k as f64));
            w.add_clump(0, crate::clump::Placement { template, scale: 1.0, position, orientation, velocity, angular_velocity });
        }
        let n = w.particles.len() as u32;
        w.surface_stage.history.resize(n as usize);
        w.reorder(&(0..n).rev().collect::<Vec<_>>());
        w.chunks = Chunks::even(&vec![0; n as usize]);
        assert!(!w.clumps_whole_in_row_order() && w.chunks.splits_a_body(&w.particles.member));
        let state = |w: &World| {
            let p = &w.particles;
            let mut s: Vec<_> =
                (0..p.len()).map(|i| (p.id[i], p.member[i], [p.position[i], p.velocity[i], p.angular_velocity[i]])).collect();
            s.sort_by_key(|e| e.0);
            s
        };
        let before = state(&w);
        w.bodies_together();
        assert!(w.clumps_whole_in_row_order(), "the clumps were not brought together");
        assert!(!w.chunks.splits_a_body(&w.particles.member), "a chunk bound is left inside a clump");
        assert!(state(&w) == before, "bringing the clumps together changed a particle");
    }

    fn pressed_pair() -> World {
        let m = Material::new("m", 2500.0, 1e7, 0.3);
        let mut pairs = PairTable::new(1);
        let law = ContactLaw { rolling: RollingModel::Epsd, ..ContactLaw::COMPLETE };
        pairs.set(0, 0, PairProperties::new(&m, &m, 0.5, 0.5, 0.1, law));
        let mut w = World::new(vec![m], pairs, 1e-6, DVec3::ZERO);
        w.add_particle(0, 0.005, DVec3::new(0.0, 0.0, 0.0069), DVec3::new(0.02, 0.0, -0.01), DVec3::new(0.0, 3.0, 1.0));
        w.add_particle(0, 0.005, DVec3::new(0.0, 0.0, -0.003), DVec3::new(-0.02, 0.01, 0.01), DVec3::new(1.0, -2.0, -1.0));
        // Far away and first in the order; the other two are apart along z.
        w.add_particle(0, 0.005, DVec3::splat(-1.0), DVec3::ZERO, DVec3::ZERO);
        w
    }

    /// A re-sort that turns a pair's order round must not change the motion: its history
    /// (tangential spring, twist angle, rolling spring) is re-expressed from the other side.
    /// Two spheres pressed together, sliding, twisting and rolling are followed with and
    /// without a swap halfway; they agree to rounding (1e-12 relative). Keeping the history
    /// as it was after the swap (not negating spring and rolling moment) reverses the
    /// tangential force and misses by orders of magnitude more.
    #[test]
    fn renumbering_keeps_the_contact_history() {
        let (mut a, mut b) = (pressed_pair(), pressed_pair());
        for _ in 0..300 {
            a.step().unwrap();
            b.step().unwrap();
        }
        assert!(a.pair_history.state.iter().any(|h| h.is_active() && h.spring() != DVec3::ZERO && h.twist != 0.0));
        b.sort_particles();
        assert_eq!(b.particles.id, vec![2, 1, 0], "the sort must turn the pair round");
        for _ in 0..300 {
            a.step().unwrap();
            b.step().unwrap();
        }
        assert_eq!(a.contact_count(), 1);
        for (ia, ib) in [(0, 2), (1, 1)] {
            for (x, y, scale) in [
                (a.particles.velocity[ia], b.particles.velocity[ib], 0.02),
                (a.particles.angular_velocity[ia], b.particles.angular_velocity[ib], 3.0),
            ] {
                assert!((x - y).length() < 1e-12 * scale, "{x} vs {y}");
            }
        }
    }

    /// Surface histories follow their particles through a re-sort, also right after an
    /// insertion (the new particle has none yet). Spheres sliding on a plane, apart from each
    /// other, have one contact each, so the sort cannot change any sum: the runs with and
    /// without re-sorting must agree bit for bit, particle by particle.
    #[test]
    fn surface_histories_follow_a_sort_after_an_insertion() {
        let run = |sort_interval: u64| {
            let m = Material::new("m", 2500.0, 1e7, 0.3);
            let mut pairs = PairTable::new(1);
            pairs.set(0, 0, PairProperties::new(&m, &m, 0.5, 0.5, 0.0, ContactLaw::COMPLETE));
            let mut w = World::new(vec![m], pairs, 2e-6, DVec3::new(0.0, 0.0, -9.81));
            w.sort_interval = sort_interval;
            w.surfaces.add("floor", 0, crate::surfaces::SurfaceShape::Plane, parry3d_f64::math::Pose::IDENTITY);
            // Reverse order, so that the sort moves everything.
            for k in (0..2100).rev() {
                let (x, y) = ((k % 50) as f64 * 0.02, (k / 50) as f64 * 0.02);
                w.add_particle(0, 0.005, DVec3::new(x, y, 0.00499), DVec3::new(0.1 * (k % 3) as f64, 0.05, 0.0), DVec3::ZERO);
            }
            for s in 0..1100 {
                if s == 999 {
                    // As a factory inserts: straight into the store, inside the step's stages.
                    w.particles.push(0, 0.005, 2500.0, DVec3::new(-0.5, -0.5, 0.00499), DVec3::X * 0.1, DVec3::ZERO);
                    w.neighbours.invalidate();
                }
                w.step().unwrap();
            }
            let mut by_id: Vec<(u32, [u64; 6])> = (0..w.particles.len())
                .map(|i| {
                    let (v, x) = (w.particles.velocity[i], w.particles.position[i]);
                    (w.particles.id[i], [v.x, v.y, v.z, x.x, x.y, x.z].map(f64::to_bits))
                })
                .collect();
            by_id.sort();
            (by_id, w.particles.id[0])
        };
        let (plain, first_plain) = run(0);
        let (sorted, first_sorted) = run(1000);
        assert_ne!(first_plain, first_sorted, "the sort must reorder the particles");
        assert!(plain == sorted, "histories did not follow their particles");
    }
}
