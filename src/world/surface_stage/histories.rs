//! The particles' surface-contact histories in flat buffers, one per thread range.

use crate::contact::SurfaceHistory;
use crossbeam_utils::CachePadded;

/// Where a particle's surface-contact histories lie: entries `start..start + len` of
/// buffer `buf` of the last pass's buffers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Run {
    /// First entry.
    pub start: u32,
    /// The buffer.
    pub buf: u16,
    /// Entries.
    pub len: u16,
}

impl Run {
    /// The run's histories in `done`.
    pub fn of<'a>(&self, done: &'a [Buffer]) -> &'a [SurfaceHistory] {
        if self.len == 0 {
            return &[];
        }
        &done[self.buf as usize][self.start as usize..self.start as usize + self.len as usize]
    }
}

/// The particles' surface-contact histories in flat buffers: per particle a run of entries
/// in one buffer per thread range. A pass writes each range's histories afresh into that
/// range's spare buffer, reading the last step's from any buffer (the split moves), and
/// the two sets then trade places: no heap list per particle, and each buffer written by
/// one thread alone. Re-sorts and removals move only the runs.
#[derive(Clone, Debug, Default)]
pub struct SurfaceHistories {
    /// Per particle, its run in `done`.
    runs: Vec<Run>,
    /// The last pass's histories, one buffer per range.
    done: Vec<Buffer>,
    /// The buffers the next pass writes, one per range.
    spare: Vec<Buffer>,
}

/// One range's histories, its vector's header on a cache line of its own: side by side,
/// the two ranges' headers, written at each push, shared a line (`docs/performance.md`).
pub type Buffer = CachePadded<Vec<SurfaceHistory>>;

/// One range's share of the surface histories in a pass: its particles' runs (from
/// particle `first`), every buffer of the last step, and its own buffer to write (number
/// `buf`).
pub struct HistoryPart<'a> {
    /// The range's first particle.
    pub first: usize,
    /// Its particles' runs.
    pub runs: &'a mut [Run],
    /// The last step's buffers.
    pub done: &'a [Buffer],
    /// Its own buffer to write.
    pub new: &'a mut Vec<SurfaceHistory>,
    /// That buffer's number.
    pub buf: u16,
}

impl SurfaceHistories {
    /// Histories as one list per particle, from `lists` (a checkpoint's).
    pub fn from_lists(lists: Vec<Vec<SurfaceHistory>>) -> Self {
        let mut flat = Vec::with_capacity(lists.iter().map(Vec::len).sum());
        let runs = lists
            .iter()
            .map(|l| {
                let start = flat.len() as u32;
                flat.extend_from_slice(l);
                Run { start, buf: 0, len: l.len() as u16 }
            })
            .collect();
        SurfaceHistories { runs, done: vec![CachePadded::new(flat)], spare: vec![Buffer::default()] }
    }

    /// One list per particle (for a checkpoint).
    pub fn to_lists(&self) -> Vec<Vec<SurfaceHistory>> {
        self.runs.iter().map(|r| r.of(&self.done).to_vec()).collect()
    }

    /// One run per particle for `n` particles (those added have none).
    pub fn resize(&mut self, n: usize) {
        self.runs.resize(n, Run::default());
    }

    /// Reorders the particles' runs: new particle k is old particle `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        crate::particles::permute_by(&mut self.runs, order);
    }

    /// Replaces the first `old` particles' runs by `new` empty ones (a rank's ghost rows,
    /// which have no surface histories, exchanged for others).
    pub fn replace_leading(&mut self, old: usize, new: usize) {
        self.runs.splice(..old, std::iter::repeat_n(Run::default(), new));
    }

    /// Keeps the runs of the particles with `keep[i]`.
    pub fn retain(&mut self, keep: &[bool]) {
        crate::particles::retain_by_mask(&mut self.runs, keep);
    }

    /// Splits the histories among `ranges` (contiguous to the last particle; the rows
    /// before the first range, a rank's ghosts, have none) for a pass.
    pub fn split(&mut self, ranges: &[(usize, usize)]) -> Vec<HistoryPart<'_>> {
        let k = ranges.len().max(self.done.len());
        self.done.resize_with(k, Buffer::default);
        self.spare.resize_with(k, Buffer::default);
        let first = ranges.first().map_or(0, |r| r.0);
        let (mut runs, done) = (&mut self.runs[first..], &self.done[..]);
        let mut parts = Vec::with_capacity(ranges.len());
        for (b, (&(lo, hi), new)) in ranges.iter().zip(&mut self.spare).enumerate() {
            let (mine, rest) = std::mem::take(&mut runs).split_at_mut(hi - lo);
            runs = rest;
            parts.push(HistoryPart { first: lo, runs: mine, done, new, buf: b as u16 });
        }
        parts
    }

    /// After a pass: the buffers it wrote become the last step's.
    pub fn passed(&mut self) {
        std::mem::swap(&mut self.done, &mut self.spare);
    }
}
