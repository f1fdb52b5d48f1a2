//! The Verlet neighbour list: every pair within reach of touching, rebuilt from a
//! [`CellGrid`] only when a particle has moved half its skin, edited in place when particles
//! are appended or removed.

use super::CellGrid;
use crate::math::DVec3;
use crate::parallel::on_threads;

/// A Verlet neighbour list: every pair closer than r_i + r_j + (s_i + s_j) / 2, rebuilt
/// from a [`CellGrid`] only when some particle i has moved more than s_i / 2 since the last
/// build (then no pair left out can have closed its gap). s_i is particle i's skin: the base
/// `skin`, grown for particles fast enough to end the list within [`SKIN_STEPS`] steps,
/// up to [`SKIN_GROWTH`] times the base ([`VerletList::build`]). Stored by rows (compressed
/// sparse rows): the entries of particle i are `start[i]..start[i + 1]`, each naming a
/// partner j < i, ascending; contacts are therefore always visited in the same order
/// whatever the list holds beyond the touching pairs (the force sums do not depend on
/// rebuild times or skins).
#[derive(Clone, Debug, Default)]
pub struct VerletList {
    /// Base skin distance, m: the skin of a particle at rest.
    pub skin: f64,
    /// First entry of each particle's row, and the total at the end (length N + 1).
    pub start: Vec<u32>,
    /// The partner j of each entry.
    pub partner: Vec<u32>,
    reference: Vec<DVec3>,
    /// Per particle, half its skin s_i / 2 at the build (m): how far it may move before the
    /// list is stale.
    half_skin: Vec<f64>,
    /// An upper bound on how far any particle has moved since the build (m), less the
    /// margin the last look at the positions found: the sum over the drifts of the fastest
    /// particle's |v| Δt plus their rounding. The positions are looked at when it reaches
    /// half the base skin.
    moved: f64,
    /// The most that rounding can add to one drift's displacement (m): √3 ε (X + g s), X
    /// the largest coordinate magnitude at the build (or of a particle appended since), g s
    /// the largest skin.
    rounding: f64,
    /// Steps the skins were grown to last at the build.
    lasts: f64,
    /// The fastest speed of all ranks' particles at the coming build, m/s (0 in one
    /// process): each rank then grows a particle's skin as its owner does, so the owner's
    /// check of its drift is the check every rank's list needs.
    pub fastest_of_all: f64,
    grid: CellGrid,
    /// Particles 0..in_grid are in the grid (those of the build still present).
    in_grid: usize,
    /// Number of builds so far.
    pub builds: u64,
    /// Bumped by every change of the entries (a build, [`VerletList::append`],
    /// [`VerletList::retain`], [`VerletList::set_entries`]).
    pub version: u64,
    /// Changes without a build so far: appends and retains.
    pub updates: u64,
}

/// Steps that a particle's skin is grown to last at its speed at the build (at most
/// [`SKIN_GROWTH`] times the base skin): a fast stream beside a slow bed would otherwise
/// rebuild the list every few steps (`docs/performance.md`, "grown skins").
pub const SKIN_STEPS: f64 = 20.0;

/// The largest skin, in base skins.
pub const SKIN_GROWTH: f64 = 2.0;

/// Row starts of a compressed-sparse-row table of `n` rows whose entries belong to the rows
/// `rows` (one per entry, any order): row r will hold `start[r]..start[r + 1]`.
pub fn row_starts(n: usize, rows: impl Iterator<Item = usize>) -> Vec<u32> {
    let mut start = vec![0u32; n + 1];
    for r in rows {
        start[r + 1] += 1;
    }
    for r in 0..n {
        start[r + 1] += start[r];
    }
    start
}

/// Fewest rows per thread of a parallel list build.
const BUILD_BLOCK: usize = 2048;

impl VerletList {
    /// Forces a rebuild at the next check (particles were added, removed or re-sorted).
    pub fn invalidate(&mut self) {
        self.reference.clear();
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.partner.len()
    }

    /// True when the list has no entries.
    pub fn is_empty(&self) -> bool {
        self.partner.is_empty()
    }

    /// The entries (i, j) in list order.
    pub fn iter(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.start
            .windows(2)
            .enumerate()
            .flat_map(move |(i, w)| self.partner[w[0] as usize..w[1] as usize].iter().map(move |&j| (i, j as usize)))
    }

