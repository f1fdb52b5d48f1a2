//! Scenario → World, with validation that reports every problem at once.

use super::line_of;
use super::spec::*;
use crate::contact::{ContactLaw, PairProperties, PairTable, RollingModel};
use crate::error::{Error, InputError};
use crate::insertion::{Basis, Factory, FactoryState, RadiusDistribution, Rate, Region};
use crate::integrate::{choose_time_step, Partner, TimeStepReport, TimeStepRule};
use crate::materials::Material;
use crate::math::{vec3, DQuat, DVec3};
use crate::sensors::{FlowSensor, SensorShape};
use crate::surfaces::{mesh_io, mesh_shape, Active, Motion, SurfaceShape};
use crate::world::Sink;
use crate::world::World;
use parry3d_f64::math::Pose;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A built scenario: the world and how to run and record it.
pub struct Built {
    /// The scenario's name.
    pub name: String,
    /// The world at t = 0.
    pub world: World,
    /// How long to run and what to record when.
    pub plan: crate::simulation::RunPlan,
    /// Output file from the scenario (relative to the current folder).
    pub output: PathBuf,
    /// The derived time-step numbers.
    pub report: TimeStepReport,
    /// Warnings to print before running.
    pub warnings: Vec<String>,
    /// Estimated peak particle count (placed + what the factories insert over the run).
    pub peak_particles: f64,
    /// Estimated peak memory, bytes.
    pub memory_bytes: f64,
    /// How the run is drawn.
    pub style: crate::record::Style,
    /// The files the scenario was read from: itself and every mesh (no output may land on
    /// one of them).
    pub inputs: Vec<PathBuf>,
    /// FNV-1a of the scenario as parsed, its duration and outputs left out: what a
    /// checkpoint must match to be resumed.
    pub fingerprint: u64,
}

/// Memory per particle assumed by the estimate, bytes: the store (~200 B), neighbour list
/// and histories (~250 B, twice that while the list is rebuilt), output frames in flight
/// (~300 B), with a margin; the measured figure is 0.8–1.4 KB (see the README's
/// Performance section).
pub const BYTES_PER_PARTICLE: f64 = 2048.0;

/// The most steps a run may take (10¹²: years at any speed).
const MAX_STEPS: u64 = 1_000_000_000_000;

/// Refuses placed particles that overlap beyond `limit` × the smaller radius (coincident
/// ones included, which passed through each other with overlap reported 0), naming both.
fn overlapping_particles(pr: &mut Problems, particles: &[ParticleSpec], limit: f64) {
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

/// Memory the system can still give, bytes (`MemAvailable` of `/proc/meminfo`), if known.
pub fn available_memory() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/meminfo").ok()?;
    let l = s.lines().find(|l| l.starts_with("MemAvailable:"))?;
    Some(l.split_whitespace().nth(1)?.parse::<f64>().ok()? * 1024.0)
}

