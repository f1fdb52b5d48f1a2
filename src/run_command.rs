//! `sypka run`: the scenario built and checked, the output opened (by rank 0), the world
//! dealt among the ranks when `mpirun` started several, the run, and its summary.

use crate::{fail, ready};
use std::io::IsTerminal;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;
use sypka::error::Error;
use sypka::record::McapRecorder;
use sypka::scenario;
use sypka::simulation::run;

/// Progress bar, warnings and checkpoints of `sypka run`.
struct Hooks {
    tty: bool,
    scenario: String,
    fingerprint: u64,
    checkpoint: std::path::PathBuf,
}

impl sypka::simulation::RunHooks for Hooks {
    fn progress(&mut self, p: sypka::simulation::Progress) {
        if self.tty {
            let frac = (p.time / p.end.max(1e-300)).clamp(0.0, 1.0);
            let eta = if frac > 0.0 { p.wall * (1.0 - frac) / frac } else { 0.0 };
            let bar = "#".repeat((frac * 30.0) as usize);
            tell_part!("\r[{bar:<30}] t = {:.3}/{:.3} s  {} particles  ETA {:.0} s ", p.time, p.end, p.particles, eta);
        }
    }
    fn log(&mut self, l: &str) {
        if self.tty {
            tell!();
        }
        tell!("warning: {l}");
    }
    fn checkpoint(&mut self, world: &sypka::world::World) -> Result<(), String> {
        let mut c = world.checkpoint(&self.scenario);
        c.fingerprint = self.fingerprint;
        c.save(&self.checkpoint)
    }
}

/// Rank 0's part of starting a run: the output file cleared and opened, the scenario as run
/// written into it (for `sypka report` and anyone reading the file later). Returns the
/// recorder, or the exit code it failed with.
fn open_output(
    out: &std::path::Path,
    built: &scenario::Built,
    path: &std::path::Path,
    spec: &scenario::Scenario,
    sets: &[String],
    resume: Option<&std::path::Path>,
    live: Option<&str>,
) -> (Option<McapRecorder>, Option<i32>) {
    if let Err(e) = sypka::files::outputs_clear(out, &built.inputs, resume) {
        tell!("error: {e}");
        return (None, Some(2));
    }
    let mut rec = match McapRecorder::create(out, built.style.clone(), live) {
        Ok(r) => r,
        Err(e) => {
            tell!("error: {e}");
            return (None, Some(2));
        }
    };
    // The scenario as run, for `sypka report` and anyone reading the file later.
    let r = &built.report;
    let contacts: Vec<serde_json::Value> = r
        .contacts
        .iter()
        .map(|c| serde_json::json!({ "materials": [c.materials.0, c.materials.1], "contact_time": c.contact_time, "steps_per_contact": c.steps_per_contact }))
        .collect();
    let info = serde_json::json!({
        "file": path.display().to_string(), "scenario": spec, "sets": sets, "time_step": r.dt,
        "rayleigh_step": r.rayleigh, "steps": r.steps, "contacts": contacts
    });
    let schema = sypka::record::topics::SCENARIO_JSON;
    let info = serde_json::to_vec(&info).expect("the scenario serialises");
    if let Err(e) =
        sypka::record::Recorder::sample(&mut rec, sypka::record::topics::SCENARIO, schema.name, schema.schema, built.world.time, info)
    {
        tell!("error: {e}");
        return (None, Some(3));
    }
    (Some(rec), None)
}

