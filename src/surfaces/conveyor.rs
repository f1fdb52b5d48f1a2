//! A conveyor belt as one working surface: the carrying strand troughed on three- or
//! five-roll idler sets, and with pulleys the whole belt loop (the trough flattening to the
//! head and tail pulleys it wraps, and the return strand), its material moving at the belt's
//! speed along the loop. Rigid: the belt does not sag between idlers.

use crate::math::DVec3;
use std::f64::consts::PI;

/// A conveyor's shape in its own frame: the carrying strand runs along +x over `length`
/// between the pulley centres, centred on the origin, its centre panel at z = 0; with a
/// `pulley_radius` the pulleys' axes lie along y at x = ±length/2, z = −radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conveyor {
    /// Belt width along the troughed profile, m.
    pub width: f64,
    /// Length of the carrying strand (pulley centre to pulley centre), m.
    pub length: f64,
    /// Trough angle of the wing rolls, rad.
    pub trough: f64,
    /// Rolls per idler set: 1, 3 or 5.
    pub rolls: u32,
    /// Pulley radius, m (0: an open carrying strand, no pulleys).
    pub pulley_radius: f64,
}

/// Where on the loop a point lies: what the loop coordinate's pieces are.
enum Piece {
    /// The carrying strand at x, m.
    Carrying(f64),
    /// Around the head pulley, the angle from the top, rad.
    Head(f64),
    /// The return strand at x, m.
    Return(f64),
    /// Around the tail pulley, the angle from the bottom, rad.
    Tail(f64),
}

impl Conveyor {
    /// How far from each pulley the trough flattens to meet it, m: one belt width (CEMA's
    /// transition distances for 20–45° troughs are about 0.5–1.6 widths), at most half the
    /// strand; 0 without pulleys.
    pub fn transition(&self) -> f64 {
        if self.pulley_radius > 0.0 {
            self.width.min(0.5 * self.length)
        } else {
            0.0
        }
    }

    /// The loop's length, m: the strand alone without pulleys, else 2 L + 2π R.
    pub fn loop_length(&self) -> f64 {
        if self.pulley_radius > 0.0 {
            2.0 * self.length + 2.0 * PI * self.pulley_radius
        } else {
            self.length
        }
    }

    /// The trough angle at station x of the carrying strand, rad: full between the
    /// transitions, falling linearly to 0 at the pulley centres.
    fn trough_at(&self, x: f64) -> f64 {
        let tr = self.transition();
        if tr <= 0.0 {
            return self.trough;
        }
        let from_end = 0.5 * self.length - x.abs();
        self.trough * (from_end / tr).clamp(0.0, 1.0)
    }

    /// The cross-section's points (y, z) from −y to +y for wings at `angle` rad; always
    /// 2 + 2·wings points, so that every section of the loop has as many.
    fn profile(&self, angle: f64) -> Vec<(f64, f64)> {
        let panel = self.width / self.rolls.max(1) as f64;
        let angles: &[f64] = match self.rolls {
            5 => &[0.5, 1.0],
            3 => &[1.0],
            _ => &[],
        };
        let mut side = vec![(0.5 * panel, 0.0)];
        for a in angles {
            let (y, z) = *side.last().expect("a point");
            side.push((y + panel * (a * angle).cos(), z + panel * (a * angle).sin()));
        }
        let mut p: Vec<(f64, f64)> = side.iter().rev().map(|&(y, z)| (-y, z)).collect();
        p.extend(side);
        p
    }

    /// The piece of the loop at loop coordinate `s` (m from the tail end of the carrying
    /// strand, in the direction of travel; taken modulo the loop's length).
    fn piece(&self, s: f64) -> Piece {
        let (l, r) = (self.length, self.pulley_radius);
        if r <= 0.0 {
            return Piece::Carrying(s.clamp(0.0, l) - 0.5 * l);
        }
        let s = s.rem_euclid(self.loop_length());
        let arc = PI * r;
        if s < l {
            Piece::Carrying(s - 0.5 * l)
        } else if s < l + arc {
            Piece::Head((s - l) / r)
        } else if s < 2.0 * l + arc {
            Piece::Return(0.5 * l - (s - l - arc))
        } else {
            Piece::Tail((s - 2.0 * l - arc) / r)
        }
    }

