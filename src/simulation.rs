//! Running a world for a duration: the step loop with its frame and statistics schedule,
//! interrupt checks and the guarantee that output is closed whatever happens.

use crate::analysis::liner::LinerReport;
use crate::analysis::Stats;
use crate::error::Error;
use crate::record::topics::{self, SurfaceLoadMessage};
use crate::record::{Bounds, Frame, Recorder, SurfaceGeometry, SurfacePose};
use crate::sensors::RegionWatch;
use crate::world::{MassBalance, World};

/// A frame of `world`, with its force network when `contacts` > 0.
fn frame(world: &World, contacts: usize) -> Frame {
    let mut f = Frame::of(world);
    if contacts > 0 {
        f.contacts = world.contact_network(contacts);
    }
    f
}

/// JSON schemas of `/sensors/<name>` and `/surfaces/<name>/load` (kept here for the paths
/// they had; they live in [`topics`](crate::record::topics)).
pub use crate::record::topics::{FLOW_SCHEMA, LOAD_SCHEMA};

/// Progress of a run, given to the caller's callback about twice a second.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Simulated time, s.
    pub time: f64,
    /// Simulated end time, s.
    pub end: f64,
    /// Particles now.
    pub particles: usize,
    /// Wall seconds so far.
    pub wall: f64,
}
use std::sync::atomic::{AtomicUsize, Ordering};

/// How long to run and how often to record.
///
/// `duration` s of simulated time; `frame_rate` and `stats_rate` per simulated second.
/// A frame is written at the start, at the first step with t ≥ k/frame_rate (stamped
/// with that step's time) and at the end; statistics likewise at `stats_rate`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunPlan {
    /// Simulated end time, s (the run goes on from the world's current time).
    pub duration: f64,
    /// Frames per simulated second.
    pub frame_rate: f64,
    /// Statistics samples per simulated second.
    pub stats_rate: f64,
    /// Load sensors.
    pub loads: Vec<LoadSensor>,
    /// Hold-up regions.
    pub regions: Vec<crate::sensors::HoldUpRegion>,
    /// The mesh surfaces whose liner maps are written at the end (`/surfaces/<name>/liner`),
    /// with their wear law (k −, H Pa) if their material has one.
    pub liners: Vec<(usize, Option<(f64, f64)>)>,
    /// The flow sensor (index) whose cumulative mass is the liners' throughput.
    pub throughput: Option<usize>,
    /// Simulated seconds between checkpoints (`None`: no checkpoints).
    pub checkpoint_every: Option<f64>,
    /// Strongest contacts per frame on `/contacts` (0: none).
    pub contacts: usize,
}

/// A load sensor: which surface, its topic, and the point its moment is taken about.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadSensor {
    /// Its topic (`/surfaces/<name>/load`).
    pub topic: String,
    /// The surface's index.
    pub surface: usize,
    /// The point the moment is taken about, m.
    pub about: crate::math::DVec3,
}

/// What the caller hears during a run; every method has a no-op default.
pub trait RunHooks {
    /// About twice a second of wall time.
    fn progress(&mut self, _p: Progress) {}
    /// A message for the user (a crowded inlet).
    fn log(&mut self, _line: &str) {}
    /// Time for a checkpoint (on schedule, when interrupted and at the end).
    fn checkpoint(&mut self, _world: &World) -> Result<(), String> {
        Ok(())
    }
}

impl RunHooks for () {}

/// What a finished run did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Mass bookkeeping at the end.
    pub mass: MassBalance,
    /// Factories that fell behind their rate: name, steps crowded, largest backlog (kg).
    pub shortfalls: Vec<(String, u64, f64)>,
    /// Steps taken.
    pub steps: u64,
    /// Frames written.
    pub frames: u64,
    /// Wall-clock seconds of the step loop.
    pub wall_seconds: f64,
    /// Particle-steps per wall second.
    pub particle_steps_per_second: f64,
    /// Blockage alarms raised.
    pub blockages: Vec<crate::sensors::Blockage>,
    /// The liner maps at the end.
    pub liners: Vec<crate::analysis::liner::LinerReport>,
    /// The load sensors' readings at the end, in the plan's order.
    pub loads: Vec<LoadReading>,
    /// The box the particles of every frame lay in (the view a layout frames).
    pub seen: Bounds,
    /// On several ranks, what each rank's exchanges carried per step, the ranks' mean.
    pub exchanges: Option<crate::world::ExchangeRates>,
}

