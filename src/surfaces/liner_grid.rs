//! The liner grid of a box or a cylinder: its faces cut into cells of about a sixteenth of
//! its largest dimension, two triangles each, so that walls, skirts and drums get liner
//! maps like meshes; and the triangle a contact point falls in. Local frame, m.

use crate::math::DVec3;
use std::f64::consts::TAU;

/// Cells along the largest dimension: a 1.6 m wall gets 0.1 m cells, a liner plate's size.
const CELLS: f64 = 16.0;

/// Segments round a cylinder.
const AROUND: usize = 48;

/// A box's grid: cells per axis, each face (axis a, side ±) cut into the other two axes'
/// cells, faces in the order −x, +x, −y, +y, −z, +z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxGrid {
    half: DVec3,
    cells: [usize; 3],
}

impl BoxGrid {
    /// The grid of a box of `half` extents, m.
    pub fn new(half: DVec3) -> Self {
        let h = 2.0 * half.max_element() / CELLS;
        let n = |l: f64| ((2.0 * l / h).round() as usize).max(1);
        BoxGrid { half, cells: [n(half.x), n(half.y), n(half.z)] }
    }

    /// The two axes across face axis `a`.
    fn across(a: usize) -> (usize, usize) {
        ((a + 1) % 3, (a + 2) % 3)
    }

    /// The first triangle of face (axis `a`, side `s` 0: −, 1: +).
    fn face_start(&self, a: usize, s: usize) -> u32 {
        let face = |a: usize| {
            let (b, c) = Self::across(a);
            2 * self.cells[b] * self.cells[c]
        };
        ((0..a).map(|k| 2 * face(k)).sum::<usize>() + s * face(a)) as u32
    }

    /// How many triangles the grid has.
    pub fn triangles(&self) -> usize {
        self.face_start(3, 0) as usize
    }

    /// The triangle that local point `p` (on the box's surface, or near it) falls in.
    pub fn triangle(&self, p: DVec3) -> u32 {
        let h = self.half.to_array();
        let q = p.to_array();
        // The face: the axis along which p lies farthest out, relative to the extent.
        let a = (0..3).max_by(|&i, &j| (q[i].abs() / h[i]).total_cmp(&(q[j].abs() / h[j]))).unwrap_or(2);
        let s = (q[a] > 0.0) as usize;
        let (b, c) = Self::across(a);
        let cell = |k: usize| {
            let u = ((q[k] + h[k]) / (2.0 * h[k]) * self.cells[k] as f64).clamp(0.0, self.cells[k] as f64 - 1e-9);
            (u.floor() as usize, u.fract())
        };
        let ((ib, fb), (ic, fc)) = (cell(b), cell(c));
        self.face_start(a, s) + 2 * (ib * self.cells[c] + ic) as u32 + (fb < fc) as u32
    }

    /// The grid as triangles (vertices, triangles), in the order [`Self::triangle`] numbers.
    pub fn mesh(&self) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let h = self.half.to_array();
        let (mut v, mut t) = (Vec::new(), Vec::new());
        for a in 0..3 {
            let (b, c) = Self::across(a);
            for s in 0..2 {
                let first = v.len() as u32;
                let (nb, nc) = (self.cells[b], self.cells[c]);
                for ib in 0..=nb {
                    for ic in 0..=nc {
                        let mut p = [0.0; 3];
                        p[a] = if s == 0 { -h[a] } else { h[a] };
                        p[b] = -h[b] + 2.0 * h[b] * ib as f64 / nb as f64;
                        p[c] = -h[c] + 2.0 * h[c] * ic as f64 / nc as f64;
                        v.push(DVec3::from_array(p));
                    }
                }
                let at = |ib: usize, ic: usize| first + (ib * (nc + 1) + ic) as u32;
                for ib in 0..nb {
                    for ic in 0..nc {
                        let (p00, p10, p11, p01) = (at(ib, ic), at(ib + 1, ic), at(ib + 1, ic + 1), at(ib, ic + 1));
                        // Split along the cell's diagonal: the first holds fb ≥ fc.
                        t.push([p00, p10, p11]);
                        t.push([p00, p11, p01]);
                    }
                }
            }
        }
        (v, t)
    }
}

/// A cylinder's grid (axis local z from 0 to `height`): the side in 48 segments by
/// rows of about a sixteenth of the largest dimension, then, for a solid one, each end cap
/// as a fan of 48 triangles (bottom, then top).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderGrid {
    radius: f64,
    height: f64,
    rows: usize,
    caps: bool,
}

