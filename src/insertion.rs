//! Particle factories: inlets that generate particles (material, radius) at a mass or
//! count rate and place them (pose, velocity) without overlap — MercuryDPM's
//! generate/place split, LIGGGHTS' `insert/rate/region` with `particledistribution`.

use crate::math::{in_box, DVec3};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// Where a factory places particle centres. Lengths m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    /// A box; whole particles fit inside.
    Box {
        /// Centre, m.
        center: DVec3,
        /// Half extents, m.
        half_extents: DVec3,
    },
    /// A flat disk (centres on the disk).
    Disk {
        /// Centre, m.
        center: DVec3,
        /// Unit normal.
        normal: DVec3,
        /// Radius, m.
        radius: f64,
    },
}

impl Region {
    /// A random centre for a particle of radius `r` (m).
    fn sample(&self, rng: &mut Rng, r: f64) -> DVec3 {
        match *self {
            Region::Box { center, half_extents } => {
                let h = (half_extents - DVec3::splat(r)).max(DVec3::ZERO);
                center + DVec3::new(h.x * (2.0 * rng.uniform() - 1.0), h.y * (2.0 * rng.uniform() - 1.0), h.z * (2.0 * rng.uniform() - 1.0))
            }
            Region::Disk { center, normal, radius } => {
                let (u, v) = normal.any_orthonormal_pair();
                let rho = (radius - r).max(0.0) * rng.uniform().sqrt();
                let phi = std::f64::consts::TAU * rng.uniform();
                center + u * (rho * phi.cos()) + v * (rho * phi.sin())
            }
        }
    }

    /// Bounding box (min, max), m.
    pub fn aabb(&self) -> (DVec3, DVec3) {
        match *self {
            Region::Box { center, half_extents } => (center - half_extents, center + half_extents),
            Region::Disk { center, radius, .. } => (center - DVec3::splat(radius), center + DVec3::splat(radius)),
        }
    }
}

/// How fast a factory inserts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rate {
    /// kg/s.
    Mass(f64),
    /// Particles per second.
    Count(f64),
}

/// What the fractions of a size distribution count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Basis {
    /// Fractions of the number of particles.
    #[default]
    Number,
    /// Fractions of the mass.
    Mass,
}

/// A radius distribution, m.
#[derive(Clone, Debug, PartialEq)]
pub enum RadiusDistribution {
    /// One radius.
    Mono(f64),
    /// Uniform between `min` and `max`.
    Uniform(f64, f64),
    /// Normal (mean, std), truncated to [min, max].
    Normal(f64, f64, f64, f64),
    /// Discrete radii with fractions (normalised).
    Table(Vec<(f64, f64)>),
}

impl RadiusDistribution {
    /// The smallest radius it can produce, m.
    pub fn min(&self) -> f64 {
        match self {
            RadiusDistribution::Mono(r) => *r,
            RadiusDistribution::Uniform(a, _) => *a,
            RadiusDistribution::Normal(_, _, a, _) => *a,
            RadiusDistribution::Table(t) => t.iter().map(|x| x.0).fold(f64::INFINITY, f64::min),
        }
    }

    /// The largest radius it can produce, m.
    pub fn max(&self) -> f64 {
        match self {
            RadiusDistribution::Mono(r) => *r,
            RadiusDistribution::Uniform(_, b) => *b,
            RadiusDistribution::Normal(_, _, _, b) => *b,
            RadiusDistribution::Table(t) => t.iter().map(|x| x.0).fold(0.0, f64::max),
        }
    }

    /// Draws a radius. With `Basis::Mass` the fractions weigh mass, so a radius is kept
    /// with probability (r_min / r)³ (number ∝ mass / r³).
    pub fn sample(&self, basis: Basis, rng: &mut Rng) -> f64 {
        loop {
            let r = match self {
                RadiusDistribution::Mono(r) => return *r,
                RadiusDistribution::Uniform(a, b) => a + (b - a) * rng.uniform(),
                RadiusDistribution::Normal(mean, std, a, b) => {
                    // Truncated by rejection; after 10,000 misses (a window far narrower
                    // than std) the mean, which lies inside [min, max], is used.
                    let mut r = *mean;
                    for _ in 0..10_000 {
                        let x = mean + std * rng.normal();
                        if x >= *a && x <= *b {
                            r = x;
                            break;
                        }
                    }
                    r
                }
                RadiusDistribution::Table(t) => {
                    let total: f64 = t.iter().map(|x| x.1).sum();
                    let mut u = rng.uniform() * total;
                    let mut pick = t[t.len() - 1].0;
                    for (r, f) in t {
                        if u < *f {
                            pick = *r;
                            break;
                        }
                        u -= f;
                    }
                    pick
                }
            };
            if basis == Basis::Number || rng.uniform() < (self.min() / r).powi(3) {
                return r;
            }
        }
    }
}

