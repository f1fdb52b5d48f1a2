//! The world: particles, working surfaces, materials and pair laws, and the clock; its
//! step (`step.rs`, [`World::step`]) and the stages the step runs, one file each.

mod checkpoint;
mod chunks;
mod clump_stage;
mod contact_pass;
mod energy;
mod flow;
mod guards;
mod kick;
mod ordering;
mod pair_stage;
mod ranks;
mod ranks_flow;
mod snapshot;
mod stats;
mod step;
mod surface_stage;

pub use checkpoint::{Checkpoint, CHECKPOINT_VERSION, MAGIC};
pub use chunks::Chunks;
pub use energy::Energy;
pub use flow::{MassBalance, Removals, Sink, SinkKind, Tally};
pub use guards::Instability;
pub use ranks::{ExchangeRates, Traffic};
pub use stats::ContactStats;

use crate::contact::{PairTable, Velocities};
use crate::insertion::Factory;
use crate::materials::Material;
use crate::math::DVec3;
use crate::neighbours::{PairHistories, VerletList};
use crate::parallel::ThreadRanges;
use crate::particles::Particles;
use crate::sensors::FlowSensor;
use crate::surfaces::SurfaceSet;
use flow::FlowScratch;
use pair_stage::PairStage;
use surface_stage::SurfaceStage;

/// A DEM world: particles, working surfaces, materials and pair laws, and the clock.
///
/// Units: `time`, `dt` s; `gravity` m/s².
pub struct World {
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Time step Δt, s.
    pub dt: f64,
    /// Gravitational acceleration, m/s².
    pub gravity: DVec3,
    /// Materials by index.
    pub materials: Vec<Material>,
    patch_factor: Vec<f64>,
    /// Pair properties by material indices.
    pub pairs: PairTable,
    /// The particles. Whoever moves them other than by stepping, or adds or removes
    /// some, invalidates [`World::neighbours`]; their velocities lag half a kick after
    /// [`World::advance`] until [`World::sync`].
    pub particles: Particles,
    /// The clump templates (rigid multi-sphere shapes) particles may take.
    pub templates: Vec<crate::clump::Template>,
    /// The clumps: rigid bodies whose member spheres are rows of [`World::particles`].
    pub clumps: crate::clump::Clumps,
    /// Where the kick pass puts the clumps' members, by row ([`World::kick`]).
    clump_placed: Vec<clump_stage::Placed>,
    /// The working surfaces.
    pub surfaces: SurfaceSet,
    /// Overlap over the smaller radius above which the run stops, −.
    pub max_overlap_ratio: f64,
    /// Rayleigh step of the smallest radius, s (for instability advice; ∞ if unknown).
    pub rayleigh_step: f64,
    /// A particle faster than this (m/s) gained energy without a source: the run stops
    /// (default ∞; scenarios set 50 × the expected speed).
    pub speed_limit: f64,
    /// Statistics of the last force evaluation.
    pub stats: ContactStats,
    /// Steps between re-sorts of the particles by recursive bisection (0: never), applied to worlds
    /// of at least 2,048 particles (smaller ones fit in the caches).
    pub sort_interval: u64,
    /// Loads on each working surface.
    pub surface_loads: Vec<SurfaceLoad>,
    /// Per mesh triangle of each surface: accumulated shear work and impact energy, J
    /// (empty for analytic surfaces) — the wear picture.
    pub surface_wear: Vec<Vec<TriangleWear>>,
    /// Particle factories.
    pub factories: Vec<Factory>,
    /// Removal regions.
    pub sinks: Vec<Sink>,
    /// Particles leaving this box (min, max; m) are removed.
    pub domain: Option<(DVec3, DVec3)>,
    /// What the domain bounds removed.
    pub domain_removed: Tally,
    /// What was placed at t = 0 (by [`World::add_particle`]).
    pub initial: Tally,
    /// Mass-flow sensors.
    pub sensors: Vec<FlowSensor>,
    /// The hold-up regions' alarm states, in the run plan's order (the run sizes it).
    pub region_watches: Vec<crate::sensors::RegionWatch>,
    /// Messages for the user produced while stepping (crowded inlets); drained by the run loop.
    pub log: Vec<String>,
    /// What the drift found for the flow stages.
    flow: FlowScratch,
    /// The particle–particle Verlet list.
    pub neighbours: VerletList,
    /// Contact histories aligned with the Verlet list entries.
    pair_history: PairHistories,
    /// The split into thread ranges.
    ranges: ThreadRanges,
    /// The pair stage's buffers (ghost copies, cross entries, loads, reaches).
    pair_stage: PairStage,
    /// The surface stage's candidates, histories and buffers.
    surface_stage: SurfaceStage,
    /// The own rows' surface chunks (`chunks.rs`).
    chunks: chunks::Chunks,
    /// The forces of the current state are known.
    forces_ready: bool,
    /// When the velocities the force evaluation under way reads were taken.
    velocities: Velocities,
    /// The last step's final half kick is still to be applied (see [`World::advance`]).
    kick_pending: bool,
    /// This rank's share when the world is cut among ranks (`ranks.rs`; none in one process).
    share: Option<ranks::Share>,
    /// What this rank's per-step exchanges carried (`ranks.rs`).
    traffic: Traffic,
}

