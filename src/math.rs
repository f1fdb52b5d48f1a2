//! Scalars and vectors: `Real = f64` and glam's [`DVec3`], the one vector type
//! (the type rapier3d-f64 0.36 and parry3d-f64 0.31 use in their public API).

pub use parry3d_f64::glamx::{DQuat, DVec3};

/// The floating-point type of all physics: f64, because overlaps are micrometres on
/// metre-sized scenes.
pub type Real = f64;

/// Builds a vector from a scenario triple `(x, y, z)`.
///
/// # Example
/// ```
/// let v = sypka::math::vec3((1.0, 2.0, 3.0));
/// assert_eq!(v.y, 2.0);
/// ```
pub fn vec3(t: (Real, Real, Real)) -> DVec3 {
    DVec3::new(t.0, t.1, t.2)
}

/// The part of `v` orthogonal to the unit vector `n`: `v − (v·n) n`.
///
/// # Example
/// ```
/// use sypka::math::{tangential, DVec3};
/// let t = tangential(DVec3::new(1.0, 2.0, 3.0), DVec3::Z);
/// assert_eq!(t, DVec3::new(1.0, 2.0, 0.0));
/// ```
#[inline]
pub fn tangential(v: DVec3, n: DVec3) -> DVec3 {
    v - n * v.dot(n)
}

/// True when `x` lies in the axis-aligned box from `lo` to `hi` (faces included).
///
/// # Example
/// ```
/// use sypka::math::{in_box, DVec3};
/// assert!(in_box(DVec3::ONE, DVec3::ZERO, DVec3::ONE));
/// assert!(!in_box(DVec3::new(0.5, 0.5, 1.5), DVec3::ZERO, DVec3::ONE));
/// ```
#[inline]
pub fn in_box(x: DVec3, lo: DVec3, hi: DVec3) -> bool {
    x.cmpge(lo).all() && x.cmple(hi).all()
}