/// A load sensor's reading at the end of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadReading {
    /// Its topic (`/surfaces/<name>/load`).
    pub topic: String,
    /// Force on the surface, N.
    pub force: crate::math::DVec3,
    /// Moment about the sensor's point, N·m.
    pub moment: crate::math::DVec3,
    /// The mean power the surface delivered over `span`, W (the work's difference over it).
    pub mean_power: f64,
    /// The span the power is averaged over: the last second of samples, or less, s.
    pub span: f64,
}

/// The span a [`LoadReading`]'s mean power covers, s.
const POWER_SPAN: f64 = 1.0;

struct Schedule {
    rate: f64,
    next: u64,
}

impl Schedule {
    fn due(&mut self, t: f64) -> bool {
        // Due at the first step with t ≥ k / rate (a tiny tolerance absorbs round-off of t).
        if t * self.rate + 1e-9 >= self.next as f64 {
            self.next = ((t * self.rate + 1e-9).floor() as u64).saturating_add(1);
            true
        } else {
            false
        }
    }
}

/// Runs `world` for `plan.duration`, recording into `rec`. `interrupt` holds 0, or the
/// number of a signal that asked the run to stop (checked every step). On any ending —
/// done, unstable, interrupted — the last frame and statistics are written and the
/// recorder finished, so the output stays readable.
pub fn run(
    world: &mut World,
    plan: &RunPlan,
    rec: &mut dyn Recorder,
    interrupt: &AtomicUsize,
    hooks: &mut dyn RunHooks,
) -> Result<RunSummary, Error> {
    let out = |r: Result<(), crate::record::RecordError>| r.map_err(Error::Output);
    let t_end = plan.duration;
    let total = ((plan.duration / world.dt) - 1e-9).ceil().max(0.0) as u64;
    let resumed = world.step > 0;
    let steps = total.saturating_sub(world.step);
    let mut frames = Schedule { rate: plan.frame_rate, next: 0 };
    let mut stats = Schedule { rate: plan.stats_rate, next: 0 };
    let mut checkpoints = Schedule { rate: plan.checkpoint_every.map_or(0.0, |e| 1.0 / e), next: 0 };
    let start = std::time::Instant::now();
    let mut n_frames = 0u64;
    let mut seen = Bounds::default();
    let mut last_frame_step: Option<u64> = None;
    let mut particle_steps = 0u64;
    let mut sampler = Sampler { removal: Removal::of(world), work: Vec::new() };
    let several = crate::cluster::place().ranks > 1;
    let result = (|| -> Result<(), Error> {
        let setup = out(rec.setup(world.time, &SurfaceGeometry::of(world), &SurfacePose::all(world)));
        if several && !crate::cluster::agree(setup.is_ok()) {
            return setup.and(Err(Error::Output(crate::record::RecordError("rank 0 could not write the output".into()))));
        }
        setup?;
        world.prepare();
        frames.due(world.time);
        stats.due(world.time);
        checkpoints.due(world.time);
        if !resumed {
            // A resumed run's first frame was the last frame of the run it continues.
            whole_on_rank0(world, plan.contacts > 0, |world| {
                out(rec.frame(frame(world, plan.contacts)))?;
                n_frames += 1;
                seen.include_particles(world);
                out(rec.stats(&Stats::of(world)))?;
                sampler.write(world, plan, rec, hooks)
            })?;
        }
        let mut last_report = std::time::Instant::now();
        for k in 0..steps {
            let mut sig = interrupt.load(Ordering::Relaxed) as i32;
            if several {
                // Every rank stops at the same step: the signal's number, looked at together.
                sig =
                    if k % 16 == 0 { crate::cluster::with(|c| c.reduce(&[sig as f64], crate::cluster::Reduce::Max))[0] as i32 } else { 0 };
            }
            if sig != 0 {
                return Err(Error::Interrupted(sig));
            }
            // The step's final half kick waits for the next step's first pass unless
            // something reads the state now.
            world.advance().map_err(Error::Unstable)?;
            particle_steps += world.global_rows() as u64;
            let last = k + 1 == steps;
            let frame_due = frames.due(world.time) || last;
            let stats_due = stats.due(world.time) || last;
            let checkpoint_due = plan.checkpoint_every.is_some() && checkpoints.due(world.time) && !last;
            if frame_due || stats_due || checkpoint_due {
                world.sync().map_err(Error::Unstable)?;
                whole_on_rank0(world, checkpoint_due || (frame_due && plan.contacts > 0), |world| {
                    if frame_due {
                        out(rec.frame(frame(world, plan.contacts)))?;
                        n_frames += 1;
                        seen.include_particles(world);
                        last_frame_step = Some(world.step);
                    }
                    if stats_due {
                        out(rec.stats(&Stats::of(world)))?;
                        sampler.write(world, plan, rec, hooks)?;
                    }
                    if checkpoint_due {
                        // The log first: on disk up to now before the checkpoint says
                        // "resume from now" (else a kill -9 between the two loses the span
                        // in between for good).
                        out(rec.sync())?;
                        hooks.checkpoint(world).map_err(|e| Error::Output(crate::record::RecordError(e)))?;
                    }
                    Ok(())
                })?;
            }
            for line in world.log.drain(..) {
                hooks.log(&line);
            }
            if k % 64 == 0 && last_report.elapsed().as_secs_f64() > 0.5 {
                last_report = std::time::Instant::now();
                hooks.progress(Progress {
                    time: world.time,
                    end: t_end,
                    particles: world.bodies_everywhere(),
                    wall: start.elapsed().as_secs_f64(),
                });
            }
        }
        Ok(())
    })();
    let wall = start.elapsed().as_secs_f64();
    // Every rank comes here, however the loop ended (they agreed on it).
    let exchanges = world.exchange_rates(world.step.saturating_sub(total - steps));
    // The world whole on rank 0 for what follows (nothing when it is so already).
    world.gather();
    match result {
        Ok(()) => {
            // A finished run leaves its final state too, so `--resume` with a longer
            // duration extends it.
            if plan.checkpoint_every.is_some() && steps > 0 {
                out(rec.sync())?;
                hooks.checkpoint(world).map_err(|e| Error::Output(crate::record::RecordError(e)))?;
            }
            let liners = write_liners(world, plan, rec)?;
            out(rec.finish())?;
            Ok(RunSummary {
                mass: world.mass_balance(),
                shortfalls: world
                    .factories
                    .iter()
                    .filter(|f| f.state.crowded_steps > 0)
                    .map(|f| (f.name.clone(), f.state.crowded_steps, f.state.max_backlog))
                    .collect(),
                steps,
                frames: n_frames,
                wall_seconds: wall,
                particle_steps_per_second: particle_steps as f64 / wall.max(1e-12),
                blockages: world.region_watches.iter().filter_map(|w| w.alarm.clone()).collect(),
                liners,
                loads: sampler.readings(world, plan),
                seen,
                exchanges,
            })
        }
        Err(Error::Output(e)) => {
            let _ = rec.finish();
            Err(Error::Output(e))
        }
        Err(e) => {
            // Unstable or interrupted: save the state we stopped at, then close. An
            // interrupted run may stop with a final half kick pending: an instability it
            // finds is what stopped the run (and no checkpoint is written of it).
            let e = match (world.sync(), e) {
                (Err(u), Error::Interrupted(_)) => Error::Unstable(u),
                (_, e) => e,
            };
            if last_frame_step != Some(world.step) {
                let _ = rec.frame(frame(world, plan.contacts));
                let _ = rec.stats(&Stats::of(world));
                let _ = sampler.write(world, plan, rec, hooks);
            }
            let _ = write_liners(world, plan, rec);
            if matches!(e, Error::Interrupted(_)) && plan.checkpoint_every.is_some() && rec.sync().is_ok() {
                let _ = hooks.checkpoint(world);
            }
            rec.finish().map_err(Error::Output)?;
            Err(e)
        }
    }
}

