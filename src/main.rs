//! The `sypka` binary: parse the command line, load the scenario, build the world, run,
//! and map every ending to an exit code (0 done, 1 unstable, 2 invalid input, 3 output
//! failed, 130/143/129/131 interrupted by SIGINT/SIGTERM/SIGHUP/SIGQUIT).

/// `println!` that never panics: a closed stdout (`sypka run … | head`) must not end a run
/// early (its MCAP would be cut short); what cannot be printed is dropped.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write;
        if !crate::SILENT.load(std::sync::atomic::Ordering::Relaxed) {
            let _ = writeln!(std::io::stdout(), $($t)*);
        }
    }};
}

/// Set on the ranks other than 0: one rank speaks for all (a message once, not N times).
static SILENT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// `eprintln!` that never panics on a closed stderr.
macro_rules! tell {
    ($($t:tt)*) => {{
        use std::io::Write;
        if !crate::SILENT.load(std::sync::atomic::Ordering::Relaxed) {
            let _ = writeln!(std::io::stderr(), $($t)*);
        }
    }};
}

/// `eprint!` that never panics on a closed stderr.
macro_rules! tell_part {
    ($($t:tt)*) => {{
        use std::io::Write;
        if !crate::SILENT.load(std::sync::atomic::Ordering::Relaxed) {
            let _ = write!(std::io::stderr(), $($t)*);
        }
    }};
}

use clap::Parser;
use std::process::ExitCode;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;
use sypka::error::Error;
use sypka::scenario;

mod bench_command;
#[path = "cli.rs"]
mod cli;
mod run_command;
use cli::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    // `run` and `bench` are cut among ranks; another command started on several ranks
    // would run once per rank, into the same files.
    if let Some(sypka::cluster::Place { rank, ranks }) = sypka::cluster::launched_as().filter(|p| p.ranks > 1) {
        SILENT.store(rank > 0, std::sync::atomic::Ordering::Relaxed);
        if !matches!(cli.command, Command::Bench { .. } | Command::Run { .. }) {
            tell!("error: mpirun started {ranks} ranks: only `sypka run` and `sypka bench` run on several ranks (`docs/cluster.md`); run the other commands in one process");
            return ExitCode::from(2);
        }
    }
    let code = match cli.command {
        Command::Run { scenario, output, quiet, sets, threads, resume, force, live } => {
            with_threads(threads.unwrap_or_else(default_threads), || {
                on_ranks(|| run_command::cmd_run(&scenario, output, quiet, &sets, resume.as_deref(), force, live.as_deref()))
            })
        }
        Command::Check { scenario, sets, force } => cmd_check(&scenario, &sets, force),
        Command::Inspect { file, csv, repair } => cmd_inspect(&file, csv.as_deref(), repair.as_deref()),
        Command::Sweep { scenario, vary, sets, jobs, window, output, force } => {
            cmd_sweep(&scenario, vary, sets, jobs, window, output, force)
        }
        Command::Report { file, output, window } => cmd_report(&file, output, window),
        Command::Export { file, vtk, csv, frames } => cmd_export(&file, vtk.as_deref(), csv.as_deref(), frames),
        Command::Bench { particles, shape, steps, threads, force } => {
            with_threads(threads, || on_ranks(|| bench_command::bench(particles, shape.as_deref(), steps, force)))
        }
        Command::Template { mesh, spheres, smallest, name } => cmd_template(&mesh, spheres, smallest, &name),
    };
    ExitCode::from(code as u8)
}

/// `sypka template`: fills a mesh and prints the quality (a comment) and the entry.
fn cmd_template(mesh: &std::path::Path, spheres: usize, smallest: f64, name: &str) -> i32 {
    let max = sypka::clump::MAX_SPHERES;
    if !(1..=max).contains(&spheres) {
        tell!("error: --spheres {spheres}: give 1 to {max}");
        return 2;
    }
    if !(0.0..=1.0).contains(&smallest) {
        tell!("error: --smallest {smallest}: give a fraction of the largest sphere's radius, 0 to 1");
        return 2;
    }
    match sypka::clump::fill_file(mesh, spheres, smallest) {
        Ok(f) => {
            say!("// {}: {}", mesh.display(), f.quality.describe(f.members.len()));
            say!("{}", f.written(name));
            0
        }
        Err(e) => {
            tell!("error: {e}");
            2
        }
    }
}

/// All cores by default (results do not depend on the thread count).
fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs `f` on a pool of `n` worker threads.
fn with_threads(n: usize, f: impl FnOnce() -> i32 + Send) -> i32 {
    match rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build() {
        Ok(pool) => pool.install(f),
        Err(e) => {
            tell!("error: cannot start {n} worker threads: {e}");
            2
        }
    }
}

/// Runs `f` as one of the ranks `mpirun` started (or alone): joins them first and leaves
/// them after.
fn on_ranks(f: impl FnOnce() -> i32) -> i32 {
    sypka::cluster::join();
    let code = f();
    sypka::cluster::leave();
    code
}

