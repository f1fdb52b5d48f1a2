//! Per-particle candidate surfaces: the surfaces that each particle's sphere grown by its
//! skin may touch ([`crate::surfaces::SurfaceSet::candidates`]), rebuilt with the Verlet
//! list (a particle moves less than half its skin until the next rebuild) and carried
//! through the list's appends and removals.

use super::SURFACE_CHUNK;
use crate::particles::Particles;
use crate::surfaces::{MeshScratch, SurfaceSet};

/// The candidate lists (CSR), valid for the Verlet list version `build`.
#[derive(Clone, Debug)]
pub struct SurfaceCandidates {
    /// Row starts, one per particle and the total.
    start: Vec<u32>,
    /// The surfaces of each row.
    list: Vec<u16>,
    /// The list version the candidates were found for.
    build: u64,
}

impl Default for SurfaceCandidates {
    fn default() -> Self {
        SurfaceCandidates { start: Vec::new(), list: Vec::new(), build: u64::MAX }
    }
}

impl SurfaceCandidates {
    /// Finds every particle's candidates again unless they are those of list `version`;
    /// `half_skin` per particle (m).
    pub fn refresh(&mut self, version: u64, half_skin: &[f64], surfaces: &SurfaceSet, p: &Particles) {
        if p.len() < 2 || self.build == version {
            return;
        }
        use rayon::prelude::*;
        // In parallel over fixed chunks of particles, joined in order.
        let parts: Vec<(Vec<u16>, Vec<u32>)> =
            (p.position.par_chunks(SURFACE_CHUNK).zip(p.radius.par_chunks(SURFACE_CHUNK)).zip(half_skin.par_chunks(SURFACE_CHUNK)))
                .map(|((x, r), h)| {
                    let (mut scratch, mut found, mut ends) =
                        ((MeshScratch::default(), Vec::new()), Vec::new(), Vec::with_capacity(x.len()));
                    for ((&c, &r), &h) in x.iter().zip(r).zip(h) {
                        surfaces.candidates(c, r + 2.0 * h, &mut scratch, &mut found);
                        ends.push(found.len() as u32);
                    }
                    (found, ends)
                })
                .collect();
        self.start.clear();
        self.list.clear();
        self.start.push(0);
        for (found, ends) in parts {
            let base = self.list.len() as u32;
            self.list.extend(found);
            self.start.extend(ends.into_iter().map(|e| base + e));
        }
        self.build = version;
    }

    /// Appends the candidates of particles `first..` (just taken into the list, now at
    /// `version`) when the others' are those of the list before.
    pub fn append(&mut self, version: u64, first: usize, half_skin: &[f64], surfaces: &SurfaceSet, p: &Particles) {
        if !self.one_change_behind(version, first) {
            return;
        }
        let mut scratch = (MeshScratch::default(), Vec::new());
        for ((&x, &r), &h) in p.position.iter().zip(&p.radius).zip(half_skin).skip(first) {
            surfaces.candidates(x, r + 2.0 * h, &mut scratch, &mut self.list);
            self.start.push(self.list.len() as u32);
        }
        self.build = version;
    }

    /// Drops the candidate lists of removed particles (`keep[i]` false), when the others'
    /// are those of the list before its change to `version`.
    pub fn retain(&mut self, version: u64, keep: &[bool]) {
        if !self.one_change_behind(version, keep.len()) {
            return;
        }
        let (old_start, old) = (std::mem::take(&mut self.start), std::mem::take(&mut self.list));
        self.start.push(0);
        for (i, _) in keep.iter().enumerate().filter(|k| *k.1) {
            self.list.extend_from_slice(&old[old_start[i] as usize..old_start[i + 1] as usize]);
            self.start.push(self.list.len() as u32);
        }
        self.build = version;
    }

    /// True when the lists, for `n` particles, are those of the list before its last
    /// change (to `version`: what an append or a retain may carry forward).
    fn one_change_behind(&self, version: u64, n: usize) -> bool {
        version.checked_sub(1) == Some(self.build) && self.start.len() == n + 1
    }

    /// True when the lists hold n particles of list `version`.
    #[inline]
    pub fn valid(&self, version: u64, n: usize) -> bool {
        self.build == version && self.start.len() == n + 1
    }

    /// True when particle i (of n, list `version`) has no candidate surface in valid lists.
    #[inline]
    pub fn surely_clear(&self, version: u64, n: usize, i: usize) -> bool {
        self.valid(version, n) && self.start[i] == self.start[i + 1]
    }

    /// Particle i's candidates (the lists valid).
    #[inline]
    pub fn of(&self, i: usize) -> &[u16] {
        &self.list[self.start[i] as usize..self.start[i + 1] as usize]
    }
}