    /// Counts one drift of `dt` (s) in which no particle was faster than `speed` (m/s)
    /// towards [`VerletList::stale`]'s bound. Every change of the positions after the
    /// build is either such a drift or followed by [`VerletList::invalidate`].
    pub fn drifted(&mut self, speed: f64, dt: f64) {
        self.moved += speed * dt + self.rounding;
    }

    /// True when the list must be rebuilt for these positions: some particle i has moved
    /// more than s_i / 2 since the build. Not looked at while the drifts' bound stays below
    /// half the base skin (most steps of a slow bed); else checked in parallel over `ranges`
    /// (contiguous, covering the particles: those of the other passes, so that each thread
    /// reads the positions it keeps in cache), and when the list holds, the bound restarts
    /// from the least margin found, so that a bed at rest is looked at about ten times less
    /// often.
    pub fn stale(&mut self, pos: &[DVec3], ranges: &[(usize, usize)]) -> bool {
        if pos.len() != self.reference.len() || pos.is_empty() {
            return true;
        }
        // The margin covers the rounding of the bound's own sum and of the test below.
        if self.moved * (1.0 + 1e-9) < 0.5 * self.skin {
            return false;
        }
        // Per range, the least margin (h_i² − d_i²) / (2 h_i) ≤ h_i − d_i (d_i how far
        // particle i moved, h_i = s_i / 2; negative once d_i > h_i), NaN for a NaN position.
        let (reference, half_skin) = (&self.reference, &self.half_skin);
        let least_of = |m: f64, v: f64| if v < m || v.is_nan() { v } else { m };
        let least = |_, (lo, hi): (usize, usize)| {
            pos[lo..hi]
                .iter()
                .zip(&reference[lo..hi])
                .zip(&half_skin[lo..hi])
                .fold(f64::INFINITY, |m, ((a, b), h)| least_of(m, (h * h - a.distance_squared(*b)) / (2.0 * h)))
        };
        let least = on_threads(ranges.to_vec(), least).into_iter().fold(f64::INFINITY, least_of);
        if least.is_nan() || least < 0.0 {
            return true;
        }
        // Every particle has at least that left to move (less what rounding of h² − d² can
        // hide): the next look comes when the drifts have added as much.
        self.moved = 0.5 * self.skin - (least - 1e-9 * SKIN_GROWTH * self.skin);
        false
    }

    /// Rebuilds the list for positions `pos`, radii `radius` (m) and velocities `velocity`
    /// (m/s) drifting by steps of `dt` (s), rows in parallel blocks. Particle i's skin is
    /// s_i = clamp(2 |v_i| Δt K, s, g s), s the base skin, g = [`SKIN_GROWTH`] and K the
    /// steps the fastest particle lasts with the largest skin, at most [`SKIN_STEPS`]: a
    /// bed at rest keeps the base skin everywhere; in a fast flow the particles faster than
    /// 1/g of the fastest get skins in proportion to their speed, so that they all last
    /// about as long as the fastest one does (g times longer than with the base skin).
    /// Members of one clump (`clump`, [`crate::particles::Particles::clump`]; empty when
    /// there are none) are not listed against each other. Rows before `first` (a rank's
    /// ghost rows, which are partners only) are left empty.
    pub fn build(&mut self, first: usize, pos: &[DVec3], radius: &[f64], velocity: &[DVec3], clump: &[u32], dt: f64) {
        let (skin, n) = (self.skin, pos.len());
        let fastest = velocity.iter().fold(self.fastest_of_all, |m: f64, v| m.max(v.length()));
        self.lasts = (0.5 * SKIN_GROWTH * skin / (fastest * dt)).min(SKIN_STEPS);
        let mut half_skin = std::mem::take(&mut self.half_skin);
        half_skin.clear();
        half_skin.extend(velocity.iter().map(|&v| self.half_skin_of(v, dt)));
        self.half_skin = half_skin;
        let grown: Vec<f64> = radius.iter().zip(&self.half_skin).map(|(r, h)| r + h).collect();
        let largest = grown.iter().cloned().fold(0.0, f64::max);
        self.grid.build(pos, &grown, 2.0 * largest);
        self.in_grid = n;
        let grid = &self.grid;
        // One contiguous block of rows per team thread (`on_threads`: rayon's workers would
        // share the cores with the team's helpers, which spin between the step's passes).
        let rows = n - first;
        let threads = rayon::current_num_threads().min(rows.div_ceil(BUILD_BLOCK)).max(1);
        let blocks: Vec<(Vec<u32>, Vec<u32>)> =
            on_threads((0..threads).map(|t| first + t * rows / threads..first + (t + 1) * rows / threads).collect(), |_, rows| {
                let (mut counts, mut partners, mut scratch) = (Vec::with_capacity(rows.len()), Vec::new(), Vec::new());
                for i in rows {
                    let first = partners.len();
                    partners.extend_from_slice(grid.partners_below(i, (pos[i], grown[i]), &mut scratch));
                    partners[first..].sort_unstable();
                    apart_from_own_clump(&mut partners, first, i, clump);
                    counts.push((partners.len() - first) as u32);
                }
                (counts, partners)
            });
        self.start.clear();
        self.start.reserve(n + 1);
        self.start.resize(first + 1, 0);
        self.partner.clear();
        self.partner.reserve(blocks.iter().map(|b| b.1.len()).sum());
        for (counts, partners) in blocks {
            for c in counts {
                let last = *self.start.last().unwrap();
                self.start.push(last + c);
            }
            self.partner.extend_from_slice(&partners);
        }
        self.reference.clear();
        self.reference.extend_from_slice(pos);
        (self.moved, self.rounding) = (0.0, self.rounding_of(pos));
        self.builds += 1;
        self.version += 1;
    }