/// One inlet and its accounting.
///
/// Inserts while the inserted amount is behind `rate × (t − start)` (capped by
/// `total_mass`, stopped at `stop`); a particle that finds no free place after
/// [`PLACEMENT_ATTEMPTS`] tries waits for the next step, and the shortfall is reported.
#[derive(Clone, Debug)]
pub struct Factory {
    /// Name (for logs).
    pub name: String,
    /// Material index.
    pub material: u16,
    /// Density of that material, kg/m³.
    pub density: f64,
    /// Inlet region.
    pub region: Region,
    /// Insertion rate.
    pub rate: Rate,
    /// Radius distribution.
    pub radius: RadiusDistribution,
    /// What its fractions count.
    pub basis: Basis,
    /// Initial velocity, m/s.
    pub velocity: DVec3,
    /// Magnitude of a random velocity added (uniform in a ball), m/s.
    pub velocity_spread: f64,
    /// Initial angular velocity, rad/s.
    pub angular_velocity: DVec3,
    /// Start time, s.
    pub start: f64,
    /// Stop time, s.
    pub stop: f64,
    /// Mass after which it stops, kg.
    pub total_mass: f64,
    /// The clump shapes it makes, with their number fractions (empty: spheres); each
    /// particle's radius is then its clump's bounding radius.
    pub shapes: Vec<FactoryShape>,
    /// What changes while it runs (saved in checkpoints).
    pub state: FactoryState,
}

/// One clump shape a factory makes: its template, what share of the particles by number
/// takes it, and the template's volume and bounding radius (m³, m: the mass of one scaled
/// to bounding radius r is ρ V (r/R_b)³).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FactoryShape {
    /// Template index.
    pub template: u16,
    /// Number fraction (any positive weights; normalised by their sum; a scenario's mass
    /// fractions arrive converted).
    pub fraction: f64,
    /// The template's volume, m³.
    pub volume: f64,
    /// The template's bounding radius, m.
    pub bounding_radius: f64,
    /// Its member spheres (rows in the particle store).
    pub members: usize,
}

/// A particle a factory places: a sphere of `radius`, or its clump `shape` scaled to
/// that bounding radius at `orientation` (uniformly random).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inserted {
    /// The clump's template (the world's index), `None` for a sphere.
    pub template: Option<u16>,
    /// Radius (a clump's bounding radius), m.
    pub radius: f64,
    /// Centre, m.
    pub position: DVec3,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: DVec3,
    /// A clump's orientation (its template frame → world).
    pub orientation: crate::math::DQuat,
    /// Mass, kg.
    pub mass: f64,
}

/// A factory's changing state: its random generator and its accounting.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FactoryState {
    /// Random state.
    pub rng: Rng,
    /// Particles inserted so far.
    pub inserted: u64,
    /// Mass inserted so far, kg.
    pub inserted_mass: f64,
    /// The next particle's radius, drawn but not yet placed, m.
    pub pending: Option<f64>,
    /// Steps in which the region was too crowded to keep the rate.
    pub crowded_steps: u64,
    /// Largest backlog seen, kg.
    pub max_backlog: f64,
}

impl FactoryState {
    /// Nothing inserted yet; random numbers from `seed`.
    pub fn new(seed: u64) -> Self {
        FactoryState { rng: Rng::new(seed), inserted: 0, inserted_mass: 0.0, pending: None, crowded_steps: 0, max_backlog: 0.0 }
    }
}

/// Placement tries per particle per step.
pub const PLACEMENT_ATTEMPTS: usize = 40;

