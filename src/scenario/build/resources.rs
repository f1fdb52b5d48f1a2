//! Resources a run needs: the peak particle count and memory estimate, and the check
//! against the memory the system has.

use super::surfaces::Surface;
use crate::insertion::{Factory, Rate};
use crate::scenario::spec::Scenario;
use crate::surfaces::SurfaceShape;

/// Memory per particle assumed by the estimate, bytes: the store (~200 B), neighbour list
/// and histories (~250 B, twice that while the list is rebuilt), output frames in flight
/// (~300 B), with a margin; the measured figure is 0.8–1.4 KB (see the README's
/// Performance section).
pub const BYTES_PER_PARTICLE: f64 = 2048.0;

/// Memory the system can still give, bytes (`MemAvailable` of `/proc/meminfo`), if known.
pub fn available_memory() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/meminfo").ok()?;
    let l = s.lines().find(|l| l.starts_with("MemAvailable:"))?;
    Some(l.split_whitespace().nth(1)?.parse::<f64>().ok()? * 1024.0)
}

/// What a run is estimated to need at its peak.
pub(super) struct Estimate {
    /// Estimated peak particle count (placed + what the factories insert over the run).
    pub(super) peak_particles: f64,
    /// Estimated peak memory, bytes.
    pub(super) memory_bytes: f64,
}

/// Estimates the peak particle count of `s` (placed particles and what `factories` insert
/// over the run) and the memory it takes, with the triangles of the `surfaces`' meshes.
pub(super) fn estimate(s: &Scenario, factories: &[Factory], surfaces: &[Surface]) -> Estimate {
    // Placed clumps are counted as one sphere each (a few, next to what factories make).
    let (mut peak, mut spheres) = (s.particles.len() as f64, s.particles.len() as f64);
    for f in factories {
        let span = (f.stop.min(s.duration) - f.start).max(0.0);
        let r = 0.5 * (f.radius.min() + f.radius.max());
        // A clump mixture: its mean mass (ρ V (r/R_b)³) and member count by number.
        let (m, members) = if f.shapes.is_empty() {
            (crate::particles::sphere_mass(f.density, r), 1.0)
        } else {
            let total: f64 = f.shapes.iter().map(|x| x.fraction).sum();
            let mean = |g: &dyn Fn(&crate::insertion::FactoryShape) -> f64| f.shapes.iter().map(|x| x.fraction * g(x)).sum::<f64>() / total;
            (mean(&|x| f.density * x.volume * (r / x.bounding_radius).powi(3)), mean(&|x| x.members as f64))
        };
        let by_rate = match f.rate {
            Rate::Mass(q) => q * span / m,
            Rate::Count(c) => c * span,
        };
        let n = by_rate.min(f.total_mass / m);
        (peak, spheres) = (peak + n, spheres + n * members);
    }
    let triangles: usize = surfaces
        .iter()
        .map(|x| match &x.shape {
            SurfaceShape::Mesh(m) => m.as_trimesh().map_or(0, |t| t.num_triangles()),
            _ => 0,
        })
        .sum();
    let memory = spheres * BYTES_PER_PARTICLE + triangles as f64 * 250.0 + 64e6;
    Estimate { peak_particles: peak, memory_bytes: memory }
}

impl Estimate {
    /// Refuses a run whose estimated memory will not fit (more than 80 % of what is
    /// available), with a sentence naming the numbers.
    pub(super) fn check(&self) -> Result<(), String> {
        let Some(avail) = available_memory() else { return Ok(()) };
        if self.memory_bytes > 0.8 * avail || !self.peak_particles.is_finite() {
            return Err(format!(
                "this run needs about {:.1} GB ({:.3e} particles at peak); the machine has {:.1} GB available: \
                 lower the factory rates or the duration, or pass --force to run anyway",
                self.memory_bytes / 1e9,
                self.peak_particles,
                avail / 1e9
            ));
        }
        Ok(())
    }
}
