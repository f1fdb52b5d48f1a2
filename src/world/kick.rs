//! The half kicks and the drift, fused into one pass over each thread range's particles,
//! which also writes the ghost copies and finds the flow sensors' crossings and the
//! particles leaving. Clump members take the places their clump's rigid motion gives them
//! (`clump_stage.rs`).

use super::flow::leaving;
use super::World;
use crate::math::DVec3;
use crate::parallel::ghosts::{write_ghosts, Moving};
use crate::parallel::on_threads;
use crate::parallel::ranges::split_mut;

/// What a kick pass found: the first particle whose state is no longer finite and the
/// first faster than the speed limit after a final kick (`usize::MAX`: none), and the
/// largest speed of the drift (m/s, 0 without one).
#[derive(Clone, Copy, Debug)]
pub struct Kicked {
    /// The first non-finite particle.
    pub bad: usize,
    /// The first runaway particle.
    pub fast: usize,
    /// The largest drift speed, m/s.
    pub fastest: f64,
}

impl World {
    /// The half kicks v += F/m h, ω += T/I h in one pass over the particles: with `FINAL`
    /// the one that ends a step, then its checks; with `FIRST` the one that starts a step,
    /// then the drift x += v Δt, the ghost copies and the flow sensors' crossings (kept for
    /// [`World::record_crossings`]); with both, the first after the final (the forces do
    /// not change between them).
    /// The first half kick needs no check: what it could spoil (v from F, x from v) the
    /// final one checks within the same step.
    pub(super) fn kick<const FINAL: bool, const FIRST: bool>(&mut self, h: f64) -> Kicked {
        let (lim2, dt) = (self.speed_limit * self.speed_limit, self.dt);
        // The clumps move as rigid bodies; their members' rows take where they go.
        let clumped = !self.clumps.is_empty();
        let clump_fastest = if clumped { self.move_clumps::<FINAL, FIRST>(h) } else { 0.0 };
        // The contact pass's ranges, so that each thread keeps its particles in cache.
        let ranges = self.ranges.current(self.first_own(), self.particles.len());
        // The flow sensors compare each range's positions before and after its drift,
        // copied and scanned by the range's own thread (serially it cost 5 % of a run).
        let (sensors, sense) = (&self.sensors, FIRST && !self.sensors.is_empty());
        // So are the sinks and the domain bounds.
        let (sinks, domain) = (&self.sinks, self.domain);
        let leave = FIRST && (!sinks.is_empty() || domain.is_some());
        let n = self.particles.len();
        if sense {
            self.flow.previous_position.resize(n, DVec3::ZERO);
        }
        let previous: Vec<Option<&mut [DVec3]>> = if sense {
            split_mut(&mut self.flow.previous_position, &ranges).into_iter().map(Some).collect()
        } else {
            ranges.iter().map(|_| None).collect()
        };
        let placed = &self.clump_placed;
        let p = &mut self.particles;
        let (m, inertia, f, t, clump) = (&p.mass, &p.inertia, &p.force, &p.torque, &p.clump);
        let (x, v, w) =
            (split_mut(&mut p.position, &ranges), split_mut(&mut p.velocity, &ranges), split_mut(&mut p.angular_velocity, &ranges));
        // The ghost copies, written by their owner range when the set fits the coming pass.
        let ghosts_due = FIRST && ranges.len() > 1 && self.pair_stage.ghosts.fits(self.neighbours.version, &ranges);
        let ghosts: Vec<Option<_>> = if ghosts_due {
            self.pair_stage.ghosts.split_mut().into_iter().map(Some).collect()
        } else {
            ranges.iter().map(|_| None).collect()
        };
        let parts: Vec<_> = x.into_iter().zip(v).zip(w).zip(ranges).zip(ghosts).zip(previous).collect();
        let done = on_threads(parts, |_, (((((x, v), w), (o, _)), ghost), mut previous)| {
            let (mut bad, mut fast, mut fastest, mut crossed, mut left) = (usize::MAX, usize::MAX, 0.0f64, Vec::new(), Vec::new());
            if let Some(x0) = previous.as_deref_mut() {
                x0.copy_from_slice(x);
            }
            let n = x.len();
            let (m, inertia, f, t, clump) = (&m[o..o + n], &inertia[o..o + n], &f[o..o + n], &t[o..o + n], &clump[o..o + n]);
            for k in 0..n {
                if clumped && clump[k] != crate::clump::FREE {
                    continue;
                }
                // Values kept in registers: reading back what was just stored would
                // straddle two stores and stall the store forwarding.
                let (dv, dw) = (f[k] * (h / m[k]), t[k] * (h / inertia[k]));
                let (mut vk, mut wk) = (v[k], w[k]);
                if FINAL {
                    (vk, wk) = (vk + dv, wk + dw);
                    // A NaN or an infinity anywhere makes the sum non-finite.
                    if !(x[k] + vk + wk).element_sum().is_finite() {
                        bad = bad.min(o + k);
                    }
                    if vk.length_squared() > lim2 {
                        fast = fast.min(o + k);
                    }
                }
                if FIRST {
                    (vk, wk) = (vk + dv, wk + dw);
                    x[k] += vk * dt;
                    let s2 = vk.length_squared();
                    // One maxsd (a NaN speed is the guards' business).
                    fastest = if s2 > fastest { s2 } else { fastest };
                }
                (v[k], w[k]) = (vk, wk);
            }
            if clumped {
                let (lo, hi) = (placed.partition_point(|q| (q.row as usize) < o), placed.partition_point(|q| (q.row as usize) < o + n));
                for q in &placed[lo..hi] {
                    let k = q.row as usize - o;
                    (x[k], v[k], w[k]) = (q.x, q.v, q.w);
                    if FINAL {
                        if !(q.x + q.v + q.w).element_sum().is_finite() {
                            bad = bad.min(o + k);
                        }
                        if q.checked.length_squared() > lim2 {
                            fast = fast.min(o + k);
                        }
                    }
                }
            }
            if let Some(run) = ghost {
                write_ghosts(run, o, Moving { x, v, w });
            }
            if let Some(x0) = previous {
                crate::sensors::crossings(sensors, o, (x0, x), &mut crossed);
            }
            if leave {
                leaving(sinks, domain, o, x, &mut left);
            }
            (bad, fast, fastest, crossed, left)
        });
        if ghosts_due {
            self.pair_stage.ghosts.fresh = true;
        }
        let mut all = (usize::MAX, usize::MAX, 0.0f64);
        for (bad, fast, fastest, crossed, left) in done {
            all = (all.0.min(bad), all.1.min(fast), all.2.max(fastest));
            self.flow.crossed.extend(crossed);
            self.flow.leaving.extend(left);
        }
        let (bad, fast, fastest) = all;
        Kicked { bad, fast, fastest: fastest.sqrt().max(clump_fastest) }
    }
}
