//! What a run's numbers mean to its user: the run statistics (energies, counts, the worst
//! overlap) and the liner maps ([`liner`]).

pub mod liner;

use crate::world::World;
use serde::Serialize;

/// One `/stats` sample. Units: `time` s, energies J, `max_overlap_ratio` overlap over the
/// smaller radius (−).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Stats {
    /// Simulated time, s.
    pub time: f64,
    /// Translational kinetic energy Σ ½ m v², J.
    pub kinetic_energy: f64,
    /// Rotational kinetic energy Σ ½ I ω², J.
    pub rotational_energy: f64,
    /// Particles in the world.
    pub particles: usize,
    /// Contacts (particle–particle plus particle–surface).
    pub contacts: usize,
    /// Largest overlap ratio of the last step, −.
    pub max_overlap_ratio: f64,
}

impl Stats {
    /// Samples the world now.
    pub fn of(world: &World) -> Self {
        Stats {
            time: world.time,
            kinetic_energy: world.kinetic_energy(),
            rotational_energy: world.rotational_energy(),
            particles: world.body_count(),
            contacts: world.contact_count(),
            max_overlap_ratio: world.stats.max_overlap_ratio,
        }
    }
}
