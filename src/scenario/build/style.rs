//! How the run is drawn: the colouring, the speed and size scales, the materials' names
//! and the surfaces' wear laws.

use super::surfaces::Surface;
use crate::materials::Material;
use crate::scenario::spec::Scenario;

/// The drawing style of `s`: speeds scaled by the expected `speed`, sizes from the smallest
/// radius of any material (`smallest`) to `largest`, and the wear law of each surface's
/// material.
pub(super) fn style(
    s: &Scenario,
    materials: &[Material],
    surfaces: &[Surface],
    smallest: &[Option<f64>],
    largest: f64,
    speed: f64,
) -> crate::record::Style {
    let r_lo = smallest.iter().flatten().cloned().fold(f64::INFINITY, f64::min);
    crate::record::Style {
        color_by: s.output.color_by,
        speed_scale: if speed > 0.0 { speed } else { 1.0 },
        size_range: (if r_lo.is_finite() { r_lo } else { 0.0 }, largest),
        materials: materials.iter().map(|m| m.name.clone()).collect(),
        wear_law: surfaces.iter().map(|x| s.materials[&materials[x.material].name].wear.map(|w| (w.coefficient, w.hardness))).collect(),
        contacts: s.output.contacts,
    }
}
