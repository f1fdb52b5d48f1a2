//! The world and its time step, written as an ordered list of stages.

use crate::contact::{Body, ContactGeometry, ContactHistory, PairHistory, PairTable, SurfaceHistory};
use crate::materials::Material;
use crate::math::DVec3;
use crate::neighbours::VerletList;
use crate::particles::Particles;
use crate::surfaces::{MeshScratch, SurfaceContact, SurfaceSet};

/// The stages of one velocity-Verlet step, in order.
///
/// | stage | job |
/// |---|---|
/// | `Kick` | v += F/m Δt/2, ω += T/I Δt/2 |
/// | `Drift` | x += v Δt, t += Δt |
/// | `Neighbours` | cell grid over particle centres; candidate pairs |
/// | `ParticleContacts` | contact law on touching pairs, history carried by a merge walk |
/// | `SurfaceContacts` | particle–surface contacts, history matched by normal |
/// | `Body forces` | gravity |
/// | `Kick` (again) | v += F/m Δt/2, ω += T/I Δt/2 |
/// | `Guards` | non-finite state or overlap beyond `max_overlap_ratio` stops the run |
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// First half kick.
    Kick,
    /// Position update.
    Drift,
    /// Neighbour search.
    Neighbours,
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
    /// Pair properties by material indices.
    pub pairs: PairTable,
    /// The particles.
    pub particles: Particles,
    /// The working surfaces.
    pub surfaces: SurfaceSet,
    /// Overlap over the smaller radius above which the run stops, −.
    pub max_overlap_ratio: f64,
    /// Statistics of the last force evaluation.
    pub stats: ContactStats,
    /// The particle–particle Verlet list.
    pub neighbours: VerletList,
    pair_history: PairHistory,
    next_pair_history: PairHistory,
    surface_history: Vec<Vec<SurfaceHistory>>,
    contacts_scratch: Vec<SurfaceContact>,
    mesh_scratch: MeshScratch,
    hist_scratch: Vec<SurfaceHistory>,
    forces_ready: bool,
}

/// cos 30°: the widest normal turn over which a surface contact keeps its history.
const COS_MATCH: f64 = 0.866_025_403_784_438_6;

impl World {
    /// A world with no particles or surfaces.
    pub fn new(materials: Vec<Material>, pairs: PairTable, dt: f64, gravity: DVec3) -> Self {
        World {
            time: 0.0,
            step: 0,
            dt,
            gravity,
            materials,
            pairs,
            particles: Particles::default(),
            surfaces: SurfaceSet::default(),
            max_overlap_ratio: 0.25,
            stats: ContactStats::default(),
            neighbours: VerletList::default(),
            pair_history: PairHistory::default(),
            next_pair_history: PairHistory::default(),
            surface_history: Vec::new(),
            contacts_scratch: Vec::new(),
            mesh_scratch: MeshScratch::default(),
            hist_scratch: Vec::new(),
            forces_ready: false,
        }
    }

    /// Adds a sphere of material `material`; returns its index.
    pub fn add_particle(&mut self, material: u16, radius: f64, x: DVec3, v: DVec3, w: DVec3) -> usize {
        let rho = self.materials[material as usize].density;
        self.forces_ready = false;
        self.particles.push(material, radius, rho, x, v, w)
    }

    /// The number of contacts (particle–particle + particle–surface) of the last evaluation.
    pub fn contact_count(&self) -> usize {
        self.stats.particle_contacts + self.stats.surface_contacts
    }

    /// Advances one velocity-Verlet step of `dt` (kick–drift–kick; see [`Stage`]).
    pub fn step(&mut self) -> Result<(), Instability> {
        if !self.forces_ready {
            self.compute_forces();
            self.forces_ready = true;
        }
        let dt = self.dt;
        self.kick(0.5 * dt);
        let p = &mut self.particles;
        for (x, v) in p.position.iter_mut().zip(&p.velocity) {
            *x += *v * dt;
        }
        self.time += dt;
        self.step += 1;
        self.compute_forces();
        self.kick(0.5 * dt);
        self.guards()
    }

    fn kick(&mut self, h: f64) {
        let p = &mut self.particles;
        for i in 0..p.len() {
            p.velocity[i] += p.force[i] * (h / p.mass[i]);
            p.angular_velocity[i] += p.torque[i] * (h / p.inertia[i]);
        }
    }

    fn guards(&self) -> Result<(), Instability> {
        let p = &self.particles;
        for i in 0..p.len() {
            if !(p.position[i].is_finite() && p.velocity[i].is_finite() && p.angular_velocity[i].is_finite()) {
                return Err(Instability {
                    particle: p.id[i],
                    time: self.time,
                    message: "position or velocity is no longer finite (NaN or infinite); the time step is likely too \
                              large for the stiffest contact: use time_step: Auto(fraction: 0.2) or a smaller Fixed step"
                        .into(),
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
                     impact speed or the time step too large: raise youngs_modulus, lower the speed, or use a smaller time step",
                    self.stats.max_overlap_ratio, self.max_overlap_ratio
                ),
            });
        }
        Ok(())
    }