impl Built {
    /// Refuses a run whose estimated memory will not fit (more than 80 % of what is
    /// available), with a sentence naming the numbers.
    pub fn check_resources(&self) -> Result<(), String> {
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

/// Reads and parses a scenario file; returns the scenario and its source text.
pub fn load(path: &Path) -> Result<(Scenario, String), Error> {
    load_with(path, &[])
}

/// Reads a scenario file, applies `PATH=VALUE` overrides (RON values, e.g.
/// `duration=0.5`, `factories[0].rate=Mass(25.0)`, `materials.ore.density=2600`) and parses it.
pub fn load_with(path: &Path, sets: &[String]) -> Result<(Scenario, String), Error> {
    let unreadable =
        |message: String| Error::Input(vec![InputError { file: path.into(), line: None, column: None, path: String::new(), message }]);
    let bytes = crate::files::read_input(path, "scenario", crate::files::MAX_SCENARIO_BYTES).map_err(unreadable)?;
    let mut src = String::from_utf8(bytes).map_err(|e| unreadable(format!("the scenario is not UTF-8 text: {e}")))?;
    let mut problems = Vec::new();
    for set in sets {
        let (p, v) = match set.split_once('=') {
            Some((p, v)) => (p.trim(), v.trim()),
            None => {
                problems.push(format!("--set {set}: expected PATH=VALUE"));
                continue;
            }
        };
        match super::set_value(&src, p, v) {
            Ok(s) => src = s,
            Err(e) => problems.push(e),
        }
    }
    if !problems.is_empty() {
        return Err(Error::Input(
            problems
                .into_iter()
                .map(|message| InputError { file: path.into(), line: None, column: None, path: String::new(), message })
                .collect(),
        ));
    }
    let s = parse(&src, path)?;
    Ok((s, src))
}

/// Parses RON source; a syntax or type error names the file, line, column and field path.
pub fn parse(src: &str, file: &Path) -> Result<Scenario, Error> {
    let err =
        |line, column, path: String, message: String| Error::Input(vec![InputError { file: file.into(), line, column, path, message }]);
    let opts = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let mut de = ron::Deserializer::from_str_with_options(src, &opts)
        .map_err(|e| err(Some(e.span.start.line), Some(e.span.start.col), String::new(), e.code.to_string()))?;
    let value: Result<Scenario, _> = serde_path_to_error::deserialize(&mut de);
    match value {
        Ok(v) => {
            de.end().map_err(|e| {
                let s = de.span_error(e);
                err(Some(s.span.start.line), Some(s.span.start.col), String::new(), s.code.to_string())
            })?;
            Ok(v)
        }
        Err(e) => {
            let path = e.path().to_string();
            let path = if path == "." || path == "?" { String::new() } else { path };
            let s = de.span_error(e.into_inner());
            Err(err(Some(s.span.start.line), Some(s.span.start.col), path, s.code.to_string()))
        }
    }
}

struct Problems<'a> {
    file: &'a Path,
    src: &'a str,
    list: Vec<InputError>,
}

impl Problems<'_> {
    fn add(&mut self, path: impl Into<String>, message: impl Into<String>) {
        let path = path.into();
        let line = line_of(self.src, &path);
        self.list.push(InputError { file: self.file.into(), line, column: None, path, message: message.into() });
    }
    fn positive(&mut self, path: impl Into<String>, x: f64) {
        if !x.is_finite() {
            self.add(path, format!("must be a finite number, got {x}"));
        } else if x <= 0.0 {
            self.add(path, format!("must be positive, got {x}"));
        }
    }
    /// A box given by its corners: both finite, `max` above `min` on every axis.
    fn bounds(&mut self, path: &str, min: Triple, max: Triple) {
        self.finite(format!("{path}.min"), min);
        self.finite(format!("{path}.max"), max);
        if !(max.0 > min.0 && max.1 > min.1 && max.2 > min.2) {
            self.add(path, "max must exceed min in x, y and z");
        }
    }

    fn finite(&mut self, path: impl Into<String>, t: Triple) {
        if !(t.0.is_finite() && t.1.is_finite() && t.2.is_finite()) {
            self.add(path, format!("must be finite, got ({}, {}, {})", t.0, t.1, t.2));
        }
    }
    fn direction(&mut self, path: impl Into<String>, t: Triple) {
        let path = path.into();
        let v = vec3(t);
        if !v.is_finite() {
            self.add(path, format!("must be finite, got ({}, {}, {})", t.0, t.1, t.2));
        } else if v.length() < 1e-12 {
            self.add(path, "must be a non-zero direction");
        }
    }
}

/// Rotation of a pose: degrees about x, then y, then z.
fn rotation_xyz(deg: Triple) -> DQuat {
    let r = |d: f64| d.to_radians();
    DQuat::from_rotation_z(r(deg.2)) * DQuat::from_rotation_y(r(deg.1)) * DQuat::from_rotation_x(r(deg.0))
}

fn pose_of(p: Option<PoseSpec>) -> Pose {
    let p = p.unwrap_or_default();
    Pose::from_parts(vec3(p.translation), rotation_xyz(p.rotation))
}

