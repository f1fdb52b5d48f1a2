//! Scenario → World, with validation that reports every problem at once.
//!
//! Each section of the scenario is checked and made in a file of its own, in the order
//! [`build`] calls them; every section reports into the one problem collector
//! (`problems.rs`), so that the problems come out in one list, ordered by line.

mod factories;
mod hazards;
mod load;
mod materials;
mod names;
mod particles;
mod partners;
mod problems;
mod resources;
mod sensors;
mod settings;
mod style;
mod surfaces;
mod templates;
mod time_step;
mod world;

pub use load::{load, load_with, parse};
pub use resources::{available_memory, BYTES_PER_PARTICLE};

use crate::error::Error;
use crate::integrate::TimeStepReport;
use crate::scenario::spec::Scenario;
use crate::world::World;
use problems::Problems;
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
    /// What `check` says besides the numbers: how each `FromMesh` template matches its mesh.
    pub notes: Vec<String>,
    /// What would fail the run at once (`hazards.rs`): refused unless `--force`.
    pub hazards: Vec<crate::error::InputError>,
    /// Estimated peak particle count (placed + what the factories insert over the run).
    pub peak_particles: f64,
    /// Estimated peak memory, bytes.
    pub memory_bytes: f64,
    /// How the run is drawn.
    pub style: crate::record::Style,
    /// The files the scenario was read from: itself and every mesh, a template's too (no
    /// output may land on one of them).
    pub inputs: Vec<PathBuf>,
    /// FNV-1a of the scenario as parsed, its duration and outputs left out: what a
    /// checkpoint must match to be resumed.
    pub fingerprint: u64,
}

impl Built {
    /// Refuses a run whose estimated memory will not fit (more than 80 % of what is
    /// available), with a sentence naming the numbers.
    pub fn check_resources(&self) -> Result<(), String> {
        resources::Estimate { peak_particles: self.peak_particles, memory_bytes: self.memory_bytes }.check()
    }
}

/// Validates `s` (from `file`, source `src`) and builds its world. `output` overrides the
/// scenario's output file.
pub fn build(s: &Scenario, src: &str, file: &Path) -> Result<Built, Error> {
    let mut pr = Problems { file, src, list: Vec::new() };
    settings::check(&mut pr, s);
    let materials = materials::materials(&mut pr, s);
    names::unique(&mut pr, s);
    particles::overlapping_particles(&mut pr, &s.particles, s.max_overlap_ratio);
    let mut templates = templates::templates(&mut pr, s, file);
    let mut occurrence = particles::placed(&mut pr, s, &materials, &templates);
    let factories = factories::factories(&mut pr, s, &materials, &templates, &mut occurrence);
    let interactions = materials::interactions(&mut pr, s, &materials);
    let largest = factories::largest_radius(&s.particles, &factories.list);
    let surfaces = surfaces::surfaces(&mut pr, s, &materials, file, largest);
    let partners = partners::partners(&mut pr, &materials.list, &interactions.given, &occurrence, &surfaces.list);
    let sensing = sensors::sensing(&mut pr, s, &surfaces.list);
    if !pr.list.is_empty() {
        pr.list.sort_by_key(|e| e.line.unwrap_or(usize::MAX));
        return Err(Error::Input(pr.list));
    }

    let speed = time_step::expected_speed(s, &factories, &surfaces);
    let step = time_step::choose(&pr, s, &materials.list, &interactions.pairs, &occurrence.smallest, &partners, speed)?;
    time_step::step_count(&mut pr, s, &step);
    if !pr.list.is_empty() {
        return Err(Error::Input(pr.list));
    }
    let mut warnings = surfaces.warnings;
    warnings.extend(step.report.warnings());
    warnings.append(&mut templates.warnings);

    let estimate = resources::estimate(s, &factories.list, &surfaces.list);
    let style = style::style(s, &materials.list, &surfaces.list, &occurrence.smallest, largest, speed);
    let mut inputs = surfaces.inputs;
    inputs.append(&mut templates.inputs);
    let notes = std::mem::take(&mut templates.notes);
    let has_liner: Vec<bool> = surfaces.list.iter().map(|x| x.shape.liner_len() > 0).collect();
    let world = world::world(
        s,
        world::Parts {
            materials,
            pairs: interactions.pairs,
            dt: step.dt,
            rayleigh_step: step.report.rayleigh,
            speed,
            surfaces: surfaces.list,
            factories: factories.list,
            sinks: sensing.sinks,
            domain: sensing.domain,
            sensors: sensing.sensors,
            templates,
        },
    );
    let mut hz = Problems { file, src, list: Vec::new() };
    hazards::hazards(&mut hz, s, &world);
    hz.list.sort_by_key(|e| e.line.unwrap_or(usize::MAX));
    Ok(Built {
        hazards: hz.list,
        name: s.name.clone(),
        world,
        plan: crate::simulation::RunPlan {
            duration: s.duration,
            frame_rate: s.output.frame_rate,
            stats_rate: s.output.stats_rate,
            loads: sensing.loads,
            regions: sensing.regions,
            liners: style.wear_law.iter().enumerate().filter(|(k, _)| has_liner[*k]).map(|(k, l)| (k, *l)).collect(),
            throughput: sensing.throughput,
            checkpoint_every: s.output.checkpoint_every,
            contacts: s.output.contacts,
        },
        output: PathBuf::from(s.output.file.clone().unwrap_or_else(|| format!("{}.mcap", s.name))),
        report: step.report,
        warnings,
        peak_particles: estimate.peak_particles,
        memory_bytes: estimate.memory_bytes,
        style,
        inputs,
        notes,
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
    crate::digest::fnv1a(&json)
}
