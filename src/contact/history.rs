//! Per-contact state that lives as long as the contact (`docs/physics.md` §3–4).

use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// The history of one contact.
///
/// `spring` ξ (m) is the tangential Mindlin spring, kept in the current tangent plane
/// (for the `Incremental` law: the stored tangential force F_t, N);
/// `twist` θ_tw (rad) the twisting angle (for `Incremental`: the stored moment, N·m); `rolling` M_k (N·m) the EPSD rolling spring
/// moment; `contact_radius` a (m) of the previous step (for `MindlinRescaled` and `Incremental`);
/// `unforced_rate` z (m/s) the approach rate −v_n of the previous step less what this
/// contact's own normal force did to it over that step, z = −v_n − Δt P/m* (so that
/// (−v_n − z)/Δt next step is the relative normal acceleration from everything else: gravity
/// and the other contacts; 0 marks a contact seen for the first time).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    /// Tangential spring ξ, m (`Incremental`: the stored force, N).
    pub spring: [f64; 3],
    /// Twist angle θ_tw, rad (`Incremental`: the stored moment, N·m).
    pub twist: f64,
    /// Rolling spring moment M_k, N·m.
    pub rolling: [f64; 3],
    /// Contact radius a of the last step, m.
    pub contact_radius: f64,
    /// Approach rate of the last step without this contact's own normal force, m/s.
    pub unforced_rate: f64,
}

impl ContactHistory {
    /// ξ as a vector.
    #[inline]
    pub fn spring(&self) -> DVec3 {
        DVec3::from_array(self.spring)
    }
    /// M_k as a vector.
    #[inline]
    pub fn rolling(&self) -> DVec3 {
        DVec3::from_array(self.rolling)
    }

    /// True while the contact lasts (it touched, or was about to, at the last step); false
    /// for a fresh or reset history.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.contact_radius > 0.0 || self.unforced_rate != 0.0
    }

    /// The same history seen from the other body (i and j swapped, n reversed): the spring
    /// and the rolling moment change sign; the twist angle about n, measured from either
    /// side, does not.
    pub fn seen_from_other_side(self) -> Self {
        let neg = |v: [f64; 3]| [-v[0], -v[1], -v[2]];
        ContactHistory { spring: neg(self.spring), rolling: neg(self.rolling), ..self }
    }
}

/// The history of one particle–surface contact, matched from step to step by its normal
/// (the best `n_new·n_old` above cos 30°), so that it survives crossing mesh triangles
/// (`docs/parry-surface-contacts.md` §4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceHistory {
    /// Surface index.
    pub surface: u16,
    /// World normal of the last step.
    pub normal: [f64; 3],
    /// Contact state.
    pub state: ContactHistory,
}
