//! Particle–particle neighbour search: a hashed cell grid (cells of the largest
//! diameter, counting-sorted by cell hash), giving every candidate pair once.

use crate::math::DVec3;

/// A hashed uniform grid over particle centres.
///
/// The cell edge is at least the largest particle diameter (m), so touching spheres lie
/// in the same or adjacent cells. Cells are hashed into a table of ≥ 2N buckets, so the
/// grid needs no domain bounds and a particle far away costs nothing. Each bucket's
/// particles are also kept as one contiguous run of (centre, radius, cell key, index), so
/// that a search reads memory in order.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    cell: f64,
    mask: u64,
    start: Vec<u32>,
    /// Per particle: its cell's coordinates.
    coords: Vec<[i64; 3]>,
    /// In bucket order, each bucket in ascending particle index (what
    /// [`CellGrid::partners_above`] relies on): centre and radius (m), packed cell key and
    /// particle index.
    sorted: Vec<Entry>,
    /// Most particles in one bucket.
    fullest: usize,
}

/// A particle in a bucket: centre x, y, z and radius (m), its packed cell key, its index.
#[derive(Clone, Copy, Debug, Default)]
struct Entry {
    c: [f64; 4],
    key: u64,
    index: u64,
}

#[inline]
fn hash(c: [i64; 3], mask: u64) -> usize {
    let h = (c[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (c[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (c[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    ((h ^ (h >> 29)) & mask) as usize
}

/// The cell coordinates packed 21 bits each: equal keys mean the same cell for grids up to
/// 2^21 cells across (beyond, two cells may share a key: their particles are then found
/// twice, never missed).
#[inline]
fn key(c: [i64; 3]) -> u64 {
    (c[0] as u64 & 0x1f_ffff) | (c[1] as u64 & 0x1f_ffff) << 21 | (c[2] as u64 & 0x1f_ffff) << 42
}

impl CellGrid {
    /// Sorts the particles at `pos` with radii `radius` (m) into cells of edge `cell` (m).
    pub fn build(&mut self, pos: &[DVec3], radius: &[f64], cell: f64) {
        let n = pos.len();
        self.cell = cell;
        let buckets = (2 * n).next_power_of_two().max(16);
        self.mask = buckets as u64 - 1;
        self.coords.clear();
        self.coords.extend(pos.iter().map(|p| {
            let q = *p / cell;
            [q.x.floor() as i64, q.y.floor() as i64, q.z.floor() as i64]
        }));
        self.start.clear();
        self.start.resize(buckets + 1, 0);
        for c in &self.coords {
            self.start[hash(*c, self.mask) + 1] += 1;
        }
        self.fullest = self.start.iter().copied().max().unwrap_or(0) as usize;
        for b in 0..buckets {
            self.start[b + 1] += self.start[b];
        }
        self.sorted.clear();
        self.sorted.resize(n, Entry::default());
        let mut fill = self.start.clone();
        for (i, c) in self.coords.iter().enumerate() {
            let b = hash(*c, self.mask);
            let p = pos[i];
            self.sorted[fill[b] as usize] = Entry { c: [p.x, p.y, p.z, radius[i]], key: key(*c), index: i as u64 };
            fill[b] += 1;
        }
    }

    /// Every particle j > i in the same or an adjacent cell as particle i (centre `x`,
    /// radius `r`, m) whose centre is closer than r + r_j + `reach` (m), in bucket order,
    /// written at the start of `scratch` (grown to hold every candidate, since each is
    /// written before it is kept or not). The candidates are tested without a branch each.
    #[inline]
    pub fn partners_above<'s>(&self, i: usize, (x, r): (DVec3, f64), reach: f64, scratch: &'s mut Vec<u32>) -> &'s [u32] {
        let c = self.coords[i];
        if scratch.len() < 27 * self.fullest {
            scratch.resize(27 * self.fullest, 0);
        }
        let (out, mut len) = (&mut scratch[..], 0);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let nc = [c[0] + dx, c[1] + dy, c[2] + dz];
                    let (b, k) = (hash(nc, self.mask), key(nc));
                    let bucket = &self.sorted[self.start[b] as usize..self.start[b + 1] as usize];
                    // A bucket holds its particles in ascending index: those above i are
                    // its tail.
                    for e in &bucket[bucket.partition_point(|e| e.index <= i as u64)..] {
                        let s = r + e.c[3] + reach;
                        let d2 = x.distance_squared(DVec3::new(e.c[0], e.c[1], e.c[2]));
                        out[len] = e.index as u32;
                        len += ((e.key == k) & (d2 < s * s)) as usize;
                    }
                }
            }
        }
        &scratch[..len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair closer than the cell edge is found exactly once, and no other (brute-force
    /// check).
    #[test]
    fn finds_all_close_pairs_once() {
        let mut pos = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..500 {
            pos.push(DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 0.3);
        }
        let mut g = CellGrid::default();
        g.build(&pos, &vec![0.0; pos.len()], 0.02);
        let mut found = Vec::new();
        for (i, &p) in pos.iter().enumerate() {
            let mut scratch = Vec::new();
            found.extend(g.partners_above(i, (p, 0.0), 0.02, &mut scratch).iter().map(|&j| (i, j as usize)));
        }
        found.sort();
        let mut brute = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if pos[i].distance(pos[j]) < 0.02 {
                    brute.push((i, j));
                }
            }
        }
        assert!(!brute.is_empty());
        assert_eq!(found, brute);
    }

    /// The drifts' bound never hides a stale list: particles 1 km from the origin (where
    /// rounding is largest) drift in straight lines, the fastest straight at the limit, and
    /// whenever one has really moved past half the skin since the build, `stale` says so.
    /// A bound that counted less than each drift's |v| Δt fails this.
    #[test]
    fn the_drift_bound_never_hides_a_stale_list() {
        let n = 200;
        let (dt, skin) = (1e-5, 1e-3);
        let mut x: Vec<DVec3> = (0..n).map(|i| DVec3::new(1000.0 + 0.01 * i as f64, -1000.0, 999.0 + 0.003 * (i % 7) as f64)).collect();
        let v: Vec<DVec3> = (0..n).map(|i| DVec3::new((i % 5) as f64 - 2.0, 0.1 * (i % 3) as f64, -0.5) * (1.0 + 0.01 * i as f64)).collect();
        let fastest = v.iter().map(|v| v.length_squared()).fold(0.0, f64::max).sqrt();
        let mut list = VerletList { skin, ..Default::default() };
        let r = vec![0.004; n];
        list.build(&x, &r);
        let (mut reference, mut builds, mut skipped) = (x.clone(), 0, 0);
        for _ in 0..2000 {
            for (x, v) in x.iter_mut().zip(&v) {
                *x += *v * dt;
            }
            list.drifted(fastest, dt);
            let moved = x.iter().zip(&reference).any(|(a, b)| a.distance(*b) > 0.5 * skin);
            let stale = list.stale(&x, &[(0, n)]);
            assert!(stale || !moved, "a particle moved past half the skin and the list was kept");
            skipped += (list.moved * (1.0 + 1e-9) < 0.5 * skin) as usize;
            if stale {
                list.build(&x, &r);
                reference.clone_from(&x);
                builds += 1;
            }
        }
        assert!(builds > 100 && skipped > 1000, "{builds} builds, {skipped} steps not looked at");
    }
}

/// A Verlet neighbour list: every pair closer than R_i + R_j + `skin`, rebuilt from a
/// [`CellGrid`] only when some particle has moved more than half the skin since the last
/// build. Stored by rows (compressed sparse rows): the entries of particle i are
/// `start[i]..start[i + 1]`, each naming a partner j > i, ascending; contacts are therefore
/// always visited in the same order whenever the list was built (the force sums do not
/// depend on rebuild times).
#[derive(Clone, Debug, Default)]
pub struct VerletList {
    /// Skin distance, m.
    pub skin: f64,
    /// First entry of each particle's row, and the total at the end (length N + 1).
    pub start: Vec<u32>,
    /// The partner j of each entry.
    pub partner: Vec<u32>,
    reference: Vec<DVec3>,
    /// An upper bound on how far any particle has moved since the build (m): the sum over
    /// the drifts of the fastest particle's |v| Δt plus their rounding.
    moved: f64,
    /// The most that rounding can add to one drift's displacement (m): √3 ε (X + skin), X
    /// the largest coordinate magnitude at the build.
    rounding: f64,
    grid: CellGrid,
    /// Number of builds so far.
    pub builds: u64,
}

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

/// Particles per row block of a parallel list build.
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
        self.start.windows(2).enumerate().flat_map(move |(i, w)| self.partner[w[0] as usize..w[1] as usize].iter().map(move |&j| (i, j as usize)))
    }

    /// Counts one drift of `dt` (s) in which no particle was faster than `speed` (m/s)
    /// towards [`VerletList::stale`]'s bound. Every change of the positions after the
    /// build is either such a drift or followed by [`VerletList::invalidate`].
    pub fn drifted(&mut self, speed: f64, dt: f64) {
        self.moved += speed * dt + self.rounding;
    }

    /// True when the list must be rebuilt for these positions: some particle has moved more
    /// than half the skin since the build. Not looked at while the drifts' bound stays
    /// below that (most steps of a slow bed: the 10k bench bed looks at 102 of 2,200);
    /// else checked in parallel over `ranges` (contiguous, covering the particles: those of
    /// the other passes, so that each thread reads the positions it keeps in cache).
    pub fn stale(&self, pos: &[DVec3], ranges: &[(usize, usize)]) -> bool {
        if pos.len() != self.reference.len() || pos.is_empty() {
            return true;
        }
        // The margin covers the rounding of the bound's own sum and of the test below.
        if self.moved * (1.0 + 1e-9) < 0.5 * self.skin {
            return false;
        }
        let lim = 0.25 * self.skin * self.skin;
        let moved = |_, (lo, hi): (usize, usize)| pos[lo..hi].iter().zip(&self.reference[lo..hi]).any(|(a, b)| a.distance_squared(*b) > lim);
        crate::threads::on_threads(ranges.to_vec(), moved).contains(&true)
    }

    /// Rebuilds the list for positions `pos` and radii `radius` (m), rows in parallel blocks.
    pub fn build(&mut self, pos: &[DVec3], radius: &[f64]) {
        use rayon::prelude::*;
        let r_max = radius.iter().cloned().fold(0.0, f64::max);
        self.grid.build(pos, radius, 2.0 * r_max + self.skin);
        let (skin, grid) = (self.skin, &self.grid);
        let n = pos.len();
        let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BUILD_BLOCK))
            .into_par_iter()
            .map(|b| {
                let rows = b * BUILD_BLOCK..((b + 1) * BUILD_BLOCK).min(n);
                let (mut counts, mut partners, mut scratch) = (Vec::with_capacity(rows.len()), Vec::new(), Vec::new());
                for i in rows {
                    let first = partners.len();
                    partners.extend_from_slice(grid.partners_above(i, (pos[i], radius[i]), skin, &mut scratch));
                    partners[first..].sort_unstable();
                    counts.push((partners.len() - first) as u32);
                }
                (counts, partners)
            })
            .collect();
        self.start.clear();
        self.start.reserve(n + 1);
        self.start.push(0);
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
        let far = pos.iter().fold(0.0, |m: f64, p| m.max(p.abs().max_element()));
        (self.moved, self.rounding) = (0.0, 3f64.sqrt() * f64::EPSILON * (far + self.skin));
        self.builds += 1;
    }

    /// Replaces the entries by `rows` (already in current particle indices, each row's
    /// partners ascending), keeping the list stale so that it is rebuilt at the next check.
    pub fn set_entries(&mut self, start: Vec<u32>, partner: Vec<u32>) {
        self.start = start;
        self.partner = partner;
        self.invalidate();
    }
}