impl CylinderGrid {
    /// The grid of a cylinder; `caps`: a solid one with end caps (not a container).
    pub fn new(radius: f64, height: f64, caps: bool) -> Self {
        let h = (2.0 * radius).max(height) / CELLS;
        CylinderGrid { radius, height, rows: ((height / h).round() as usize).max(1), caps }
    }

    /// How many triangles the grid has.
    pub fn triangles(&self) -> usize {
        2 * AROUND * (self.rows + self.caps as usize)
    }

    /// The triangle that local point `p` (on the surface, or near it) falls in.
    pub fn triangle(&self, p: DVec3) -> u32 {
        let rho = p.x.hypot(p.y);
        let u = (p.y.atan2(p.x).rem_euclid(TAU) / TAU * AROUND as f64).clamp(0.0, AROUND as f64 - 1e-9);
        let (k, fk) = (u.floor() as usize, u.fract());
        let side = 2 * AROUND * self.rows;
        if self.caps {
            let (ds, db, dt) = ((rho - self.radius).abs(), p.z.abs(), (p.z - self.height).abs());
            if db < ds && db <= dt {
                return (side + k) as u32;
            }
            if dt < ds {
                return (side + AROUND + k) as u32;
            }
        }
        let z = (p.z / self.height * self.rows as f64).clamp(0.0, self.rows as f64 - 1e-9);
        let (j, fz) = (z.floor() as usize, z.fract());
        (2 * (j * AROUND + k) + (fk < fz) as usize) as u32
    }

    /// The grid as triangles (vertices, triangles), in the order [`Self::triangle`] numbers.
    pub fn mesh(&self) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let ring = |z: f64| {
            (0..AROUND).map(move |k| {
                let th = TAU * k as f64 / AROUND as f64;
                DVec3::new(self.radius * th.cos(), self.radius * th.sin(), z)
            })
        };
        let mut v: Vec<DVec3> = (0..=self.rows).flat_map(|j| ring(self.height * j as f64 / self.rows as f64)).collect();
        let at = |j: usize, k: usize| (j * AROUND + k % AROUND) as u32;
        let mut t = Vec::new();
        for j in 0..self.rows {
            for k in 0..AROUND {
                let (p00, p10, p11, p01) = (at(j, k), at(j, k + 1), at(j + 1, k + 1), at(j + 1, k));
                t.push([p00, p10, p11]);
                t.push([p00, p11, p01]);
            }
        }
        if self.caps {
            for (j, z) in [(0, 0.0), (self.rows, self.height)] {
                let centre = v.len() as u32;
                v.push(DVec3::new(0.0, 0.0, z));
                t.extend((0..AROUND).map(|k| [centre, at(j, k), at(j, k + 1)]));
            }
        }
        (v, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle's centroid maps back to that triangle.
    fn round_trip(mesh: (Vec<DVec3>, Vec<[u32; 3]>), triangle: impl Fn(DVec3) -> u32) {
        let (v, t) = mesh;
        for (k, tri) in t.iter().enumerate() {
            let c = (v[tri[0] as usize] + v[tri[1] as usize] + v[tri[2] as usize]) / 3.0;
            assert_eq!(triangle(c), k as u32, "triangle {k} at {c}");
        }
    }

    #[test]
    fn a_box_grid_numbers_its_triangles_as_it_draws_them() {
        let g = BoxGrid::new(DVec3::new(0.5, 0.8, 0.01));
        assert_eq!(g.cells, [10, 16, 1]);
        round_trip(g.mesh(), |p| g.triangle(p));
        let (v, t) = g.mesh();
        assert_eq!(t.len(), g.triangles());
        let area: f64 =
            t.iter().map(|t| 0.5 * (v[t[1] as usize] - v[t[0] as usize]).cross(v[t[2] as usize] - v[t[0] as usize]).length()).sum();
        assert!((area - 2.0 * (1.0 * 1.6 + 1.0 * 0.02 + 1.6 * 0.02)).abs() < 1e-12, "{area}");
    }

    #[test]
    fn a_cylinder_grid_numbers_its_triangles_as_it_draws_them() {
        for caps in [true, false] {
            let g = CylinderGrid::new(0.3, 0.7, caps);
            assert_eq!(g.mesh().1.len(), g.triangles());
            round_trip(g.mesh(), |p| g.triangle(p));
        }
    }
}
