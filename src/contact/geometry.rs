//! Contact geometry and kinematics, computed once per contact (`PHYSICS.md` §0–1).

use crate::math::DVec3;

/// What the contact law needs to know of one body at a contact.
///
/// Units: `velocity` m/s (of the body's reference point for a surface: its point velocity
/// at the contact), `angular_velocity` rad/s, `radius` m (the branch-vector length; a
/// surface uses 0, its contact point lies on it), `curvature` 1/m (of a surface: 0 for
/// a plane, −1/R_w inside a drum; a sphere's is 1/R and is not read), `mass` kg and `inertia` kg·m² (infinite for a
/// surface), `patch_shift` ν/G in 1/Pa (0 when rigid).
#[derive(Clone, Copy, Debug)]
pub struct Body {
    /// Velocity at the reference point, m/s.
    pub velocity: DVec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: DVec3,
    /// Radius used for the branch vector, m.
    pub radius: f64,
    /// Surface curvature at the contact, 1/m.
    pub curvature: f64,
    /// Mass, kg (`f64::INFINITY` for a working surface).
    pub mass: f64,
    /// Moment of inertia, kg·m² (`f64::INFINITY` for a working surface).
    pub inertia: f64,
    /// Patch-shift factor ν/G, 1/Pa.
    pub patch_shift: f64,
}

/// The geometry of one contact between body i (a sphere, K_i = 1/R_i) and body j (a
/// sphere or a working surface).
///
/// `n` points from i to j; `delta` is the overlap (m); `l_i`, `l_j` are the lengths of
/// the branch vectors from the centres to the contact point, r_i = l_i n and
/// r_j = −l_j n (m; l = R − δ/2, and l_j = 0 for a surface); `v_n` is
/// the normal velocity of j's contact point seen from i (m/s, negative while
/// approaching), `v_t` its tangential part; `w_rel = ω_i − ω_j` (rad/s); `r_star` (m),
/// `m_star` (kg), `a = √(R* δ)` (m). `i`, `j` are the bodies themselves, for the slots
/// that need more of them (rolling inertia, patch shift).
#[derive(Clone, Copy, Debug)]
pub struct ContactGeometry<'a> {
    /// Unit normal from i towards j.
    pub n: DVec3,
    /// Overlap δ, m.
    pub delta: f64,
    /// Effective radius R* = 1/(K_i + K_j), m.
    pub r_star: f64,
    /// Effective mass m*, kg.
    pub m_star: f64,
    /// Contact radius a = √(R* δ), m.
    pub a: f64,
    /// Branch length of i, m.
    pub l_i: f64,
    /// Branch length of j, m (0 for a surface).
    pub l_j: f64,
    /// Normal relative velocity v_rel·n, m/s.
    pub v_n: f64,
    /// Tangential relative velocity, m/s.
    pub v_t: DVec3,
    /// Relative angular velocity ω_i − ω_j, rad/s.
    pub w_rel: DVec3,
    /// Body i.
    pub i: &'a Body,
    /// Body j.
    pub j: &'a Body,
}

impl<'a> ContactGeometry<'a> {
    /// Builds the geometry from the normal `n` (i → j), the overlap `delta` (m) and the two
    /// bodies. j is a sphere when its `radius` is positive (R* = R_i R_j/(R_i + R_j)), else
    /// a surface of curvature K_j (R* = R_i/(1 + R_i K_j)).
    ///
    /// # Example
    /// ```
    /// use sypka::{contact::{Body, ContactGeometry}, math::DVec3};
    /// let p = Body { velocity: DVec3::new(0.0, 0.0, -1.0), angular_velocity: DVec3::ZERO, radius: 0.01,
    ///     curvature: 100.0, mass: 1.0, inertia: 4e-5, patch_shift: 0.0 };
    /// let wall = Body { velocity: DVec3::ZERO, angular_velocity: DVec3::ZERO, radius: 0.0, curvature: 0.0,
    ///     mass: f64::INFINITY, inertia: f64::INFINITY, patch_shift: 0.0 };
    /// let g = ContactGeometry::new(-DVec3::Z, 1e-4, &p, &wall);
    /// assert!(g.v_n < 0.0 && (g.r_star - 0.01).abs() < 1e-15 && g.m_star == 1.0);
    /// ```
    #[inline]
    pub fn new(n: DVec3, delta: f64, i: &'a Body, j: &'a Body) -> Self {
        let sphere_j = j.radius > 0.0;
        let (r_star, m_star) = if sphere_j {
            // R_i R_j/(R_i + R_j) and m_i m_j/(m_i + m_j) with one division.
            let (rs, ms) = (i.radius + j.radius, i.mass + j.mass);
            let inv = 1.0 / (rs * ms);
            (i.radius * j.radius * ms * inv, i.mass * j.mass * rs * inv)
        } else {
            (i.radius / (1.0 + i.radius * j.curvature), i.mass)
        };
        let l_i = i.radius - 0.5 * delta;
        let l_j = if sphere_j { j.radius - 0.5 * delta } else { 0.0 };
        // v_j + ω_j × r_j − v_i − ω_i × r_i with r_i = l_i n, r_j = −l_j n.
        let v_rel = j.velocity - i.velocity - (i.angular_velocity * l_i + j.angular_velocity * l_j).cross(n);
        let v_n = v_rel.dot(n);
        ContactGeometry {
            n,
            delta,
            r_star,
            m_star,
            a: (r_star * delta).sqrt(),
            l_i,
            l_j,
            v_n,
            v_t: v_rel - n * v_n,
            w_rel: i.angular_velocity - j.angular_velocity,
            i,
            j,
        }
    }

    /// Rolling inertia I_r, kg·m²: 1/I_r = Σ 1/(I + m R²) over the bodies (a surface adds 0).
    pub fn rolling_inertia(&self) -> f64 {
        let inv = |b: &Body| {
            let v = b.inertia + b.mass * b.radius * b.radius;
            if v.is_finite() { 1.0 / v } else { 0.0 }
        };
        1.0 / (inv(self.i) + inv(self.j))
    }
}
