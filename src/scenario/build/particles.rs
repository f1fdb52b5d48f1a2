//! Placed particles: their checks, overlaps between them, and which materials particles
//! can be of.

use super::materials::Materials;
use super::problems::Problems;
use super::templates::Templates;
use crate::math::vec3;
use crate::scenario::spec::{ParticleSpec, Scenario};

/// Refuses placed spheres that overlap beyond `limit` × the smaller radius (coincident
/// ones included, which passed through each other with overlap reported 0), naming both.
/// (Clumps are left to the run's overlap guard: their bounding spheres may overlap.)
pub(super) fn overlapping_particles(pr: &mut Problems, particles: &[ParticleSpec], limit: f64) {
    let mut order: Vec<usize> = (0..particles.len())
        .filter(|&k| vec3(particles[k].position).is_finite() && particles[k].radius > 0.0 && particles[k].shape.is_none())
        .collect();
    order.sort_by(|&a, &b| particles[a].position.0.total_cmp(&particles[b].position.0));
    let r_max = order.iter().map(|&k| particles[k].radius).fold(0.0, f64::max);
    let mut found = 0;
    for (n, &a) in order.iter().enumerate() {
        let (pa, ra) = (vec3(particles[a].position), particles[a].radius);
        for &b in &order[n + 1..] {
            let (pb, rb) = (vec3(particles[b].position), particles[b].radius);
            if pb.x - pa.x > ra + r_max {
                break;
            }
            let delta = ra + rb - pa.distance(pb);
            if delta > limit * ra.min(rb) && found < 10 {
                found += 1;
                let (i, j) = (a.min(b), a.max(b));
                pr.add(
                    format!("particles[{j}].position"),
                    format!(
                        "overlaps particles[{i}] by {:.3} of the smaller radius (max_overlap_ratio {limit}); move them apart",
                        delta / ra.min(rb)
                    ),
                );
            }
        }
    }
}

/// Which materials particles can be of, counted per material (a factory counts 2: it makes
/// many), and the smallest radius of each.
pub(super) struct Occurrence {
    /// Placed particles of each material, plus 2 per factory of it.
    pub(super) count: Vec<usize>,
    /// The smallest radius of each material's particles, placed or inserted.
    pub(super) smallest: Vec<Option<f64>>,
}

/// Checks the placed particles of `s` and counts them by material.
pub(super) fn placed(pr: &mut Problems, s: &Scenario, materials: &Materials, templates: &Templates) -> Occurrence {
    let mut count = vec![0usize; materials.list.len()];
    let mut smallest: Vec<Option<f64>> = vec![None; materials.list.len()];
    for (k, p) in s.particles.iter().enumerate() {
        let path = |f: &str| format!("particles[{k}].{f}");
        pr.positive(path("radius"), p.radius);
        pr.finite(path("position"), p.position);
        pr.finite(path("velocity"), p.velocity);
        pr.finite(path("angular_velocity"), p.angular_velocity);
        let (w, x, y, z) = p.orientation;
        let norm = (w * w + x * x + y * y + z * z).sqrt();
        if !(norm.is_finite() && norm > 1e-12) {
            pr.add(path("orientation"), "not a rotation: give a unit quaternion (w, x, y, z), e.g. (1, 0, 0, 0)");
        } else if p.shape.is_none() && p.orientation != (1.0, 0.0, 0.0, 0.0) {
            pr.add(path("orientation"), "a sphere has no orientation: name a `shape` or leave `orientation` out");
        }
        if let Some(m) = materials.lookup(pr, path("material"), &p.material) {
            count[m] += 1;
            if materials.list[m].rigid {
                pr.add(path("material"), format!("particles cannot be of the rigid material '{}'", p.material));
            }
            let shape = p.shape.as_ref().map(|t| templates.lookup(pr, path("shape"), t));
            // A clump's smallest sphere: its template's scaled to the bounding radius.
            let least = match shape {
                None => Some(p.radius),
                Some(Some(t)) => Some(templates.list[t].smallest_radius() * p.radius / templates.list[t].bounding_radius),
                Some(None) => None,
            };
            if let Some(r) = least.filter(|r| r.is_finite() && *r > 0.0) {
                smallest[m] = Some(smallest[m].map_or(r, |s: f64| s.min(r)));
            }
        }
    }
    Occurrence { count, smallest }
}