pub fn cmd_run(
    path: &std::path::Path,
    output: Option<std::path::PathBuf>,
    quiet: bool,
    sets: &[String],
    resume: Option<&std::path::Path>,
    force: bool,
    live: Option<&str>,
) -> i32 {
    // On several ranks, every way out before the run is agreed by all ranks (the first
    // `agree` below): a rank that stopped alone would leave the others waiting.
    let refused = |e: &Error| {
        let code = fail(e);
        sypka::cluster::agree(false);
        code
    };
    let (spec, src) = match scenario::load_with(path, sets) {
        Ok(x) => x,
        Err(e) => return refused(&e),
    };
    let mut built = match scenario::build(&spec, &src, path) {
        Ok(b) => b,
        Err(e) => return refused(&e),
    };
    for w in &built.warnings {
        tell!("warning: {w}");
    }
    // The ranks stop together (a rank's memory or files may differ from another's).
    let here = ready(&built, force, |w| tell!("{w}"));
    if !sypka::cluster::agree(here) {
        if here {
            tell!("error: another rank refuses the run (its scenario, its files or its memory: run `sypka check` there)");
        }
        return 2;
    }
    if let Some(ck) = resume {
        let restored = sypka::world::Checkpoint::load(ck).and_then(|c| {
            if c.scenario != built.name {
                return Err(format!("{} is a checkpoint of scenario '{}', not '{}'", ck.display(), c.scenario, built.name));
            }
            if c.fingerprint != built.fingerprint {
                return Err(format!(
                    "{} was written by a different version of scenario '{}' (only its duration, output file and checkpoint interval may change for a resume); run it afresh, or resume with the scenario and --set values it was written with",
                    ck.display(),
                    built.name
                ));
            }
            if c.time >= built.plan.duration - 0.5 * c.dt {
                return Err(format!(
                    "{} is at t = {} s, at or past the duration {} s: nothing left to run; extend it with --set duration=LONGER",
                    ck.display(),
                    c.time,
                    built.plan.duration
                ));
            }
            built.world.restore(c)
        });
        if let Err(e) = &restored {
            tell!("error: {e}");
        }
        if !sypka::cluster::agree(restored.is_ok()) {
            if restored.is_ok() {
                tell!("error: another rank cannot resume from {} (every rank reads it: is it on a shared folder?)", ck.display());
            }
            return 2;
        }
    }
    let out = output.unwrap_or_else(|| {
        if resume.is_some() {
            let stem = built.output.file_stem().map_or("run".into(), |s| s.to_string_lossy().to_string());
            built.output.with_file_name(format!("{stem}_from_{:.4}s.mcap", built.world.time))
        } else {
            built.output.clone()
        }
    });
    // Cut among the ranks (refused alike on every rank), then rank 0 writes the
    // output; the ranks go on together or stop together.
    if let Err(e) = built.world.deal(None) {
        tell!("error: {e}");
        return 2;
    }
    let rank0 = sypka::cluster::place().rank == 0;
    let (mut rec, failed) = if rank0 { open_output(&out, &built, path, &spec, sets, resume, live) } else { (None, None) };
    if !sypka::cluster::agree(failed.is_none()) {
        return failed.unwrap_or(2);
    }
    let layout_path = out.with_extension("layout.json");
    let w = &built.world;
    let measured = sypka::record::Measured {
        sensors: w.sensors.iter().map(|s| s.name.clone()).collect(),
        belts: w.sensors.iter().filter(|s| s.profile.is_some()).map(|s| s.name.clone()).collect(),
        regions: built.plan.regions.iter().map(|r| r.name.clone()).collect(),
        sinks: !w.sinks.is_empty(),
    };
    // Framed on what is there at the start; rewritten at the end framed on where the
    // particles went.
    let write_layout = |view: Option<(sypka::math::DVec3, f64)>| {
        let (center, extent) = view.unwrap_or((sypka::math::DVec3::ZERO, 0.5));
        let text = sypka::record::layout_json(center, extent, built.plan.duration, &measured);
        if let Err(e) = sypka::files::write_by_rename(&layout_path, text.as_bytes()) {
            tell!("warning: cannot write the Foxglove layout {}: {e}", layout_path.display());
        }
    };
    if rank0 {
        write_layout(sypka::record::scene_bounds(w).view());
    }
    let interrupt = Arc::new(AtomicUsize::new(0));
    // A closed terminal or a dropped SSH session (SIGHUP) and SIGQUIT end the run as SIGTERM
    // does: the file closed, a checkpoint written.
    use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};
    for sig in [SIGINT, SIGTERM, SIGHUP, SIGQUIT] {
        if let Err(e) = signal_hook::flag::register_usize(sig, Arc::clone(&interrupt), sig as usize) {
            tell!("warning: cannot handle signal {sig}: {e}");
        }
    }
    if let Some(addr) = live {
        tell!("live view: Foxglove → Open connection → Foxglove WebSocket → ws://{addr}");
    }
    if !quiet {
        tell!(
            "running {}: {} particles, {} surfaces, dt = {:.3e} s, {} steps",
            built.name,
            built.world.bodies_everywhere(),
            built.world.surfaces.len(),
            built.world.dt,
            built.report.steps
        );
    }
    let tty = !quiet && std::io::stderr().is_terminal();
    let mut hooks = Hooks { tty, scenario: built.name.clone(), fingerprint: built.fingerprint, checkpoint: out.with_extension("ckpt") };
    let result = match rec.as_mut() {
        Some(rec) => run(&mut built.world, &built.plan, rec, &interrupt, &mut hooks),
        None => run(&mut built.world, &built.plan, &mut (), &interrupt, &mut ()),
    };
    if tty {
        tell!();
    }
    match result {
        Ok(s) => {
            if rank0 {
                write_layout(s.seen.view().or_else(|| sypka::record::scene_bounds(&built.world).view()));
            }
            let m = s.mass;
            say!(
                "mass: inserted {:.6} kg ({} particles) = in the domain {:.6} kg ({}) + removed {:.6} kg ({})",
                m.inserted,
                m.inserted_count,
                m.present,
                m.present_count,
                m.removed,
                m.removed_count
            );
            let w = &built.world;
            for k in &w.sinks {
                let kind = match k.kind {
                    sypka::world::SinkKind::Product => "product",
                    sypka::world::SinkKind::Spill => "spill",
                };
                say!("sink '{}' ({kind}): {:.6} kg ({} particles)", k.name, k.removed_mass, k.removed);
            }
            let r = w.removals();
            if w.domain.is_some() {
                say!("left the domain bounds: {:.6} kg ({} particles)", r.domain.mass, r.domain.count);
            }
            if w.sinks.iter().any(|k| k.kind == sypka::world::SinkKind::Spill) {
                let share = if m.inserted > 0.0 { 100.0 * r.spill.mass / m.inserted } else { 0.0 };
                say!("spillage: {:.6} kg ({} particles), {share:.3} % of the mass inserted", r.spill.mass, r.spill.count);
            }
            // What a chute designer reads first (docs/designing-a-chute.md): each flow
            // sensor's last window, each region's hold-up, each load's vectors and power.
            for f in &w.sensors {
                let x = f.sample(w.time);
                let mut line = format!(
                    "flow '{}': {:.2} kg/s, mean velocity ({:.3}, {:.3}, {:.3}) m/s, speed {:.3} ± {:.3} m/s (last {} s)",
                    f.name, x.mass_flow_rate, x.mean_vx, x.mean_vy, x.mean_vz, x.mean_speed, x.speed_spread, x.window
                );
                if let Some(b) = &x.belt {
                    line += &format!(
                        "; load {:.1} mm off centre, {:.2} kg/m, {:.3} m/s along the belt's {:.3} m/s (slip {:.2} %)",
                        1e3 * b.centroid_offset,
                        b.mass_per_metre,
                        b.along_speed,
                        b.belt_speed,
                        100.0 * b.slip
                    );
                }
                say!("{line}");
            }
            for r in &built.plan.regions {
                let x = r.sample(&w.particles, w.time, (0.0, 0.0));
                say!("region '{}': {:.3} kg held up ({} particles)", r.name, x.mass, x.count);
            }
            for l in &s.loads {
                let name = l.topic.trim_start_matches("/surfaces/").trim_end_matches("/load");
                let power = if l.mean_power != 0.0 {
                    format!("; mean power {:.1} W over the last {:.2} s", l.mean_power, l.span)
                } else {
                    String::new()
                };
                say!(
                    "load '{name}': force ({:.1}, {:.1}, {:.1}) N, moment ({:.1}, {:.1}, {:.1}) N·m{power}",
                    l.force.x,
                    l.force.y,
                    l.force.z,
                    l.moment.x,
                    l.moment.y,
                    l.moment.z
                );
            }
            for b in &s.blockages {
                say!("warning: {b}");
            }
            let untouched: Vec<&str> =
                s.liners.iter().filter(|l| l.peak(|t| t.pressure).is_none_or(|p| p.pressure <= 0.0)).map(|l| l.surface.as_str()).collect();
            for l in &s.liners {
                let (Some(p), Some(w)) = (l.peak(|t| t.pressure), l.peak(|t| t.wear_rate_mm_per_mt.max(t.wear_depth_mm))) else { continue };
                if p.pressure <= 0.0 {
                    continue;
                }
                let at = |t: &sypka::analysis::liner::TriangleReport| format!("({:.2}, {:.2}, {:.2}) m", t.x, t.y, t.z);
                let wear = if w.wear_rate_mm_per_mt > 0.0 {
                    format!(
                        "; wear up to {:.3} mm per million tonnes ({:.3e} mm so far) at {}",
                        w.wear_rate_mm_per_mt,
                        w.wear_depth_mm,
                        at(w)
                    )
                } else if w.wear_depth_mm > 0.0 {
                    format!("; wear up to {:.3e} mm so far at {} (name output.throughput for a rate)", w.wear_depth_mm, at(w))
                } else {
                    " (no wear law)".into()
                };
                say!("liner '{}': mean pressure up to {:.2} kPa at {}{wear}", l.surface, p.pressure / 1e3, at(p));
            }
            if !untouched.is_empty() {
                say!("liners not touched: {}", untouched.join(", "));
            }
            for (name, steps, backlog) in &s.shortfalls {
                say!("warning: factory '{name}' could not keep its rate in {steps} steps (largest backlog {backlog:.3} kg)");
            }
            say!(
                "done: {} steps, {:.2} s wall, {:.3e} particle-steps/s, {} frames, output {} (layout {})",
                s.steps,
                s.wall_seconds,
                s.particle_steps_per_second,
                s.frames,
                out.display(),
                layout_path.display()
            );
            if let Some(x) = s.exchanges {
                say!(
                    "exchanges between ranks: {:.1} KB in {:.2} messages a step per rank, {:.0} µs a step in them",
                    x.bytes / 1e3,
                    x.messages,
                    1e6 * x.seconds
                );
            }
            0
        }
        Err(Error::Interrupted(sig)) => {
            tell!(
                "interrupted by signal {sig} at t = {:.6} s (step {}); output closed and readable: {}",
                built.world.time,
                built.world.step,
                out.display()
            );
            if built.plan.checkpoint_every.is_some() {
                tell!("checkpoint: {} (continue with --resume)", hooks.checkpoint.display());
            }
            128 + sig
        }
        Err(e) => {
            let code = fail(&e);
            // What a reader will find, not how far the run got.
            match sypka::record::inspect::inspect(&out, |_| {}) {
                Ok(ins) if ins.messages > 0 => tell!(
                    "readable in {}: t = {:.6} .. {:.6} s ({} messages; the run reached t = {:.6} s)",
                    out.display(),
                    ins.span.0,
                    ins.span.1,
                    ins.messages,
                    built.world.time
                ),
                _ => tell!("nothing readable was written to {} (the run reached t = {:.6} s)", out.display(), built.world.time),
            }
            code
        }
    }
}
