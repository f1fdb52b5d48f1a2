//! Ghost copies: (x, v, ω) of the particles that a higher thread range's cross entries read
//! (like MPI halos), one contiguous run per owner range, written by the owner range in its
//! drift kick (else before the pass). The higher range reads the copies, so the owner's
//! arrays stay in its core's cache alone and its kicks do not wait for the other core to
//! give up their lines (`docs/performance.md`, "ghost copies").

use super::ranges::boundaries;
use crate::math::DVec3;

/// The ghost set of one Verlet list and split: which particles are copied, where, and the
/// cross entries that read them.
#[derive(Clone, Debug, Default)]
pub struct Ghosts {
    /// The list version and the split boundaries the set was chosen for.
    key: (u64, Vec<usize>),
    /// Per particle, its slot (`u32::MAX`: none).
    pub slot: Vec<u32>,
    /// The particle of each slot.
    members: Vec<u32>,
    /// First slot of each range, and the total.
    first: Vec<usize>,
    /// The cross entries in row order (all ranges but the first).
    entries: Vec<CrossEntry>,
    /// Positions by slot, m.
    pub x: Vec<DVec3>,
    /// Velocities by slot, m/s.
    pub v: Vec<DVec3>,
    /// Angular velocities by slot, rad/s.
    pub w: Vec<DVec3>,
    /// Written since the last pass.
    pub fresh: bool,
}

/// A Verlet-list entry whose partner lies in a lower thread range than its row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CrossEntry {
    /// The row (particle index).
    pub row: u32,
    /// The list entry.
    pub entry: u32,
    /// The partner's ghost slot.
    pub slot: u32,
}

/// The Verlet list as the ghost set reads it (CSR rows of lower partners).
#[derive(Clone, Copy, Debug)]
pub struct ListRows<'a> {
    /// The list's version (changes with every rebuild or edit).
    pub version: u64,
    /// Row starts, one per particle and the total.
    pub start: &'a [u32],
    /// Partners, ascending within a row.
    pub partner: &'a [u32],
}

/// One range's ghost particles and their copies to write.
pub struct GhostRun<'a> {
    /// The particles copied, in slot order.
    pub members: &'a [u32],
    /// Their positions, m.
    pub x: &'a mut [DVec3],
    /// Their velocities, m/s.
    pub v: &'a mut [DVec3],
    /// Their angular velocities, rad/s.
    pub w: &'a mut [DVec3],
}

/// The moving state the copies are taken from: arrays of positions (m), velocities (m/s)
/// and angular velocities (rad/s) that start at one particle.
#[derive(Clone, Copy)]
pub struct Moving<'a> {
    /// Positions, m.
    pub x: &'a [DVec3],
    /// Velocities, m/s.
    pub v: &'a [DVec3],
    /// Angular velocities, rad/s.
    pub w: &'a [DVec3],
}

impl Ghosts {
    /// True when the set fits the list (its version) and the split.
    pub fn fits(&self, version: u64, ranges: &[(usize, usize)]) -> bool {
        self.key.0 == version && self.key.1.iter().copied().eq(boundaries(ranges))
    }

    /// Makes the copies ready for a pass over `ranges`: the set chosen again if it does not
    /// fit, the copies taken from `state` unless the drift kick wrote them since the last
    /// pass.
    pub fn ready(&mut self, list: ListRows, ranges: &[(usize, usize)], state: Moving) {
        if !self.fits(list.version, ranges) {
            self.choose(list, ranges, state.x.len());
        }
        if !self.fresh {
            for run in self.split_mut() {
                write_ghosts(run, 0, state);
            }
        }
        self.fresh = false;
    }

