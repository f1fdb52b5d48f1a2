//! Thread ranges: the particles (and their Verlet-list rows) cut into one contiguous range
//! per thread, the same ranges for every pass of a step, moved from step to step towards
//! equal busy times. The split changes no result (`docs/architecture.md`, "threads").

/// Fewest rows per thread worth a parallel pass.
pub const MIN_ROWS_PER_THREAD: usize = 1024;

/// Rows per surface chunk after a regrouping (`world/chunks.rs`): range boundaries fall on
/// chunk bounds, so that each chunk lies in one range.
pub const RANGE_ALIGN: usize = 256;

/// The bound in `bounds` (ascending, the first range's start first and its end last)
/// nearest to `row`.
pub fn round_chunk(row: usize, bounds: &[usize]) -> usize {
    let k = bounds.partition_point(|&b| b < row);
    match (k.checked_sub(1).map(|j| bounds[j]), bounds.get(k)) {
        (Some(lo), Some(&hi)) => {
            if row - lo <= hi - row {
                lo
            } else {
                hi
            }
        }
        (Some(lo), None) => lo,
        (None, Some(&hi)) => hi,
        (None, None) => row,
    }
}

/// The boundaries of contiguous ranges: each start, then the last end.
pub fn boundaries(ranges: &[(usize, usize)]) -> impl Iterator<Item = usize> + '_ {
    ranges.iter().map(|r| r.0).chain(ranges.last().map(|r| r.1))
}

/// `v` cut at the ranges' boundaries (ranges contiguous to `v.len()`, from the first
/// range's start: rows before it, a rank's ghosts, are left out).
pub fn split_mut<'a, T>(v: &'a mut [T], ranges: &[(usize, usize)]) -> Vec<&'a mut [T]> {
    let mut v = &mut v[ranges.first().map_or(0, |r| r.0)..];
    ranges
        .iter()
        .map(|&(lo, hi)| {
            let (a, b) = std::mem::take(&mut v).split_at_mut(hi - lo);
            v = b;
            a
        })
        .collect()
}

/// Threads worth using for n particles: the pool's, at most one per
/// [`MIN_ROWS_PER_THREAD`] particles.
pub fn threads_for(n: usize) -> usize {
    rayon::current_num_threads().min(n / MIN_ROWS_PER_THREAD).max(1)
}

/// The split of the rows `first..n` (a rank's own rows; its ghost rows come before
/// `first`) into one range per thread: boundaries, first `first`, last n; every boundary
/// a surface chunk's bound.
#[derive(Clone, Debug, Default)]
pub struct ThreadRanges {
    split: Vec<usize>,
}

impl ThreadRanges {
    /// True when the split holds one range per thread over rows first..n.
    fn fits(&self, threads: usize, first: usize, n: usize) -> bool {
        self.split.len() == threads + 1 && self.split.first() == Some(&first) && self.split.last() == Some(&n)
    }

    /// The ranges of the coming contact pass over rows first..n with list row starts
    /// `start` and surface chunk bounds `bounds` (first `first`, last n): last step's, or
    /// equal numbers of entries when the thread count, the rows or the chunks changed.
    pub fn for_pass(&mut self, first: usize, n: usize, start: &[u32], bounds: &[usize]) -> Vec<(usize, usize)> {
        let threads = threads_for(n - first);
        let on_bounds = self.split.iter().all(|b| bounds.binary_search(b).is_ok());
        if !self.fits(threads, first, n) || !on_bounds {
            let (base, total) = (start[first] as u64, start.last().map_or(0, |&s| s as u64) - start[first] as u64);
            self.split = (0..=threads)
                .map(|t| match t {
                    0 => first,
                    t if t == threads => n,
                    t => {
                        let row = start.partition_point(|&s| (s as u64 - base.min(s as u64)) * (threads as u64) < total * t as u64);
                        round_chunk(row.max(first), bounds)
                    }
                })
                .collect();
        }
        self.current(first, n)
    }

    /// The current split if it fits rows first..n, else one range per thread of about
    /// equal size (for passes that follow the contact pass's split).
    pub fn current(&self, first: usize, n: usize) -> Vec<(usize, usize)> {
        let threads = threads_for(n - first);
        if self.fits(threads, first, n) {
            return self.split.windows(2).map(|w| (w[0], w[1])).collect();
        }
        let rows = n - first;
        (0..threads).map(|t| (first + t * rows / threads, first + (t + 1) * rows / threads)).collect()
    }

    /// How many ranges the last contact pass ran (1 on one thread).
    pub fn count(&self) -> usize {
        self.split.len().saturating_sub(1).max(1)
    }

    /// Moves the split halfway towards equal busy times (`busy[r]` s for range r, assumed
    /// spread evenly over its list entries; `start` the list's row starts), boundaries on
    /// the chunk bounds `bounds`.
    pub fn rebalance(&mut self, start: &[u32], ranges: &[(usize, usize)], busy: &[f64], bounds: &[usize]) {
        let split = &mut self.split;
        let total: f64 = busy.iter().sum();
        if ranges.len() < 2 || total <= 0.0 {
            return;
        }
        let (first, n) = (ranges[0].0, ranges[ranges.len() - 1].1);
        let (mut r, mut before) = (0, 0.0);
        // t is also the range's share of the total.
        #[allow(clippy::needless_range_loop)]
        for t in 1..ranges.len() {
            let target = total * t as f64 / ranges.len() as f64;
            while r + 1 < ranges.len() && before + busy[r] < target {
                before += busy[r];
                r += 1;
            }
            let (lo, hi) = ranges[r];
            let share = if busy[r] > 0.0 { ((target - before) / busy[r]).clamp(0.0, 1.0) } else { 0.0 };
            let entry = start[lo] as f64 + share * (start[hi] - start[lo]) as f64;
            let row = start.partition_point(|&s| (s as f64) < entry).clamp(first, n);
            split[t] = round_chunk((split[t] + row) / 2, bounds);
        }
        let mut floor = first;
        for b in split.iter_mut() {
            floor = (*b).max(floor);
            *b = floor;
        }
    }
}
