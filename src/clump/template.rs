//! A clump template: rigid overlapping spheres, and the mass properties of their *union*
//! (overlaps counted once) — volume, centre of mass, inertia tensor — with the spheres
//! moved into the principal frame (centre at the origin, inertia diagonal).
//!
//! The union is integrated column by column: on an n × n grid of (x, y) columns over the
//! template's footprint, each sphere cuts a column in a z-interval, the intervals are
//! merged, and ∫dz, ∫z dz, ∫z² dz over them are exact; only the (x, y) midpoint rule is
//! approximate. 512 × 512 columns give a sphere within 2e-6 and the union of two
//! overlapping spheres within 6e-6 of the lens formulae's volume and axial moment (tests,
//! which allow 5e-5), far inside the 0.5 % the issue asks for.

use crate::math::DVec3;

/// The most spheres a template may have (its mass properties take about 0.3 s at this).
pub const MAX_SPHERES: usize = 1000;

/// Columns per side of the integration grid.
const COLUMNS: usize = 512;

/// The fewest grid columns across a member's radius for [`Template::resolved`] (a sphere
/// of 8 columns' radius: its volume within about 0.3 % by the midpoint rule).
const MIN_COLUMNS: f64 = 8.0;

/// One member sphere: centre (m, in the template's frame) and radius (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Member {
    /// Centre, m.
    pub centre: DVec3,
    /// Radius, m.
    pub radius: f64,
}

/// Volume, first and second moments of a solid of unit density, in the frame it was
/// integrated in.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Moments {
    /// ∫ dV, m³.
    volume: f64,
    /// ∫ r dV, m⁴.
    first: DVec3,
    /// ∫ (x², y², z²) dV, m⁵.
    squares: DVec3,
    /// ∫ (xy, xz, yz) dV, m⁵.
    products: DVec3,
}

/// The union's moments by column integration (module doc).
fn moments(members: &[Member]) -> Moments {
    let lo = members.iter().fold(DVec3::splat(f64::INFINITY), |a, m| a.min(m.centre - DVec3::splat(m.radius)));
    let hi = members.iter().fold(DVec3::splat(f64::NEG_INFINITY), |a, m| a.max(m.centre + DVec3::splat(m.radius)));
    let (hx, hy) = ((hi.x - lo.x) / COLUMNS as f64, (hi.y - lo.y) / COLUMNS as f64);
    let mut m = Moments::default();
    let mut spans: Vec<(f64, f64)> = Vec::with_capacity(members.len());
    for i in 0..COLUMNS {
        let x = lo.x + (i as f64 + 0.5) * hx;
        for j in 0..COLUMNS {
            let y = lo.y + (j as f64 + 0.5) * hy;
            spans.clear();
            for s in members {
                let rho2 = (x - s.centre.x).powi(2) + (y - s.centre.y).powi(2);
                if rho2 < s.radius * s.radius {
                    let half = (s.radius * s.radius - rho2).sqrt();
                    spans.push((s.centre.z - half, s.centre.z + half));
                }
            }
            if spans.is_empty() {
                continue;
            }
            spans.sort_by(|a, b| a.0.total_cmp(&b.0));
            // ∫dz, ∫z dz, ∫z² dz over the merged intervals.
            let (mut l, mut z1, mut z2) = (0.0, 0.0, 0.0);
            let mut add = |a: f64, b: f64| {
                l += b - a;
                z1 += 0.5 * (b * b - a * a);
                z2 += (b * b * b - a * a * a) / 3.0;
            };
            let mut cur = spans[0];
            for &(a, b) in &spans[1..] {
                if a <= cur.1 {
                    cur.1 = cur.1.max(b);
                } else {
                    add(cur.0, cur.1);
                    cur = (a, b);
                }
            }
            add(cur.0, cur.1);
            let da = hx * hy;
            m.volume += l * da;
            m.first += DVec3::new(x * l, y * l, z1) * da;
            m.squares += DVec3::new(x * x * l, y * y * l, z2) * da;
            m.products += DVec3::new(x * y * l, x * z1, y * z1) * da;
        }
    }
    m
}

/// A template's mass properties per unit density, in its principal frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Template {
    /// The member spheres, moved into the principal frame.
    pub members: Vec<Member>,
    /// Volume of the union, m³.
    pub volume: f64,
    /// Principal moments of inertia per unit density, m⁵ (ascending).
    pub inertia: DVec3,
    /// The centre of mass in the given frame (m), and the rotation from the given frame to
    /// the principal one: p_principal = rotation · (p − centre).
    pub centre: DVec3,
    /// See `centre`.
    pub rotation: crate::math::DQuat,
    /// The radius of the smallest sphere about the centre holding every member, m.
    pub bounding_radius: f64,
}

impl Template {
    /// True when the smallest member spans at least `MIN_COLUMNS` (8) grid columns across its
    /// radius (the midpoint rule's error then stays under 0.5 % of its volume).
    pub fn resolved(members: &[Member]) -> bool {
        let lo = members.iter().fold(DVec3::splat(f64::INFINITY), |a, m| a.min(m.centre - DVec3::splat(m.radius)));
        let hi = members.iter().fold(DVec3::splat(f64::NEG_INFINITY), |a, m| a.max(m.centre + DVec3::splat(m.radius)));
        let column = (hi.x - lo.x).max(hi.y - lo.y) / COLUMNS as f64;
        members.iter().all(|m| m.radius >= MIN_COLUMNS * column)
    }

    /// The smallest member's radius, m.
    pub fn smallest_radius(&self) -> f64 {
        self.members.iter().map(|m| m.radius).fold(f64::INFINITY, f64::min)
    }

