//! Which particles lie within reach of another rank's: boxes around runs of that rank's
//! rows, and a tree over them. A rank's block of the bisection order is a few compact
//! boxes, not one (its cuts fall inside the tree's nodes), so the box around the whole
//! block can hold most of its neighbour; the boxes of runs of [`RUN`] rows follow its shape.

use crate::math::DVec3;

/// Rows per run: one box per run of this many rows.
pub const RUN: usize = 64;

/// An axis-aligned box, m (an empty one has lo above hi).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The least corner.
    pub lo: DVec3,
    /// The greatest corner.
    pub hi: DVec3,
}

impl Aabb {
    /// The box around `x` (empty when x is).
    pub fn around(x: &[DVec3]) -> Aabb {
        x.iter().fold(Aabb { lo: DVec3::INFINITY, hi: DVec3::NEG_INFINITY }, |b, p| Aabb { lo: b.lo.min(*p), hi: b.hi.max(*p) })
    }

    /// The box around both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb { lo: self.lo.min(o.lo), hi: self.hi.max(o.hi) }
    }

    /// The squared distance to the nearest point of `o` (0 when they meet), m².
    pub fn gap2(self, o: Aabb) -> f64 {
        (self.lo - o.hi).max(o.lo - self.hi).max(DVec3::ZERO).length_squared()
    }

    /// The box as six doubles: lo, then hi.
    pub fn to_array(self) -> [f64; 6] {
        let (l, h) = (self.lo, self.hi);
        [l.x, l.y, l.z, h.x, h.y, h.z]
    }

    /// The box of six doubles (lo, then hi).
    pub fn from_slice(b: &[f64]) -> Aabb {
        Aabb { lo: DVec3::new(b[0], b[1], b[2]), hi: DVec3::new(b[3], b[4], b[5]) }
    }
}

/// The boxes (min x, y, z, max x, y, z; m) around each run of [`RUN`] of `x`, in order.
pub fn run_boxes(x: &[DVec3]) -> Vec<f64> {
    x.chunks(RUN).flat_map(|run| Aabb::around(run).to_array()).collect()
}

/// A binary tree over run boxes, to ask whether a point lies within reach of any of them.
pub struct Near {
    /// Boxes by level: the runs' first, then each level's pairs merged, up to one.
    levels: Vec<Vec<Aabb>>,
    /// The reach squared, m².
    reach2: f64,
}

impl Near {
    /// The tree over `boxes` ([`run_boxes`]' layout) for points within `reach` (m).
    pub fn new(boxes: &[f64], reach: f64) -> Self {
        let mut levels = vec![boxes.chunks_exact(6).map(Aabb::from_slice).collect::<Vec<_>>()];
        while levels.last().is_some_and(|l| l.len() > 1) {
            let up = levels.last().expect("a level").chunks(2).map(|p| p.iter().fold(p[0], |a, &b| a.union(b))).collect();
            levels.push(up);
        }
        Near { levels, reach2: reach * reach }
    }

    /// True when `x` lies within reach of some run's box.
    pub fn holds(&self, x: DVec3) -> bool {
        let point = Aabb { lo: x, hi: x };
        let close = |b: Aabb| b.gap2(point) <= self.reach2;
        let Some(top) = self.levels.len().checked_sub(1) else { return false };
        let mut stack = vec![(top, 0usize)];
        while let Some((level, i)) = stack.pop() {
            let Some(&b) = self.levels[level].get(i) else { continue };
            if !close(b) {
                continue;
            }
            if level == 0 {
                return true;
            }
            stack.extend([(level - 1, 2 * i), (level - 1, 2 * i + 1)]);
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on an L-shaped set: one box around all of it would hold the empty corner;
    /// the runs' boxes do not. A point by the set is near, one in the corner beyond reach
    /// is not, and every point of the set is near itself; an empty set holds nothing.
    #[test]
    fn the_run_boxes_follow_an_l_shape() {
        let mut x = Vec::new();
        for k in 0..640 {
            let t = (k % 64) as f64 / 64.0;
            // Runs along the L's two arms: x from 0 to 1 at y ≈ 0, y from 0 to 1 at x ≈ 0.
            x.push(if k < 320 { DVec3::new(t, 0.01 * (k / 64) as f64, 0.0) } else { DVec3::new(0.01 * (k / 64) as f64, t, 0.0) });
        }
        let near = Near::new(&run_boxes(&x), 0.1);
        assert!(near.holds(DVec3::new(0.5, 0.12, 0.0)));
        assert!(!near.holds(DVec3::new(0.8, 0.8, 0.0)), "the corner is not near the L");
        assert!(x.iter().all(|&p| near.holds(p)));
        assert!(!Near::new(&[], 1.0).holds(DVec3::ZERO));
    }
}
