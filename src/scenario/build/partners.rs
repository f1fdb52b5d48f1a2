//! Which materials can meet: each such pair must have an interaction, and they are the
//! partners the time step is chosen for.

use super::particles::Occurrence;
use super::problems::Problems;
use super::surfaces::Surface;
use crate::integrate::Partner;
use crate::materials::Material;

/// Checks that every pair of materials that can meet (particles of both, or particles and
/// a surface) has an interaction (`given`, as the interactions left it) and returns them
/// as time-step partners.
pub(super) fn partners(
    pr: &mut Problems,
    materials: &[Material],
    given: &[bool],
    occurrence: &Occurrence,
    surfaces: &[Surface],
) -> Vec<Partner> {
    let Occurrence { count, smallest } = occurrence;
    // Every pair that can meet must be given.
    let mut partners = Vec::new();
    for a in 0..materials.len() {
        if count[a] == 0 {
            continue;
        }
        for b in a..materials.len() {
            let meet = if a == b { count[a] >= 2 } else { count[b] > 0 };
            if meet {
                partners.push(Partner { material: b, radius: smallest[b] });
                if !given[a * materials.len() + b] {
                    pr.add(
                        "interactions",
                        format!(
                            "missing interaction between '{}' and '{}' (particles of both can occur)",
                            materials[a].name, materials[b].name
                        ),
                    );
                }
            }
        }
    }
    let mut seen = vec![false; materials.len()];
    for (k, Surface { material: m, .. }) in surfaces.iter().enumerate() {
        for a in 0..materials.len() {
            if count[a] > 0 && !given[a * materials.len() + *m] {
                pr.add(
                    format!("surfaces[{k}].material"),
                    format!(
                        "missing interaction between '{}' (particles) and '{}' (surface '{}')",
                        materials[a].name, materials[*m].name, surfaces[k].name
                    ),
                );
            }
        }
        if !seen[*m] {
            seen[*m] = true;
            partners.push(Partner { material: *m, radius: None });
        }
    }
    partners
}
