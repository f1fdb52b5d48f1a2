//! Damping slot: the velocity-independent viscous term of Tsuji et al. (1992),
//! `P = P_el − α √(m* k_H) δ^(1/4) v_n` with `k_H = (4/3) E* √R*`
//! (Antypov & Elliott, EPL 94 (2011) 50004), the calibration of α, and the step that
//! applies it without ever overshooting (`docs/physics.md` §2).

use crate::lanes::Lanes;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// Normal damping model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum DampingModel {
    /// α calibrated so that the clamped contact (P ≥ 0) returns the requested restitution
    /// exactly; never attractive. Applied as the fraction [`removed_fraction`] of the
    /// predicted approach rate that the dashpot takes away over one step, with the force
    /// averaged over the step ([`crate::contact::swept_means`]): stable for any α and step,
    /// and within ±0.01 of the requested restitution at 10 steps per contact. The default.
    #[default]
    Calibrated,
    /// LIGGGHTS/EDEM form (`limitForce off`): α = √5 β, β = −ln e / √(π² + ln² e), no clamp,
    /// evaluated as they do (at the step's point, with the half-step velocity), to match them.
    Unclamped,
    /// No normal damping (e = 1).
    None,
}

/// Damping force on the normal, N: `−α √(m* k_H) δ^(1/4) v_n = −α √(m* k_n) v_n`.
///
/// `root_mk` = √(m* k_n) in kg/s, with k_n = k_H √δ = (4/3) E* a the Hertz secant
/// stiffness (N/m) and m* the effective mass (kg); `v_n` m/s (negative while approaching).
#[inline(always)]
pub fn damping_force<T: Lanes>(alpha: T, root_mk: T, v_n: T) -> T {
    -alpha * root_mk * v_n
}

/// The fraction of its approach rate that a dashpot of rate `s` = c Δt / m* (−) takes
/// from a contact in one step: `φ = 1 − 1/(1 + s + s²/2 + s³/6 + s⁴/24)`, which is
/// `1 − e^(−s)` (the exact decay of u̇ = −(c/m*) u over Δt) to O(s⁵) and, unlike the explicit
/// `φ = s`, never exceeds 1 for any s: the damper never reverses the approach it brakes, so
/// a large α (e → 0) or a coarse step cannot make it overshoot and create energy (the
/// explicit form returned a 1 m/s drop at 1.69 m/s with e = 0).
///
/// # Example
/// ```
/// use sypka::contact::removed_fraction;
/// assert!((removed_fraction(1e-3) - (1.0 - (-1e-3f64).exp())).abs() < 1e-15);
/// assert!(removed_fraction(1e6) <= 1.0 && removed_fraction(10.0) > 0.998);
/// ```
#[inline(always)]
pub fn removed_fraction<T: Lanes>(s: T) -> T {
    let one = T::splat(1.0);
    let t = one + s * (one + s * (T::splat(0.5) + s * (T::splat(1.0 / 6.0) + s * T::splat(1.0 / 24.0))));
    one - one / t
}

/// α of the unclamped form: √5 β with β = −ln e / √(π² + ln² e) (β = 1 at e = 0).
///
/// # Example
/// ```
/// assert_eq!(sypka::contact::unclamped_alpha(1.0), 0.0);
/// assert!((sypka::contact::unclamped_alpha(0.0) - 5f64.sqrt()).abs() < 1e-12);
/// ```
pub fn unclamped_alpha(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    if e <= 0.0 {
        return 5f64.sqrt();
    }
    let l = e.ln();
    5f64.sqrt() * (-l / (std::f64::consts::PI.powi(2) + l * l).sqrt())
}

/// Restitution of the clamped, dimensionless contact `x'' = −max(0, x^1.5 + α x^¼ x')`,
/// `x(0) = 0`, `x'(0) = 1`, integrated with RK4 (Δτ = 2e-4) to separation; e = −x'(end).
///
/// The scaling `δ = L x`, `t = T τ` with `T² = m*/(k_H √L)`, `L/T = v` removes mass,
/// stiffness and speed, so e depends on α alone.
///
/// # Example
/// ```
/// assert!((sypka::contact::restitution_for_alpha(0.0) - 1.0).abs() < 1e-6);
/// ```
pub fn restitution_for_alpha(alpha: f64) -> f64 {
    let accel = |x: f64, v: f64| -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let f = x * x.sqrt() + alpha * x.sqrt().sqrt() * v;
        -f.max(0.0)
    };
    let h = 2e-4;
    let (mut x, mut v) = (0.0f64, 1.0f64);
    let mut tau = 0.0;
    while tau < 1.0e4 {
        let (k1x, k1v) = (v, accel(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, accel(x + h * k3x, v + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        tau += h;
        if xn <= 0.0 && tau > h {
            return (-vn).max(0.0);
        }
        // Clamped and receding: the force is zero from here on, so the exit speed is known.
        if vn < 0.0 && xn > 0.0 && accel(xn, vn) == 0.0 {
            return -vn;
        }
        x = xn;
        v = vn;
        if v >= 0.0 && x > 0.0 && accel(x, v) == 0.0 && v < 1e-9 {
            return 0.0;
        }
    }
    0.0
}

/// The largest α of the table; its restitution is ≤ 0.01 (used for e = 0).
pub const ALPHA_MAX: f64 = 40.0;

static CACHE: Mutex<Vec<(u64, f64)>> = Mutex::new(Vec::new());

/// α of the clamped model that returns restitution `e` (bisection on
/// [`restitution_for_alpha`], cached by e). e = 1 gives α = 0 exactly; e = 0 gives
/// `ALPHA_MAX` (40).
///
/// # Example
/// ```
/// let a = sypka::contact::alpha_for_restitution(0.5);
/// assert!((sypka::contact::restitution_for_alpha(a) - 0.5).abs() < 1e-6);
/// ```
pub fn alpha_for_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    if e <= 0.0 {
        return ALPHA_MAX;
    }
    let key = e.to_bits();
    if let Some(&(_, a)) = CACHE.lock().unwrap().iter().find(|(k, _)| *k == key) {
        return a;
    }
    let (mut lo, mut hi) = (0.0, ALPHA_MAX);
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if restitution_for_alpha(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-9 {
            break;
        }
    }
    let a = 0.5 * (lo + hi);
    CACHE.lock().unwrap().push((key, a));
    a
}
