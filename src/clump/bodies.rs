//! The clump table: one row per rigid multi-sphere body (structure of arrays). Its member
//! spheres stay rows of the particle store (`Particles::clump`, `Particles::member`), so
//! the neighbour list, the pair kernel and the surface stage treat them as spheres; this
//! table holds what the body has as a whole.

use super::{Rotation, Template};
use crate::math::{DQuat, DVec3};
use crate::particles::FREE;
use serde::{Deserialize, Serialize};

/// The world-frame inverse inertia tensor of a body, symmetric: (xx, yy, zz, xy, xz, yz),
/// 1/(kg·m²).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InverseInertia(pub [f64; 6]);

impl InverseInertia {
    /// R diag(1/I) Rᵀ for principal moments `inertia` (kg·m²) and orientation `q`.
    pub fn of(q: DQuat, inertia: DVec3) -> Self {
        // Σ over the principal axes a_k of a_k a_kᵀ / I_k.
        let axes = [q * DVec3::X, q * DVec3::Y, q * DVec3::Z];
        let inv = DVec3::ONE / inertia;
        let e = |i: usize, j: usize| (0..3).map(|k| inv[k] * axes[k][i] * axes[k][j]).sum::<f64>();
        InverseInertia([e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2)])
    }

    /// u · I⁻¹ u: for `u` a lever arm (m) crossed with a unit normal, the rotational part
    /// of the inverse effective mass, 1/kg.
    #[inline(always)]
    pub fn quadratic(&self, u: DVec3) -> f64 {
        let [xx, yy, zz, xy, xz, yz] = self.0;
        xx * u.x * u.x + yy * u.y * u.y + zz * u.z * u.z + 2.0 * (xy * u.x * u.y + xz * u.x * u.z + yz * u.y * u.z)
    }
}

/// What a contact with one of a body's spheres reads of the body: its mass, centre and
/// world-frame inverse inertia (a ghost member carries its clump's, `world/ranks.rs`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m.
    pub position: DVec3,
    /// World-frame inverse inertia, 1/(kg·m²).
    pub inverse_inertia: InverseInertia,
}

impl Body {
    /// 1/(1/M + (d × n) · I⁻¹ (d × n)), kg: the effective mass at a point at lever `d` (m,
    /// from the centre) pushed along the unit `n` — a rigid body's resistance to a normal
    /// impulse there (Brach, "Mechanical Impact Dynamics", §4).
    #[inline(always)]
    pub fn effective_mass(&self, d: DVec3, n: DVec3) -> f64 {
        1.0 / (1.0 / self.mass + self.inverse_inertia.quadratic(d.cross(n)))
    }
}

/// The orientation of a body's principal frame (body → world) for a clump of template `t`
/// placed at `orientation` (of the frame its spheres were given in): orientation ·
/// rotation⁻¹.
pub fn principal_frame(t: &Template, orientation: DQuat) -> DQuat {
    (orientation.normalize() * t.rotation.inverse()).normalize()
}

/// Calls `$m!($args; column, column, …)` with every per-clump column of a [`Clumps`]: the
/// one list of its columns (the row index is derived and left out).
macro_rules! with_columns {
    ($m:ident!($($args:tt)*)) => {
        $m!($($args)*; template, scale, mass, inertia, position, velocity, rotation, inverse_inertia, force, torque, id)
    };
}

/// Runs `$e` with `$v` bound to each per-clump column of a [`Clumps`] (borrowed `&` or
/// `&mut`).
macro_rules! each_column {
    ([&] $c:ident, |$v:ident| $e:expr) => {
        with_columns!(each_column!(@ref $c, |$v| $e))
    };
    ([&mut] $c:ident, |$v:ident| $e:expr) => {
        with_columns!(each_column!(@mut $c, |$v| $e))
    };
    (@ref $c:ident, |$v:ident| $e:expr; $($f:ident),*) => {{
        $( { let $v = &$c.$f; $e; } )*
    }};
    (@mut $c:ident, |$v:ident| $e:expr; $($f:ident),*) => {{
        $( { let $v = &mut $c.$f; $e; } )*
    }};
}

/// All clumps of a world. Units: mass kg, inertia kg·m² (principal, in the template's
/// axes), position m, velocity m/s, force N, torque N·m.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Clumps {
    /// Template index (into the world's templates).
    pub template: Vec<u16>,
    /// Length scale of the template, −: the members' centres and radii are the template's
    /// times it.
    pub scale: Vec<f64>,
    /// Mass of the union, kg.
    pub mass: Vec<f64>,
    /// Principal moments, kg·m².
    pub inertia: Vec<DVec3>,
    /// Centre of mass, m.
    pub position: Vec<DVec3>,
    /// Velocity of the centre of mass, m/s.
    pub velocity: Vec<DVec3>,
    /// Orientation (body → world) and body-frame angular momentum.
    pub rotation: Vec<Rotation>,
    /// World-frame inverse inertia at the current orientation (what the contact dampers'
    /// effective mass reads).
    pub inverse_inertia: Vec<InverseInertia>,
    /// Σ over the members of the contact forces, plus M g, N.
    pub force: Vec<DVec3>,
    /// Σ over the members of (x_k − x_c) × F_k + T_k, N·m.
    pub torque: Vec<DVec3>,
    /// The clump's id: that of its first member sphere.
    pub id: Vec<u32>,
    /// The members' rows: clump c's member k at `rows[first[c] + k]` (rebuilt from the
    /// particle store by [`Clumps::index_rows`], so any order of the rows serves).
    #[serde(skip)]
    rows: Vec<u32>,
    /// Where each clump's members start in `rows` (one more entry than clumps).
    #[serde(skip)]
    first: Vec<u32>,
}

