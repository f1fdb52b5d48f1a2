//! Factories: their checks and the inserters they become, and the largest radius placed
//! or inserted.

use super::materials::Materials;
use super::particles::Occurrence;
use super::problems::Problems;
use super::templates::Templates;
use crate::insertion::{Basis, Factory, FactoryShape, FactoryState, RadiusDistribution, Rate, Region};
use crate::math::{vec3, DVec3};
use crate::scenario::spec::{BasisSpec, DistributionSpec, FactorySpec, ParticleSpec, RateSpec, RegionSpec, Scenario};

/// The factories made, and the fastest speed they insert at.
pub(super) struct Factories {
    /// The factories, in scenario order (those of an unknown material left out).
    pub(super) list: Vec<Factory>,
    /// The fastest insertion speed: velocity plus spread.
    pub(super) speed: f64,
}

/// Checks the factories of `s` and makes them; each counts towards its material in
/// `occurrence`.
pub(super) fn factories(
    pr: &mut Problems,
    s: &Scenario,
    materials: &Materials,
    templates: &Templates,
    occurrence: &mut Occurrence,
) -> Factories {
    let Occurrence { count, smallest } = occurrence;
    let mut factories = Vec::new();
    let mut factory_speed: f64 = 0.0;
    for (k, f) in s.factories.iter().enumerate() {
        let path = |x: &str| format!("factories[{k}].{x}");
        let m = materials.lookup(pr, path("material"), &f.material);
        let region = match f.region {
            RegionSpec::Box { center, half_extents } => {
                pr.finite(path("region.center"), center);
                pr.positive(path("region.half_extents.0"), half_extents.0);
                pr.positive(path("region.half_extents.1"), half_extents.1);
                pr.positive(path("region.half_extents.2"), half_extents.2);
                Region::Box { center: vec3(center), half_extents: vec3(half_extents) }
            }
            RegionSpec::Disk { center, normal, radius } => {
                pr.finite(path("region.center"), center);
                pr.direction(path("region.normal"), normal);
                pr.positive(path("region.radius"), radius);
                Region::Disk { center: vec3(center), normal: vec3(normal).normalize_or(DVec3::Z), radius }
            }
        };
        let rate = match f.rate {
            RateSpec::Mass(q) => {
                pr.positive(path("rate"), q);
                Rate::Mass(q)
            }
            RateSpec::Count(c) => {
                pr.positive(path("rate"), c);
                Rate::Count(c)
            }
        };
        let radius = match &f.radius {
            DistributionSpec::Mono(r) => {
                pr.positive(path("radius"), *r);
                RadiusDistribution::Mono(*r)
            }
            DistributionSpec::Uniform { min, max } => {
                pr.positive(path("radius.min"), *min);
                pr.positive(path("radius.max"), *max);
                // Written negated so that a NaN fails it too.
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                if !(max >= min) {
                    pr.add(path("radius.max"), format!("must be ≥ min ({min}), got {max}"));
                }
                RadiusDistribution::Uniform(*min, *max)
            }
            DistributionSpec::Normal { mean, std, min, max } => {
                pr.positive(path("radius.mean"), *mean);
                pr.positive(path("radius.std"), *std);
                pr.positive(path("radius.min"), *min);
                pr.positive(path("radius.max"), *max);
                if !(max >= min && *mean <= *max && *mean >= *min) {
                    pr.add(path("radius"), format!("needs min ≤ mean ≤ max, got {min}, {mean}, {max}"));
                }
                RadiusDistribution::Normal(*mean, *std, *min, *max)
            }
            DistributionSpec::Table(t) => {
                if t.is_empty() {
                    pr.add(path("radius"), "a Table needs at least one (radius, fraction)");
                }
                for (j, (r, fr)) in t.iter().enumerate() {
                    pr.positive(format!("factories[{k}].radius[{j}].0"), *r);
                    if !(fr.is_finite() && *fr >= 0.0) {
                        pr.add(format!("factories[{k}].radius[{j}].1"), format!("a fraction must be ≥ 0, got {fr}"));
                    }
                }
                if !t.is_empty() && t.iter().map(|x| x.1).sum::<f64>() <= 0.0 {
                    pr.add(path("radius"), "the fractions sum to zero");
                }
                RadiusDistribution::Table(t.clone())
            }
        };
        pr.finite(path("velocity"), f.velocity);
        pr.finite(path("angular_velocity"), f.angular_velocity);
        if !(f.velocity_spread.is_finite() && f.velocity_spread >= 0.0) {
            pr.add(path("velocity_spread"), format!("must be ≥ 0, got {}", f.velocity_spread));
        }
        if !f.start.is_finite() || f.start < 0.0 {
            pr.add(path("start"), format!("must be ≥ 0, got {}", f.start));
        }
        if let Some(stop) = f.stop {
            // Written negated so that a NaN fails it too.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(stop > f.start) {
                pr.add(path("stop"), format!("must be after start ({}), got {stop}", f.start));
            }
        }
        if let Some(tm) = f.total_mass {
            pr.positive(path("total_mass"), tm);
        }
        factory_speed = factory_speed.max(vec3(f.velocity).length() + f.velocity_spread);
        let shapes = shapes(pr, k, f, templates);
        let Some(m) = m else { continue };
        count[m] += 2;
        // A clump's smallest sphere: its template's smallest member at the smallest scale.
        let least_member = shapes.iter().map(|s| {
            let t = &templates.list[s.template as usize];
            t.smallest_radius() / t.bounding_radius
        });
        let rmin = radius.min() * least_member.fold(if shapes.is_empty() { 1.0 } else { f64::INFINITY }, f64::min);
        if rmin.is_finite() && rmin > 0.0 {
            smallest[m] = Some(smallest[m].map_or(rmin, |r: f64| r.min(rmin)));
        }
        factories.push(Factory {
            name: f.name.clone().unwrap_or_else(|| format!("factories[{k}]")),
            material: m as u16,
            density: materials.list[m].density,
            region,
            rate,
            radius,
            basis: match f.basis {
                BasisSpec::Number => Basis::Number,
                BasisSpec::Mass => Basis::Mass,
            },
            velocity: vec3(f.velocity),
            velocity_spread: f.velocity_spread,
            angular_velocity: vec3(f.angular_velocity),
            start: f.start,
            stop: f.stop.unwrap_or(f64::INFINITY),
            total_mass: f.total_mass.unwrap_or(f64::INFINITY),
            shapes,
            state: FactoryState::new(f.seed),
        });
    }
    Factories { list: factories, speed: factory_speed }
}