    /// Adds particles `first..` (just inserted: `pos`, `radius`, `velocity` hold all
    /// particles) to a list that is valid for the others, without a rebuild: each new
    /// particle k gets its skin as at the build, its reference position where it is, and
    /// its row: every j whose reference lies closer than R_j + R_k (R = r +
    /// s/2), found in the grid of the build and among those appended since. A pair left
    /// out cannot touch before the list is stale: each of j and k moves less than its s/2
    /// from its reference until then. The new rows go after the others, which do not
    /// change (their partners are lower), so every entry keeps its place. Returns false
    /// (nothing changed) when the list is not in step with particles 0..first (it was
    /// invalidated; one made stale by the drifts is fine: the next check rebuilds it), or
    /// when more than a quarter of the build's particles (and 256) have been appended since
    /// it: then it must be rebuilt. (Without appends, a factory's inlet caused most of a
    /// chute's rebuilds.)
    pub fn append(&mut self, first: usize, pos: &[DVec3], radius: &[f64], velocity: &[DVec3], clump: &[u32], dt: f64) -> bool {
        let n = pos.len();
        // Past a quarter of the build appended, the search among those appended (quadratic)
        // would cost more than a rebuild.
        let out_of_step = self.reference.len() != first || self.start.len() != first + 1;
        if out_of_step || first == 0 || n <= first || n - self.in_grid > self.in_grid / 4 + 256 {
            return false;
        }
        let half_skin: Vec<f64> = velocity[first..].iter().map(|&v| self.half_skin_of(v, dt)).collect();
        self.half_skin.extend(half_skin);
        self.reference.extend_from_slice(&pos[first..]);
        let (h, reference, in_grid) = (&self.half_skin, &self.reference, self.in_grid);
        for k in first..n {
            let (rk, row) = (radius[k] + h[k], self.partner.len());
            self.grid.near(pos[k], rk, |j| self.partner.push(j as u32));
            for j in in_grid..k {
                let s = rk + radius[j] + h[j];
                if reference[j].distance_squared(pos[k]) < s * s {
                    self.partner.push(j as u32);
                }
            }
            self.partner[row..].sort_unstable();
            apart_from_own_clump(&mut self.partner, row, k, clump);
            self.start.push(self.partner.len() as u32);
        }
        self.rounding = self.rounding.max(self.rounding_of(&pos[first..]));
        // A new particle has all its half skin to go: at least half the base skin, which
        // the bound must not start beyond.
        self.moved = self.moved.max(0.0);
        self.version += 1;
        self.updates += 1;
        true
    }

