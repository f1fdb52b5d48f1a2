//! The world and its time step, written as an ordered list of stages.

use crate::checkpoint::{Checkpoint, CHECKPOINT_VERSION};
use crate::contact::{Body, ContactGeometry, ContactHistory, PairHistory, PairTable, SurfaceHistory};
use crate::materials::Material;
use crate::math::DVec3;
use crate::neighbours::VerletList;
use parry3d_f64::either::Either;
use rayon::prelude::*;
use crate::insertion::Factory;
use crate::particles::Particles;
use crate::sensors::FlowSensor;
use crate::surfaces::{MeshScratch, SurfaceContact, SurfaceSet};

/// The stages of one velocity-Verlet step, in order.
///
/// | stage | job |
/// |---|---|
/// | `Kick` | v += F/m Δt/2, ω += T/I Δt/2 |
/// | `Drift` | x += v Δt, t += Δt |
/// | `Surfaces` | moving surfaces to their pose at t (kinematic rapier bodies), time windows |
/// | `Sensors` | mass crossing each flow sensor during the drift |
/// | `Removal` | particles out of the domain or in a sink, counted |
/// | `Insertion` | factories place what their rate asks for, without overlap |
/// | `ParticleContacts` | Verlet list (rebuilt past half the skin), contact law on each entry, per-particle sums in list order |
/// | `SurfaceContacts` | particle–surface contacts, history matched by normal, loads and wear per triangle |
/// | `BodyForces` | gravity (written first, before the contacts are added) |
/// | `FinalKick` | v += F/m Δt/2, ω += T/I Δt/2 |
/// | `Guards` | non-finite state, overlap beyond `max_overlap_ratio` or a runaway speed stops the run |
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// First half kick.
    Kick,
    /// Position update.
    Drift,
    /// Surface poses.
    Surfaces,
    /// Flow sensors.
    Sensors,
    /// Sinks and domain.
    Removal,
    /// Factories.
    Insertion,
    /// Particle–particle forces.
    ParticleContacts,
    /// Particle–surface forces.
    SurfaceContacts,
    /// Gravity.
    BodyForces,
    /// Second half kick.
    FinalKick,
    /// Stability checks.
    Guards,
}

/// Why a run had to stop: the particle, the time (s) and a sentence.
#[derive(Clone, Debug, PartialEq)]
pub struct Instability {
    /// The particle's id.
    pub particle: u32,
    /// Simulated time, s.
    pub time: f64,
    /// What happened, the likely cause and a remedy.
    pub message: String,
}

impl std::fmt::Display for Instability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "particle {} at t = {:.6e} s: {}", self.particle, self.time, self.message)
    }
}

/// Per-step contact statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactStats {
    /// Particle–particle contacts.
    pub particle_contacts: usize,
    /// Particle–surface contacts.
    pub surface_contacts: usize,
    /// Largest overlap over the smaller radius, −.
    pub max_overlap_ratio: f64,
    /// Index of the particle with that overlap.
    pub worst_particle: usize,
}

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
    /// The particles.
    pub particles: Particles,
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
    /// Loads on each working surface.
    pub surface_loads: Vec<SurfaceLoad>,
    /// Per mesh triangle of each surface: accumulated shear work and impact energy, J
    /// (empty for analytic surfaces) — the wear picture.
    pub surface_wear: Vec<Vec<[f64; 2]>>,
    /// Particle factories.
    pub factories: Vec<Factory>,
    /// Removal regions.
    pub sinks: Vec<Sink>,
    /// Particles leaving this box (min, max; m) are removed.
    pub domain: Option<(DVec3, DVec3)>,
    /// Particles and mass (kg) removed by the domain bounds.
    pub domain_removed: (u64, f64),
    /// Mass and count placed at t = 0 (kg, −).
    pub initial: (f64, u64),
    /// Mass-flow sensors.
    pub sensors: Vec<FlowSensor>,
    /// Messages for the user produced while stepping (crowded inlets); drained by the run loop.
    pub log: Vec<String>,
    previous_position: Vec<DVec3>,
    /// The particle–particle Verlet list.
    pub neighbours: VerletList,
    /// Contact histories aligned with the Verlet list entries.
    pair_history: PairHistory,
    pair_out: Vec<PairOut>,
    adjacency_start: Vec<u32>,
    adjacency: Vec<u32>,
    /// Per particle, the surfaces within its radius plus the skin (CSR), valid for the
    /// Verlet build `candidates_build`.
    candidate_start: Vec<u32>,
    candidates: Vec<u16>,
    candidates_build: u64,
    surface_history: Vec<Vec<SurfaceHistory>>,
    forces_ready: bool,
}