/// A clump to place: its template, scale, pose and motion.
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    /// Template index.
    pub template: u16,
    /// Length scale, −.
    pub scale: f64,
    /// Centre of mass, m.
    pub position: DVec3,
    /// Orientation of the template's own frame (the one its spheres were given in) → world.
    pub orientation: DQuat,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Angular velocity, world frame, rad/s.
    pub angular_velocity: DVec3,
}

impl Clumps {
    /// Number of clumps.
    pub fn len(&self) -> usize {
        self.mass.len()
    }

    /// True without clumps.
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }

    /// Adds the clump `p` of template `t` and density `density` (kg/m³) with first member
    /// id `id`; returns its index.
    pub fn push(&mut self, t: &Template, p: &Placement, density: f64, id: u32) -> usize {
        let s = p.scale;
        let inertia = t.inertia * (density * s.powi(5));
        // The body frame is the principal one: given = rotation⁻¹ · principal.
        let rotation = Rotation::new(principal_frame(t, p.orientation), p.angular_velocity, inertia);
        self.template.push(p.template);
        self.scale.push(s);
        self.mass.push(density * t.volume * s.powi(3));
        self.inertia.push(inertia);
        self.position.push(p.position);
        self.velocity.push(p.velocity);
        self.inverse_inertia.push(InverseInertia::of(rotation.q, inertia));
        self.rotation.push(rotation);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.id.push(id);
        self.len() - 1
    }

    /// True when every column has one entry per clump.
    pub fn lengths_agree(&self) -> bool {
        let n = self.len();
        let mut agree = true;
        each_column!([&] self, |v| agree &= v.len() == n);
        agree
    }

    /// Reorders the clumps: new index k holds the clump that was at `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        each_column!([&mut] self, |v| crate::particles::permute_by(v, order));
    }

    /// Clumps `range`, in their order.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Clumps {
        let mut out = Clumps::default();
        macro_rules! take {
            ($out:ident, $from:ident; $($f:ident),*) => { $( $out.$f = $from.$f[range.clone()].to_vec(); )* };
        }
        let from = self;
        with_columns!(take!(out, from));
        out
    }

    /// Appends `other`'s clumps after these.
    pub fn append(&mut self, other: Clumps) {
        macro_rules! append {
            ($to:ident, $from:ident; $($f:ident),*) => { $( $to.$f.extend($from.$f); )* };
        }
        let (to, from) = (&mut *self, other);
        with_columns!(append!(to, from));
    }

    /// What a contact with clump c's spheres reads of it.
    #[inline(always)]
    pub fn body(&self, c: usize) -> Body {
        Body { mass: self.mass[c], position: self.position[c], inverse_inertia: self.inverse_inertia[c] }
    }

    /// Keeps the clumps with `keep[c]` true, in their order.
    pub fn retain(&mut self, keep: &[bool]) {
        each_column!([&mut] self, |v| crate::particles::retain_by_mask(v, keep));
    }

    /// Finds every clump's member rows from the particle store's `clump` and `member`
    /// columns from row `first` on (the rows before are ghosts), with `members(template)`
    /// members per clump of that template.
    pub fn index_rows(&mut self, first: usize, clump: &[u32], member: &[u16], members: impl Fn(u16) -> usize) {
        self.first.clear();
        self.first.push(0);
        for &t in &self.template {
            let last = *self.first.last().expect("starts at 0");
            self.first.push(last + members(t) as u32);
        }
        self.rows.clear();
        self.rows.resize(*self.first.last().expect("starts at 0") as usize, u32::MAX);
        for (i, (&c, &k)) in clump.iter().zip(member).enumerate().skip(first) {
            if c != FREE {
                self.rows[(self.first[c as usize] + k as u32) as usize] = i as u32;
            }
        }
    }

    /// Clump c's member rows in member order (after [`Clumps::index_rows`]).
    pub fn rows_of(&self, c: usize) -> &[u32] {
        &self.rows[self.first[c] as usize..self.first[c + 1] as usize]
    }

    /// 1/(1/M + (d × n) · I⁻¹ (d × n)), kg: the effective mass of clump c at a point at
    /// lever `d` (m, from its centre) pushed along the unit `n` — a rigid body's
    /// resistance to a normal impulse there (Brach, "Mechanical Impact Dynamics", §4).
    #[inline(always)]
    pub fn effective_mass(&self, c: usize, d: DVec3, n: DVec3) -> f64 {
        self.body(c).effective_mass(d, n)
    }

    /// Translational kinetic energy Σ ½ M v², J.
    pub fn kinetic_energy(&self) -> f64 {
        self.mass.iter().zip(&self.velocity).map(|(m, v)| 0.5 * m * v.length_squared()).sum()
    }

    /// Rotational kinetic energy Σ Σᵢ Lᵢ²/(2Iᵢ), J.
    pub fn rotational_energy(&self) -> f64 {
        self.rotation.iter().zip(&self.inertia).map(|(r, &i)| r.energy(i)).sum()
    }

    /// Angular velocity of clump c, world frame, rad/s.
    pub fn angular_velocity(&self, c: usize) -> DVec3 {
        self.rotation[c].omega(self.inertia[c])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The world-frame inverse inertia of a rotated body equals R diag(1/I) Rᵀ applied to a
    /// vector: u·I⁻¹u against (Rᵀu)·diag(1/I)(Rᵀu).
    #[test]
    fn the_inverse_inertia_turns_with_the_body() {
        let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0);
        let i = DVec3::new(1.0, 2.5, 4.0);
        let u = DVec3::new(0.2, -0.7, 1.3);
        let b = q.inverse() * u;
        let expect = (b * b / i).element_sum();
        assert!((InverseInertia::of(q, i).quadratic(u) - expect).abs() < 1e-14 * expect);
    }
}
