//! Hold-up regions: the mass of particles whose centre lies in a box (of a clump, each
//! sphere's share of its mass, `Particles::mass`), sampled over time,
//! and the blockage alarm. A region named with the flow sensors that measure what enters
//! and what leaves it raises the alarm when, after start-up (the first time its outflow
//! reaches half its inflow), its hold-up keeps rising for longer than `after` seconds while
//! its outflow stays below `outflow_share` of its inflow.

use crate::math::{in_box, DVec3};
use crate::particles::Particles;
use serde::{Deserialize, Serialize};

/// A hold-up region and its alarm's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldUpRegion {
    /// Name (topic `/regions/<name>`).
    pub name: String,
    /// Box corners, m.
    pub min: DVec3,
    /// Box corners, m.
    pub max: DVec3,
    /// The flow sensors (indices) measuring what enters and what leaves, for the alarm.
    pub flows: Option<(usize, usize)>,
    /// How long the hold-up must rise with the outflow short before the alarm, s.
    pub after: f64,
    /// The outflow, as a share of the inflow, below which it counts as short, −.
    pub outflow_share: f64,
}

/// One `/regions/<name>` sample. Units: `time` s, `mass` kg, rates kg/s.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RegionSample {
    /// Whether the blockage alarm has been raised.
    pub blocked: bool,
    /// Particles inside.
    pub count: u64,
    /// The inflow sensor's mass-flow rate, kg/s (0 without one).
    pub inflow_rate: f64,
    /// The mass inside, kg.
    pub mass: f64,
    /// The outflow sensor's mass-flow rate, kg/s (0 without one).
    pub outflow_rate: f64,
    /// Simulated time, s.
    pub time: f64,
}

/// A raised blockage alarm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Blockage {
    /// The region's name.
    pub region: String,
    /// When it was raised, s.
    pub time: f64,
    /// Since when the hold-up had been rising with the outflow short, s.
    pub since: f64,
    /// The hold-up then and now, kg.
    pub mass: (f64, f64),
    /// The rates at the alarm, kg/s.
    pub rates: (f64, f64),
}

impl std::fmt::Display for Blockage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "region '{}' may be blocking at t = {:.3} s: its hold-up rose from {:.2} to {:.2} kg since t = {:.3} s while its outflow \
             stayed below its inflow ({:.2} against {:.2} kg/s)",
            self.region, self.time, self.mass.0, self.mass.1, self.since, self.rates.1, self.rates.0
        )
    }
}

/// A region's alarm state through a run (checkpointed with the world).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RegionWatch {
    /// The outflow has reached half the inflow once.
    started: bool,
    /// Since when (s) the hold-up rises with the outflow short, and the hold-up then (kg).
    rising: Option<(f64, f64)>,
    /// The hold-up at the last sample, kg.
    last_mass: f64,
    /// The alarm, once raised.
    pub alarm: Option<Blockage>,
}

impl HoldUpRegion {
    /// The region's hold-up now, with the rates `(inflow, outflow)` (kg/s); `blocked` is
    /// left for the caller, who knows the alarm.
    pub fn sample(&self, p: &Particles, time: f64, (inflow, outflow): (f64, f64)) -> RegionSample {
        let (mut mass, mut count) = (0.0, 0);
        for ((x, m), &k) in p.position.iter().zip(&p.mass).zip(&p.member) {
            if in_box(*x, self.min, self.max) {
                mass += m;
                // A clump is counted by its first sphere (a free sphere's member is 0).
                count += (k == 0) as u64;
            }
        }
        RegionSample { blocked: false, count, inflow_rate: inflow, mass, outflow_rate: outflow, time }
    }

    /// Updates the alarm with a sample; returns the alarm when it is raised by this one.
    pub fn watch(&self, s: &RegionSample, w: &mut RegionWatch) -> Option<Blockage> {
        let (inflow, outflow) = (s.inflow_rate, s.outflow_rate);
        let rising = s.mass > w.last_mass;
        w.last_mass = s.mass;
        if self.flows.is_none() || w.alarm.is_some() {
            return None;
        }
        w.started |= inflow > 0.0 && outflow >= 0.5 * inflow;
        let short = w.started && inflow > 0.0 && outflow < self.outflow_share * inflow;
        match (short, w.rising) {
            (false, _) => w.rising = None,
            (true, None) => w.rising = rising.then_some((s.time, s.mass)),
            (true, Some((since, m0))) => {
                if s.time - since > self.after && s.mass > m0 {
                    let b = Blockage { region: self.name.clone(), time: s.time, since, mass: (m0, s.mass), rates: (inflow, outflow) };
                    w.alarm = Some(b.clone());
                    return Some(b);
                }
            }
        }
        None
    }
}
