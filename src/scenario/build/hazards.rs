//! What a valid scenario would fail at once: particles placed overlapping a working
//! surface, and factory regions whose particles would. `check` and `run` refuse them (exit
//! 2) unless `--force`; each names its field and what to change. (A factory region inside a
//! solid box ran into "contact too soft or time step too large".) A step too long for the
//! contacts is refused on its own (`time_step.rs`: unstable springs, with the step to use).

use super::problems::Problems;
use crate::insertion::Region;
use crate::math::DVec3;
use crate::scenario::spec::Scenario;
use crate::surfaces::{MeshScratch, SurfaceSet};
use crate::world::World;

/// Overlaps below this share of the radius are contacts at rest (a sphere placed on a
/// floor at its radius, rounded), not hazards.
const OVERLAP_TOLERANCE: f64 = 0.01;

/// The most places a factory region is probed at.
const MAX_PROBES: usize = 20_000;

/// The hazards of the scenario `s`, built into `world`, reported into `pr`.
pub(super) fn hazards(pr: &mut Problems, s: &Scenario, world: &World) {
    let surfaces = &world.surfaces;
    let mut scratch = MeshScratch::default();
    // The placed particles' spheres are the world's first rows, in the scenario's order
    // (a clump's members one after another).
    let (placed, mut row) = (&world.particles, 0);
    for (k, p) in s.particles.iter().enumerate() {
        let spheres = match &p.shape {
            Some(_) => world.templates[world.clumps.template[placed.clump[row] as usize] as usize].members.len(),
            None => 1,
        };
        for i in row..row + spheres {
            let (c, r) = (placed.position[i], placed.radius[i]);
            for (name, depth) in overlaps(surfaces, c, r, &mut scratch) {
                let what = if p.shape.is_some() {
                    format!("a sphere of the clump (radius {r:.4} m)")
                } else {
                    format!("the particle (radius {r} m)")
                };
                pr.add(
                    format!("particles[{k}].position"),
                    format!(
                        "{what} overlaps surface '{name}' by {:.3} mm{}: move it clear of the surface",
                        1e3 * depth,
                        if depth > r { ", its centre inside" } else { "" }
                    ),
                );
            }
        }
        row += spheres;
    }
    for (k, f) in world.factories.iter().enumerate() {
        let r = f.radius.max();
        let probes = probes(&f.region, r, f.radius.min());
        let mut worst: Vec<(String, usize, f64)> = Vec::new();
        for c in &probes {
            for (name, depth) in overlaps(surfaces, *c, r, &mut scratch) {
                match worst.iter_mut().find(|w| w.0 == name) {
                    Some(w) => {
                        w.1 += 1;
                        w.2 = w.2.max(depth);
                    }
                    None => worst.push((name, 1, depth)),
                }
            }
        }
        for (name, hits, depth) in worst {
            pr.add(
                format!("factories[{k}].region"),
                format!(
                    "{:.0} % of the places it puts particles (radius up to {r} m) overlap surface '{name}', by up to {:.1} mm: move the region clear of the surface or shrink it",
                    (100.0 * hits as f64 / probes.len() as f64).max(1.0),
                    1e3 * depth
                ),
            );
        }
    }
}

/// Each surface a sphere at `c` of radius `r` overlaps by more than the tolerance, with
/// the largest overlap, m.
fn overlaps(surfaces: &SurfaceSet, c: DVec3, r: f64, scratch: &mut MeshScratch) -> Vec<(String, f64)> {
    let mut found = Vec::new();
    let mut out = Vec::new();
    for (s, surf) in surfaces.surfaces.iter().enumerate() {
        out.clear();
        surfaces.contacts(s, c, r, scratch, &mut out);
        let depth = out.iter().map(|k| k.delta).fold(0.0, f64::max);
        if depth > OVERLAP_TOLERANCE * r {
            found.push((surf.name.clone(), depth));
        }
    }
    found
}

/// Where a factory's region can put the centre of a particle of radius `r` (as
/// `Region::sample` does), on a grid of at most [`MAX_PROBES`] points no coarser than the
/// smallest radius `r_min` where that allows.
fn probes(region: &Region, r: f64, r_min: f64) -> Vec<DVec3> {
    // Odd counts, so that the centre is probed (a small disk's only place).
    let steps = |length: f64, per: f64| {
        let n = ((length / r_min.max(1e-9)).ceil() as usize).clamp(1, per as usize - 1) + 1;
        n + (1 - n % 2)
    };
    let at = |k: usize, n: usize| if n > 1 { 2.0 * k as f64 / (n - 1) as f64 - 1.0 } else { 0.0 };
    match *region {
        Region::Box { center, half_extents } => {
            let h = (half_extents - DVec3::splat(r)).max(DVec3::ZERO);
            let per = (MAX_PROBES as f64).cbrt();
            let (nx, ny, nz) = (steps(2.0 * h.x, per), steps(2.0 * h.y, per), steps(2.0 * h.z, per));
            let mut v = Vec::with_capacity(nx * ny * nz);
            for i in 0..nx {
                for j in 0..ny {
                    for k in 0..nz {
                        v.push(center + DVec3::new(h.x * at(i, nx), h.y * at(j, ny), h.z * at(k, nz)));
                    }
                }
            }
            v
        }
        Region::Disk { center, normal, radius } => {
            let (u, w) = normal.any_orthonormal_pair();
            let rho = (radius - r).max(0.0);
            let n = steps(2.0 * rho, (MAX_PROBES as f64).sqrt());
            let mut v = Vec::with_capacity(n * n);
            for i in 0..n {
                for j in 0..n {
                    let (a, b) = (at(i, n), at(j, n));
                    if a * a + b * b <= 1.0 + 1e-12 {
                        v.push(center + u * (rho * a) + w * (rho * b));
                    }
                }
            }
            v
        }
    }
}
