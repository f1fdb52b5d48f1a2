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

/// Rotates a tangential history vector into the plane orthogonal to `n`, keeping its
/// length (step 1 of the Mindlin spring update, `PHYSICS.md` §3).
///
/// # Example
/// ```
/// use sypka::math::{rotate_into_plane, DVec3};
/// let x = rotate_into_plane(DVec3::new(3.0, 0.0, 4.0), DVec3::Z);
/// assert!((x.length() - 5.0).abs() < 1e-12 && x.z == 0.0);
/// ```
#[inline]
pub fn rotate_into_plane(xi: DVec3, n: DVec3) -> DVec3 {
    let len2 = xi.length_squared();
    if len2 == 0.0 {
        return xi;
    }
    let c = xi.dot(n);
    let t = xi - n * c;
    let t2 = len2 - c * c;
    if t2 <= 1e-30 * len2 {
        DVec3::ZERO
    } else {
        t * (len2 / t2).sqrt()
    }
}
