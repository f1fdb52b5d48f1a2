//! The contact-patch shift (the paper's δ_ij = F_ij ν_i / (4 a_ij G_i), `docs/physics.md` §4).

use crate::lanes::{Lanes, V3};

/// Moment on a body from the shift of its normal-force centre, N·m:
/// `−(ν ‖F_t‖ P / (4 a G)) ω_r/‖ω_r‖`.
///
/// The shift `‖s‖ = ν ‖F_t‖/(4 a G)` is applied as the pressure centre moving forward in
/// the direction of rolling, so it always opposes the relative rolling rate `w_r` (the
/// tangential part of this body's ω minus the partner's) and dissipates. The law applies
/// it as one couple per contact (the partner gets the opposite moment, so angular
/// momentum is kept): with i's own ν/G against a surface, and the mean of both bodies'
/// ν/G between two particles (`docs/physics.md` §4 takes each body's own; for unlike materials
/// two different shifts would not cancel and could feed energy in). `nu_over_g` 1/Pa,
/// `f_t` N, `p` N, `a` m.
///
/// # Example
/// ```
/// use sypka::{contact::patch_shift_moment, lanes::V3};
/// let m = patch_shift_moment(1e-9, 2.0, 100.0, 1e-3, V3::new(0.0, 5.0, 0.0));
/// assert!(m.y < 0.0 && (m.y + 1e-9 * 2.0 * 100.0 / 4e-3).abs() < 1e-18);
/// ```
#[inline(always)]
pub fn patch_shift_moment<T: Lanes>(nu_over_g: T, f_t: T, p: T, a: T, w_r: V3<T>) -> V3<T> {
    let w = w_r.length();
    let zero = T::splat(0.0);
    // Below the rolling slot's rate threshold, as CDT's: no chatter at rest.
    let none = w.lt(T::splat(super::rolling::CDT_MIN_RATE)) | a.le(zero) | nu_over_g.eq(zero);
    V3::select(none, V3::zero(), w_r * (-(nu_over_g * f_t * p / (T::splat(4.0) * a)) / w))
}