impl Factory {
    /// The shape of the next particle, by the number fractions (`None`: a sphere; one
    /// shape draws no number).
    fn pick_shape(&mut self) -> Option<FactoryShape> {
        match self.shapes.len() {
            0 => None,
            1 => Some(self.shapes[0]),
            _ => {
                let total: f64 = self.shapes.iter().map(|s| s.fraction).sum();
                let mut u = self.state.rng.uniform() * total;
                for s in &self.shapes {
                    if u < s.fraction {
                        return Some(*s);
                    }
                    u -= s.fraction;
                }
                self.shapes.last().copied()
            }
        }
    }

    /// True when the factory has less in than its rate asks for by `t`.
    pub fn behind(&self, t: f64) -> bool {
        if t < self.start || self.state.inserted_mass >= self.total_mass {
            return false;
        }
        let span = t.min(self.stop) - self.start;
        match self.rate {
            Rate::Mass(q) => self.state.inserted_mass < q * span,
            Rate::Count(c) => (self.state.inserted as f64) < (c * span).floor(),
        }
    }

    /// Backlog at `t`, kg (what the rate asks for and is not yet inserted).
    pub fn backlog(&self, t: f64) -> f64 {
        if t < self.start {
            return 0.0;
        }
        let span = t.min(self.stop) - self.start;
        let due = match self.rate {
            Rate::Mass(q) => q * span,
            Rate::Count(c) => {
                (c * span).floor() * crate::particles::sphere_mass(self.density, 0.5 * (self.radius.min() + self.radius.max()))
            }
        };
        (due.min(self.total_mass) - self.state.inserted_mass).max(0.0)
    }

    /// Places what is due at time `t` among the spheres at `x` of radii `r` (m; the
    /// largest radius of all the world's spheres is `largest`, m) with material density
    /// `self.density` into `out`, never overlapping an existing sphere or one placed
    /// before (a clump by its bounding sphere). Returns true when the region was too
    /// crowded. A sphere factory draws the same random numbers as before clumps came.
    pub fn insert(&mut self, t: f64, x: &[DVec3], r: &[f64], largest: f64, out: &mut Vec<Inserted>) -> bool {
        if !self.behind(t) {
            return false;
        }
        let (lo, hi) = self.region.aabb();
        let reach = DVec3::splat(self.radius.max() + largest);
        let mut near: Vec<(DVec3, f64)> =
            x.iter().zip(r).filter(|(&x, _)| in_box(x, lo - reach, hi + reach)).map(|(&x, &r)| (x, r)).collect();
        let mut crowded = false;
        while self.behind(t) {
            let r = match self.state.pending {
                Some(r) => r,
                None => {
                    let r = self.radius.sample(self.basis, &mut self.state.rng);
                    self.state.pending = Some(r);
                    r
                }
            };
            let mut placed = None;
            for _ in 0..PLACEMENT_ATTEMPTS {
                let x = self.region.sample(&mut self.state.rng, r);
                if near.iter().all(|&(y, ry)| y.distance_squared(x) >= (r + ry).powi(2)) {
                    placed = Some(x);
                    break;
                }
            }
            let Some(x) = placed else {
                crowded = true;
                break;
            };
            let mut v = self.velocity;
            if self.velocity_spread > 0.0 {
                let d = loop {
                    let d = DVec3::new(self.state.rng.uniform(), self.state.rng.uniform(), self.state.rng.uniform()) * 2.0 - DVec3::ONE;
                    if d.length_squared() <= 1.0 {
                        break d;
                    }
                };
                v += d * self.velocity_spread;
            }
            let (template, orientation, mass) = match self.pick_shape() {
                None => (None, crate::math::DQuat::IDENTITY, crate::particles::sphere_mass(self.density, r)),
                Some(s) => {
                    // As `Clumps::push` computes it, bit for bit.
                    let mass = self.density * s.volume * (r / s.bounding_radius).powi(3);
                    (Some(s.template), self.state.rng.orientation(), mass)
                }
            };
            out.push(Inserted {
                template,
                radius: r,
                position: x,
                velocity: v,
                angular_velocity: self.angular_velocity,
                orientation,
                mass,
            });
            near.push((x, r));
            self.state.pending = None;
            self.state.inserted += 1;
            self.state.inserted_mass += mass;
        }
        if crowded {
            self.state.crowded_steps += 1;
            self.state.max_backlog = self.state.max_backlog.max(self.backlog(t));
        }
        crowded
    }
}