/// What a working surface carries: the force sums of the last step (N) and the energies
/// accumulated since t = 0 (J). `impact_energy` is the normal kinetic energy ½ m v_n² of
/// arriving contacts; `shear_work` is Σ |F_t · v_t| Δt, the work of the tangential forces
/// (what wears a liner).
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
}

/// A region where particles are removed (a sink), with what it has taken.
#[derive(Clone, Debug, PartialEq)]
pub struct Sink {
    /// Name.
    pub name: String,
    /// Box corners, m.
    pub min: DVec3,
    /// Box corners, m.
    pub max: DVec3,
    /// Particles removed.
    pub removed: u64,
    /// Mass removed, kg.
    pub removed_mass: f64,
}

/// Mass bookkeeping: what came in and where it is. Units kg.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MassBalance {
    /// Placed at t = 0 plus inserted by factories, kg.
    pub inserted: f64,
    /// In the world now, kg.
    pub present: f64,
    /// Removed by sinks and the domain bounds, kg.
    pub removed: f64,
    /// Particles placed or inserted.
    pub inserted_count: u64,
    /// Particles in the world.
    pub present_count: u64,
    /// Particles removed.
    pub removed_count: u64,
}

/// What one Verlet-list entry exerted this step.
#[derive(Clone, Copy, Debug, Default)]
struct PairOut {
    force: DVec3,
    torque_i: DVec3,
    torque_j: DVec3,
    ratio: f64,
    touching: bool,
}

