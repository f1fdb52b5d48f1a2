//! Normal slot: Hertz's elastic force from the surface curvatures (the paper's eq. 1).

use crate::lanes::Lanes;
use serde::{Deserialize, Serialize};

/// Normal-force model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum NormalModel {
    /// `P = k_ij u^1.5 / (K_i + K_j)^0.5 = (4/3) E* √R* δ^1.5` (Hertz 1882; the paper's eq. 1).
    #[default]
    Hertz,
    /// No normal force (contacts are detected and reported, nothing pushes).
    None,
}

/// Hertz elastic normal force, N: `P = (4/3) E* √R* δ^(3/2)`.
///
/// `e_star` Pa, `r_star` m (R* = 1/(K_i + K_j)), `delta` m (overlap).
///
/// # Example
/// ```
/// let p = sypka::contact::hertz_force(1.0e9, 0.01, 1.0e-4);
/// assert!((p - 4.0 / 3.0 * 1.0e9 * 0.1 * 1.0e-6).abs() < 1e-6);
/// ```
#[inline]
pub fn hertz_force(e_star: f64, r_star: f64, delta: f64) -> f64 {
    4.0 / 3.0 * e_star * (r_star * delta).sqrt() * delta
}

/// Hertz contact duration of an elastic impact, s:
/// `t_c = 2.868 (m*² / (R* E*² v))^(1/5)` (`docs/physics.md` §5). `v` the normal approach speed, m/s.
///
/// # Example
/// ```
/// // Chung & Ooi test 1 (glass): 40.3 µs
/// let m = 2800.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-6;
/// let e_star = 0.5 * 4.8e10 / (1.0 - 0.04);
/// let tc = sypka::contact::hertz_contact_time(m / 2.0, 0.005, e_star, 20.0);
/// assert!((tc - 40.3e-6).abs() < 0.3e-6);
/// ```
pub fn hertz_contact_time(m_star: f64, r_star: f64, e_star: f64, v: f64) -> f64 {
    2.868 * (m_star * m_star / (r_star * e_star * e_star * v)).powf(0.2)
}

/// Peak overlap of an elastic Hertz impact, m: `δ_max = (15 m* v² / (16 E* √R*))^(2/5)`.
pub fn hertz_peak_overlap(m_star: f64, r_star: f64, e_star: f64, v: f64) -> f64 {
    (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4)
}

/// The means of δ^(3/2), δ^(1/4) and δ^(1/2) over the overlaps a contact sweeps in one
/// kick interval, δ from `lo` to `hi` (m; `lo` ≤ `hi`, overlaps below 0 counting as no
/// contact), in m^(3/2), m^(1/4) and m^(1/2):
///
/// `⟨δ^(3/2)⟩ = (2/5) (hi^(5/2) − lo^(5/2)) / (hi − lo)`, `⟨δ^(1/4)⟩ = (4/5) (hi^(5/4) − lo^(5/4)) / (hi − lo)`,
/// `⟨δ^(1/2)⟩ = (2/3) (hi^(3/2) − lo^(3/2)) / (hi − lo)`.
///
/// Written with x = √δ and y = δ^(1/4) as sums of positive terms, so that a nearly resting
/// contact (hi → lo) loses no digits: x₂⁵ − x₁⁵ = (x₂ − x₁)(x₂⁴ + x₂³x₁ + … + x₁⁴) and
/// hi − lo = (x₂ − x₁)(x₂ + x₁) = (y₂ − y₁)(y₂ + y₁)(y₂² + y₁²). At hi = lo they are the
/// point values δ^(3/2) and δ^(1/4). Why a mean: the force of a step acts over the whole
/// kick interval, and a contact that starts or ends inside it (or whose damper grows as
/// δ^(1/4) from nothing) is otherwise sampled at one point, which made the restitution
/// depend on where in a step the contact began (e 0.3: 0.27–0.31 at 10 steps per contact).
///
/// # Example
/// ```
/// use sypka::contact::swept_means;
/// let (p, d, a) = swept_means(4e-6, 4e-6);
/// assert!((p - 8e-9).abs() < 1e-22 && (d - 4e-6f64.powf(0.25)).abs() < 1e-15 && (a - 2e-3).abs() < 1e-15);
/// // Half the interval outside the contact: ∫₀^h δ^(3/2) dδ / (2h).
/// let (p, _, _) = swept_means(-1e-6, 1e-6);
/// assert!((p - 0.4 * 1e-15 / 2e-6).abs() < 1e-22);
/// ```
#[inline(always)]
pub fn swept_means<T: Lanes>(lo: T, hi: T) -> (T, T, T) {
    let zero = T::splat(0.0);
    let (x1, x2) = (lo.max(zero).sqrt(), hi.max(zero).sqrt());
    let (y1, y2) = (x1.sqrt(), x2.sqrt());
    let inside = zero.le(lo);
    let fifth = |a: T, b: T| {
        let (a2, b2) = (a * a, b * b);
        a2 * a2 + a2 * a * b + a2 * b2 + a * b2 * b + b2 * b2
    };
    let (x2_2, y2_2) = (x2 * x2, y2 * y2);
    let span = hi - lo;
    // Nothing swept inside the contact: both means are 0 (the numerators are).
    let one = T::splat(1.0);
    let den_x = T::select(x2.gt(zero), T::select(inside, x2 + x1, span), one);
    let den_y = T::select(x2.gt(zero), T::select(inside, (y2 + y1) * (y2_2 + y1 * y1), span), one);
    let num_x = T::select(inside, fifth(x2, x1), x2_2 * x2_2 * x2);
    let num_y = T::select(inside, fifth(y2, y1), y2_2 * y2_2 * y2);
    // x₂³ − x₁³ = (x₂ − x₁)(x₂² + x₂x₁ + x₁²).
    let num_a = T::select(inside, x2_2 + x2 * x1 + x1 * x1, x2_2 * x2);
    (T::splat(0.4) * num_x / den_x, T::splat(0.8) * num_y / den_y, T::splat(2.0 / 3.0) * num_a / den_x)
}

/// The factors ⟨δ^(3/2)⟩/δ^(3/2) and ⟨δ^(1/4)⟩/δ^(1/4) of [`swept_means`] for a sweep
/// δ(1 ± r) well inside the contact, from `r2` = r² ≤ 0.09: the binomial series
/// Σ C(p, 2k) r^(2k)/(2k + 1), to r⁴ (the next terms are below 1e-6 and 3e-6 at r = 0.3):
/// `1 + r²/8 + 3r⁴/640` and `1 − r²/32 − 77r⁴/10240`. No root is taken: the point values
/// k_n δ and √(k_n/m*) carry them.
///
/// # Example
/// ```
/// use sypka::contact::{near_means, swept_means};
/// for r in [0.01, 0.1, 0.3] {
///     let d = 1e-5;
///     let (m32, m14, _) = swept_means(d * (1.0 - r), d * (1.0 + r));
///     let (f32_, f14) = near_means(r * r);
///     assert!((m32 / d.powf(1.5) - f32_).abs() < 1e-6 && (m14 / d.powf(0.25) - f14).abs() < 3e-6);
/// }
/// ```
#[inline(always)]
pub fn near_means<T: Lanes>(r2: T) -> (T, T) {
    let one = T::splat(1.0);
    (one + r2 * (T::splat(1.0 / 8.0) + r2 * T::splat(3.0 / 640.0)), one - r2 * (T::splat(1.0 / 32.0) + r2 * T::splat(77.0 / 10240.0)))
}
