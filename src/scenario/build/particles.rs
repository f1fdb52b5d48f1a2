//! Placed particles: their checks, overlaps between them, and which materials particles
//! can be of.

use super::materials::Materials;
use super::problems::Problems;
use crate::math::vec3;
use crate::scenario::spec::{ParticleSpec, Scenario};

/// Refuses placed particles that overlap beyond `limit` × the smaller radius (coincident
/// ones included, which passed through each other with overlap reported 0), naming both.
pub(super) fn overlapping_particles(pr: &mut Problems, particles: &[ParticleSpec], limit: f64) {
    let mut order: Vec<usize> =
        (0..particles.len()).filter(|&k| vec3(particles[k].position).is_finite() && particles[k].radius > 0.0).collect();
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
pub(super) fn placed(pr: &mut Problems, s: &Scenario, materials: &Materials) -> Occurrence {
    let mut count = vec![0usize; materials.list.len()];
    let mut smallest: Vec<Option<f64>> = vec![None; materials.list.len()];
    for (k, p) in s.particles.iter().enumerate() {
        let path = |f: &str| format!("particles[{k}].{f}");
        pr.positive(path("radius"), p.radius);
        pr.finite(path("position"), p.position);
        pr.finite(path("velocity"), p.velocity);
        pr.finite(path("angular_velocity"), p.angular_velocity);
        if let Some(m) = materials.lookup(pr, path("material"), &p.material) {
            count[m] += 1;
            if materials.list[m].rigid {
                pr.add(path("material"), format!("particles cannot be of the rigid material '{}'", p.material));
            }
            if p.radius.is_finite() && p.radius > 0.0 {
                smallest[m] = Some(smallest[m].map_or(p.radius, |r: f64| r.min(p.radius)));
            }
        }
    }
    Occurrence { count, smallest }
}