/// cos 30°: the widest normal turn over which a surface contact keeps its history.
const COS_MATCH: f64 = 0.866_025_403_784_438_6;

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
            surfaces: SurfaceSet::default(),
            max_overlap_ratio: 0.25,
            rayleigh_step: f64::INFINITY,
            speed_limit: f64::INFINITY,
            stats: ContactStats::default(),
            surface_loads: Vec::new(),
            surface_wear: Vec::new(),
            factories: Vec::new(),
            sinks: Vec::new(),
            domain: None,
            domain_removed: (0, 0.0),
            initial: (0.0, 0),
            sensors: Vec::new(),
            log: Vec::new(),
            previous_position: Vec::new(),
            neighbours: VerletList::default(),
            pair_history: PairHistory::default(),
            pair_out: Vec::new(),
            adjacency_start: Vec::new(),
            adjacency: Vec::new(),
            candidate_start: Vec::new(),
            candidates: Vec::new(),
            candidates_build: u64::MAX,
            surface_history: Vec::new(),
            forces_ready: false,
        }
    }

    /// Adds a sphere of material `material`; returns its index.
    pub fn add_particle(&mut self, material: u16, radius: f64, x: DVec3, v: DVec3, w: DVec3) -> usize {
        let rho = self.materials[material as usize].density;
        self.forces_ready = false;
        let i = self.particles.push(material, radius, rho, x, v, w);
        self.initial.0 += self.particles.mass[i];
        self.initial.1 += 1;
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
            .pairs
            .iter()
            .filter_map(|&(i, j)| {
                let (i, j) = (i as usize, j as usize);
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

    /// The complete dynamic state, for a checkpoint.
    pub fn checkpoint(&self, scenario: &str) -> Checkpoint {
        Checkpoint {
            version: CHECKPOINT_VERSION,
            scenario: scenario.into(),
            time: self.time,
            step: self.step,
            dt: self.dt,
            particles: self.particles.clone(),
            pair_keys: self.pair_history.keys.clone(),
            pair_state: self.pair_history.state.clone(),
            surface_history: self.surface_history.clone(),
            surface_loads: self.surface_loads.clone(),
            surface_wear: self.surface_wear.clone(),
            factories: self.factories.iter().map(|f| f.state.clone()).collect(),
            sinks: self.sinks.iter().map(|s| (s.removed, s.removed_mass)).collect(),
            domain_removed: self.domain_removed,
            initial: self.initial,
            sensors: self.sensors.iter().map(|s| s.state.clone()).collect(),
        }
    }

    /// Continues from a checkpoint of a world built from the same scenario.
    pub fn restore(&mut self, c: Checkpoint) -> Result<(), String> {
        if c.factories.len() != self.factories.len() || c.sinks.len() != self.sinks.len() || c.sensors.len() != self.sensors.len() {
            return Err("the checkpoint was written by a different scenario (factories, sinks or sensors differ)".into());
        }
        if c.dt.to_bits() != self.dt.to_bits() {
            return Err(format!("the checkpoint's time step {} s differs from the scenario's {} s", c.dt, self.dt));
        }
        let q = &c.particles;
        let n = q.position.len();
        let lens = [q.velocity.len(), q.angular_velocity.len(), q.radius.len(), q.mass.len(), q.inertia.len(), q.material.len(), q.id.len(), q.force.len(), q.torque.len()];
        if lens.iter().any(|&l| l != n) {
            return Err("the checkpoint is inconsistent: particle arrays of different lengths".into());
        }
        if !q.id.windows(2).all(|w| w[0] < w[1]) || q.id.last().is_some_and(|&l| l >= q.next_id) {
            return Err("the checkpoint is inconsistent: particle ids out of order".into());
        }
        if c.pair_keys.len() != c.pair_state.len() || !c.pair_keys.windows(2).all(|w| w[0] < w[1]) {
            return Err("the checkpoint is inconsistent: contact histories".into());
        }
        if !(c.surface_history.is_empty() || c.surface_history.len() == n)
            || c.surface_history.iter().flatten().any(|h| h.surface as usize >= self.surfaces.len() && h.surface != u16::MAX)
            || !(c.surface_loads.is_empty() || c.surface_loads.len() == self.surfaces.len())
            || !(c.surface_wear.is_empty() || c.surface_wear.len() == self.surfaces.len())
        {
            return Err("the checkpoint was written for other surfaces".into());
        }
        if q.radius.iter().chain(&q.mass).chain(&q.inertia).any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err("the checkpoint is inconsistent: a non-positive radius, mass or inertia".into());
        }
        if q.material.iter().any(|&m| m as usize >= self.materials.len()) {
            return Err("the checkpoint names materials the scenario does not have".into());
        }
        self.particles = c.particles;
        self.time = c.time;
        self.step = c.step;
        self.pair_history = PairHistory { keys: c.pair_keys, state: c.pair_state };
        self.surface_history = c.surface_history;
        self.surface_loads = c.surface_loads;
        self.surface_wear = c.surface_wear;
        for (f, s) in self.factories.iter_mut().zip(c.factories) {
            f.state = s;
        }
        for (k, (n, m)) in self.sinks.iter_mut().zip(c.sinks) {
            k.removed = n;
            k.removed_mass = m;
        }
        self.domain_removed = c.domain_removed;
        self.initial = c.initial;
        for (s, st) in self.sensors.iter_mut().zip(c.sensors) {
            s.state = st;
        }
        self.neighbours.invalidate();
        self.surfaces.update(self.time);
        self.forces_ready = true;
        Ok(())
    }

    /// Advances one velocity-Verlet step of `dt` (kick–drift–kick; see [`Stage`]).
    pub fn step(&mut self) -> Result<(), Instability> {
        self.prepare();
        let dt = self.dt;
        self.kick(0.5 * dt);
        if !self.sensors.is_empty() {
            self.previous_position.clone_from(&self.particles.position);
        }
        let p = &mut self.particles;
        p.position.par_iter_mut().zip(p.velocity.par_iter()).with_min_len(2048).for_each(|(x, v)| *x += *v * dt);
        self.time += dt;
        self.step += 1;
        self.surfaces.update(self.time);
        for s in &mut self.sensors {
            s.update(&self.previous_position, &self.particles.position, &self.particles.mass, self.time);
        }
        self.remove_particles();
        self.insert_particles();
        self.compute_forces();
        self.kick(0.5 * dt);
        self.guards()
    }

    /// Removes particles that left the domain or entered a sink, keeping the order of the rest.
    fn remove_particles(&mut self) {
        if self.sinks.is_empty() && self.domain.is_none() {
            return;
        }
        let p = &self.particles;
        let mut keep = vec![true; p.len()];
        let mut any = false;
        for i in 0..p.len() {
            let x = p.position[i];
            if let Some(s) = self.sinks.iter_mut().find(|s| x.cmpge(s.min).all() && x.cmple(s.max).all()) {
                s.removed += 1;
                s.removed_mass += p.mass[i];
                keep[i] = false;
                any = true;
            } else if let Some((lo, hi)) = self.domain {
                if !(x.cmpge(lo).all() && x.cmple(hi).all()) {
                    self.domain_removed.0 += 1;
                    self.domain_removed.1 += p.mass[i];
                    keep[i] = false;
                    any = true;
                }
            }
        }
        if any {
            self.particles.retain(&keep);
            let mut k = 0;
            self.surface_history.retain(|_| {
                k += 1;
                keep.get(k - 1).copied().unwrap_or(false)
            });
            self.neighbours.invalidate();
        }
    }

    fn insert_particles(&mut self) {
        let before = self.particles.len();
        for f in &mut self.factories {
            let first = f.state.crowded_steps == 0;
            if f.insert(self.time, &mut self.particles) && (first || f.state.crowded_steps % 1000 == 0) {
                self.log.push(format!(
                    "factory '{}' at t = {:.4} s: the inlet region is too crowded to keep the rate; {:.3} kg behind \
                     ({} crowded steps so far); enlarge the region or lower the rate",
                    f.name,
                    self.time,
                    f.backlog(self.time),
                    f.state.crowded_steps
                ));
            }
        }
        if self.particles.len() != before {
            self.neighbours.invalidate();
        }
    }

    /// Mass bookkeeping: inserted = present + removed, to the particle.
    pub fn mass_balance(&self) -> MassBalance {
        let (mut removed, mut removed_count) = (self.domain_removed.1, self.domain_removed.0);
        for s in &self.sinks {
            removed += s.removed_mass;
            removed_count += s.removed;
        }
        let (mut inserted, mut inserted_count) = self.initial;
        for f in &self.factories {
            inserted += f.state.inserted_mass;
            inserted_count += f.state.inserted;
        }
        MassBalance {
            inserted,
            present: self.particles.total_mass(),
            removed,
            inserted_count,
            present_count: self.particles.len() as u64,
            removed_count,
        }
    }

    fn kick(&mut self, h: f64) {
        let p = &mut self.particles;
        (p.velocity.par_iter_mut(), p.force.par_iter(), p.mass.par_iter())
            .into_par_iter()
            .with_min_len(2048)
            .for_each(|(v, f, m)| *v += *f * (h / m));
        (p.angular_velocity.par_iter_mut(), p.torque.par_iter(), p.inertia.par_iter())
            .into_par_iter()
            .with_min_len(2048)
            .for_each(|(w, t, i)| *w += *t * (h / i));
    }

    /// The time-step advice of an instability message.
    fn remedy(&self) -> String {
        if self.rayleigh_step.is_finite() && self.rayleigh_step > 0.0 {
            let suggested = 0.2 * self.rayleigh_step;
            if self.dt > suggested {
                return format!(
                    "; the Rayleigh step is {:.3e} s: use time_step: Auto(fraction: 0.2) (= {:.3e} s) or Fixed({:.1e})",
                    self.rayleigh_step, suggested, suggested
                );
            }
        }
        "; or use a smaller time step".into()
    }

    fn guards(&self) -> Result<(), Instability> {
        let p = &self.particles;
        let bad = (0..p.len())
            .into_par_iter()
            .with_min_len(4096)
            .find_first(|&i| !(p.position[i].is_finite() && p.velocity[i].is_finite() && p.angular_velocity[i].is_finite()));
        if let Some(i) = bad {
            {
                return Err(Instability {
                    particle: p.id[i],
                    time: self.time,
                    message: format!(
                        "position or velocity is no longer finite (NaN or infinite); the time step {:.3e} s is likely too \
                         large for the stiffest contact{}",
                        self.dt,
                        self.remedy()
                    ),
                });
            }
        }
        let lim2 = self.speed_limit * self.speed_limit;
        if lim2.is_finite() {
            let fast = (0..p.len()).into_par_iter().with_min_len(4096).find_first(|&i| p.velocity[i].length_squared() > lim2);
            if let Some(i) = fast {
                return Err(Instability {
                    particle: p.id[i],
                    time: self.time,
                    message: format!(
                        "speed {:.3e} m/s is more than 50 times the fastest expected ({:.3} m/s): energy grew without a \
                         source, a sign of an unstable contact{}",
                        p.velocity[i].length(),
                        self.speed_limit / 50.0,
                        self.remedy()
                    ),
                });
            }
        }
        if self.stats.max_overlap_ratio > self.max_overlap_ratio {
            let i = self.stats.worst_particle;
            return Err(Instability {
                particle: p.id[i],
                time: self.time,
                message: format!(
                    "overlap reached {:.3} of its radius (limit max_overlap_ratio = {}); the contact is too soft for the \
                     impact speed or the time step {:.3e} s too large: raise youngs_modulus or lower the speed{}",
                    self.stats.max_overlap_ratio,
                    self.max_overlap_ratio,
                    self.dt,
                    self.remedy()
                ),
            });
        }
        Ok(())
    }

    /// Evaluates all forces and torques at the current state (contacts and gravity).
    pub fn compute_forces(&mut self) {
        let p = &mut self.particles;
        let g = self.gravity;
        p.force.par_iter_mut().zip(p.mass.par_iter()).with_min_len(4096).for_each(|(f, m)| *f = g * *m);
        p.torque.par_iter_mut().with_min_len(4096).for_each(|t| *t = DVec3::ZERO);
        self.stats = ContactStats::default();
        self.particle_contacts();
        self.surface_contacts();
    }

    fn particle_body(&self, i: usize) -> Body {
        let p = &self.particles;
        Body {
            velocity: p.velocity[i],
            angular_velocity: p.angular_velocity[i],
            radius: p.radius[i],
            curvature: 1.0 / p.radius[i],
            mass: p.mass[i],
            inertia: p.inertia[i],
            patch_shift: self.patch_factor[p.material[i] as usize],
        }
    }

    /// Rebuilds the Verlet list when stale and carries the contact histories over to the
    /// new list by a merge walk on the pairs' ids.
    fn refresh_neighbours(&mut self) {
        if self.neighbours.skin <= 0.0 {
            let r_min = self.particles.radius.iter().cloned().fold(f64::INFINITY, f64::min);
            self.neighbours.skin = 0.4 * r_min;
        }
        if !self.neighbours.stale(&self.particles.position) {
            return;
        }
        self.neighbours.build(&self.particles.position, &self.particles.radius);
        let id = &self.particles.id;
        let old = std::mem::take(&mut self.pair_history);
        let mut new = PairHistory { keys: Vec::with_capacity(self.neighbours.pairs.len()), state: Vec::with_capacity(self.neighbours.pairs.len()) };
        let mut cursor = 0usize;
        for &(i, j) in &self.neighbours.pairs {
            let key = (id[i as usize], id[j as usize]);
            while cursor < old.keys.len() && old.keys[cursor] < key {
                cursor += 1;
            }
            let h = if cursor < old.keys.len() && old.keys[cursor] == key { old.state[cursor] } else { ContactHistory::default() };
            new.keys.push(key);
            new.state.push(h);
        }
        debug_assert!(new.keys.windows(2).all(|w| w[0] < w[1]), "indices follow id order");
        self.pair_history = new;
        // Each particle's list entries, ascending: 2k for the i side of entry k, 2k + 1 for j.
        let n = self.particles.len();
        self.adjacency_start.clear();
        self.adjacency_start.resize(n + 1, 0);
        for &(i, j) in &self.neighbours.pairs {
            self.adjacency_start[i as usize + 1] += 1;
            self.adjacency_start[j as usize + 1] += 1;
        }
        for p in 0..n {
            self.adjacency_start[p + 1] += self.adjacency_start[p];
        }
        let mut fill: Vec<u32> = self.adjacency_start[..n].to_vec();
        self.adjacency.clear();
        self.adjacency.resize(2 * self.neighbours.pairs.len(), 0);
        for (k, &(i, j)) in self.neighbours.pairs.iter().enumerate() {
            for (p, side) in [(i as usize, 0u32), (j as usize, 1u32)] {
                self.adjacency[fill[p] as usize] = 2 * k as u32 + side;
                fill[p] += 1;
            }
        }
    }

    /// One list entry: the contact's effect, or `None` (history reset) when apart.
    #[inline]
    fn pair_contact(&self, i: usize, j: usize, h: &mut ContactHistory, dt: f64) -> Option<PairOut> {
        let p = &self.particles;
        let d_vec = p.position[j] - p.position[i];
        let s = p.radius[i] + p.radius[j];
        let d2 = d_vec.length_squared();
        let pair = match self.pairs.get(p.material[i] as usize, p.material[j] as usize) {
            Some(pair) if d2 < s * s && d2 > 0.0 => pair,
            _ => {
                *h = ContactHistory::default();
                return None;
            }
        };
        let d = d2.sqrt();
        let delta = s - d;
        let g = ContactGeometry::new(d_vec / d, delta, &self.particle_body(i), &self.particle_body(j));
        let f = pair.law.evaluate(&g, pair, h, dt);
        Some(PairOut { force: f.force, torque_i: f.torque_i, torque_j: f.torque_j, ratio: delta / p.radius[i].min(p.radius[j]), touching: true })
    }

    /// Particle–particle contacts. Every list entry is evaluated independently (in
    /// parallel), then every particle sums its entries in list order, so the result does
    /// not depend on the number of threads.
    fn particle_contacts(&mut self) {
        let n = self.particles.len();
        if n < 2 {
            self.pair_history = PairHistory::default();
            self.neighbours.invalidate();
            return;
        }
        self.refresh_neighbours();
        let dt = self.dt;
        let m = self.neighbours.pairs.len();
        self.pair_out.resize(m, PairOut::default());
        if rayon::current_num_threads() == 1 {
            // One thread: accumulate directly in list order. Each particle receives its
            // entries in ascending order, exactly as the parallel path sums them, so the
            // results are bit-identical.
            let mut state = std::mem::take(&mut self.pair_history.state);
            let (mut count, mut worst) = (0usize, (0.0f64, usize::MAX));
            for (k, h) in state.iter_mut().enumerate() {
                let (i, j) = (self.neighbours.pairs[k].0 as usize, self.neighbours.pairs[k].1 as usize);
                let Some(o) = self.pair_contact(i, j, h, dt) else { continue };
                let p = &mut self.particles;
                p.force[i] += o.force;
                p.torque[i] += o.torque_i;
                p.force[j] -= o.force;
                p.torque[j] += o.torque_j;
                count += 1;
                if o.ratio > worst.0 {
                    worst = (o.ratio, i);
                }
            }
            self.pair_history.state = state;
            self.stats.particle_contacts = count;
            if worst.0 > self.stats.max_overlap_ratio {
                self.stats.max_overlap_ratio = worst.0;
                self.stats.worst_particle = worst.1;
            }
            return;
        }
        let mut state = std::mem::take(&mut self.pair_history.state);
        let mut out = std::mem::take(&mut self.pair_out);
        let this = &*self;
        let pairs = &this.neighbours.pairs;
        state.par_iter_mut().zip(out.par_iter_mut()).enumerate().with_min_len(1024).for_each(|(k, (h, o))| {
            let (i, j) = (pairs[k].0 as usize, pairs[k].1 as usize);
            *o = this.pair_contact(i, j, h, dt).unwrap_or_default();
        });
        let (start, adj) = (&self.adjacency_start, &self.adjacency);
        let outs = &out;
        let p = &mut self.particles;
        let (count, worst) = p
            .force
            .par_iter_mut()
            .zip(p.torque.par_iter_mut())
            .enumerate()
            .with_min_len(512)
            .map(|(q, (f, t))| {
                let mut count = 0usize;
                let mut worst = (0.0f64, usize::MAX);
                for &e in &adj[start[q] as usize..start[q + 1] as usize] {
                    let o = &outs[(e >> 1) as usize];
                    if !o.touching {
                        continue;
                    }
                    if e & 1 == 0 {
                        *f += o.force;
                        *t += o.torque_i;
                        count += 1;
                        if o.ratio > worst.0 {
                            worst = (o.ratio, q);
                        }
                    } else {
                        *f -= o.force;
                        *t += o.torque_j;
                    }
                }
                (count, worst)
            })
            .reduce(
                || (0, (0.0, usize::MAX)),
                |a, b| (a.0 + b.0, if b.1 .0 > a.1 .0 || (b.1 .0 == a.1 .0 && b.1 .1 < a.1 .1) { b.1 } else { a.1 }),
            );
        self.stats.particle_contacts = count;
        if worst.0 > self.stats.max_overlap_ratio {
            self.stats.max_overlap_ratio = worst.0;
            self.stats.worst_particle = worst.1;
        }
        self.pair_history.state = state;
        self.pair_out = out;
    }

    /// Particle–surface contacts, in parallel over fixed chunks of particles; loads are
    /// summed per chunk and the chunks in order, so results do not depend on threads.
    fn surface_contacts(&mut self) {
        let n = self.particles.len();
        self.surface_history.resize_with(n, Vec::new);
        if self.surfaces.is_empty() {
            return;
        }
        let ns = self.surfaces.len();
        self.surface_loads.resize(ns, SurfaceLoad::default());
        self.refresh_surface_candidates();
        if self.surface_wear.len() != ns {
            self.surface_wear = self
                .surfaces
                .surfaces
                .iter()
                .map(|s| match &s.shape {
                    crate::surfaces::SurfaceShape::Mesh(m) => vec![[0.0; 2]; m.as_trimesh().map_or(0, |t| t.num_triangles())],
                    _ => Vec::new(),
                })
                .collect();
        }
        let mut history = std::mem::take(&mut self.surface_history);
        let this = &*self;
        let chunks: Vec<SurfaceChunk> = history
            .par_chunks_mut(SURFACE_CHUNK)
            .enumerate()
            .map(|(c, hist)| {
                let mut out = SurfaceChunk { loads: vec![SurfaceLoad::default(); ns], ..Default::default() };
                let mut scratch = (Vec::new(), MeshScratch::default(), Vec::new());
                for (k, h) in hist.iter_mut().enumerate() {
                    let i = c * SURFACE_CHUNK + k;
                    let (f, t) = this.surface_contacts_of(i, h, &mut scratch, &mut out);
                    out.forces.push((f, t));
                }
                out
            })
            .collect();
        self.surface_history = history;
        for l in &mut self.surface_loads {
            l.normal_force = 0.0;
            l.tangential_force = 0.0;
        }
        for (c, ch) in chunks.into_iter().enumerate() {
            for (k, (f, t)) in ch.forces.into_iter().enumerate() {
                self.particles.force[c * SURFACE_CHUNK + k] += f;
                self.particles.torque[c * SURFACE_CHUNK + k] += t;
            }
            for (l, x) in self.surface_loads.iter_mut().zip(&ch.loads) {
                l.normal_force += x.normal_force;
                l.tangential_force += x.tangential_force;
                l.impact_energy += x.impact_energy;
                l.shear_work += x.shear_work;
            }
            for (sf, tri, shear, impact) in ch.wear {
                if let Some(w) = self.surface_wear[sf as usize].get_mut(tri as usize) {
                    w[0] += shear;
                    w[1] += impact;
                }
            }
            self.stats.surface_contacts += ch.count;
            if ch.worst.0 > self.stats.max_overlap_ratio {
                self.stats.max_overlap_ratio = ch.worst.0;
                self.stats.worst_particle = ch.worst.1;
            }
        }
    }

    /// Rebuilds the per-particle surface candidates with the Verlet list: a fixed surface
    /// is a candidate when the particle's sphere grown by the skin reaches its bounding box
    /// (a plane: its half-space); moving surfaces are always candidates.
    fn refresh_surface_candidates(&mut self) {
        if self.particles.len() < 2 || self.candidates_build == self.neighbours.builds {
            return;
        }
        use crate::surfaces::{Motion, SurfaceShape};
        let skin = self.neighbours.skin;
        let n = self.particles.len();
        self.candidate_start.clear();
        self.candidates.clear();
        self.candidate_start.push(0);
        for i in 0..n {
            let (c, r) = (self.particles.position[i], self.particles.radius[i] + skin);
            for (k, s) in self.surfaces.surfaces.iter().enumerate() {
                let near = match (&s.motion, &s.shape, s.aabb) {
                    (Motion::Rotating { .. } | Motion::Translating { .. }, _, _) => true,
                    (_, SurfaceShape::Plane, _) => s.pose.inverse_transform_point(c).z < r,
                    (_, _, Some((lo, hi))) => (c + DVec3::splat(r)).cmpge(lo).all() && (c - DVec3::splat(r)).cmple(hi).all(),
                    _ => true,
                };
                if near {
                    self.candidates.push(k as u16);
                }
            }
            self.candidate_start.push(self.candidates.len() as u32);
        }
        self.candidates_build = self.neighbours.builds;
    }

    /// The surface contacts of particle `i`: its total force and torque; updates its
    /// history list and the chunk's loads and statistics.
    fn surface_contacts_of(
        &self,
        i: usize,
        old: &mut Vec<SurfaceHistory>,
        scratch: &mut (Vec<SurfaceContact>, MeshScratch, Vec<SurfaceHistory>),
        out: &mut SurfaceChunk,
    ) -> (DVec3, DVec3) {
        let (contacts, mesh, fresh) = scratch;
        let (c, r) = (self.particles.position[i], self.particles.radius[i]);
        let (mut force, mut torque) = (DVec3::ZERO, DVec3::ZERO);
        fresh.clear();
        let dt = self.dt;
        // This particle's candidate surfaces while the list is valid, else all of them.
        let list = if self.candidates_build == self.neighbours.builds && self.candidate_start.len() == self.particles.len() + 1 {
            let k = &self.candidates[self.candidate_start[i] as usize..self.candidate_start[i + 1] as usize];
            Either::Left(k.iter().map(|&s| s as usize))
        } else {
            Either::Right(0..self.surfaces.len())
        };
        for s in list {
            contacts.clear();
            self.surfaces.contacts(s, c, r, mesh, contacts);
            if contacts.is_empty() {
                continue;
            }
            let surf = &self.surfaces.surfaces[s];
            let surf_mat = surf.material as usize;
            let Some(pair) = self.pairs.get(self.particles.material[i] as usize, surf_mat) else { continue };
            let bi = self.particle_body(i);
            for k in contacts.iter() {
                // Match the unused old contact of this surface with the closest normal.
                let mut best: Option<(usize, f64)> = None;
                for (m, h) in old.iter().enumerate() {
                    if h.surface as usize == s {
                        let cs = k.normal.dot(DVec3::from_array(h.normal));
                        if cs > COS_MATCH && best.is_none_or(|(_, bc)| cs > bc) {
                            best = Some((m, cs));
                        }
                    }
                }
                let is_new = best.is_none();
                let mut h = match best {
                    Some((m, _)) => {
                        old[m].surface = u16::MAX; // used
                        old[m].state
                    }
                    None => ContactHistory::default(),
                };
                let bj = Body {
                    velocity: surf.motion.velocity_at(k.point, k.normal),
                    angular_velocity: surf.motion.angular_velocity(),
                    radius: 0.0,
                    curvature: k.curvature,
                    mass: f64::INFINITY,
                    inertia: f64::INFINITY,
                    patch_shift: self.patch_factor[surf_mat],
                };
                let g = ContactGeometry::new(k.normal, k.delta, &bi, &bj);
                let f = pair.law.evaluate(&g, pair, &mut h, dt);
                force += f.force;
                torque += f.torque_i;
                let load = &mut out.loads[s];
                load.normal_force += f.normal;
                load.tangential_force += f.tangential;
                let shear = (f.force - g.n * g.n.dot(f.force)).dot(g.v_t).abs() * dt;
                let impact = if is_new && g.v_n < 0.0 { 0.5 * self.particles.mass[i] * g.v_n * g.v_n } else { 0.0 };
                load.shear_work += shear;
                load.impact_energy += impact;
                if matches!(surf.shape, crate::surfaces::SurfaceShape::Mesh(_)) {
                    out.wear.push((s as u16, k.feature, shear, impact));
                }
                let ratio = k.delta / r;
                if ratio > out.worst.0 {
                    out.worst = (ratio, i);
                }
                out.count += 1;
                fresh.push(SurfaceHistory { surface: s as u16, normal: k.normal.to_array(), state: h });
            }
        }
        std::mem::swap(old, fresh);
        (force, torque)
    }
}

/// Particles per chunk of the surface-contact stage (fixed, so that sums do not depend on
/// the number of threads).
const SURFACE_CHUNK: usize = 256;

#[derive(Default)]
struct SurfaceChunk {
    loads: Vec<SurfaceLoad>,
    wear: Vec<(u16, u32, f64, f64)>,
    forces: Vec<(DVec3, DVec3)>,
    count: usize,
    worst: (f64, usize),
}
