//! Particles in and out: factories inserting, sinks and the domain bounds removing, the
//! flow sensors counting crossings, and the mass balance.

use super::World;
use crate::clump::Placement;
use crate::math::{in_box, DVec3};

/// What a sink takes: the product (material delivered where it should go) or spillage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SinkKind {
    /// Material delivered (the default).
    #[default]
    Product,
    /// Material lost: off a belt's edge, out of a chute's gap.
    Spill,
}

/// A region where particles are removed (a sink), with what it has taken.
#[derive(Clone, Debug, PartialEq)]
pub struct Sink {
    /// Name.
    pub name: String,
    /// What it takes.
    pub kind: SinkKind,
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

/// A count of particles and their mass.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tally {
    /// Particles.
    pub count: u64,
    /// Their mass, kg.
    pub mass: f64,
}

impl Tally {
    /// One more particle of mass `m` kg.
    pub fn add(&mut self, m: f64) {
        self.count += 1;
        self.mass += m;
    }
}

/// What the sinks and the domain bounds have removed since t = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Removals {
    /// By the sinks of kind product.
    pub product: Tally,
    /// By the sinks of kind spill.
    pub spill: Tally,
    /// By the domain bounds.
    pub domain: Tally,
}

/// A particle leaving through a sink or the domain bounds.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(super) struct Leaver {
    /// Its row (in the news of a world cut among ranks, its global row).
    pub row: u32,
    /// The sink (`u16::MAX`: the domain bounds).
    pub sink: u16,
    /// The mass counted, kg (0 for a clump's member that goes with the one counted).
    pub mass: f64,
}

/// What the drift found for the flow stages, kept until they run.
#[derive(Clone, Debug, Default)]
pub(super) struct FlowScratch {
    /// The flow sensors' crossings in the last drift: (particle, sensor, ±1), particles
    /// ascending for each sensor.
    pub crossed: Vec<(u32, u16, i8)>,
    /// The particles that the last drift took into a sink or out of the domain: (particle,
    /// sink, `u16::MAX` for the domain bounds), ascending.
    pub leaving: Vec<(u32, u16)>,
    /// The positions before the last drift (with flow sensors only).
    pub previous_position: Vec<DVec3>,
    /// On a world cut among ranks, every rank's news of the last drift (`ranks_flow.rs`).
    pub gathered: Option<super::ranks_flow::DriftNews>,
}

impl World {
    /// Adds the flow sensors' crossings found by the last drift ([`World::kick`]), each
    /// sensor's in particle order (the same bits for any number of threads).
    pub(super) fn record_crossings(&mut self) {
        // On a world cut among ranks, every rank's crossings, in global row order (none
        // gathered: no rank's drift crossed a sensor).
        let (crossed, p) = match &self.flow.gathered {
            Some(g) => (&g.crossed, &g.crossing),
            None => (&self.flow.crossed, &self.particles),
        };
        for (k, s) in self.sensors.iter_mut().enumerate() {
            let of_k = crossed.iter().filter(|e| e.1 as usize == k).map(|&(i, _, c)| (i as usize, c));
            s.record(of_k, p, self.time);
        }
        self.flow.crossed.clear();
    }

    /// Removes the particles that the last drift took into a sink or out of the domain
    /// (found by each thread range in [`World::kick`]), counting them in particle order and
    /// keeping the order of the rest.
    pub(super) fn remove_particles(&mut self) {
        if self.share.is_some() {
            if let Some(news) = self.flow.gathered.take() {
                self.remove_across_ranks(&news);
                self.flow.gathered = Some(news);
            }
            return;
        }
        if self.flow.leaving.is_empty() {
            return;
        }
        let leavers = self.leavers();
        let mut keep = vec![true; self.particles.len()];
        for l in &leavers {
            self.count_leaving(l);
            keep[l.row as usize] = false;
        }
        self.drop_clumps(&keep);
        self.chunks.retain(&keep);
        self.drop_rows(&keep);
    }

    /// Counts a leaving particle in its sink or the domain's tally.
    pub(super) fn count_leaving(&mut self, l: &Leaver) {
        if l.mass == 0.0 {
            return;
        }
        match self.sinks.get_mut(l.sink as usize) {
            Some(s) => (s.removed, s.removed_mass) = (s.removed + 1, s.removed_mass + l.mass),
            None => self.domain_removed.add(l.mass),
        }
    }

    /// Drops the rows without `keep[k]` from the particles, their histories and the lists.
    pub(super) fn drop_rows(&mut self, keep: &[bool]) {
        self.particles.retain(keep);
        self.surface_stage.history.retain(keep);
        let new_index = crate::particles::kept_indices(keep);
        let n = self.particles.len();
        self.pair_history.retain(&mut self.neighbours, keep, &new_index, n);
        self.surface_stage.candidates.retain(self.neighbours.version, keep);
    }