    /// Evaluates all forces and torques at the current state (contacts and gravity).
    pub fn compute_forces(&mut self) {
        let n = self.particles.len();
        let p = &mut self.particles;
        for i in 0..n {
            p.force[i] = self.gravity * p.mass[i];
            p.torque[i] = DVec3::ZERO;
        }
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
            patch_shift: self.materials[p.material[i] as usize].patch_shift_factor(),
        }
    }

    fn particle_contacts(&mut self) {
        let n = self.particles.len();
        if n < 2 {
            self.pair_history.keys.clear();
            self.pair_history.state.clear();
            return;
        }
        if self.neighbours.skin <= 0.0 {
            let r_min = self.particles.radius.iter().cloned().fold(f64::INFINITY, f64::min);
            self.neighbours.skin = 0.4 * r_min;
        }
        if self.neighbours.stale(&self.particles.position) {
            self.neighbours.build(&self.particles.position, &self.particles.radius);
        }
        let mut next = std::mem::take(&mut self.next_pair_history);
        next.keys.clear();
        next.state.clear();
        let mut cursor = 0usize;
        let dt = self.dt;
        for k in 0..self.neighbours.pairs.len() {
            let (i, j) = self.neighbours.pairs[k];
            let (i, j) = (i as usize, j as usize);
            let p = &self.particles;
            let d_vec = p.position[j] - p.position[i];
            let s = p.radius[i] + p.radius[j];
            let d2 = d_vec.length_squared();
            if d2 >= s * s || d2 == 0.0 {
                continue;
            }
            let d = d2.sqrt();
            let delta = s - d;
            let key = {
                let (a, b) = (p.id[i], p.id[j]);
                (a.min(b), a.max(b))
            };
            let old = &self.pair_history;
            while cursor < old.keys.len() && old.keys[cursor] < key {
                cursor += 1;
            }
            let mut h = if cursor < old.keys.len() && old.keys[cursor] == key { old.state[cursor] } else { ContactHistory::default() };
            let (bi, bj) = (self.particle_body(i), self.particle_body(j));
            let g = ContactGeometry::new(d_vec / d, delta, &bi, &bj);
            let Some(pair) = self.pairs.get(p.material[i] as usize, p.material[j] as usize) else { continue };
            let f = pair.law.evaluate(&g, pair, &mut h, dt);
            let ratio = delta / p.radius[i].min(p.radius[j]);
            let pm = &mut self.particles;
            pm.force[i] += f.force;
            pm.force[j] -= f.force;
            pm.torque[i] += f.torque_i;
            pm.torque[j] += f.torque_j;
            if ratio > self.stats.max_overlap_ratio {
                self.stats.max_overlap_ratio = ratio;
                self.stats.worst_particle = i;
            }
            self.stats.particle_contacts += 1;
            next.keys.push(key);
            next.state.push(h);
        }
        // Keys are sorted because indices follow id order (particles keep their relative order).
        debug_assert!(next.keys.windows(2).all(|w| w[0] < w[1]));
        self.next_pair_history = std::mem::replace(&mut self.pair_history, next);
    }

    fn surface_contacts(&mut self) {
        let n = self.particles.len();
        self.surface_history.resize_with(n, Vec::new);
        if self.surfaces.is_empty() {
            return;
        }
        let dt = self.dt;
        let mut contacts = std::mem::take(&mut self.contacts_scratch);
        let mut fresh = std::mem::take(&mut self.hist_scratch);
        for i in 0..n {
            let (c, r) = (self.particles.position[i], self.particles.radius[i]);
            fresh.clear();
            for s in 0..self.surfaces.len() {
                contacts.clear();
                self.surfaces.contacts(s, c, r, &mut self.mesh_scratch, &mut contacts);
                if contacts.is_empty() {
                    continue;
                }
                let surf_mat = self.surfaces.surfaces[s].material as usize;
                let Some(pair) = self.pairs.get(self.particles.material[i] as usize, surf_mat) else { continue };
                let bi = self.particle_body(i);
                let old = &mut self.surface_history[i];
                for k in &contacts {
                    // Match the unused old contact of this surface with the closest normal.
                    let mut best: Option<(usize, f64)> = None;
                    for (m, h) in old.iter().enumerate() {
                        if h.surface as usize == s {
                            let c = k.normal.dot(DVec3::from_array(h.normal));
                            if c > COS_MATCH && best.is_none_or(|(_, bc)| c > bc) {
                                best = Some((m, c));
                            }
                        }
                    }
                    let mut h = match best {
                        Some((m, _)) => {
                            let h = old[m].state;
                            old[m].surface = u16::MAX; // used
                            h
                        }
                        None => ContactHistory::default(),
                    };
                    let bj = Body {
                        velocity: DVec3::ZERO,
                        angular_velocity: DVec3::ZERO,
                        radius: 0.0,
                        curvature: k.curvature,
                        mass: f64::INFINITY,
                        inertia: f64::INFINITY,
                        patch_shift: self.materials[surf_mat].patch_shift_factor(),
                    };
                    let g = ContactGeometry::new(k.normal, k.delta, &bi, &bj);
                    let f = pair.law.evaluate(&g, pair, &mut h, dt);
                    self.particles.force[i] += f.force;
                    self.particles.torque[i] += f.torque_i;
                    let ratio = k.delta / r;
                    if ratio > self.stats.max_overlap_ratio {
                        self.stats.max_overlap_ratio = ratio;
                        self.stats.worst_particle = i;
                    }
                    self.stats.surface_contacts += 1;
                    fresh.push(SurfaceHistory { surface: s as u16, normal: k.normal.to_array(), state: h });
                }
            }
            std::mem::swap(&mut self.surface_history[i], &mut fresh);
        }
        self.contacts_scratch = contacts;
        self.hist_scratch = fresh;
    }
}
