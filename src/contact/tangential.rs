//! Tangential slot: the simplified Mindlin–Deresiewicz spring with history and a Coulomb
//! cap (`PHYSICS.md` §3).

use crate::math::{rotate_into_plane, DVec3};
use serde::{Deserialize, Serialize};

/// Tangential-force model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TangentialModel {
    /// Spring ξ with k_t = 8 G* a, damping γ_t = 2 √(5/6) β_eff √(k_t m*), capped at μ P.
    #[default]
    Mindlin,
    /// As `Mindlin`, and ξ scaled by a_new/a_old when the contact shrinks (Thornton et al. 2013).
    MindlinRescaled,
    /// No tangential force.
    None,
}

/// One step of the tangential spring; returns the force on i (N) and updates `xi` (m).
///
/// 1. rotate ξ into the plane ⟂ `n`, keeping its length; 2. ξ ← ξ + v_t Δt;
/// 3. F* = k_t ξ + γ_t v_t; 4. if ‖F*‖ > `f_max` (= μ P): F = f_max F*/‖F*‖ and ξ truncated
/// so that k_t ξ + γ_t v_t = F.
///
/// `k_t` N/m, `gamma_t` N·s/m, `v_t` m/s, `dt` s, `f_max` N.
///
/// # Example
/// ```
/// use sypka::{contact::mindlin_force, math::DVec3};
/// let mut xi = DVec3::ZERO;
/// let f = mindlin_force(&mut xi, DVec3::Z, DVec3::new(1.0, 0.0, 0.0), 1e-3, 1e5, 0.0, 1e9);
/// assert!((f.x - 100.0).abs() < 1e-9); // stick: k_t v_t Δt
/// let f = mindlin_force(&mut xi, DVec3::Z, DVec3::new(1.0, 0.0, 0.0), 1e-3, 1e5, 0.0, 150.0);
/// assert!((f.x - 150.0).abs() < 1e-9 && (xi.x - 1.5e-3).abs() < 1e-15); // slip at μP
/// ```
#[inline]
pub fn mindlin_force(xi: &mut DVec3, n: DVec3, v_t: DVec3, dt: f64, k_t: f64, gamma_t: f64, f_max: f64) -> DVec3 {
    *xi = rotate_into_plane(*xi, n) + v_t * dt;
    let trial = *xi * k_t + v_t * gamma_t;
    let t2 = trial.length_squared();
    if t2 > f_max * f_max {
        let f = if t2 > 0.0 { trial * (f_max / t2.sqrt()) } else { DVec3::ZERO };
        *xi = if k_t > 0.0 { (f - v_t * gamma_t) / k_t } else { DVec3::ZERO };
        f
    } else {
        trial
    }
}
