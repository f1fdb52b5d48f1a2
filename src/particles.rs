//! The structure-of-arrays particle store shared by the neighbour search, the contact
//! kernels, the integrator and the recorders.

use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// `Particles::clump` of a sphere that belongs to no clump.
pub const FREE: u32 = u32::MAX;

/// `Particles::clump` of a ghost row copying another rank's clump member (its clump's
/// body rides with it: `world/ranks.rs`).
pub const GHOST: u32 = u32::MAX - 1;

/// Mass of a solid sphere of density `rho` (kg/m³) and radius `r` (m), kg.
#[inline]
pub fn sphere_mass(rho: f64, r: f64) -> f64 {
    rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

/// Calls `$m!($args; field, field, …)` with every per-particle array of a [`Particles`]:
/// the one list of its fields.
macro_rules! with_arrays {
    ($m:ident!($($args:tt)*)) => {
        $m!($($args)*; position, velocity, angular_velocity, radius, mass, inertia, material, id, force, torque, contact_load, clump, member)
    };
}

/// Calls `$f(&mut array, $arg)` (or, with `len`, `$f(array.len())`) for every per-particle
/// array of a [`Particles`].
macro_rules! each_array {
    (len $p:ident, $f:ident) => {
        with_arrays!(each_array!(@ref $p, |v| $f(v.len())))
    };
    ($p:ident, $f:ident, $arg:expr) => {
        with_arrays!(each_array!(@mut $p, |v| $f(v, $arg)))
    };
    (@ref $p:ident, |$v:ident| $e:expr; $($field:ident),*) => {{
        $( { let $v = &$p.$field; $e; } )*
    }};
    (@mut $p:ident, |$v:ident| $e:expr; $($field:ident),*) => {{
        $( { let $v = &mut $p.$field; $e; } )*
    }};
}

/// Reorders `v`: new index k holds the element that was at `order[k]`.
pub fn permute_by<T: Default>(v: &mut Vec<T>, order: &[u32]) {
    let mut old = std::mem::take(v);
    *v = order.iter().map(|&o| std::mem::take(&mut old[o as usize])).collect();
}

/// The index each element kept by `keep` gets once the others are dropped (its rank among
/// the kept ones), `u32::MAX` for a dropped one.
pub fn kept_indices(keep: &[bool]) -> Vec<u32> {
    let mut next = 0u32;
    keep.iter()
        .map(|&kept| {
            next += kept as u32;
            if kept {
                next - 1
            } else {
                u32::MAX
            }
        })
        .collect()
}

/// Keeps the elements `v[i]` for which `keep[i]` is true, in their order (`v` may be
/// shorter than `keep`).
pub fn retain_by_mask<T>(v: &mut Vec<T>, keep: &[bool]) {
    let mut k = 0;
    v.retain(|_| {
        k += 1;
        keep[k - 1]
    });
}

/// All particles of a world, one entry per array per particle (structure of arrays).
///
/// Units: position m, velocity m/s, angular velocity rad/s, radius m, mass kg,
/// moment of inertia kg·m² (a sphere: I = (2/5) m R²), force N, torque N·m.
/// `id` is stable for a particle's life; indices may change when particles are removed
/// or re-sorted, ids never do.
///
/// # Example
/// ```
/// use sypka::{particles::Particles, math::DVec3};
/// let mut p = Particles::default();
/// p.push(0, 0.01, 2500.0, DVec3::ZERO, DVec3::X, DVec3::ZERO);
/// assert!((p.mass[0] - 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-6).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Centre position, m.
    pub position: Vec<DVec3>,
    /// Velocity, m/s.
    pub velocity: Vec<DVec3>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec<DVec3>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// Moment of inertia about the centre, kg·m².
    pub inertia: Vec<f64>,
    /// Index of the particle's material in the world's material list.
    pub material: Vec<u16>,
    /// Stable identity.
    pub id: Vec<u32>,
    /// Sum of forces of the last evaluation, N.
    pub force: Vec<DVec3>,
    /// Sum of torques about the centre of the last evaluation, N·m.
    pub torque: Vec<DVec3>,
    /// Each particle's contact load L (−) of the last force evaluation: Σ over its contacts
    /// of m*/m (a particle partner) or ½ (a surface). A contact's damper takes at most
    /// 1/max(1, L_i, L_j) of its approach rate in a step, which keeps the dampers of a
    /// particle with many contacts passive together (`docs/physics.md` §2).
    pub contact_load: Vec<f64>,
    /// The clump (rigid multi-sphere body, index into the world's [`crate::clump::Clumps`])
    /// the sphere is a member of; [`FREE`] for a sphere on its own, [`GHOST`] for a ghost
    /// row copying another rank's clump member.
    pub clump: Vec<u32>,
    /// Which member of its clump's template the sphere is (0 for a free sphere).
    pub member: Vec<u16>,
    /// The id the next particle gets (ids are never reused).
    pub next_id: u32,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds a solid sphere of radius `r` (m) and density `rho` (kg/m³); returns its index.
    pub fn push(&mut self, material: u16, r: f64, rho: f64, x: DVec3, v: DVec3, w: DVec3) -> usize {
        let m = sphere_mass(rho, r);
        let id = self.next_id;
        self.next_id += 1;
        self.position.push(x);
        self.velocity.push(v);
        self.angular_velocity.push(w);
        self.radius.push(r);
        self.mass.push(m);
        self.inertia.push(0.4 * m * r * r);
        self.material.push(material);
        self.id.push(id);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.contact_load.push(0.0);
        self.clump.push(FREE);
        self.member.push(0);
        self.len() - 1
    }

    /// True when some sphere is a clump's member.
    pub fn has_clumps(&self) -> bool {
        self.clump.iter().any(|&c| c != FREE)
    }

    /// Keeps the particles for which `keep[i]` is true, in their order.
    pub fn retain(&mut self, keep: &[bool]) {
        each_array!(self, retain_by_mask, keep);
    }

    /// Reorders the particles: new index k holds the particle that was at `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        each_array!(self, permute_by, order);
    }

    /// The particles at `rows`, in that order (`next_id` kept).
    pub fn pick(&self, rows: &[u32]) -> Particles {
        let mut out = Particles { next_id: self.next_id, ..Particles::default() };
        macro_rules! pick {
            ($out:ident, $from:ident; $($f:ident),*) => { $( $out.$f = rows.iter().map(|&i| $from.$f[i as usize]).collect(); )* };
        }
        let from = self;
        with_arrays!(pick!(out, from));
        out
    }

    /// Appends `other`'s particles after these (`next_id` the larger of the two).
    pub fn append(&mut self, other: Particles) {
        macro_rules! append {
            ($to:ident, $from:ident; $($f:ident),*) => { $( $to.$f.extend($from.$f); )* };
        }
        self.next_id = self.next_id.max(other.next_id);
        let (to, from) = (&mut *self, other);
        with_arrays!(append!(to, from));
    }

    /// True when every per-particle array has the same length.
    pub fn lengths_agree(&self) -> bool {
        let n = self.len();
        let mut agree = true;
        let mut check = |l: usize| agree &= l == n;
        each_array!(len self, check);
        agree
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Translational kinetic energy Σ ½ m v² of the free spheres, J (a clump's is its
    /// own: [`crate::clump::Clumps::kinetic_energy`]).
    pub fn kinetic_energy(&self) -> f64 {
        self.free().map(|i| 0.5 * self.mass[i] * self.velocity[i].length_squared()).sum()
    }

    /// Rotational kinetic energy Σ ½ I ω² of the free spheres, J.
    pub fn rotational_energy(&self) -> f64 {
        self.free().map(|i| 0.5 * self.inertia[i] * self.angular_velocity[i].length_squared()).sum()
    }

    /// The indices of the spheres that are no clump's members.
    pub fn free(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.len()).filter(|&i| self.clump[i] == FREE)
    }
}
