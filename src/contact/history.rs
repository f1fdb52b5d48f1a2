//! Per-contact state that lives as long as the contact (`PHYSICS.md` §3–4).

use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// The history of one contact.
///
/// `spring` ξ (m) is the tangential Mindlin spring, kept in the current tangent plane;
/// `twist` θ_tw (rad) the twisting angle; `rolling` M_k (N·m) the EPSD rolling spring
/// moment; `contact_radius` a (m) of the previous step (for `MindlinRescaled`); `normal`
/// the contact normal of the previous step (surface contacts are matched by it across
/// mesh triangles).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    /// Tangential spring ξ, m.
    pub spring: [f64; 3],
    /// Twist angle θ_tw, rad.
    pub twist: f64,
    /// Rolling spring moment M_k, N·m.
    pub rolling: [f64; 3],
    /// Contact radius a of the last step, m.
    pub contact_radius: f64,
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
}

/// Histories of particle–particle contacts as flat arrays sorted by the pair's ids
/// (lower id first), carried from step to step by a merge walk (no hash map).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PairHistory {
    /// (id_i, id_j) with id_i < id_j, ascending.
    pub keys: Vec<(u32, u32)>,
    /// The history of each key.
    pub state: Vec<ContactHistory>,
}

/// The history of one particle–surface contact, matched from step to step by its normal
/// (the best `n_new·n_old` above cos 30°), so that it survives crossing mesh triangles
/// (`notes/parry-surface-contacts.md` §4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceHistory {
    /// Surface index.
    pub surface: u16,
    /// World normal of the last step.
    pub normal: [f64; 3],
    /// Contact state.
    pub state: ContactHistory,
}