/// Runs `write` with the world whole on rank 0 (the other ranks run it on no particles,
/// into no output); when `write` fails on rank 0 every rank stops. On a world cut among
/// ranks, with `histories` (a checkpoint, the contact network) the world itself is
/// gathered on rank 0 and cut again after, by the ranks' measured cost; else only its
/// rows are sent to rank 0 and the cut stays ([`World::with_rows_on_rank0`]). Alone, just
/// `write`.
fn whole_on_rank0(world: &mut World, histories: bool, write: impl FnOnce(&mut World) -> Result<(), Error>) -> Result<(), Error> {
    if !histories {
        let r = world.with_rows_on_rank0(write);
        return if crate::cluster::place().ranks == 1 || crate::cluster::agree(r.is_ok()) { r } else { rank0_failed(r) };
    }
    let cost = world.gather();
    let r = write(world);
    if crate::cluster::place().ranks == 1 {
        return r;
    }
    if !crate::cluster::agree(r.is_ok()) {
        return rank0_failed(r);
    }
    let cost = cost.iter().any(|&c| c > 0.0).then_some(&cost[..]);
    world.deal(cost).expect("a world that was dealt deals again");
    Ok(())
}

/// What a rank returns when rank 0 could not write (`r`, rank 0's own error).
fn rank0_failed(r: Result<(), Error>) -> Result<(), Error> {
    r.and(Err(Error::Output(crate::record::RecordError("rank 0 could not write the output".into()))))
}

