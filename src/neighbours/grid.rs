//! Particle–particle neighbour search: a hashed cell grid (cells of the largest
//! diameter, counting-sorted by cell hash), giving every candidate pair once.

use crate::math::DVec3;

/// A hashed uniform grid over spheres (a particle's centre and its radius grown by half its
/// skin).
///
/// The cell edge is at least the largest sphere's diameter (m), so touching spheres lie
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
    /// [`CellGrid::partners_below`] relies on): centre and radius (m), packed cell key and
    /// particle index.
    sorted: Vec<Entry>,
    /// Most particles in one bucket.
    fullest: usize,
}

/// The index of a sphere removed since the build.
const GONE: u64 = u64::MAX;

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
    /// Sorts the spheres at `pos` with radii `radius` (m) into cells of edge `cell` (m).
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

    /// Every sphere j < i in the same or an adjacent cell as sphere i (centre `x`, radius
    /// `r`, m) whose centre is closer than r + r_j (m), in bucket order,
    /// written at the start of `scratch` (grown to hold every candidate, since each is
    /// written before it is kept or not). The candidates are tested without a branch each.
    #[inline]
    pub fn partners_below<'s>(&self, i: usize, (x, r): (DVec3, f64), scratch: &'s mut Vec<u32>) -> &'s [u32] {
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
                    // A bucket holds its particles in ascending index: those below i are
                    // its head.
                    for e in &bucket[..bucket.partition_point(|e| e.index < i as u64)] {
                        let s = r + e.c[3];
                        let d2 = x.distance_squared(DVec3::new(e.c[0], e.c[1], e.c[2]));
                        out[len] = e.index as u32;
                        len += ((e.key == k) & (d2 < s * s)) as usize;
                    }
                }
            }
        }
        &scratch[..len]
    }

    /// Renumbers the spheres by `new_index[old]` (ascending with the old index), those with
    /// `keep[old]` false marked gone (only [`CellGrid::near`] reads the grid until the next
    /// build).
    pub fn renumber(&mut self, keep: &[bool], new_index: &[u32]) {
        for e in &mut self.sorted {
            if e.index != GONE {
                e.index = if keep[e.index as usize] { new_index[e.index as usize] as u64 } else { GONE };
            }
        }
    }

    /// Calls `found(j)` for every sphere j whose centre is closer to `x` than `reach` + r_j
    /// (m), in bucket order (the cells within reach + the largest radius, half a cell).
    pub fn near(&self, x: DVec3, reach: f64, mut found: impl FnMut(usize)) {
        if self.sorted.is_empty() {
            return;
        }
        let q = x / self.cell;
        let c = [q.x.floor() as i64, q.y.floor() as i64, q.z.floor() as i64];
        let span = ((reach + 0.5 * self.cell) / self.cell).ceil() as i64;
        for dx in -span..=span {
            for dy in -span..=span {
                for dz in -span..=span {
                    let nc = [c[0] + dx, c[1] + dy, c[2] + dz];
                    let (b, k) = (hash(nc, self.mask), key(nc));
                    for e in &self.sorted[self.start[b] as usize..self.start[b + 1] as usize] {
                        let s = reach + e.c[3];
                        if e.key == k && e.index != GONE && x.distance_squared(DVec3::new(e.c[0], e.c[1], e.c[2])) < s * s {
                            found(e.index as usize);
                        }
                    }
                }
            }
        }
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
        g.build(&pos, &vec![0.01; pos.len()], 0.02);
        let mut found = Vec::new();
        for (i, &p) in pos.iter().enumerate() {
            let mut scratch = Vec::new();
            found.extend(g.partners_below(i, (p, 0.01), &mut scratch).iter().map(|&j| (j as usize, i)));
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
}
