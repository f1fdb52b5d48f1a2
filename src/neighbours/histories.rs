//! The particle–particle contact histories, one per Verlet-list entry, and their upkeep:
//! carried over to a rebuilt list row by row, kept in place when particles are appended,
//! moved with their entries when particles are removed, and re-expressed when the
//! particles are renumbered.

use super::{row_starts, VerletList};
use crate::contact::ContactHistory;
use crate::particles::{retain_by_mask, Particles};

/// The history of each list entry, and a byte per entry saying whether it is active.
#[derive(Clone, Debug, Default)]
pub struct PairHistories {
    /// History of each list entry (default when the pair is apart).
    pub state: Vec<ContactHistory>,
    /// Per entry, 1 while its history is active ([`ContactHistory::is_active`]): what the
    /// pair stage's distance filter reads to reset a history that came apart, one byte
    /// instead of the history's cache line.
    pub active: Vec<u8>,
}

/// A lasting contact between two particles: row i (the higher index, or the id of the
/// particle whose row holds it), partner j, and its history seen from i.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairEntry {
    /// The particle whose row holds the entry.
    pub i: u32,
    /// Its partner.
    pub j: u32,
    /// The history, seen from i.
    pub history: ContactHistory,
}

impl PairHistories {
    /// Sets the entries' histories (and their active bytes).
    fn set_state(&mut self, state: Vec<ContactHistory>) {
        self.active = state.iter().map(|h| h.is_active() as u8).collect();
        self.state = state;
    }

    /// Rebuilds `list` when it is stale for the particles (checked over the thread
    /// `ranges`) and carries the histories over to the new list, row by row (both lists
    /// in the current particle indices). A list without a skin gets 0.4 r_min.
    pub fn refresh(&mut self, list: &mut VerletList, p: &Particles, ranges: &[(usize, usize)], dt: f64) {
        if list.skin <= 0.0 && !p.is_empty() {
            let r_min = p.radius.iter().cloned().fold(f64::INFINITY, f64::min);
            list.skin = 0.4 * r_min;
        }
        if !list.stale(&p.position, ranges) {
            return;
        }
        let (old_start, old_partner) = (std::mem::take(&mut list.start), std::mem::take(&mut list.partner));
        let old_state = std::mem::take(&mut self.state);
        let first = ranges.first().map_or(0, |r| r.0);
        list.build(first, &p.position, &p.radius, &p.velocity, clumps(p), dt);
        let mut state = vec![ContactHistory::default(); list.len()];
        let old_rows = old_start.len().saturating_sub(1);
        for i in 0..old_rows.min(p.len()) {
            let (mut a, b) = (old_start[i] as usize, old_start[i + 1] as usize);
            // k indexes the new list's partners and states alike.
            #[allow(clippy::needless_range_loop)]
            for k in list.start[i] as usize..list.start[i + 1] as usize {
                let j = list.partner[k];
                while a < b && old_partner[a] < j {
                    a += 1;
                }
                if a < b && old_partner[a] == j {
                    state[k] = old_state[a];
                }
            }
        }
        self.set_state(state);
    }

    /// Takes particles `first..` (just inserted) into `list` without a rebuild where it
    /// can ([`VerletList::append`]: new rows at the end, with fresh histories; the others
    /// keep theirs in place) and returns true; else leaves the list to be rebuilt and
    /// returns false.
    pub fn extend(&mut self, list: &mut VerletList, first: usize, p: &Particles, dt: f64) -> bool {
        if !list.append(first, &p.position, &p.radius, &p.velocity, clumps(p), dt) {
            list.invalidate();
            return false;
        }
        self.state.resize(list.len(), ContactHistory::default());
        self.active.resize(list.len(), 0);
        true
    }

    /// Drops removed particles (`keep[i]` false, `new_index[old]` the new index of a kept
    /// one, n of them) from `list` and the histories without a rebuild where the list
    /// allows it ([`VerletList::retain`]), else renumbers the histories and leaves the list
    /// to be rebuilt.
    pub fn retain(&mut self, list: &mut VerletList, keep: &[bool], new_index: &[u32], n: usize) {
        match list.retain(keep, new_index) {
            Some(kept) => {
                retain_by_mask(&mut self.state, &kept);
                retain_by_mask(&mut self.active, &kept);
            }
            None => self.renumber(list, new_index, n),
        }
    }

    /// Re-expresses the histories after the particles were renumbered: `new_index[old]` is
    /// a particle's new index (`u32::MAX` when removed), n the new count. A pair whose
    /// order turns round has its history seen from the other side (spring and rolling
    /// moment negated; the twist angle is the same from both sides). The list is left stale.
    pub fn renumber(&mut self, list: &mut VerletList, new_index: &[u32], n: usize) {
        let entries = list
            .iter()
            .zip(&self.state)
            .filter(|(_, h)| h.is_active())
            .map(|((i, j), h)| PairEntry { i: new_index[i], j: new_index[j], history: *h })
            .collect();
        self.set_entries(list, n, entries);
    }

    /// Replaces the list and its histories by `entries` (particle indices, either order;
    /// entries naming `u32::MAX` or a particle beyond n are dropped) and leaves the list
    /// stale.
    pub fn set_entries(&mut self, list: &mut VerletList, n: usize, mut entries: Vec<PairEntry>) {
        entries.retain(|e| e.i != u32::MAX && e.j != u32::MAX && e.i != e.j && (e.i as usize) < n && (e.j as usize) < n);
        for e in &mut entries {
            if e.i < e.j {
                *e = PairEntry { i: e.j, j: e.i, history: e.history.seen_from_other_side() };
            }
        }
        entries.sort_unstable_by_key(|e| (e.i, e.j));
        entries.dedup_by_key(|e| (e.i, e.j));
        let start = row_starts(n, entries.iter().map(|e| e.i as usize));
        let partner = entries.iter().map(|e| e.j).collect();
        self.set_state(entries.into_iter().map(|e| e.history).collect());
        list.set_entries(start, partner);
    }

    /// The active histories with the particles named by `id`, in list order.
    pub fn entries_by_id(&self, list: &VerletList, id: &[u32]) -> Vec<PairEntry> {
        list.iter()
            .zip(&self.state)
            .filter(|(_, h)| h.is_active())
            .map(|((i, j), h)| PairEntry { i: id[i], j: id[j], history: *h })
            .collect()
    }
}

/// The particles' clump column when some are clump members (else empty: no filter).
fn clumps(p: &Particles) -> &[u32] {
    if p.has_clumps() {
        &p.clump
    } else {
        &[]
    }
}