/// Validates `s` (from `file`, source `src`) and builds its world. `output` overrides the
/// scenario's output file.
pub fn build(s: &Scenario, src: &str, file: &Path) -> Result<Built, Error> {
    let mut pr = Problems { file, src, list: Vec::new() };
    if s.version != 1 {
        pr.add("version", format!("unsupported version {} (this Sypka reads version 1)", s.version));
    }
    pr.finite("gravity", s.gravity);
    pr.positive("duration", s.duration);
    match s.time_step {
        TimeStepSpec::Auto { fraction } => {
            if !(fraction.is_finite() && fraction > 0.0 && fraction <= 1.0) {
                pr.add("time_step.fraction", format!("must be in (0, 1], got {fraction}"));
            }
        }
        TimeStepSpec::Fixed(dt) => pr.positive("time_step", dt),
    }
    pr.positive("output.frame_rate", s.output.frame_rate);
    pr.positive("output.stats_rate", s.output.stats_rate);
    for (name, rate) in [("output.frame_rate", s.output.frame_rate), ("output.stats_rate", s.output.stats_rate)] {
        if rate * s.duration > 1e9 {
            pr.add(name, format!("{rate} per second over {} s is more than 10⁹ samples", s.duration));
        }
    }
    if let Some(c) = s.output.checkpoint_every {
        if c > 0.0 && s.duration / c > 1e9 {
            pr.add("output.checkpoint_every", format!("{c} s over {} s is more than 10⁹ checkpoints", s.duration));
        }
        pr.positive("output.checkpoint_every", c);
    }
    if s.surfaces.len() > 60_000 {
        pr.add("surfaces", format!("{} surfaces; at most 60,000 (merge them into meshes)", s.surfaces.len()));
    }
    pr.positive("max_overlap_ratio", s.max_overlap_ratio);
    if let Some(v) = s.expected_speed {
        pr.positive("expected_speed", v);
    }

    // Materials, in name order.
    let names: Vec<&String> = s.materials.keys().collect();
    let index: BTreeMap<&str, usize> = names.iter().enumerate().map(|(i, n)| (n.as_str(), i)).collect();
    let mut materials = Vec::new();
    for (name, m) in &s.materials {
        let p = |f: &str| format!("materials.{name}.{f}");
        pr.positive(p("density"), m.density);
        pr.positive(p("youngs_modulus"), m.youngs_modulus);
        if let Some(w) = m.wear {
            pr.positive(p("wear.coefficient"), w.coefficient);
            pr.positive(p("wear.hardness"), w.hardness);
        }
        if !(m.poisson_ratio.is_finite() && m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
            pr.add(p("poisson_ratio"), format!("must be in (-1, 0.5), got {}", m.poisson_ratio));
        }
        materials.push(Material {
            name: name.clone(),
            density: m.density,
            youngs_modulus: m.youngs_modulus,
            poisson_ratio: m.poisson_ratio,
            rigid: m.rigid,
        });
    }
    let lookup = |pr: &mut Problems, path: String, name: &str| -> Option<usize> {
        let i = index.get(name).copied();
        if i.is_none() {
            let known: Vec<&str> = index.keys().copied().collect();
            pr.add(path, format!("unknown material '{name}' (defined: {})", known.join(", ")));
        }
        i
    };

    // Names that key topics and logs are unique (two sensors of one name interleaved their
    // series in one topic).
    for (what, names) in [
        ("surfaces", s.surfaces.iter().map(|x| x.name.as_str()).collect::<Vec<_>>()),
        ("sensors", s.sensors.iter().map(|x| x.name.as_str()).collect()),
        ("sinks", s.sinks.iter().map(|x| x.name.as_str()).collect()),
    ] {
        for (k, n) in names.iter().enumerate() {
            if let Some(j) = names[..k].iter().position(|m| m == n) {
                pr.add(format!("{what}[{k}].name"), format!("'{n}' is also {what}[{j}]'s name; give each a name of its own"));
            }
        }
    }
    overlapping_particles(&mut pr, &s.particles, s.max_overlap_ratio);

    // Particles.
    let mut count = vec![0usize; materials.len()];
    let mut smallest: Vec<Option<f64>> = vec![None; materials.len()];
    for (k, p) in s.particles.iter().enumerate() {
        let path = |f: &str| format!("particles[{k}].{f}");
        pr.positive(path("radius"), p.radius);
        pr.finite(path("position"), p.position);
        pr.finite(path("velocity"), p.velocity);
        pr.finite(path("angular_velocity"), p.angular_velocity);
        if let Some(m) = lookup(&mut pr, path("material"), &p.material) {
            count[m] += 1;
            if materials[m].rigid {
                pr.add(path("material"), format!("particles cannot be of the rigid material '{}'", p.material));
            }
            if p.radius.is_finite() && p.radius > 0.0 {
                smallest[m] = Some(smallest[m].map_or(p.radius, |r: f64| r.min(p.radius)));
            }
        }
    }

    // Factories.
    let mut factories = Vec::new();
    let mut factory_speed: f64 = 0.0;
    for (k, f) in s.factories.iter().enumerate() {
        let path = |x: &str| format!("factories[{k}].{x}");
        let m = lookup(&mut pr, path("material"), &f.material);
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
        let Some(m) = m else { continue };
        count[m] += 2;
        let rmin = radius.min();
        if rmin.is_finite() && rmin > 0.0 {
            smallest[m] = Some(smallest[m].map_or(rmin, |r: f64| r.min(rmin)));
        }
        factories.push(Factory {
            name: f.name.clone().unwrap_or_else(|| format!("factories[{k}]")),
            material: m as u16,
            density: materials[m].density,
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
            state: FactoryState::new(f.seed),
        });
    }

    // Interactions.
    let mut pairs = PairTable::new(materials.len());
    let mut given = vec![false; materials.len() * materials.len()];
    for (k, it) in s.interactions.iter().enumerate() {
        let path = |f: &str| format!("interactions[{k}].{f}");
        let a = lookup(&mut pr, path("materials"), &it.materials.0);
        let b = lookup(&mut pr, path("materials"), &it.materials.1);
        if !(it.restitution.is_finite() && (0.0..=1.0).contains(&it.restitution)) {
            pr.add(path("restitution"), format!("must be in [0, 1], got {}", it.restitution));
        }
        if !(it.friction.is_finite() && it.friction >= 0.0) {
            pr.add(path("friction"), format!("must be ≥ 0, got {}", it.friction));
        }
        if !(it.rolling_friction.is_finite() && it.rolling_friction >= 0.0) {
            pr.add(path("rolling_friction"), format!("must be ≥ 0, got {}", it.rolling_friction));
        }
        let (Some(a), Some(b)) = (a, b) else { continue };
        if given[a * materials.len() + b] {
            pr.add(path("materials"), format!("the pair ({}, {}) is given twice", it.materials.0, it.materials.1));
        }
        given[a * materials.len() + b] = true;
        given[b * materials.len() + a] = true;
        if materials[a].rigid && materials[b].rigid {
            pr.add(path("materials"), "two rigid materials cannot be in contact (E* would be infinite)");
            continue;
        }
        let d = ContactLaw::default();
        let m = it.model;
        let law = ContactLaw {
            normal: m.normal.unwrap_or(d.normal),
            damping: m.damping.unwrap_or(d.damping),
            tangential: m.tangential.unwrap_or(d.tangential),
            twisting: m.twisting.unwrap_or(d.twisting),
            rolling: m.rolling.unwrap_or(if it.rolling_friction > 0.0 { RollingModel::Epsd } else { RollingModel::None }),
            patch_shift: m.patch_shift.unwrap_or(d.patch_shift),
        };
        if pr.list.is_empty() {
            pairs.set(a, b, PairProperties::new(&materials[a], &materials[b], it.restitution, it.friction, it.rolling_friction, law));
        }
    }

    // Surfaces.
    let largest =
        s.particles.iter().map(|p| p.radius).chain(factories.iter().map(|f| f.radius.max())).filter(|r| r.is_finite()).fold(0.0, f64::max);
    let base = file.parent().unwrap_or(Path::new("."));
    let mut surfaces: Vec<(String, usize, SurfaceShape, Pose, Motion, Active)> = Vec::new();
    let mut surface_speed: f64 = 0.0;
    let mut warnings = Vec::new();
    let mut inputs = vec![file.to_path_buf()];
    for (k, sf) in s.surfaces.iter().enumerate() {
        let path = |f: &str| format!("surfaces[{k}].{f}");
        let m = lookup(&mut pr, path("material"), &sf.material);
        if let Some(p) = sf.pose {
            pr.finite(path("pose.translation"), p.translation);
            pr.finite(path("pose.rotation"), p.rotation);
        }
        let shape = match &sf.shape {
            ShapeSpec::Plane { point, normal } => {
                pr.finite(path("shape.point"), *point);
                pr.direction(path("shape.normal"), *normal);
                if sf.pose.is_some() {
                    pr.add(path("pose"), "a Plane is placed by its point and normal; pose applies to Mesh and Box");
                }
                let n = vec3(*normal).normalize_or(DVec3::Z);
                Some((SurfaceShape::Plane, Pose::from_parts(vec3(*point), DQuat::from_rotation_arc(DVec3::Z, n))))
            }
            ShapeSpec::Box { center, half_extents } => {
                pr.finite(path("shape.center"), *center);
                pr.positive(path("shape.half_extents.0"), half_extents.0);
                pr.positive(path("shape.half_extents.1"), half_extents.1);
                pr.positive(path("shape.half_extents.2"), half_extents.2);
                let pose = pose_of(sf.pose) * Pose::from_translation(vec3(*center));
                Some((SurfaceShape::Box { half_extents: vec3(*half_extents) }, pose))
            }
            ShapeSpec::Cylinder { base: b, axis, radius, height, inside } => {
                pr.finite(path("shape.base"), *b);
                pr.direction(path("shape.axis"), *axis);
                pr.positive(path("shape.radius"), *radius);
                pr.positive(path("shape.height"), *height);
                if *inside && *radius <= largest {
                    pr.add(path("shape.radius"), format!("a container of radius {radius} m cannot hold particles of radius {largest} m"));
                }
                if sf.pose.is_some() {
                    pr.add(path("pose"), "a Cylinder is placed by its base and axis; pose applies to Mesh and Box");
                }
                let ax = vec3(*axis).normalize_or(DVec3::Z);
                Some((
                    SurfaceShape::Cylinder { radius: *radius, height: *height, inside: *inside },
                    Pose::from_parts(vec3(*b), DQuat::from_rotation_arc(DVec3::Z, ax)),
                ))
            }
            ShapeSpec::Mesh { file: f, scale } => {
                pr.positive(path("shape.scale"), *scale);
                let full = base.join(f);
                inputs.push(full.clone());
                if !full.is_file() {
                    pr.add(path("shape.file"), format!("mesh file not found: {}", full.display()));
                    None
                } else if *scale > 0.0 && scale.is_finite() {
                    match mesh_io::load_mesh(&full, *scale) {
                        Ok(mesh) => {
                            if mesh.dropped > 0 {
                                warnings.push(format!(
                                    "{}: dropped {} degenerate triangle(s) of {}",
                                    path("shape.file"),
                                    mesh.dropped,
                                    full.display()
                                ));
                            }
                            match mesh_shape(mesh.vertices, mesh.triangles) {
                                Ok(shape) => Some((shape, pose_of(sf.pose))),
                                Err(e) => {
                                    pr.add(path("shape.file"), format!("{}: {e}", full.display()));
                                    None
                                }
                            }
                        }
                        Err(e) => {
                            pr.add(path("shape.file"), e);
                            None
                        }
                    }
                } else {
                    None
                }
            }
        };
        let motion = match sf.motion {
            None => Motion::Fixed,
            Some(MotionSpec::Belt { velocity }) => {
                pr.finite(path("motion.velocity"), velocity);
                Motion::Belt { velocity: vec3(velocity) }
            }
            Some(MotionSpec::Translating { velocity }) => {
                pr.finite(path("motion.velocity"), velocity);
                Motion::Translating { velocity: vec3(velocity) }
            }
            Some(MotionSpec::Rotating { axis_point, axis, angular_velocity }) => {
                pr.finite(path("motion.axis_point"), axis_point);
                pr.direction(path("motion.axis"), axis);
                if !angular_velocity.is_finite() {
                    pr.add(path("motion.angular_velocity"), format!("must be finite, got {angular_velocity}"));
                }
                Motion::Rotating { axis_point: vec3(axis_point), axis: vec3(axis).normalize_or(DVec3::Z), angular_velocity }
            }
        };
        let active = match sf.active {
            None => Active::default(),
            Some(a) => {
                if !(a.from.is_finite() && a.until > a.from) {
                    pr.add(path("active"), format!("needs from < until, got ({}, {})", a.from, a.until));
                }
                Active { from: a.from, until: a.until }
            }
        };
        if let (Some(m), Some((shape, pose))) = (m, shape) {
            let reach = shape.local_aabb().map_or(0.0, |(a, b)| {
                let c = match motion {
                    Motion::Rotating { axis_point, .. } => axis_point,
                    _ => pose.translation,
                };
                (pose.transform_point(a) - c).length().max((pose.transform_point(b) - c).length())
            });
            surface_speed = surface_speed.max(motion.max_speed(reach));
            surfaces.push((sf.name.clone(), m, shape, pose, motion, active));
        }
    }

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
    for (k, (_, m, _, _, _, _)) in surfaces.iter().enumerate() {
        for a in 0..materials.len() {
            if count[a] > 0 && !given[a * materials.len() + *m] {
                pr.add(
                    format!("surfaces[{k}].material"),
                    format!(
                        "missing interaction between '{}' (particles) and '{}' (surface '{}')",
                        materials[a].name, materials[*m].name, surfaces[k].0
                    ),
                );
            }
        }
        if !seen[*m] {
            seen[*m] = true;
            partners.push(Partner { material: *m, radius: None });
        }
    }
    let domain = s.domain.map(|d| {
        pr.bounds("domain", d.min, d.max);
        (vec3(d.min), vec3(d.max))
    });
    let mut sinks = Vec::new();
    for (k, sk) in s.sinks.iter().enumerate() {
        pr.bounds(&format!("sinks[{k}]"), sk.min, sk.max);
        sinks.push(Sink { name: sk.name.clone(), min: vec3(sk.min), max: vec3(sk.max), removed: 0, removed_mass: 0.0 });
    }
    let mut sensors = Vec::new();
    let mut loads = Vec::new();
    for (k, se) in s.sensors.iter().enumerate() {
        let path = |x: &str| format!("sensors[{k}].{x}");
        pr.positive(path("window"), se.window);
        let shape = match &se.shape {
            SensorShapeSpec::Plane { point, normal } => {
                pr.finite(path("shape.point"), *point);
                pr.direction(path("shape.normal"), *normal);
                Some(SensorShape::Plane { point: vec3(*point), normal: vec3(*normal).normalize_or(DVec3::Z) })
            }
            SensorShapeSpec::Rectangle { center, normal, axis, half_extents } => {
                pr.finite(path("shape.center"), *center);
                pr.direction(path("shape.normal"), *normal);
                pr.direction(path("shape.axis"), *axis);
                pr.positive(path("shape.half_extents.0"), half_extents.0);
                pr.positive(path("shape.half_extents.1"), half_extents.1);
                let n = vec3(*normal).normalize_or(DVec3::Z);
                let u = crate::math::tangential(vec3(*axis), n).normalize_or(n.any_orthonormal_vector());
                Some(SensorShape::Rectangle { center: vec3(*center), normal: n, u, half_extents: *half_extents })
            }
            SensorShapeSpec::Disk { center, normal, radius } => {
                pr.finite(path("shape.center"), *center);
                pr.direction(path("shape.normal"), *normal);
                pr.positive(path("shape.radius"), *radius);
                Some(SensorShape::Disk { center: vec3(*center), normal: vec3(*normal).normalize_or(DVec3::Z), radius: *radius })
            }
            SensorShapeSpec::Load { surface } => {
                match surfaces.iter().position(|x| &x.0 == surface) {
                    Some(i) => loads.push((crate::record::topics::surface_load_topic(surface), i)),
                    None => pr.add(path("shape.surface"), format!("no surface named '{surface}'")),
                }
                None
            }
        };
        if let Some(sh) = shape {
            sensors.push(FlowSensor::new(&se.name, sh, se.window));
        }
    }
    if !pr.list.is_empty() {
        pr.list.sort_by_key(|e| e.line.unwrap_or(usize::MAX));
        return Err(Error::Input(pr.list));
    }

    // Expected speed: the scenario's, or the fastest initial speed plus √(2 g H).
    let g = vec3(s.gravity);
    let speed = s.expected_speed.unwrap_or_else(|| {
        let up = if g.length() > 0.0 { -g / g.length() } else { DVec3::Z };
        let mut hi = f64::NEG_INFINITY;
        let mut lo = f64::INFINITY;
        let mut vmax: f64 = 0.0;
        for p in &s.particles {
            let h = vec3(p.position).dot(up);
            hi = hi.max(h);
            lo = lo.min(h);
            vmax = vmax.max(vec3(p.velocity).length());
        }
        vmax = vmax.max(factory_speed).max(surface_speed);
        for f in &factories {
            let (a, b) = f.region.aabb();
            for c in [a, b] {
                hi = hi.max(c.dot(up));
                lo = lo.min(c.dot(up));
            }
        }
        for (_, _, shape, pose, _, _) in &surfaces {
            match shape.local_aabb() {
                None => lo = lo.min(pose.translation.dot(up)),
                Some((a, b)) => {
                    for c in [a, b] {
                        lo = lo.min(pose.transform_point(c).dot(up));
                    }
                }
            }
        }
        let h = if hi > lo { hi - lo } else { 0.0 };
        vmax + (2.0 * g.length() * h).sqrt()
    });
    let rule = match s.time_step {
        TimeStepSpec::Auto { fraction } => TimeStepRule::Auto { fraction },
        TimeStepSpec::Fixed(dt) => TimeStepRule::Fixed(dt),
    };
    let report = choose_time_step(rule, &materials, &pairs, &smallest, &partners, speed, s.duration);
    if let Some(message) = report.instability() {
        let mut pr = Problems { file, src, list: Vec::new() };
        pr.add("time_step", message);
        return Err(Error::Input(pr.list));
    }
    let dt = if report.dt.is_finite() { report.dt } else { s.duration };
    // A run that can never end, or that does nothing.
    if report.steps > MAX_STEPS {
        pr.add(
            "time_step",
            format!(
                "{} steps of {dt:.3e} s for {} s: more than 10¹² can never finish; use a larger time step or a shorter duration",
                report.steps, s.duration
            ),
        );
    } else if report.steps == 0 {
        pr.add("duration", format!("the run takes no step (duration {} s, time step {dt:.3e} s)", s.duration));
    }
    if !pr.list.is_empty() {
        return Err(Error::Input(pr.list));
    }
    warnings.extend(report.warnings());

    let mut peak = s.particles.len() as f64;
    for f in &factories {
        let span = (f.stop.min(s.duration) - f.start).max(0.0);
        let r = 0.5 * (f.radius.min() + f.radius.max());
        let m = crate::particles::sphere_mass(f.density, r);
        let by_rate = match f.rate {
            Rate::Mass(q) => q * span / m,
            Rate::Count(c) => c * span,
        };
        peak += by_rate.min(f.total_mass / m);
    }
    let triangles: usize = surfaces
        .iter()
        .map(|x| match &x.2 {
            SurfaceShape::Mesh(m) => m.as_trimesh().map_or(0, |t| t.num_triangles()),
            _ => 0,
        })
        .sum();
    let memory = peak * BYTES_PER_PARTICLE + triangles as f64 * 250.0 + 64e6;

    let r_lo = smallest.iter().flatten().cloned().fold(f64::INFINITY, f64::min);
    let style = crate::record::Style {
        color_by: s.output.color_by,
        speed_scale: if speed > 0.0 { speed } else { 1.0 },
        size_range: (if r_lo.is_finite() { r_lo } else { 0.0 }, largest),
        materials: materials.iter().map(|m| m.name.clone()).collect(),
        wear_law: surfaces.iter().map(|x| s.materials[&materials[x.1].name].wear.map(|w| (w.coefficient, w.hardness))).collect(),
        contacts: s.output.contacts,
    };
    let mut world = World::new(materials, pairs, dt, g);
    world.max_overlap_ratio = s.max_overlap_ratio;
    world.rayleigh_step = report.rayleigh;
    if speed > 0.0 {
        world.speed_limit = 50.0 * speed;
    }
    for (name, m, shape, pose, motion, active) in surfaces {
        world.surfaces.add_moving(&name, m as u16, shape, pose, motion, active);
    }
    world.factories = factories;
    world.sinks = sinks;
    world.domain = domain;
    world.sensors = sensors;
    for p in &s.particles {
        let m = index[p.material.as_str()];
        world.add_particle(m as u16, p.radius, vec3(p.position), vec3(p.velocity), vec3(p.angular_velocity));
    }
    Ok(Built {
        name: s.name.clone(),
        world,
        plan: crate::simulation::RunPlan {
            duration: s.duration,
            frame_rate: s.output.frame_rate,
            stats_rate: s.output.stats_rate,
            loads,
            checkpoint_every: s.output.checkpoint_every,
            contacts: s.output.contacts,
        },
        output: PathBuf::from(s.output.file.clone().unwrap_or_else(|| format!("{}.mcap", s.name))),
        report,
        warnings,
        peak_particles: peak,
        memory_bytes: memory,
        style,
        inputs,
        fingerprint: fingerprint(s),
    })
}

/// FNV-1a (64 bit) of the scenario's JSON with `duration` and the output file and
/// checkpoint interval cleared: a resume may run longer or write elsewhere, nothing else.
fn fingerprint(s: &Scenario) -> u64 {
    let mut s = s.clone();
    s.duration = 0.0;
    s.output.file = None;
    s.output.checkpoint_every = None;
    let json = serde_json::to_vec(&s).unwrap_or_default();
    json.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}
