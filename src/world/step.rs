//! The time step: velocity Verlet, its stages written once, here, in the order they run.
//!
//! | stage | where | job |
//! |---|---|---|
//! | kick + drift | [`World::kick`] | v += F/m Δt/2, ω += T/I Δt/2, x += v Δt; per thread range also the ghost copies, the flow sensors' crossings and the particles leaving (in a run, fused with the last step's final kick) |
//! | clock | here | t += Δt |
//! | surfaces | [`crate::surfaces::SurfaceSet::update`] | moving surfaces to their pose at t, time windows |
//! | news | [`World::share_flow`] | on a world cut among ranks: the ghosts' new state up, and every rank's crossings, leaving rows and rows near the factories to all ranks (`ranks_flow.rs`) |
//! | sensors | [`World::record_crossings`] | the mass that crossed each flow sensor in the drift |
//! | removal | [`World::remove_particles`] | particles in a sink or out of the domain: counted, dropped from the Verlet list |
//! | insertion | [`World::insert_particles`] | factories place what their rate asks for, appended to the Verlet list |
//! | order | [`World::sort_particles`] | every `sort_interval` steps a re-sort by recursive bisection, and the surface chunks regrouped (`chunks.rs`) |
//! | forces | [`World::contacts`] | the Verlet list refreshed; the pair stage (gravity is the first term of each particle's sum) and the surface stage on the thread ranges |
//! | clumps | [`World::sum_clump_forces`] | each clump's force and moment about its centre from its members' (the kick passes move clumps rigidly: `clump_stage.rs`) |
//! | final kick | [`World::kick`] | v += F/m Δt/2, ω += T/I Δt/2, deferred in a run into the next step's first pass ([`World::advance`]) |
//! | guards | [`World::guards`] | a non-finite state, a runaway speed or an overlap beyond the limit stops the run |

use super::guards::Instability;
use super::stats::ContactStats;
use super::World;
use crate::contact::Velocities;

impl World {
    /// Advances one velocity-Verlet step of `dt` (kick–drift–kick; see the module's table).
    pub fn step(&mut self) -> Result<(), Instability> {
        self.advance()?;
        self.sync()
    }

    /// [`World::step`] with its final half kick left pending: the velocities lag it until
    /// [`World::sync`], or until the next `advance`, which applies it and its guards in the
    /// same pass as its own first half kick (one pass over the particles instead of two,
    /// the same arithmetic: the results are bit-identical to `step`'s). Whoever reads the
    /// velocities, adds particles or saves a checkpoint syncs first. An overlap beyond the
    /// limit stops the run as `step` does; a non-finite or runaway particle found by the
    /// fused pass is reported for the step it belongs to (its time, its particle, its
    /// speed), with the particles already drifted half a kick and a step on. After an
    /// error the world is not to be advanced further.
    pub fn advance(&mut self) -> Result<(), Instability> {
        self.prepare();
        let h = 0.5 * self.dt;
        let pending = std::mem::take(&mut self.kick_pending);
        if pending && self.overlap_beyond_limit_anywhere() {
            // Known before the pass: stop where a whole step stops.
            self.kick_pending = true;
            return self.sync();
        }
        let kicked = if pending { self.kick::<true, true>(h) } else { self.kick::<false, true>(h) };
        // Counted before anything can return: the particles have drifted (the ghosts too).
        // On ranks, in the same reduction: whether any rank's drift has flow news.
        let news = (!self.flow.crossed.is_empty() || !self.flow.leaving.is_empty()) as u8 as f64;
        let [fastest, news] = self.across_ranks_each([kicked.fastest, news], crate::cluster::Reduce::Max);
        self.neighbours.drifted(fastest, self.dt);
        if pending {
            self.guards((kicked.bad, kicked.fast), h)?;
        }
        self.time += self.dt;
        self.step += 1;
        self.surfaces.update(self.time);
        self.share_flow(news > 0.0);
        self.record_crossings();
        self.remove_particles();
        self.insert_particles();
        self.velocities = Velocities::HalfStep;
        self.compute_forces();
        self.velocities = Velocities::AtState;
        self.kick_pending = true;
        Ok(())
    }

    /// Applies the pending final half kick of the last [`World::advance`] and its guards
    /// (nothing when none is pending).
    pub fn sync(&mut self) -> Result<(), Instability> {
        if !std::mem::take(&mut self.kick_pending) {
            return Ok(());
        }
        let kicked = self.kick::<true, false>(0.5 * self.dt);
        self.guards((kicked.bad, kicked.fast), 0.0)
    }

    /// Evaluates all forces and torques at the current state (gravity and contacts); every
    /// `sort_interval` steps the particles are first re-sorted and the surface chunks
    /// regrouped. A world cut among ranks
    /// first exchanges what its ghost rows need (`ranks.rs`).
    pub fn compute_forces(&mut self) {
        // One surface-history list per particle, also for those inserted since the last call.
        self.surface_stage.history.resize(self.particles.len());
        let (sort, regroup) = (self.sort_due(), self.regroup_due());
        if self.share.is_some() {
            self.ranks_before_pass(sort, regroup);
        } else {
            if sort {
                self.sort_particles();
            }
            if regroup {
                self.chunks = super::chunks::Chunks::even(&self.particles.member);
            }
        }
        self.stats = ContactStats::default();
        if let Some(share) = &mut self.share {
            share.stats_gathered = false;
        }
        self.contacts();
        self.sum_clump_forces();
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactLaw, PairProperties, PairTable};
    use crate::materials::Material;
    use crate::math::DVec3;

    /// A run that defers its final kicks (`advance`, as the run loop does) stops on an
    /// overlap beyond the limit exactly where whole steps stop: the same step, the same
    /// message, the same bits of x and v. A sphere at 2 m/s onto a floor of E = 1e5 Pa
    /// sinks through the limit within a few hundred steps.
    #[test]
    fn a_deferred_run_stops_on_an_overlap_where_whole_steps_stop() {
        let soft = || {
            let m = Material::new("m", 2500.0, 1e5, 0.3);
            let mut pairs = PairTable::new(1);
            pairs.set(0, 0, PairProperties::new(&m, &m, 0.5, 0.5, 0.0, ContactLaw::COMPLETE));
            let mut w = World::new(vec![m], pairs, 1e-5, DVec3::new(0.0, 0.0, -9.81));
            w.surfaces.add("floor", 0, crate::surfaces::SurfaceShape::Plane, parry3d_f64::math::Pose::IDENTITY);
            w.add_particle(0, 0.005, DVec3::new(0.0, 0.0, 0.0051), DVec3::new(0.1, 0.0, -2.0), DVec3::ZERO);
            w
        };
        let stop = |w: &mut World, deferred: bool| {
            for _ in 0..100_000 {
                let r = if deferred { w.advance() } else { w.step() };
                if let Err(e) = r {
                    return (w.step, e.to_string());
                }
            }
            panic!("no instability");
        };
        let (mut a, mut b) = (soft(), soft());
        let (sa, sb) = (stop(&mut a, false), stop(&mut b, true));
        assert!(sa.1.contains("overlap"), "{}", sa.1);
        assert_eq!(sa, sb);
        let bits = |w: &World| [w.particles.position[0], w.particles.velocity[0]].map(|v| v.to_array().map(f64::to_bits));
        assert_eq!(bits(&a), bits(&b));
    }
}
