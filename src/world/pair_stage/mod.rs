//! The particle–particle stage: the contact law on each touching Verlet-list entry
//! ([`kernel`]) and the per-particle sums in a fixed order ([`sums`]).

mod kernel;
mod sums;

pub use kernel::View;
pub use sums::{Cross, Sums};

use super::World;
use crate::contact::ContactHistory;
use crate::parallel::Ghosts;

/// What the pair stage keeps from step to step besides the list and its histories.
#[derive(Clone, Debug, Default)]
pub struct PairStage {
    /// Copies of the particles read across thread ranges.
    pub ghosts: Ghosts,
    /// Per thread range, its touching cross entries of the last pass in row order (the
    /// buffers kept for the next).
    pub cross: Vec<Vec<Cross>>,
    /// The buffer the next pass writes the contact loads into (then traded with the
    /// particles' own).
    pub load_next: Vec<f64>,
    /// Per particle, its radius and how far it may move in the coming half step, m
    /// ([`World::fill_reach`]; empty when no force is a step mean).
    pub reach: Vec<f64>,
}

/// The histories of a run of list entries and their active bytes
/// ([`crate::neighbours::PairHistories`]).
pub struct EntrySlots<'a> {
    /// The entries' histories.
    pub state: &'a mut [ContactHistory],
    /// Their active bytes.
    pub active: &'a mut [u8],
}

impl World {
    /// How far beyond its radius (m) particle i may reach within the coming half step,
    /// with a quarter to spare: 0.625 Δt |v_i|; two particles whose reaches overlap may
    /// touch before the step's kick interval ends, which the normal force's step mean
    /// reads. Beside a surface its fastest point's speed is added. 0 when no pair's force
    /// is a step mean.
    pub(super) fn fill_reach(&mut self) {
        let p = &self.particles;
        let reach = &mut self.pair_stage.reach;
        reach.clear();
        if self.pairs.has_step_means() {
            let k = 0.625 * self.dt;
            reach.extend(p.radius.iter().zip(&p.velocity).map(|(r, v)| r + k * v.length()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactLaw, PairProperties, PairTable};
    use crate::materials::Material;
    use crate::math::DVec3;

    /// Two spheres pressed together and sliding, for `steps` steps, then placed at `x`
    /// with velocities `v` and no spin.
    fn sliding_pair(steps: usize, x: [DVec3; 2], v: [DVec3; 2]) -> World {
        let m = Material::new("m", 2500.0, 1e7, 0.3);
        let mut pairs = PairTable::new(1);
        pairs.set(0, 0, PairProperties::new(&m, &m, 0.5, 0.5, 0.0, ContactLaw::COMPLETE));
        let mut w = World::new(vec![m], pairs, 1e-6, DVec3::ZERO);
        w.add_particle(0, 0.005, DVec3::new(0.0, 0.0, 0.0099), DVec3::new(0.05, 0.0, 0.0), DVec3::ZERO);
        w.add_particle(0, 0.005, DVec3::ZERO, DVec3::new(-0.05, 0.0, 0.0), DVec3::ZERO);
        for _ in 0..steps {
            w.step().unwrap();
        }
        w.particles.position.copy_from_slice(&x);
        w.particles.velocity.copy_from_slice(&v);
        w.particles.angular_velocity.fill(DVec3::ZERO);
        w
    }

    /// A pair that comes apart while it stays in the Verlet list has its history reset (the
    /// filter's active byte), so that when it touches again it starts as a fresh contact:
    /// pressed and sliding for 200 steps (a tangential spring builds up), then 0.2 mm apart
    /// (the list is not rebuilt: 0.3 mm is less than half the skin), then pressed again —
    /// its forces must equal, bit for bit, those of the same pair meeting for the first time.
    /// Without the reset the old spring adds to the new one.
    #[test]
    fn a_pair_that_came_apart_starts_afresh() {
        let v = [DVec3::new(0.05, 0.0, 0.0), DVec3::new(-0.05, 0.0, 0.0)];
        let mut a = sliding_pair(200, [DVec3::new(0.0, 0.0, 0.0099), DVec3::ZERO], v);
        assert!(a.pair_history.state[0].spring() != DVec3::ZERO && a.pair_history.active[0] == 1);
        let builds = a.neighbours.builds;
        a.particles.position[0] = DVec3::new(0.0, 0.0, 0.0102);
        a.compute_forces();
        assert_eq!((a.neighbours.builds, a.neighbours.len(), a.contact_count()), (builds, 1, 0), "apart, still listed");
        assert_eq!((a.pair_history.state[0], a.pair_history.active[0]), (ContactHistory::default(), 0));
        let again = [DVec3::new(0.001, 0.0, 0.0099), DVec3::ZERO];
        a.particles.position.copy_from_slice(&again);
        a.compute_forces();
        assert_eq!(a.neighbours.builds, builds);
        let mut fresh = sliding_pair(0, again, v);
        fresh.compute_forces();
        assert!(a.particles.force[0].length() > 0.0);
        for (p, q) in [(a.particles.force[0], fresh.particles.force[0]), (a.particles.torque[0], fresh.particles.torque[0])] {
            assert_eq!(p.to_array().map(f64::to_bits), q.to_array().map(f64::to_bits), "{p} vs {q}");
        }
    }
}
