//! The surface stage's chunks: runs of consecutive rows whose surface loads and wear are
//! summed apart and then added in chunk order, so that the sums do not depend on how the
//! rows are split among threads or ranks (a range or a rank holds whole chunks). A
//! regrouping makes chunks of [`CHUNK_ROWS`] rows; removals shrink them where they stand
//! (a chunk emptied is gone) and each insertion's new rows form chunks of their own, so a
//! chunk's rows stay together whatever is removed before it: a rank's first row stays a
//! chunk's first row between regroupings. A bound never falls inside a clump (its members
//! are consecutive rows, member 0 first: `ordering.rs`), so neither does a rank's cut.

use serde::{Deserialize, Serialize};

/// Rows per chunk after a regrouping.
pub const CHUNK_ROWS: usize = crate::parallel::ranges::RANGE_ALIGN;

/// Steps between regroupings when the world is never re-sorted (a regrouping keeps the
/// chunks full after many insertions and removals).
pub const REGROUP_STEPS: u64 = 1000;

/// The chunks of a run of rows: each chunk's first row (counted from the run's first), then
/// the row count.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Chunks {
    bounds: Vec<u32>,
}

impl Default for Chunks {
    fn default() -> Self {
        Chunks { bounds: vec![0] }
    }
}

impl Chunks {
    /// The rows of members `member` (`Particles::member`: 0 where a body begins) regrouped:
    /// chunks of 256 rows (`CHUNK_ROWS`), each bound moved on to the next body's first row,
    /// the last chunk shorter.
    pub fn even(member: &[u16]) -> Self {
        let mut bounds = body_bounds(member, 0);
        bounds.push(member.len() as u32);
        Chunks { bounds }
    }

    /// The rows the chunks cover.
    pub fn rows(&self) -> usize {
        *self.bounds.last().expect("one bound") as usize
    }

    /// The chunks' bounds from row `first`: each chunk's first row, then the end.
    pub fn bounds_from(&self, first: usize) -> Vec<usize> {
        self.bounds.iter().map(|&b| first + b as usize).collect()
    }

    /// The rows with `keep[k]` stay (`keep` over the covered rows), each in its chunk.
    pub fn retain(&mut self, keep: &[bool]) {
        if keep.len() < self.rows() {
            // Regrouped by the next `fit`, which sees the rows' members.
            *self = Chunks::default();
            return;
        }
        let mut bounds = vec![0u32];
        let mut kept = 0u32;
        for w in self.bounds.windows(2) {
            kept += keep[w[0] as usize..w[1] as usize].iter().filter(|&&k| k).count() as u32;
            if kept > *bounds.last().expect("one bound") {
                bounds.push(kept);
            }
        }
        self.bounds = bounds;
    }

    /// More rows at the end (one insertion's, of members `member`), in chunks of their own.
    pub fn append(&mut self, member: &[u16]) {
        let n = self.rows();
        self.bounds.pop();
        self.bounds.extend(body_bounds(member, n));
        self.bounds.push((n + member.len()) as u32);
    }

    /// Covers exactly the rows of members `member`: rows added since (placed by hand) as an
    /// insertion's; if rows went without a word, regrouped.
    pub fn fit(&mut self, member: &[u16]) {
        let n = member.len();
        match self.rows().cmp(&n) {
            std::cmp::Ordering::Less => self.append(&member[self.rows()..]),
            std::cmp::Ordering::Greater => *self = Chunks::even(member),
            std::cmp::Ordering::Equal => {}
        }
    }

    /// Rows `lo..hi` (both chunk bounds) as chunks of their own.
    pub fn slice(&self, lo: u32, hi: u32) -> Chunks {
        let (a, b) = (self.bounds.partition_point(|&x| x < lo), self.bounds.partition_point(|&x| x <= hi));
        Chunks { bounds: self.bounds[a..b].iter().map(|&x| x - lo).collect() }
    }

    /// `other`'s rows after these, its chunks after these ones.
    pub fn join(&mut self, other: &Chunks) {
        let n = self.bounds.pop().expect("one bound");
        self.bounds.extend(other.bounds.iter().map(|&x| x + n));
    }

    /// True when a bound falls inside a body of the rows of members `member` (where a
    /// member other than 0 begins a chunk).
    pub fn splits_a_body(&self, member: &[u16]) -> bool {
        self.bounds.iter().any(|&b| member.get(b as usize).is_some_and(|&m| m != 0))
    }

    /// True when the bounds ascend from 0 (what a checkpoint must hold).
    pub fn well_formed(&self) -> bool {
        self.bounds.first() == Some(&0) && self.bounds.windows(2).all(|w| w[0] < w[1])
    }
}

/// The first rows (plus `offset`) of chunks of about [`CHUNK_ROWS`] rows over the rows of
/// members `member`: the first row, then every 256th on moved on to the next body's first
/// row (member 0).
fn body_bounds(member: &[u16], offset: usize) -> Vec<u32> {
    let mut bounds = Vec::new();
    let mut k = 0;
    while k < member.len() {
        bounds.push((offset + k) as u32);
        let from = k + CHUNK_ROWS;
        match member.get(from..).and_then(|m| m.iter().position(|&m| m == 0)) {
            Some(s) => k = from + s,
            None => break,
        }
    }
    bounds
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removals_shrink_chunks_in_place_and_insertions_make_their_own() {
        let mut c = Chunks::even(&[0; 600]);
        assert_eq!(c.bounds, [0, 256, 512, 600]);
        let mut keep = vec![true; 600];
        keep[0..10].iter_mut().for_each(|k| *k = false);
        keep[256..512].iter_mut().for_each(|k| *k = false);
        c.retain(&keep);
        assert_eq!(c.bounds, [0, 246, 334]);
        c.append(&[0; 3]);
        c.append(&[0; 300]);
        assert_eq!(c.bounds, [0, 246, 334, 337, 593, 637]);
        assert_eq!(c.slice(246, 593).bounds, [0, 88, 91, 347]);
        let mut a = c.slice(0, 334);
        a.join(&c.slice(334, 637));
        assert_eq!(a, c);
    }

    /// No bound falls inside a body: rows of three-sphere clumps (members 0, 1, 2) give
    /// chunks of 258 rows, the first multiple of 3 from 256 on.
    #[test]
    fn a_chunk_holds_whole_clumps() {
        let member: Vec<u16> = (0..600).map(|k| (k % 3) as u16).collect();
        assert_eq!(Chunks::even(&member).bounds, [0, 258, 516, 600]);
        let mut c = Chunks::even(&member[..300]);
        c.append(&member[..300]);
        assert_eq!(c.bounds, [0, 258, 300, 558, 600]);
    }
}
