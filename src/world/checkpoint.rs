//! Checkpoints: the complete dynamic state of a world — particles, forces, contact
//! histories, factory and random state, sensor accumulators and region alarms, surface
//! loads and wear, and the clock — so that a resumed run continues bit for bit. Surface poses follow from the
//! clock and are not stored. Encoded with bincode (f64 bit patterns preserved).

use super::flow::Tally;
use super::surface_stage::SurfaceHistories;
use super::{SurfaceLoad, World};
use crate::contact::SurfaceHistory;
use crate::insertion::FactoryState;
use crate::neighbours::PairEntry;
use crate::particles::Particles;
use crate::sensors::{RegionWatch, SensorState};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format version written into every checkpoint.
pub const CHECKPOINT_VERSION: u32 = 9;

/// Everything that changes during a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Format version.
    pub version: u32,
    /// Scenario name (a resume must use the same scenario).
    pub scenario: String,
    /// The scenario's fingerprint with its duration, output file and checkpoint interval left out
    /// (`scenario::Built::fingerprint`): a resume may extend the run or write elsewhere,
    /// nothing else.
    pub fingerprint: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Time step, s.
    pub dt: f64,
    /// Particles (spheres, clump members among them).
    pub particles: Particles,
    /// The clumps (rigid bodies of member spheres).
    pub clumps: crate::clump::Clumps,
    /// The lasting particle–particle contacts, by particle id (`i` the particle whose row
    /// holds the entry), the history seen from i.
    pub pair_contacts: Vec<PairEntry>,
    /// Surface-contact histories per particle.
    pub surface_history: Vec<Vec<SurfaceHistory>>,
    /// The rows' surface chunks (their sums' order).
    pub chunks: super::chunks::Chunks,
    /// Surface loads (last step's forces and the accumulated energies).
    pub surface_loads: Vec<SurfaceLoad>,
    /// What each triangle of the mesh surfaces has taken.
    pub surface_wear: Vec<Vec<super::TriangleWear>>,
    /// Factories in scenario order.
    pub factories: Vec<FactoryState>,
    /// What each sink removed.
    pub sinks: Vec<Tally>,
    /// What the domain bounds removed.
    pub domain_removed: Tally,
    /// What was placed at t = 0.
    pub initial: Tally,
    /// Flow sensors in scenario order.
    pub sensors: Vec<SensorState>,
    /// The hold-up regions' alarm states in scenario order.
    pub region_watches: Vec<RegionWatch>,
}

impl Checkpoint {
    /// Writes the checkpoint atomically (a temporary file beside it renamed over `path`: a
    /// link at `path` is replaced, never written through): [`MAGIC`], the format version
    /// (u32 LE), the CRC32 of the payload (u32 LE), the payload (bincode).
    pub fn save(&self, path: &Path) -> Result<(), String> {
        let payload = bincode::serialize(self).map_err(|e| e.to_string())?;
        let mut bytes = Vec::with_capacity(payload.len() + 16);
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        bytes.extend_from_slice(&payload);
        crate::files::write_by_rename(path, &bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))
    }

    /// Reads a checkpoint, refusing with a sentence one that is not a Sypka checkpoint, of
    /// another format version, damaged (its checksum) or not a state a run can be in (time
    /// not finite, negative or not its step count × Δt).
    pub fn load(path: &Path) -> Result<Self, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read checkpoint {}: {e}", path.display()))?;
        if bytes.len() < 16 || &bytes[..8] != MAGIC {
            return Err(format!("{} is not a Sypka checkpoint", path.display()));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != CHECKPOINT_VERSION {
            return Err(format!("{}: checkpoint format version {version} (this Sypka reads {CHECKPOINT_VERSION})", path.display()));
        }
        let crc = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes"));
        if crc != crc32fast::hash(&bytes[16..]) {
            return Err(format!("{} is damaged: its checksum does not match its contents; resume from another checkpoint", path.display()));
        }
        let c: Checkpoint = bincode::deserialize(&bytes[16..]).map_err(|e| format!("{} is damaged: {e}", path.display()))?;
        let drift = (c.time - c.step as f64 * c.dt).abs();
        if !(c.time.is_finite() && c.time >= 0.0 && c.dt.is_finite() && c.dt > 0.0 && drift <= 1e-6 * c.time.max(c.dt)) {
            return Err(format!(
                "{} is not a state a run can be in: t = {} s after {} steps of {} s; resume from another checkpoint",
                path.display(),
                c.time,
                c.step,
                c.dt
            ));
        }
        Ok(c)
    }
}