    /// Lets each factory insert what its rate asks for, appends the new particles to the
    /// Verlet list and their surface candidates, and logs an inlet too crowded to keep its
    /// rate (at the first crowded step and every 1000th).
    pub(super) fn insert_particles(&mut self) {
        let before = self.particles.len();
        if self.share.is_some() {
            if let Some(news) = self.flow.gathered.take() {
                self.insert_across_ranks(news);
            }
        } else {
            self.insert_here();
        }
        if self.particles.len() != before && self.pair_history.extend(&mut self.neighbours, before, &self.particles, self.dt) {
            let (list, p) = (&self.neighbours, &self.particles);
            self.surface_stage.candidates.append(list.version, before, list.half_skins(), &self.surfaces, p);
        }
    }

    /// The factories' turn in one process, against all particles.
    fn insert_here(&mut self) {
        let (mut factories, mut new) = (std::mem::take(&mut self.factories), Vec::new());
        for f in &mut factories {
            new.clear();
            let behind = f.behind(self.time);
            let largest = if behind { self.particles.radius.iter().cloned().fold(0.0, f64::max) } else { 0.0 };
            let crowded = f.insert(self.time, &self.particles.position, &self.particles.radius, largest, &mut new);
            for n in &new {
                match self.clump_placement(n) {
                    None => _ = self.particles.push(f.material, n.radius, f.density, n.position, n.velocity, n.angular_velocity),
                    Some(p) => _ = self.place_clump(f.material, p),
                }
            }
            self.note_crowded(f, crowded);
        }
        self.factories = factories;
    }

    /// Where a factory's new particle `n` goes as a clump (none for a sphere): its template
    /// scaled to the drawn bounding radius.
    pub(super) fn clump_placement(&self, n: &crate::insertion::Inserted) -> Option<Placement> {
        let template = n.template?;
        let scale = n.radius / self.templates[template as usize].bounding_radius;
        let (position, orientation, velocity, angular_velocity) = (n.position, n.orientation, n.velocity, n.angular_velocity);
        Some(Placement { template, scale, position, orientation, velocity, angular_velocity })
    }

    /// Logs an inlet too crowded to keep its rate: at the first crowded step and every 1000th.
    pub(super) fn note_crowded(&mut self, f: &crate::insertion::Factory, crowded: bool) {
        if crowded && (f.state.crowded_steps == 1 || f.state.crowded_steps.is_multiple_of(1000)) {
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

    /// What the sinks, by kind, and the domain bounds have removed.
    pub fn removals(&self) -> Removals {
        let mut r = Removals { domain: self.domain_removed, ..Removals::default() };
        for s in &self.sinks {
            let t = match s.kind {
                SinkKind::Product => &mut r.product,
                SinkKind::Spill => &mut r.spill,
            };
            (t.count, t.mass) = (t.count + s.removed, t.mass + s.removed_mass);
        }
        r
    }

    /// The mass in the world, kg: the free spheres' and the clumps'.
    pub fn present_mass(&self) -> f64 {
        let p = &self.particles;
        p.free().map(|i| p.mass[i]).sum::<f64>() + self.clumps.mass.iter().sum::<f64>()
    }

    /// How many particles (free spheres and clumps) the world holds.
    pub fn body_count(&self) -> usize {
        self.particles.free().count() + self.clumps.len()
    }

    /// Mass bookkeeping: inserted = present + removed, to the particle.
    pub fn mass_balance(&self) -> MassBalance {
        let (mut removed, mut removed_count) = (self.domain_removed.mass, self.domain_removed.count);
        for s in &self.sinks {
            removed += s.removed_mass;
            removed_count += s.removed;
        }
        let (mut inserted, mut inserted_count) = (self.initial.mass, self.initial.count);
        for f in &self.factories {
            inserted += f.state.inserted_mass;
            inserted_count += f.state.inserted;
        }
        MassBalance {
            inserted,
            present: self.present_mass(),
            removed,
            inserted_count,
            present_count: self.body_count() as u64,
            removed_count,
        }
    }
}

/// Particles `first..` at `x` inside a sink (the first that holds them) or else outside the
/// `domain` box: (particle, sink or `u16::MAX`) appended to `found`, ascending.
pub(super) fn leaving(sinks: &[Sink], domain: Option<(DVec3, DVec3)>, first: usize, x: &[DVec3], found: &mut Vec<(u32, u16)>) {
    for (k, x) in x.iter().enumerate() {
        let sink = sinks.iter().position(|s| in_box(*x, s.min, s.max));
        let out = domain.is_some_and(|(lo, hi)| !in_box(*x, lo, hi));
        if sink.is_some() || out {
            found.push(((first + k) as u32, sink.map_or(u16::MAX, |s| s as u16)));
        }
    }
}