    /// The belt's cross-section at loop coordinate `s`, lifted `lift` m off the belt's outer
    /// face (0: on it), from −y to +y, m.
    pub fn section(&self, s: f64, lift: f64) -> Vec<DVec3> {
        let (hl, r) = (0.5 * self.length, self.pulley_radius);
        // The flat profile's y values (for the pulleys and the return strand).
        let flat = self.profile(0.0);
        match self.piece(s) {
            Piece::Carrying(x) => {
                let angle = self.trough_at(x);
                let p = self.profile(angle);
                // Each point lifted along its panel's outward normal, the mean at a joint.
                let n = p.len();
                (0..n)
                    .map(|k| {
                        let normal = |a: usize, b: usize| {
                            let (dy, dz) = (p[b].0 - p[a].0, p[b].1 - p[a].1);
                            let len = dy.hypot(dz).max(1e-300);
                            (-dz / len, dy / len)
                        };
                        let (ny, nz) = match (k.checked_sub(1), (k + 1 < n).then_some(k + 1)) {
                            (Some(a), Some(b)) => {
                                let (n0, n1) = (normal(a, k), normal(k, b));
                                (0.5 * (n0.0 + n1.0), 0.5 * (n0.1 + n1.1))
                            }
                            (Some(a), None) => normal(a, k),
                            (None, Some(b)) => normal(k, b),
                            (None, None) => (0.0, 1.0),
                        };
                        DVec3::new(x, p[k].0 + lift * ny, p[k].1 + lift * nz)
                    })
                    .collect()
            }
            Piece::Head(th) => {
                let (sx, cz) = (th.sin(), th.cos());
                flat.iter().map(|&(y, _)| DVec3::new(hl + (r + lift) * sx, y, -r + (r + lift) * cz)).collect()
            }
            Piece::Return(x) => flat.iter().map(|&(y, _)| DVec3::new(x, y, -2.0 * r - lift)).collect(),
            Piece::Tail(th) => {
                let (sx, cz) = (th.sin(), th.cos());
                flat.iter().map(|&(y, _)| DVec3::new(-hl - (r + lift) * sx, y, -r - (r + lift) * cz)).collect()
            }
        }
    }

    /// The loop coordinates of the mesh's sections: the strand in steps of about a quarter
    /// width (an eighth of the transition in the transitions, so that the warped belt is
    /// followed), the pulleys in 24 steps each (chord sag R (1 − cos 3.75°) = 0.2 % of R).
    fn stations(&self) -> Vec<f64> {
        let (l, r, tr) = (self.length, self.pulley_radius, self.transition());
        let mut s = Vec::new();
        let run = |s: &mut Vec<f64>, from: f64, to: f64, step: f64| {
            let n = (((to - from) / step).ceil() as usize).max(1);
            s.extend((0..n).map(|k| from + (to - from) * k as f64 / n as f64));
        };
        let step = 0.25 * self.width;
        if tr > 0.0 {
            run(&mut s, 0.0, tr, tr / 8.0);
            run(&mut s, tr, l - tr, step);
            run(&mut s, l - tr, l, tr / 8.0);
        } else {
            run(&mut s, 0.0, l, step);
        }
        if r <= 0.0 {
            s.push(l);
            return s;
        }
        let arc = PI * r;
        run(&mut s, l, l + arc, arc / 24.0);
        run(&mut s, l + arc, 2.0 * l + arc, step);
        run(&mut s, 2.0 * l + arc, 2.0 * l + 2.0 * arc, arc / 24.0);
        s
    }