impl World {
    /// Refuses clumps that the particles' member rows or this world's templates do not
    /// match: a template index beyond the templates, a member row naming a missing clump or
    /// member, or a clump member missing or found twice.
    fn check_clumps(&self, p: &Particles, c: &crate::clump::Clumps) -> Result<(), String> {
        let bad = |what: &str| Err(format!("the checkpoint's clumps are inconsistent: {what}"));
        if !c.lengths_agree() {
            return bad("columns of different lengths");
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let finite = |v: &crate::math::DVec3| v.is_finite();
        if !(c.mass.iter().chain(&c.scale).all(|&x| positive(x))
            && c.inertia.iter().all(|i| i.is_finite() && i.min_element() > 0.0)
            && c.position.iter().chain(&c.velocity).chain(&c.force).chain(&c.torque).all(finite)
            && c.rotation.iter().all(|r| r.l.is_finite() && r.q.is_finite() && (r.q.length() - 1.0).abs() < 1e-9))
        {
            return bad("a non-positive mass, scale or inertia, a state not finite, or an orientation not a unit quaternion");
        }
        if c.template.iter().any(|&t| t as usize >= self.templates.len()) {
            return bad("a clump's shape is not among the scenario's templates");
        }
        let members = |t: u16| self.templates[t as usize].members.len();
        let mut seen: Vec<Vec<bool>> = c.template.iter().map(|&t| vec![false; members(t)]).collect();
        for (&k, &m) in p.clump.iter().zip(&p.member) {
            if k == crate::clump::FREE {
                continue;
            }
            match seen.get_mut(k as usize).and_then(|s| s.get_mut(m as usize)) {
                Some(s) if !*s => *s = true,
                _ => return bad("a member sphere names a missing clump or member, or one twice"),
            }
        }
        if seen.iter().flatten().any(|s| !s) {
            return bad("a clump's member sphere is missing");
        }
        Ok(())
    }
}

/// The first bytes of every checkpoint file.
pub const MAGIC: &[u8; 8] = b"SYPKACK\0";

impl World {
    /// The complete dynamic state, for a checkpoint.
    pub fn checkpoint(&self, scenario: &str) -> Checkpoint {
        assert!(!self.kick_pending, "a checkpoint of a world whose final half kick is pending (sync first)");
        Checkpoint {
            version: CHECKPOINT_VERSION,
            scenario: scenario.into(),
            fingerprint: 0,
            time: self.time,
            step: self.step,
            dt: self.dt,
            particles: self.particles.clone(),
            clumps: self.clumps.clone(),
            pair_contacts: self.pair_history.entries_by_id(&self.neighbours, &self.particles.id),
            surface_history: self.surface_stage.history.to_lists(),
            chunks: self.chunks.clone(),
            surface_loads: self.surface_loads.clone(),
            surface_wear: self.surface_wear.clone(),
            factories: self.factories.iter().map(|f| f.state.clone()).collect(),
            sinks: self.sinks.iter().map(|s| Tally { count: s.removed, mass: s.removed_mass }).collect(),
            domain_removed: self.domain_removed,
            initial: self.initial,
            sensors: self.sensors.iter().map(|s| s.state.clone()).collect(),
            region_watches: self.region_watches.clone(),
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
        let n = q.len();
        if !q.lengths_agree() {
            return Err("the checkpoint is inconsistent: particle arrays of different lengths".into());
        }
        let mut index_of: Vec<(u32, u32)> = q.id.iter().enumerate().map(|(i, &id)| (id, i as u32)).collect();
        index_of.sort_unstable();
        if index_of.windows(2).any(|w| w[0].0 == w[1].0) || q.id.iter().any(|&id| id >= q.next_id) {
            return Err("the checkpoint is inconsistent: particle ids repeated or beyond the next id".into());
        }
        let index = |id: u32| index_of.binary_search_by_key(&id, |e| e.0).map(|k| index_of[k].1).ok();
        let mut pair_entries = Vec::with_capacity(c.pair_contacts.len());
        for e in &c.pair_contacts {
            match (index(e.i), index(e.j)) {
                (Some(i), Some(j)) if i != j => pair_entries.push(PairEntry { i, j, history: e.history }),
                _ => return Err("the checkpoint is inconsistent: a contact history names a missing particle".into()),
            }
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
        self.check_clumps(&c.particles, &c.clumps)?;
        if !c.chunks.well_formed() || c.chunks.rows() != n {
            return Err("the checkpoint is inconsistent: its surface chunks do not cover its particles".into());
        }
        self.chunks = c.chunks;
        self.particles = c.particles;
        self.clumps = c.clumps;
        self.index_clump_rows();
        self.time = c.time;
        self.step = c.step;
        self.pair_history.set_entries(&mut self.neighbours, n, pair_entries);
        self.surface_stage.history = SurfaceHistories::from_lists(c.surface_history);
        self.surface_stage.history.resize(n);
        self.surface_loads = c.surface_loads;
        self.surface_wear = c.surface_wear;
        for (f, s) in self.factories.iter_mut().zip(c.factories) {
            f.state = s;
        }
        for (k, t) in self.sinks.iter_mut().zip(c.sinks) {
            (k.removed, k.removed_mass) = (t.count, t.mass);
        }
        self.domain_removed = c.domain_removed;
        self.initial = c.initial;
        for (s, st) in self.sensors.iter_mut().zip(c.sensors) {
            s.state = st;
        }
        self.region_watches = c.region_watches;
        self.bodies_together();
        self.neighbours.invalidate();
        self.surfaces.update(self.time);
        self.forces_ready = true;
        self.kick_pending = false;
        Ok(())
    }
}