/// The largest radius of the placed particles and of what the factories insert.
pub(super) fn largest_radius(particles: &[ParticleSpec], factories: &[Factory]) -> f64 {
    particles.iter().map(|p| p.radius).chain(factories.iter().map(|f| f.radius.max())).filter(|r| r.is_finite()).fold(0.0, f64::max)
}

/// The clump shapes of factory `k` (`shape`, or the `shapes` mixture), checked.
fn shapes(pr: &mut Problems, k: usize, f: &FactorySpec, templates: &Templates) -> Vec<FactoryShape> {
    let path = |x: &str| format!("factories[{k}].{x}");
    if f.shape.is_some() && !f.shapes.is_empty() {
        pr.add(path("shapes"), "give `shape` or `shapes`, not both");
        return Vec::new();
    }
    let given: Vec<(String, String, f64)> = match &f.shape {
        Some(name) => vec![(path("shape"), name.clone(), 1.0)],
        None => f.shapes.iter().enumerate().map(|(j, (name, fr))| (format!("factories[{k}].shapes[{j}]"), name.clone(), *fr)).collect(),
    };
    let mut out = Vec::new();
    for (at, name, fraction) in given {
        if !(fraction.is_finite() && fraction > 0.0) {
            pr.add(at.clone(), format!("a fraction must be > 0, got {fraction}"));
        }
        if let Some(t) = templates.lookup(pr, at, &name) {
            let template = &templates.list[t];
            let (volume, bounding_radius, members) = (template.volume, template.bounding_radius, template.members.len());
            // By mass: one clump of bounding radius r weighs ρ V (r/R_b)³, and every shape
            // draws r from the same distribution, so a mass fraction f is the number
            // weight f R_b³ / V.
            let fraction = match f.shapes_basis {
                BasisSpec::Number => fraction,
                BasisSpec::Mass => fraction * bounding_radius.powi(3) / volume,
            };
            out.push(FactoryShape { template: t as u16, fraction, volume, bounding_radius, members });
        }
    }
    out
}