    /// Chooses the set: every partner of a cross entry (an entry whose partner lies in a
    /// lower range than its row), the cross entries themselves, listed so that a pass
    /// visits them without searching its rows for them, and the copies' slots: one run per
    /// owner range, each in the order the cross entries first read them.
    fn choose(&mut self, list: ListRows, ranges: &[(usize, usize)], n: usize) {
        self.slot.clear();
        self.slot.resize(n, u32::MAX);
        self.entries.clear();
        for &(lo, hi) in ranges.iter().filter(|r| r.0 > 0) {
            for i in lo..hi {
                // Partners ascend: a row's cross entries are its first ones (most rows have
                // none).
                for k in list.start[i] as usize..list.start[i + 1] as usize {
                    let j = list.partner[k];
                    if j as usize >= lo {
                        break;
                    }
                    self.entries.push(CrossEntry { row: i as u32, entry: k as u32, slot: j });
                }
            }
        }
        self.members.clear();
        self.first.clear();
        for &(lo, hi) in ranges {
            self.first.push(self.members.len());
            for e in &self.entries {
                let j = e.slot as usize;
                if (lo..hi).contains(&j) && self.slot[j] == u32::MAX {
                    self.slot[j] = self.members.len() as u32;
                    self.members.push(j as u32);
                }
            }
        }
        self.first.push(self.members.len());
        for e in &mut self.entries {
            e.slot = self.slot[e.slot as usize];
        }
        let k = self.members.len();
        self.x.resize(k, DVec3::ZERO);
        self.v.resize(k, DVec3::ZERO);
        self.w.resize(k, DVec3::ZERO);
        self.key = (list.version, boundaries(ranges).collect());
        self.fresh = false;
    }

    /// The cross entries of rows lo..hi.
    pub fn entries_in(&self, lo: usize, hi: usize) -> &[CrossEntry] {
        let at = |row: usize| self.entries.partition_point(|e| (e.row as usize) < row);
        &self.entries[at(lo)..at(hi)]
    }

    /// Prefetches the copies of the particles below range r (what its cross entries read),
    /// which the streaming stores of [`write_ghosts`] left in memory, not in a cache.
    pub fn prefetch_below(&self, r: usize) {
        let slots = 0..self.first[r];
        for a in [&self.x[slots.clone()], &self.v[slots.clone()], &self.w[slots]] {
            let bytes = std::mem::size_of_val(a);
            for off in (0..bytes).step_by(64) {
                prefetch((a.as_ptr() as *const u8).wrapping_add(off));
            }
        }
    }

    /// Each range's members and their copies, to write.
    pub fn split_mut(&mut self) -> Vec<GhostRun<'_>> {
        let (mut m, mut x, mut v, mut w) = (&self.members[..], &mut self.x[..], &mut self.v[..], &mut self.w[..]);
        self.first
            .windows(2)
            .map(|f| {
                let k = f[1] - f[0];
                let (m0, m1) = m.split_at(k);
                let (x0, x1) = std::mem::take(&mut x).split_at_mut(k);
                let (v0, v1) = std::mem::take(&mut v).split_at_mut(k);
                let (w0, w1) = std::mem::take(&mut w).split_at_mut(k);
                (m, x, v, w) = (m1, x1, v1, w1);
                GhostRun { members: m0, x: x0, v: v0, w: w0 }
            })
            .collect()
    }
}

/// Copies the run's particles from `state` (arrays that start at particle `o`) with
/// streaming stores: the lines go to memory without being read first, and so without
/// waiting for the other core, which read them the step before, to give them up; that
/// core prefetches them before its cross entries ([`Ghosts::prefetch_below`]).
#[inline]
pub fn write_ghosts(run: GhostRun, o: usize, state: Moving) {
    /// `*d = s`, with streaming stores where the CPU has them.
    #[inline(always)]
    fn put(d: &mut DVec3, s: DVec3) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::_mm_stream_si64;
            let p = d as *mut DVec3 as *mut i64;
            // SAFETY: p points at the three f64 of d.
            unsafe {
                _mm_stream_si64(p, s.x.to_bits() as i64);
                _mm_stream_si64(p.add(1), s.y.to_bits() as i64);
                _mm_stream_si64(p.add(2), s.z.to_bits() as i64);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            *d = s;
        }
    }
    for (s, &j) in run.members.iter().enumerate() {
        let k = j as usize - o;
        put(&mut run.x[s], state.x[k]);
        put(&mut run.v[s], state.v[k]);
        put(&mut run.w[s], state.w[k]);
    }
    // SAFETY: orders the streaming stores before what follows (the pass's release).
    #[cfg(target_arch = "x86_64")]
    unsafe {
        std::arch::x86_64::_mm_sfence()
    };
}

/// Asks the CPU to bring the cache line at `p` into its caches (none where it has no
/// prefetch instruction); it reads nothing, so any address will do.
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch neither reads nor faults, whatever the address.
    unsafe {
        std::arch::x86_64::_mm_prefetch(p as *const i8, std::arch::x86_64::_MM_HINT_T0)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}
