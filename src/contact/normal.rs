//! Normal slot: Hertz's elastic force from the surface curvatures (the paper's eq. 1).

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
/// `t_c = 2.868 (m*² / (R* E*² v))^(1/5)` (`PHYSICS.md` §5). `v` the normal approach speed, m/s.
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