    /// Drops the particles with `keep[i]` false from a list that is valid for them all,
    /// without a rebuild: their rows and the entries naming them go, the partners are
    /// renumbered by `new_index` (ascending with the old index, so the rows stay ordered),
    /// the others keep their references and skins, and so does the grid, renumbered, for
    /// later appends. Returns per old entry whether it was kept, or `None` (nothing
    /// changed) when the list is not in step with the particles (see [`VerletList::append`]).
    pub fn retain(&mut self, keep: &[bool], new_index: &[u32]) -> Option<Vec<bool>> {
        if self.reference.len() != keep.len() || self.start.len() != keep.len() + 1 {
            return None;
        }
        let (old_start, old_partner) = (std::mem::take(&mut self.start), std::mem::take(&mut self.partner));
        let mut kept = Vec::with_capacity(old_partner.len());
        self.start.reserve(keep.len() + 1);
        self.partner.reserve(old_partner.len());
        self.start.push(0);
        for (i, &keep_row) in keep.iter().enumerate() {
            for &j in &old_partner[old_start[i] as usize..old_start[i + 1] as usize] {
                let k = keep_row && keep[j as usize];
                kept.push(k);
                if k {
                    self.partner.push(new_index[j as usize]);
                }
            }
            if keep_row {
                self.start.push(self.partner.len() as u32);
            }
        }
        crate::particles::retain_by_mask(&mut self.reference, keep);
        crate::particles::retain_by_mask(&mut self.half_skin, keep);
        self.in_grid = keep[..self.in_grid].iter().filter(|&&k| k).count();
        self.grid.renumber(keep, new_index);
        self.version += 1;
        self.updates += 1;
        Some(kept)
    }

    /// Half the skin (m) of a particle moving at `velocity` (m/s) in steps of `dt` (s), as
    /// [`VerletList::build`] grows it (f64::max/min also turn a NaN speed into the base).
    fn half_skin_of(&self, velocity: DVec3, dt: f64) -> f64 {
        (velocity.length() * dt * self.lasts).max(0.5 * self.skin).min(0.5 * SKIN_GROWTH * self.skin)
    }

    /// The `rounding` of one drift for particles at `pos`: √3 ε (X + g s).
    fn rounding_of(&self, pos: &[DVec3]) -> f64 {
        let far = pos.iter().fold(0.0, |m: f64, p| m.max(p.abs().max_element()));
        3f64.sqrt() * f64::EPSILON * (far + SKIN_GROWTH * self.skin)
    }

    /// Half of each particle's skin at the last build (m).
    pub fn half_skins(&self) -> &[f64] {
        &self.half_skin
    }

    /// Replaces the entries by `rows` (already in current particle indices, each row's
    /// partners ascending), keeping the list stale so that it is rebuilt at the next check.
    pub fn set_entries(&mut self, start: Vec<u32>, partner: Vec<u32>) {
        self.start = start;
        self.partner = partner;
        self.version += 1;
        self.invalidate();
    }
}