/// What a working surface carries: the force sums of the last step and the energies
/// accumulated since t = 0. `normal_force` and `tangential_force` are sums of magnitudes
/// (what presses and rubs a liner); `force` and `moment` are the vector sums the structure
/// carries (Newton's third law: minus what the surface exerts on the particles, the moment
/// about the world origin including the contact couples); `power` is Σ F·v_s, the rate at
/// which the surface's motion does work on the particles (a belt's drive power, W), and
/// `work` its integral. `impact_energy` is the normal kinetic energy ½ m v_n² of arriving
/// contacts; `shear_work` is Σ |F_t · v_t| Δt, the work of the tangential forces (what
/// wears a liner).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceLoad {
    /// Σ P over the surface's contacts, N.
    pub normal_force: f64,
    /// Σ ‖F_t‖ over the surface's contacts, N.
    pub tangential_force: f64,
    /// Accumulated impact energy, J.
    pub impact_energy: f64,
    /// Accumulated shear work, J.
    pub shear_work: f64,
    /// The force on the surface, N.
    pub force: DVec3,
    /// The moment on the surface about the world origin, N·m.
    pub moment: DVec3,
    /// The power the surface's motion delivers to the particles, W.
    pub power: f64,
    /// That power's work since t = 0, J.
    pub work: f64,
}

/// What one mesh triangle has taken since t = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TriangleWear {
    /// Shear work Σ |F_t · v_t| Δt, J.
    pub shear_work: f64,
    /// Normal kinetic energy of arriving contacts, J.
    pub impact_energy: f64,
    /// Normal impulse Σ P Δt, N·s (over the time and the area: the mean pressure).
    pub normal_impulse: f64,
}

impl SurfaceLoad {
    /// The moment about `point` (m), N·m.
    pub fn moment_about(&self, point: DVec3) -> DVec3 {
        self.moment - point.cross(self.force)
    }
}

impl World {
    /// A world with no particles or surfaces.
    pub fn new(materials: Vec<Material>, pairs: PairTable, dt: f64, gravity: DVec3) -> Self {
        World {
            patch_factor: materials.iter().map(|m| m.patch_shift_factor()).collect(),
            time: 0.0,
            step: 0,
            dt,
            gravity,
            materials,
            pairs,
            particles: Particles::default(),
            templates: Vec::new(),
            clumps: crate::clump::Clumps::default(),
            clump_placed: Vec::new(),
            surfaces: SurfaceSet::default(),
            max_overlap_ratio: 0.25,
            rayleigh_step: f64::INFINITY,
            speed_limit: f64::INFINITY,
            stats: ContactStats::default(),
            sort_interval: 1000,
            surface_loads: Vec::new(),
            surface_wear: Vec::new(),
            factories: Vec::new(),
            sinks: Vec::new(),
            domain: None,
            domain_removed: Tally::default(),
            initial: Tally::default(),
            sensors: Vec::new(),
            region_watches: Vec::new(),
            log: Vec::new(),
            flow: FlowScratch::default(),
            neighbours: VerletList::default(),
            pair_history: PairHistories::default(),
            ranges: ThreadRanges::default(),
            pair_stage: PairStage::default(),
            surface_stage: SurfaceStage::default(),
            chunks: chunks::Chunks::default(),
            forces_ready: false,
            kick_pending: false,
            velocities: Velocities::AtState,
            share: None,
            traffic: Traffic::default(),
        }
    }

    /// Adds a sphere of material `material`; returns its index.
    pub fn add_particle(&mut self, material: u16, radius: f64, x: DVec3, v: DVec3, w: DVec3) -> usize {
        assert!(!self.kick_pending, "a particle added while the final half kick is pending (sync first)");
        let rho = self.materials[material as usize].density;
        self.forces_ready = false;
        let i = self.particles.push(material, radius, rho, x, v, w);
        self.initial.add(self.particles.mass[i]);
        i
    }

    /// The number of contacts (particle–particle + particle–surface) of the last evaluation.
    pub fn contact_count(&self) -> usize {
        self.stats.particle_contacts + self.stats.surface_contacts
    }

    /// Evaluates the forces of the current state once, before the first step (a no-op when
    /// they are known, e.g. after a restore: re-evaluating would advance the histories).
    pub fn prepare(&mut self) {
        if !self.forces_ready {
            self.surfaces.update(self.time);
            self.compute_forces();
            self.forces_ready = true;
        }
    }

    /// The `n` strongest particle–particle contacts now: centres (m) and the elastic normal
    /// force (4/3) E* √R* δ^1.5 (N) — the force network, for drawing; histories untouched.
    pub fn contact_network(&self, n: usize) -> Vec<(DVec3, DVec3, f64)> {
        let p = &self.particles;
        let mut v: Vec<(DVec3, DVec3, f64)> = self
            .neighbours
            .iter()
            .filter_map(|(i, j)| {
                if i >= p.len() || j >= p.len() {
                    return None;
                }
                let d = p.position[i].distance(p.position[j]);
                let delta = p.radius[i] + p.radius[j] - d;
                let pair = self.pairs.get(p.material[i] as usize, p.material[j] as usize)?;
                (delta > 0.0).then(|| {
                    let r_star = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
                    (p.position[i], p.position[j], crate::contact::hertz_force(pair.e_star, r_star, delta))
                })
            })
            .collect();
        v.sort_by(|a, b| b.2.total_cmp(&a.2));
        v.truncate(n);
        v
    }

    /// How many thread ranges the last contact pass ran (1 on one thread): what the
    /// determinism tests check, so that they cannot compare one range with one range.
    pub fn ranges_run(&self) -> usize {
        self.ranges.count()
    }
}
