//! The guards that stop a run: a non-finite state, a runaway speed, an overlap beyond the
//! limit; each with a sentence naming the particle, the time, the likely cause and a remedy.

use super::World;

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

impl World {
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

    /// True when the last force evaluation found an overlap beyond `max_overlap_ratio`.
    pub(super) fn overlap_beyond_limit(&self) -> bool {
        self.stats.max_overlap_ratio > self.max_overlap_ratio
    }

    /// True when the last force evaluation found an overlap beyond `max_overlap_ratio` on
    /// any rank (collective on a world cut among ranks).
    pub(super) fn overlap_beyond_limit_anywhere(&self) -> bool {
        self.across_ranks(self.overlap_beyond_limit() as u8 as f64, crate::cluster::Reduce::Max) > 0.0
    }

    /// [`World::guards_here`] on every rank alike (collective on a world cut among ranks):
    /// when any rank's guards stop the run, the world is gathered on rank 0, which names
    /// the particle one process would name (the first bad row in global order; the
    /// statistics gathered), and every rank stops.
    pub(super) fn guards(&mut self, first_bad: (usize, usize), kicked_on: f64) -> Result<(), Instability> {
        let Some(share) = &self.share else { return self.guards_here(first_bad, kicked_on) };
        let n = self.particles.len();
        let row = |k: usize| if k < n { -(share.global(k) as f64) } else { f64::NEG_INFINITY };
        let local = [self.overlap_beyond_limit() as u8 as f64, row(first_bad.0), row(first_bad.1)];
        let [overlap, bad, fast] = self.across_ranks_each(local, crate::cluster::Reduce::Max);
        if overlap == 0.0 && bad == f64::NEG_INFINITY && fast == f64::NEG_INFINITY {
            return Ok(());
        }
        self.gather();
        let at = |r: f64| if r.is_finite() { -r as usize } else { usize::MAX };
        match crate::cluster::place().rank {
            0 => self.guards_here((at(bad), at(fast)), kicked_on),
            r => Err(Instability { particle: 0, time: self.time, message: format!("rank {r} stopped with rank 0") }),
        }
    }

    /// Stops the run on the first non-finite particle, the first runaway one (`first_bad`,
    /// from the final kick) or an overlap beyond the limit. `kicked_on` (s): the half kick
    /// the velocities have had since the final kick (Δt/2 after the fused pass, else 0),
    /// taken off again for the speed reported.
    fn guards_here(&self, first_bad: (usize, usize), kicked_on: f64) -> Result<(), Instability> {
        let p = &self.particles;
        if first_bad.0 < p.len() {
            let i = first_bad.0;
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
        if first_bad.1 < p.len() {
            let i = first_bad.1;
            return Err(Instability {
                particle: p.id[i],
                time: self.time,
                message: format!(
                    "speed {:.3e} m/s is more than 50 times the fastest expected ({:.3} m/s): energy grew without a \
                     source, a sign of an unstable contact{}",
                    if p.clump[i] == crate::particles::FREE {
                        (p.velocity[i] - p.force[i] * (kicked_on / p.mass[i])).length()
                    } else {
                        // A clump member's: as it left the pass (its clump's half kick is not undone here).
                        p.velocity[i].length()
                    },
                    self.speed_limit / 50.0,
                    self.remedy()
                ),
            });
        }
        if self.overlap_beyond_limit() {
            let i = self.stats.worst_particle;
            // A clump's whole mass lands on one of its spheres: the smaller that sphere
            // against the clump, the deeper (δ/r ∝ r^(−6/5) at a given clump mass).
            let clump = match p.clump.get(i) {
                Some(&c) if c != crate::particles::FREE => {
                    let t = &self.templates[self.clumps.template[c as usize] as usize];
                    format!(
                        "; it is a sphere of a clump (clump {}, its sphere {:.2} of the clump's bounding radius, the smallest {:.2}): a template whose smallest sphere is larger overlaps less (FromMesh: raise `smallest`)",
                        self.clumps.id[c as usize],
                        t.members[p.member[i] as usize].radius / t.bounding_radius,
                        t.smallest_radius() / t.bounding_radius
                    )
                }
                _ => String::new(),
            };
            return Err(Instability {
                particle: p.id[i],
                time: self.time,
                message: format!(
                    "overlap reached {:.3} of its radius (limit max_overlap_ratio = {}); the contact is too soft for the \
                     impact speed or the time step {:.3e} s too large: raise youngs_modulus or lower the speed{}{clump}",
                    self.stats.max_overlap_ratio,
                    self.max_overlap_ratio,
                    self.dt,
                    self.remedy()
                ),
            });
        }
        Ok(())
    }
}