/// Drops from `partners[from..]` (row i's) the members of i's own clump, keeping the order.
fn apart_from_own_clump(partners: &mut Vec<u32>, from: usize, i: usize, clump: &[u32]) {
    let Some(&own) = clump.get(i) else { return };
    if own != crate::particles::FREE {
        let mut kept = from;
        for k in from..partners.len() {
            if clump[partners[k] as usize] != own {
                partners[kept] = partners[k];
                kept += 1;
            }
        }
        partners.truncate(kept);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The drifts' bound never hides a stale list: particles 1 km from the origin (where
    /// rounding is largest) drift at 0.5–6 m/s, each changing speed every 7 steps (so that
    /// a particle with the base skin may outrun one with a grown skin), and whenever one
    /// has really moved past half its skin since the build, `stale` says so. A bound that
    /// counted less than each drift's |v| Δt, a margin restarted from more than the
    /// positions had left, or a check against the largest skin fails this.
    #[test]
    fn the_drift_bound_never_hides_a_stale_list() {
        let n = 200;
        let (dt, skin) = (1e-5, 1e-3);
        let mut x: Vec<DVec3> = (0..n).map(|i| DVec3::new(1000.0 + 0.01 * i as f64, -1000.0, 999.0 + 0.003 * (i % 7) as f64)).collect();
        let base: Vec<DVec3> =
            (0..n).map(|i| DVec3::new((i % 5) as f64 - 2.0, 0.1 * (i % 3) as f64, -0.5) * (1.0 + 0.01 * i as f64)).collect();
        let velocity =
            |k: usize| -> Vec<DVec3> { base.iter().enumerate().map(|(i, v)| *v * (0.5 + 0.5 * ((i + k / 7) % 3) as f64)).collect() };
        let mut list = VerletList { skin, ..Default::default() };
        let r = vec![0.004; n];
        list.build(0, &x, &r, &velocity(0), &[], dt);
        let (mut reference, mut builds, mut skipped) = (x.clone(), 0, 0);
        for k in 0..2000 {
            let v = velocity(k);
            for (x, v) in x.iter_mut().zip(&v) {
                *x += *v * dt;
            }
            list.drifted(v.iter().map(|v| v.length()).fold(0.0, f64::max), dt);
            let moved = x.iter().zip(&reference).zip(list.half_skins()).any(|((a, b), h)| a.distance(*b) > *h);
            skipped += (list.moved * (1.0 + 1e-9) < 0.5 * skin) as usize;
            let stale = list.stale(&x, &[(0, n)]);
            assert!(stale || !moved, "a particle moved past half its skin and the list was kept");
            if stale {
                list.build(0, &x, &r, &v, &[], dt);
                reference.clone_from(&x);
                builds += 1;
            }
        }
        assert!(builds > 50 && skipped > 500, "{builds} builds, {skipped} steps not looked at");
    }

    /// With skins grown by speed, and particles appended between builds, the list still
    /// holds every touching pair at every step: 400 particles in a 5 cm cube, radii 2–4 mm,
    /// a quarter of them 3–6 m/s, 10–20 times faster than the rest, crossing the cube in
    /// straight lines, 4 more appended every 5 steps up to 600 (brute force over all pairs
    /// each step).
    /// The fast ones get up to twice the base skin, the slow ones keep it, and the list
    /// lasts about twice as long as the base skin would let it. A list that left out the
    /// grown skins, or an append that did not look among the particles appended since the
    /// build, misses pairs.
    #[test]
    fn grown_skins_miss_no_contact() {
        let (n, dt, skin) = (400, 1e-5, 1e-3);
        let mut s = 99u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut particle = |i: usize| {
            let d = DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize();
            let v = d * if i.is_multiple_of(4) { 3.0 + 3.0 * rnd() } else { 0.3 * rnd() };
            (DVec3::new(rnd(), rnd(), rnd()) * 0.05, 0.002 + 0.002 * rnd(), v)
        };
        let (mut x, mut r, mut v) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            let (xi, ri, vi) = particle(i);
            x.push(xi);
            r.push(ri);
            v.push(vi);
        }
        let fastest = v.iter().map(|v| v.length()).fold(0.0, f64::max);
        let mut list = VerletList { skin, ..Default::default() };
        list.build(0, &x, &r, &v, &[], dt);
        let h = list.half_skins();
        assert!(h.iter().all(|&h| h >= 0.5 * skin && h <= 0.5 * SKIN_GROWTH * skin));
        assert_eq!(
            h.iter().filter(|&&h| h > 0.5 * skin).count(),
            h.iter().enumerate().filter(|(i, _)| v[*i].length() > fastest / SKIN_GROWTH).count()
        );
        let (steps, mut builds, mut touching, mut appended) = (2000, 1, 0, 0);
        for step in 0..steps {
            for (x, v) in x.iter_mut().zip(&v) {
                *x += *v * dt;
            }
            list.drifted(v.iter().map(|v| v.length()).fold(0.0, f64::max), dt);
            if step % 5 == 0 && x.len() < 600 {
                let first = x.len();
                for i in first..first + 4 {
                    let (xi, ri, vi) = particle(i);
                    x.push(xi);
                    r.push(ri);
                    v.push(vi);
                }
                appended += list.append(first, &x, &r, &v, &[], dt) as usize;
            }
            let n = x.len();
            if list.stale(&x, &[(0, n)]) {
                list.build(0, &x, &r, &v, &[], dt);
                builds += 1;
            }
            let listed: std::collections::HashSet<(usize, usize)> = list.iter().collect();
            for i in 0..n {
                for j in i + 1..n {
                    if x[i].distance(x[j]) < r[i] + r[j] {
                        touching += 1;
                        assert!(listed.contains(&(j, i)), "touching pair ({i}, {j}) not in the list");
                    }
                }
            }
        }
        let base_lasts = 0.5 * skin / (fastest * dt);
        assert!(touching > 1000 && appended > 40, "{touching} touching pair-steps, {appended} appends");
        assert!((builds as f64) < 0.6 * steps as f64 / base_lasts, "{builds} builds in {steps} steps; the base skin lasts {base_lasts:.1}");
    }
}
