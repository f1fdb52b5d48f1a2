//! Rolling-resistance slot (`docs/physics.md` §4).

use crate::lanes::{Lanes, V3};
use serde::{Deserialize, Serialize};

/// Rolling-resistance model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RollingModel {
    /// Constant directional torque (LIGGGHTS `cdt`): −μ_r R* P ω_r/‖ω_r‖.
    Cdt,
    /// Elastic–plastic spring–dashpot (Ai, Chen, Rotter & Ooi, Powder Technol. 206 (2011) 269).
    Epsd,
    /// No rolling resistance (the default when `rolling_friction` is 0).
    #[default]
    None,
}

/// Below this relative rolling rate (rad/s) the `cdt` moment is zero, so that a resting
/// particle does not chatter.
pub const CDT_MIN_RATE: f64 = 1e-6;

/// Constant directional torque on i, N·m: −μ_r R* P ω_r/‖ω_r‖ (0 when ‖ω_r‖ < `CDT_MIN_RATE` (1e-6 rad/s)).
/// `w_r` is the tangential part of ω_i − ω_j (rad/s).
///
/// # Example
/// ```
/// use sypka::{contact::cdt_moment, lanes::V3};
/// let m = cdt_moment(0.1, 0.01, 100.0, V3::new(0.0, 3.0, 0.0));
/// assert!((m.y + 0.1).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn cdt_moment<T: Lanes>(mu_r: T, r_star: T, p: T, w_r: V3<T>) -> V3<T> {
    let w = w_r.length();
    V3::select(w.lt(T::splat(CDT_MIN_RATE)), V3::zero(), w_r * (-mu_r * r_star * p / w))
}

/// EPSD rolling moment on i, N·m; updates the spring moment `m_k` (N·m).
///
/// M_k ← rotate(M_k) − k_r ω_r Δt, capped at M_max = μ_r R* P; damping −C_r ω_r with
/// C_r = η_r 2 √(I_r k_r) while not capped. `k_r` N·m/rad (= 2.25 k_n μ_r² R*²), `c_r` N·m·s.
///
/// # Example
/// ```
/// use sypka::{contact::epsd_moment, lanes::V3};
/// let mut mk = V3::zero();
/// let m = epsd_moment(&mut mk, V3::new(0.0, 0.0, 1.0), V3::new(1.0, 0.0, 0.0), 1e-3, 10.0, 0.0, 1.0);
/// assert!((m.x + 0.01).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn epsd_moment<T: Lanes>(m_k: &mut V3<T>, n: V3<T>, w_r: V3<T>, dt: T, k_r: T, c_r: T, m_max: T) -> V3<T> {
    *m_k = m_k.rotated_into_plane(n) - w_r * (k_r * dt);
    let l2 = m_k.length_squared();
    let capped = l2.gt(m_max * m_max);
    *m_k = V3::select(capped, *m_k * (m_max / l2.sqrt()), *m_k);
    V3::select(capped, *m_k, *m_k - w_r * c_r)
}