fn fail(e: &Error) -> i32 {
    tell!("{e}");
    e.exit_code()
}

/// `sypka sweep`: exit 0 when every variant ran, 1 when one failed (the table holds the
/// others), 2 on bad input, 128 + the signal when interrupted (130 for Ctrl-C; run it again
/// to go on).
fn cmd_sweep(
    scenario_path: &std::path::Path,
    vary: Vec<sypka::sweep::Vary>,
    sets: Vec<String>,
    jobs: usize,
    window: sypka::record::report::Window,
    output: Option<std::path::PathBuf>,
    force: bool,
) -> i32 {
    // Every variant must build and be ready to run: checked here, before any run starts.
    for v in sypka::sweep::variants(&vary) {
        let all: Vec<String> = sets.iter().cloned().chain(v.sets.iter().map(|(p, x)| format!("{p}={x}"))).collect();
        match scenario::load_with(scenario_path, &all).and_then(|(s, src)| scenario::build(&s, &src, scenario_path)) {
            Err(e) => {
                tell!("variant {} ({}):", v.index, all.join(" "));
                return fail(&e);
            }
            Ok(built) if !ready(&built, force, |w| tell!("{w}")) => {
                tell!("(variant {}: {})", v.index, all.join(" "));
                return 2;
            }
            Ok(_) => {}
        }
    }
    let name = scenario_path.file_stem().map_or("run".into(), |s| s.to_string_lossy().to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = jobs.max(1);
    let sweep = sypka::sweep::Sweep {
        scenario: scenario_path.to_path_buf(),
        vary,
        sets,
        jobs,
        threads: (cores / jobs).max(1),
        window,
        out: output.unwrap_or_else(|| std::path::PathBuf::from(format!("{name}_sweep"))),
        force,
    };
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            tell!("error: cannot find the sypka binary to run the variants: {e}");
            return 2;
        }
    };
    // Ctrl-C reaches the variants too (one process group): they close their files. Any
    // signal stops new variants from starting.
    let interrupt = Arc::new(AtomicUsize::new(0));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP] {
        let _ = signal_hook::flag::register_usize(sig, Arc::clone(&interrupt), sig as usize);
    }
    match sypka::sweep::run_sweep(&exe, &sweep, &interrupt, |l| tell!("sweep: {l}")) {
        Ok(table) => {
            say!("{}", table.markdown());
            say!("wrote {} and sweep.md", sweep.out.join("sweep.csv").display());
            for (k, why) in &table.failed {
                tell!("error: variant {k} failed ({why})");
            }
            i32::from(!table.failed.is_empty())
        }
        Err(e) => {
            tell!("error: {e}");
            match interrupt.load(std::sync::atomic::Ordering::Relaxed) {
                0 => 2,
                sig => 128 + sig as i32,
            }
        }
    }
}

/// `sypka report`: exit 0 when the page was written, 2 otherwise.
fn cmd_report(file: &std::path::Path, output: Option<std::path::PathBuf>, window: sypka::record::report::Window) -> i32 {
    let out = output.unwrap_or_else(|| file.with_extension("html"));
    if sypka::files::same_file(&out, file) || out == file {
        tell!("error: the report {} would overwrite the run; choose another name with -o", out.display());
        return 2;
    }
    let page = match sypka::record::report::report(file, window) {
        Ok(p) => p,
        Err(e) => {
            tell!("error: {e}");
            return 2;
        }
    };
    if let Err(e) = sypka::files::write_by_rename(&out, page.as_bytes()) {
        tell!("error: cannot write {}: {e}", out.display());
        return 2;
    }
    say!("wrote {} ({:.1} MB)", out.display(), page.len() as f64 / 1e6);
    0
}

/// `sypka export`: exit 0 when every file was written, 2 otherwise (nothing asked, or a file
/// unreadable or unwritable).
fn cmd_export(
    file: &std::path::Path,
    vtk: Option<&std::path::Path>,
    csv: Option<&std::path::Path>,
    frames: sypka::record::export::Frames,
) -> i32 {
    use sypka::record::export::{export, Format};
    if vtk.is_none() && csv.is_none() {
        tell!("error: say what to export: --vtk DIR (ParaView files) and/or --csv DIR (particle-state CSVs)");
        return 2;
    }
    for (dir, format) in [(vtk, Format::Vtk), (csv, Format::Csv)] {
        let Some(dir) = dir else { continue };
        match export(file, dir, format, frames) {
            Ok(files) => say!("wrote {} files into {}", files.len(), dir.display()),
            Err(e) => {
                tell!("error: {e}");
                return 2;
            }
        }
    }
    0
}