/// What the sinks and the domain bounds had removed at the last sample: the rates on
/// `/sinks` are taken over the interval since (from the run's start for the first).
struct Removal {
    /// Simulated time, s.
    time: f64,
    /// Each sink's removed mass, kg.
    sinks: Vec<f64>,
    /// The totals by kind.
    totals: crate::world::Removals,
}

impl Removal {
    fn of(world: &World) -> Self {
        Removal { time: world.time, sinks: world.sinks.iter().map(|s| s.removed_mass).collect(), totals: world.removals() }
    }
}

/// What the samples carry from one to the next: the removals for the rates (the regions'
/// alarms live in the world, so that checkpoints keep them).
struct Sampler {
    removal: Removal,
    /// Per load sensor, its (time s, work J) samples over the last [`POWER_SPAN`].
    work: Vec<std::collections::VecDeque<(f64, f64)>>,
}

impl Sampler {
    /// The load sensors' readings now.
    fn readings(&self, world: &World, plan: &RunPlan) -> Vec<LoadReading> {
        plan.loads
            .iter()
            .zip(&self.work)
            .map(|(s, h)| {
                let l = world.surface_loads.get(s.surface).copied().unwrap_or_default();
                let ((t0, w0), (t1, w1)) = (h.front().copied().unwrap_or_default(), h.back().copied().unwrap_or_default());
                let span = t1 - t0;
                let mean_power = if span > 0.0 { (w1 - w0) / span } else { 0.0 };
                LoadReading { topic: s.topic.clone(), force: l.force, moment: l.moment_about(s.about), mean_power, span }
            })
            .collect()
    }

    /// Writes the sensor, surface-load, region and sink samples of this moment; a blockage
    /// alarm goes to `/events` and to the hooks' log.
    fn write(&mut self, world: &mut World, plan: &RunPlan, rec: &mut dyn Recorder, hooks: &mut dyn RunHooks) -> Result<(), Error> {
        samples(world, plan, rec, &mut self.removal)?;
        self.work.resize_with(plan.loads.len(), Default::default);
        for (s, h) in plan.loads.iter().zip(&mut self.work) {
            h.push_back((world.time, world.surface_loads.get(s.surface).map_or(0.0, |l| l.work)));
            while h.len() > 2 && h[1].0 <= world.time - POWER_SPAN {
                h.pop_front();
            }
        }
        let mut watches = std::mem::take(&mut world.region_watches);
        watches.resize_with(plan.regions.len(), RegionWatch::default);
        for (region, watch) in plan.regions.iter().zip(&mut watches) {
            let rate = |k: usize| world.sensors.get(k).map_or(0.0, |s| s.sample(world.time).mass_flow_rate);
            let rates = region.flows.map_or((0.0, 0.0), |(i, o)| (rate(i), rate(o)));
            let mut s = region.sample(&world.particles, world.time, rates);
            let raised = region.watch(&s, watch);
            s.blocked = watch.alarm.is_some();
            put(rec, &topics::region_topic(&region.name), topics::REGION_JSON, world.time, &s)?;
            if let Some(b) = raised {
                let event = topics::EventMessage { kind: "blockage", message: b.to_string(), source: b.region.clone(), time: b.time };
                put(rec, topics::EVENTS, topics::EVENT_JSON, world.time, &event)?;
                hooks.log(&b.to_string());
            }
        }
        world.region_watches = watches;
        Ok(())
    }
}

/// Writes one JSON message on `topic` with its schema, stamped with the world's time.
fn put(rec: &mut dyn Recorder, topic: &str, schema: topics::JsonSchema, time: f64, message: &impl serde::Serialize) -> Result<(), Error> {
    let json = topics::to_json(message).expect("a message serialises");
    rec.sample(topic, schema.name, schema.schema, time, json).map_err(Error::Output)
}

