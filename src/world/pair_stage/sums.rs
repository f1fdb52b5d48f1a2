//! The per-particle sums of the pair stage, in one fixed order for any number of threads
//! and whatever the rebuild schedule (`docs/architecture.md`, "the sum order").
//!
//! Particle q's force is 0 + (m_q g + the entries of q's own row, partners ascending) − (the
//! entries naming q as partner, rows ascending), taken left to right (torques alike, from
//! 0). The list names lower partners, so the rows, visited in order, find each partner's
//! row finished: a row's own sum is added (to the zeroed force) as soon as the row is done,
//! and every partner term is subtracted as it comes. With several thread ranges, a range's
//! cross entries (partner below the range) are evaluated first and published; its pass
//! takes each row's cross entries at the row's start, and at its end it subtracts the
//! higher ranges' cross entries naming its particles (ranges ascending, each in row order).

use crate::math::DVec3;

/// What a range's pass writes for its particles: force (N), torque (N·m) and contact load
/// (−, [`crate::particles::Particles::contact_load`]).
pub struct Sums<'a> {
    /// Forces, N.
    pub force: &'a mut [DVec3],
    /// Torques, N·m.
    pub torque: &'a mut [DVec3],
    /// Contact loads, −.
    pub load: &'a mut [f64],
}

/// A touching entry whose partner lies beyond its thread's range: row i, partner j, the
/// force on i and the torques on i and j.
#[derive(Clone, Copy, Debug)]
pub struct Cross {
    /// The row.
    pub i: u32,
    /// The partner.
    pub j: u32,
    /// The force on i (N), the torques on i and on j (N·m).
    pub c: [DVec3; 3],
    /// The contact's load on i and on j, −.
    pub l: [f64; 2],
}

/// Where the evaluated contacts go, in row order, entries ascending.
pub trait ContactSink {
    /// Entry k of row i, partner j, exerts the force on i and the torques on i and j, and
    /// adds `l` to the contact loads of i and j (`None`: the law reads no loads).
    fn add(&mut self, i: usize, k: usize, j: usize, c: [DVec3; 3], l: Option<[f64; 2]>);
}

/// Rows `lo..` of a range: a row's own sum (from m g and 0; with `CROSS`, its cross
/// entries, in `cross` in row order, taken first) is added to its (zeroed) force and torque
/// when the row is finished, and each partner term (partners are lower rows, finished
/// first) is subtracted as it comes.
pub struct RowSums<'a, const CROSS: bool> {
    force: &'a mut [DVec3],
    torque: &'a mut [DVec3],
    load: &'a mut [f64],
    lo: usize,
    m: &'a [f64],
    g: DVec3,
    row: usize,
    f: DVec3,
    t: DVec3,
    l: f64,
    cross: &'a [Cross],
}

impl<'a, const CROSS: bool> RowSums<'a, CROSS> {
    /// For a range lo.. that holds at least one row.
    pub fn new(lo: usize, Sums { force, torque, load }: Sums<'a>, m: &'a [f64], g: DVec3, cross: &'a [Cross]) -> Self {
        let mut sums = RowSums { force, torque, load, lo, m, g, row: lo, f: g * m[lo], t: DVec3::ZERO, l: 0.0, cross };
        sums.take_cross();
        sums
    }

    /// Adds the cross entries of the current row.
    #[inline(always)]
    fn take_cross(&mut self) {
        while let Some((c, rest)) = if CROSS { self.cross.split_first() } else { None } {
            if c.i as usize != self.row {
                break;
            }
            self.f += c.c[0];
            self.t += c.c[1];
            self.l += c.l[0];
            self.cross = rest;
        }
    }

    /// Finishes the rows before `i`.
    #[inline(always)]
    fn finish_to(&mut self, i: usize) {
        while self.row < i {
            self.force[self.row - self.lo] += self.f;
            self.torque[self.row - self.lo] += self.t;
            self.load[self.row - self.lo] += self.l;
            self.row += 1;
            self.f = self.g * self.m[self.row];
            self.t = DVec3::ZERO;
            self.l = 0.0;
            self.take_cross();
        }
    }

    /// Finishes the remaining rows.
    pub fn finish(mut self) {
        self.finish_to(self.lo + self.force.len() - 1);
        self.force[self.row - self.lo] += self.f;
        self.torque[self.row - self.lo] += self.t;
        self.load[self.row - self.lo] += self.l;
    }
}

impl<const CROSS: bool> ContactSink for RowSums<'_, CROSS> {
    #[inline(always)]
    fn add(&mut self, i: usize, _: usize, j: usize, [f, t_i, t_j]: [DVec3; 3], l: Option<[f64; 2]>) {
        self.finish_to(i);
        self.f += f;
        self.t += t_i;
        self.force[j - self.lo] -= f;
        self.torque[j - self.lo] += t_j;
        if let Some([l_i, l_j]) = l {
            self.l += l_i;
            self.load[j - self.lo] += l_j;
        }
    }
}

impl ContactSink for Vec<Cross> {
    #[inline(always)]
    fn add(&mut self, i: usize, _: usize, j: usize, c: [DVec3; 3], l: Option<[f64; 2]>) {
        self.push(Cross { i: i as u32, j: j as u32, c, l: l.unwrap_or_default() });
    }
}