    /// The largest member's radius, m.
    pub fn largest_radius(&self) -> f64 {
        self.members.iter().map(|m| m.radius).fold(0.0, f64::max)
    }

    /// The template of `members` (centres m, radii m, in any frame); `None` without a
    /// member, with a radius that is not positive and finite, or with a union the grid
    /// finds no volume in. The grid's error grows as the smallest member shrinks against
    /// the whole: [`Template::resolved`] says whether it is within 0.5 %.
    pub fn new(members: &[Member]) -> Option<Self> {
        if members.is_empty() || members.iter().any(|m| !(m.radius > 0.0 && m.radius.is_finite() && m.centre.is_finite())) {
            return None;
        }
        let m = moments(members);
        // Members the grid does not see (far smaller than the whole) leave no volume.
        if !(m.volume.is_finite() && m.volume > 0.0) {
            return None;
        }
        let c = m.first / m.volume;
        // Second moments about the centre of mass, then the inertia tensor.
        let sq = m.squares - m.volume * c * c;
        let (xy, xz, yz) = (m.products.x - m.volume * c.x * c.y, m.products.y - m.volume * c.x * c.z, m.products.z - m.volume * c.y * c.z);
        let tensor = nalgebra::Matrix3::new(sq.y + sq.z, -xy, -xz, -xy, sq.x + sq.z, -yz, -xz, -yz, sq.x + sq.y);
        let eig = tensor.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|a, b| eig.eigenvalues[*a].total_cmp(&eig.eigenvalues[*b]));
        let axis = |k: usize| {
            let v = eig.eigenvectors.column(order[k]);
            DVec3::new(v[0], v[1], v[2]).normalize()
        };
        let (e0, e1) = (axis(0), axis(1));
        // A right-handed principal frame: its axes are rows of the rotation into it.
        let e2 = e0.cross(e1);
        let to_principal = crate::math::DQuat::from_mat3(&glam::DMat3::from_cols(e0, e1, e2).transpose());
        let moved: Vec<Member> = members.iter().map(|s| Member { centre: to_principal * (s.centre - c), radius: s.radius }).collect();
        let bounding_radius = moved.iter().map(|s| s.centre.length() + s.radius).fold(0.0, f64::max);
        Some(Template {
            members: moved,
            volume: m.volume,
            inertia: DVec3::new(eig.eigenvalues[order[0]], eig.eigenvalues[order[1]], eig.eigenvalues[order[2]]),
            centre: c,
            rotation: to_principal,
            bounding_radius,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sphere(x: f64, y: f64, z: f64, r: f64) -> Member {
        Member { centre: DVec3::new(x, y, z), radius: r }
    }

    #[test]
    fn one_sphere_is_exact_within_the_grid_error() {
        let t = Template::new(&[sphere(0.3, -0.2, 0.1, 0.5)]).unwrap();
        let v = 4.0 / 3.0 * PI * 0.125;
        assert!((t.volume / v - 1.0).abs() < 5e-5, "{} vs {v}", t.volume);
        let i = 0.4 * v * 0.25;
        println!("sphere: volume {:.3e}, moments {:?} relative error", t.volume / v - 1.0, t.inertia / i - DVec3::ONE);
        for k in 0..3 {
            assert!((t.inertia[k] / i - 1.0).abs() < 5e-5, "{:?} vs {i}", t.inertia);
        }
        assert!((t.centre - DVec3::new(0.3, -0.2, 0.1)).length() < 1e-9);
        assert!(t.members[0].centre.length() < 1e-9 && (t.bounding_radius - 0.5).abs() < 1e-9);
    }

    /// Two spheres of radius r at distance d along a tilted axis: the union is two spheres
    /// less the lens, V = 2·(4/3)πr³ − π(4r + d)(2r − d)²/12; about the axis, the lens is
    /// two caps of height h = r − d/2, each I = πh³(20r² − 15rh + 3h²)/30.
    #[test]
    fn two_overlapping_spheres_match_the_lens_formulae() {
        let (r, d) = (1.0, 1.2);
        let axis = DVec3::new(1.0, 2.0, 0.5).normalize();
        let t =
            Template::new(&[Member { centre: axis * (0.7 - 0.5 * d), radius: r }, Member { centre: axis * (0.7 + 0.5 * d), radius: r }])
                .unwrap();
        let lens = PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0;
        let v = 2.0 * 4.0 / 3.0 * PI * r.powi(3) - lens;
        println!("lens: volume {:.3e} relative error", t.volume / v - 1.0);
        assert!((t.volume / v - 1.0).abs() < 5e-5, "{} vs {v}", t.volume);
        let h = r - 0.5 * d;
        let cap = PI * h.powi(3) * (20.0 * r * r - 15.0 * r * h + 3.0 * h * h) / 30.0;
        let i_axis = 2.0 * 0.4 * (4.0 / 3.0 * PI * r.powi(3)) * r * r - 2.0 * cap;
        println!("lens: axial moment {:.3e} relative error", t.inertia.x / i_axis - 1.0);
        assert!((t.inertia.x / i_axis - 1.0).abs() < 5e-5, "{} vs {i_axis}", t.inertia.x);
        assert!((t.centre - axis * 0.7).length() < 1e-4);
        // In the principal frame the members lie on x (the axis of the least moment).
        for s in &t.members {
            assert!(s.centre.y.abs() < 1e-3 && s.centre.z.abs() < 1e-3 && (s.centre.x.abs() - 0.5 * d).abs() < 1e-3, "{:?}", s.centre);
        }
        assert!(Template::new(&[]).is_none() && Template::new(&[sphere(0.0, 0.0, 0.0, -1.0)]).is_none());
    }
}