/// Writes the liner maps of this moment on `/surfaces/<name>/liner` and returns them.
fn write_liners(world: &World, plan: &RunPlan, rec: &mut dyn Recorder) -> Result<Vec<LinerReport>, Error> {
    let throughput = plan.throughput.and_then(|k| world.sensors.get(k)).map_or(0.0, |s| s.state.cumulative_mass.max(0.0));
    let mut reports = Vec::new();
    for &(surface, law) in &plan.liners {
        let Some(r) = LinerReport::of(world, surface, law, throughput) else { continue };
        put(rec, &topics::liner_topic(&r.surface), topics::LINER_JSON, world.time, &r)?;
        reports.push(r);
    }
    Ok(reports)
}

/// Writes the sensor, surface-load and sink samples of this moment.
fn samples(world: &World, plan: &RunPlan, rec: &mut dyn Recorder, last: &mut Removal) -> Result<(), Error> {
    put(rec, topics::MASS, topics::MASS_JSON, world.time, &topics::MassMessage::new(world.time, &world.mass_balance()))?;
    for s in &world.sensors {
        put(rec, &topics::sensor_topic(&s.name), topics::FLOW_JSON, world.time, &s.sample(world.time))?;
    }
    for s in &plan.loads {
        let l = world.surface_loads.get(s.surface).copied().unwrap_or_default();
        put(rec, &s.topic, topics::LOAD_JSON, world.time, &SurfaceLoadMessage::new(world.time, &l, s.about))?;
    }
    if world.sinks.is_empty() && world.domain.is_none() {
        return Ok(());
    }
    let now = Removal::of(world);
    let dt = now.time - last.time;
    let rate = |a: f64, b: f64| if dt > 0.0 { (a - b) / dt } else { 0.0 };
    for (k, s) in world.sinks.iter().enumerate() {
        let m = topics::SinkMessage::new(world.time, s, rate(now.sinks[k], last.sinks[k]));
        put(rec, &topics::sink_topic(&s.name), topics::SINK_JSON, world.time, &m)?;
    }
    let r = now.totals;
    let m = topics::SinksMessage {
        domain_count: r.domain.count,
        domain_mass: r.domain.mass,
        product_count: r.product.count,
        product_mass: r.product.mass,
        product_rate: rate(r.product.mass, last.totals.product.mass),
        spill_count: r.spill.count,
        spill_mass: r.spill.mass,
        spill_rate: rate(r.spill.mass, last.totals.spill.mass),
        time: world.time,
    };
    put(rec, topics::SINKS, topics::SINKS_JSON, world.time, &m)?;
    *last = now;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactLaw, PairProperties, PairTable};
    use crate::materials::Material;
    use crate::math::DVec3;
    use crate::record::MemoryRecorder;

    /// The run loop on a sphere dropped onto a plane, recorded in memory: frames and
    /// statistics follow their rates from t = 0 to the end (spacing 1/rate to within one
    /// step), the surfaces are given once at setup and the recorder is finished.
    #[test]
    fn frames_and_stats_follow_their_rates() {
        let m = Material::new("m", 2500.0, 1e7, 0.3);
        let mut pairs = PairTable::new(1);
        pairs.set(0, 0, PairProperties::new(&m, &m, 0.5, 0.5, 0.0, ContactLaw::COMPLETE));
        let mut w = World::new(vec![m], pairs, 1e-5, DVec3::new(0.0, 0.0, -9.81));
        w.surfaces.add("floor", 0, crate::surfaces::SurfaceShape::Plane, parry3d_f64::math::Pose::IDENTITY);
        w.add_particle(0, 0.005, DVec3::new(0.0, 0.0, 0.01), DVec3::ZERO, DVec3::ZERO);
        let plan = RunPlan { duration: 0.05, frame_rate: 100.0, stats_rate: 400.0, ..RunPlan::default() };
        let mut rec = MemoryRecorder::default();
        run(&mut w, &plan, &mut rec, &AtomicUsize::new(0), &mut ()).unwrap();
        assert!(rec.finished && rec.surfaces.len() == 1);
        for (times, rate) in
            [(rec.frames.iter().map(|f| f.time).collect::<Vec<_>>(), 100.0), (rec.stats.iter().map(|s| s.time).collect(), 400.0)]
        {
            assert_eq!(times[0], 0.0);
            assert!((times.last().unwrap() - 0.05).abs() <= 1e-5, "last sample at {}", times.last().unwrap());
            assert!(times.len() as f64 >= 0.05 * rate, "{} samples at {rate} per second", times.len());
            for p in times.windows(2) {
                assert!(p[1] > p[0] && p[1] - p[0] <= 1.0 / rate + 1e-5 + 1e-12, "gap {} at {rate} per second", p[1] - p[0]);
            }
        }
    }
}