fn cmd_inspect(file: &std::path::Path, csv: Option<&std::path::Path>, repair: Option<&std::path::Path>) -> i32 {
    use sypka::record::inspect;
    let ins = match repair {
        Some(to) => inspect::repair(file, to),
        None => inspect::inspect(file, |_| {}),
    };
    let ins = match ins {
        Ok(i) => i,
        Err(e) => {
            tell!("error: {e}");
            return 2;
        }
    };
    say!("file: {}", file.display());
    if ins.complete {
        say!("complete: yes (summary present, {} chunks verified, its counts agree)", ins.chunks.0);
    } else {
        let first = &ins.damage[0];
        say!("complete: NO — {} problem(s), the first at byte {}: {}", ins.damage.len(), first.offset, first.what);
        for d in ins.damage.iter().skip(1).take(9) {
            say!("  also at byte {}: {}", d.offset, d.what);
        }
        if ins.damage.len() > 10 {
            say!("  and {} more", ins.damage.len() - 10);
        }
    }
    say!("readable: {} messages in {} verified chunks ({} chunks refused)", ins.messages, ins.chunks.0, ins.chunks.1);
    say!("time span: {:.6} .. {:.6} s", ins.span.0, ins.span.1);
    for (topic, (schema, n)) in &ins.topics {
        say!("topic {topic}: {n} messages ({schema})");
    }
    if let Some((_, n)) = ins.topics.get(sypka::record::topics::PARTICLES) {
        say!("frames: {n}");
    }
    for (topic, rows) in &ins.series {
        if let Some(v) = rows.last() {
            // The scenario is for `sypka report`; the line names it.
            if topic == sypka::record::topics::SCENARIO {
                say!("scenario: {} ({} steps of {} s)", v["file"].as_str().unwrap_or("?"), v["steps"], v["time_step"]);
                continue;
            }
            // A liner map's triangles are for --csv; the line says how many.
            let mut v = v.clone();
            if let Some(t) = v.get_mut("triangles") {
                let n = t.as_array().map_or(0, |a| a.len());
                *t = serde_json::Value::String(format!("{n} triangles (inspect --csv writes them)"));
            }
            say!("last {topic}: {v}");
        }
    }
    if let Some(dir) = csv {
        match inspect::write_csv(&ins, dir) {
            Ok(files) => files.iter().for_each(|f| say!("wrote {}", f.display())),
            Err(e) => {
                tell!("error: {e}");
                return 3;
            }
        }
    }
    if let Some(to) = repair {
        say!("repaired copy: {} ({} messages, every one from a verified chunk)", to.display(), ins.messages);
        return 0;
    }
    // Damage of any kind (cut short included) is not a clean bill.
    if ins.complete {
        0
    } else {
        1
    }
}

fn cmd_check(path: &std::path::Path, sets: &[String], force: bool) -> i32 {
    let built = match scenario::load_with(path, sets).and_then(|(s, src)| scenario::build(&s, &src, path)) {
        Ok(b) => b,
        Err(e) => return fail(&e),
    };
    let r = &built.report;
    say!("scenario: {} ({})", built.name, path.display());
    say!("particles: {}   surfaces: {}", built.world.body_count(), built.world.surfaces.len());
    say!("rayleigh time step: {:.4e} s", r.rayleigh);
    say!("time step: {:.4e} s   steps: {}   duration: {} s", r.dt, r.steps, built.plan.duration);
    say!("expected impact speed: {:.4} m/s", r.expected_speed);
    say!("largest stable time step: {:.4e} s", r.largest_stable_step);
    for c in &r.contacts {
        say!(
            "contact {}–{}: hertz contact time {:.4e} s = {:.1} steps; stability (≤ 1) normal {:.3}, tangential {:.3}",
            c.materials.0,
            c.materials.1,
            c.contact_time,
            c.steps_per_contact,
            c.normal_stability,
            c.tangential_stability
        );
    }
    say!("estimated peak: {:.0} particles, {:.1} MB", built.peak_particles, built.memory_bytes / 1e6);
    for n in &built.notes {
        say!("{n}");
    }
    for w in &built.warnings {
        say!("warning: {w}");
    }
    if !ready(&built, force, |w| say!("{w}")) {
        return 2;
    }
    say!("ok");
    0
}

/// False (the run refused, exit 2) when the run would fail at once — a hazard of the
/// scenario, or a memory estimate beyond what is free — unless `force`: then `warn` gets
/// each as a warning line.
fn ready(built: &scenario::Built, force: bool, warn: impl Fn(&str)) -> bool {
    let mut problems: Vec<String> = built.hazards.iter().map(|h| h.to_string()).collect();
    if let Err(e) = built.check_resources() {
        problems.push(e);
    }
    if force || problems.is_empty() {
        problems.iter().for_each(|p| warn(&format!("warning: {p}")));
        return true;
    }
    for p in &problems {
        tell!("error: {p}");
    }
    tell!("the run would fail at once: change what is named above, or pass --force to run it anyway");
    false
}