    /// The belt as a triangle mesh in its own frame (vertices m, triangles): its sections a
    /// quarter width apart along the strand, an eighth of the transition apart in the
    /// transitions and 24 round each pulley, joined, closed round the loop with pulleys.
    pub fn mesh(&self) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let stations = self.stations();
        let mut v = Vec::new();
        for &s in &stations {
            v.extend(self.section(s, 0.0));
        }
        let m = (v.len() / stations.len().max(1)) as u32;
        let sections = stations.len() as u32;
        let joins = if self.pulley_radius > 0.0 { sections } else { sections - 1 };
        let mut t = Vec::new();
        for i in 0..joins {
            let next = (i + 1) % sections;
            for j in 0..m - 1 {
                let (a, b, c, d) = (i * m + j, i * m + j + 1, next * m + j + 1, next * m + j);
                t.push([a, b, c]);
                t.push([a, c, d]);
            }
        }
        (v, t)
    }

    /// Velocity of the belt's material at local point `q` for belt speed `speed` (m/s, along
    /// +x on the carrying strand): `speed` x̂ on the carrying strand, −`speed` x̂ on the
    /// return strand (below the pulley axes), and the pulleys' rigid rotation Ω ŷ × (q − c),
    /// Ω = speed / R, beyond their centres.
    pub fn velocity(&self, q: DVec3, speed: f64) -> DVec3 {
        let (hl, r) = (0.5 * self.length, self.pulley_radius);
        if r <= 0.0 {
            return DVec3::new(speed, 0.0, 0.0);
        }
        let around = |cx: f64| {
            let (dx, dz) = (q.x - cx, q.z + r);
            DVec3::new(dz, 0.0, -dx) * (speed / r)
        };
        if q.x > hl {
            around(hl)
        } else if q.x < -hl {
            around(-hl)
        } else if q.z < -r {
            DVec3::new(-speed, 0.0, 0.0)
        } else {
            DVec3::new(speed, 0.0, 0.0)
        }
    }

    /// Angular velocity of the belt's material at local point `q`, rad/s: the pulley's
    /// (speed / R) ŷ where the belt wraps one, else 0.
    pub fn spin(&self, q: DVec3, speed: f64) -> DVec3 {
        let (hl, r) = (0.5 * self.length, self.pulley_radius);
        if r > 0.0 && q.x.abs() > hl {
            DVec3::new(0.0, speed / r, 0.0)
        } else {
            DVec3::ZERO
        }
    }

    /// Half the belt's width seen from above, m: the troughed profile's half span.
    pub fn half_span(&self) -> f64 {
        self.profile(self.trough).last().map_or(0.0, |p| p.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn belt() -> Conveyor {
        Conveyor { width: 0.9, length: 4.0, trough: 35f64.to_radians(), rolls: 3, pulley_radius: 0.25 }
    }

    #[test]
    fn the_loop_closes_and_its_sections_lie_on_it() {
        let c = belt();
        assert!((c.loop_length() - (8.0 + 2.0 * PI * 0.25)).abs() < 1e-12);
        // The section at the loop's end is the one at its start.
        let (a, b) = (c.section(0.0, 0.0), c.section(c.loop_length() - 1e-12, 0.0));
        for (p, q) in a.iter().zip(&b) {
            assert!((*p - *q).length() < 1e-9, "{p} vs {q}");
        }
        // Mid-strand: the wings at the trough angle, a third of the width each.
        let mid = c.section(2.0, 0.0);
        assert_eq!(mid.len(), 4);
        let wing = mid[3] - mid[2];
        assert!((wing.length() - 0.3).abs() < 1e-12 && (wing.z.atan2(wing.y) - c.trough).abs() < 1e-12);
        // At the head pulley's top and the return strand, flat.
        assert!(c.section(4.0, 0.0).iter().all(|p| p.z.abs() < 1e-12));
        assert!(c.section(4.0 + PI * 0.25 + 2.0, 0.0).iter().all(|p| (p.z + 0.5).abs() < 1e-12));
        let (v, t) = c.mesh();
        assert!(t.iter().flatten().all(|&i| (i as usize) < v.len()));
    }

    #[test]
    fn the_material_moves_at_belt_speed_along_the_loop() {
        let c = belt();
        let v = 3.0;
        // Everywhere on the loop the material's speed is the belt's, along the loop.
        for k in 0..400 {
            let s = c.loop_length() * (k as f64 + 0.5) / 400.0;
            let (p, ahead) = (c.section(s, 0.0)[1], c.section(s + 1e-6, 0.0)[1]);
            let u = c.velocity(p, v);
            let along = (ahead - p).normalize();
            assert!((u.length() - v).abs() < 1e-9 && (u.normalize() - along).length() < 1e-4, "s {s}: {u} vs {along}");
        }
        assert_eq!(c.spin(DVec3::new(2.1, 0.0, -0.1), v), DVec3::new(0.0, 12.0, 0.0));
        assert_eq!(c.spin(DVec3::new(1.0, 0.0, 0.0), v), DVec3::ZERO);
    }
}
