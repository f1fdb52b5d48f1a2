//! The `sypka` binary end to end: exit codes (0 done, 1 unstable, 2 invalid input,
//! 130/143/129/131 interrupted) and an MCAP that stays readable whatever the ending, a
//! closed stdout included.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

mod common;
use common::{sypka, tmp};

fn root(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// Message counts per topic of a complete MCAP (its summary must be readable).
fn topics(path: &Path) -> std::collections::BTreeMap<String, usize> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).expect("readable summary").expect("summary present");
    let mut out = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        *out.entry(m.unwrap().channel.topic.clone()).or_insert(0) += 1;
    }
    assert_eq!(out.values().sum::<usize>() as u64, summary.stats.unwrap().message_count);
    out
}

fn write(name: &str, text: &str) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, text).unwrap();
    p
}

const GLASS_BOX: &str = r#"Scenario(version: 1, name: "t", duration: DURATION, time_step: STEP,
    materials: { "glass": (density: 2500.0, youngs_modulus: MODULUS, poisson_ratio: 0.2) },
    interactions: [ (materials: ("glass", "glass"), restitution: 0.5, friction: 0.5) ],
    surfaces: [ (name: "floor", material: "glass", shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0))) ],
    particles: [ (material: "glass", radius: 0.005, position: (0.0, 0.0, 0.0051), velocity: (0.0, 0.0, -2.0)),
                 (material: "glass", radius: 0.005, position: (0.02, 0.0, 0.0051)) ],
    output: (frame_rate: 100.0))"#;

fn scenario(name: &str, duration: &str, step: &str, modulus: &str) -> PathBuf {
    write(name, &GLASS_BOX.replace("DURATION", duration).replace("STEP", step).replace("MODULUS", modulus))
}

#[test]
fn run_writes_the_contract_topics() {
    let out = tmp("rebound.mcap");
    let o = sypka().args(["run", root("scenarios/rebound.ron").to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("particle-steps/s") && stdout.contains("rebound.mcap"), "{stdout}");
    let t = topics(&out);
    assert_eq!(t["/geometry"], 1);
    // Frames at 1000 per second over 0.2 s: the start, 200 scheduled, the end coinciding.
    assert!(t["/particles"] >= 200 && t["/particles"] <= 202, "{t:?}");
    assert_eq!(t["/particles"], t["/particles/state"]);
    assert!(t["/stats"] >= 40);
    // The layout plays the 0.2 s run at Studio's slowest 0.01× (duration / 30 s is below
    // it), legends above the plots, the camera on where the spheres went: dropped at
    // x = 0 and 0.05 m from z = 0.05 and 0.06 m onto z ≈ 0 (0.01 m for the plate), radius
    // 5 mm, so the box x −0.005…0.055, z 0…0.065 m: centre (0.025, 0, ≈0.03), half-diagonal
    // ≈ 0.045 m, seen from 0.045 / sin 18.3° ≈ 0.14 m (the surfaces' box put it at 1.5 m).
    let layout: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.with_extension("layout.json")).unwrap()).unwrap();
    assert_eq!(layout["playbackConfig"]["speed"], 0.01);
    assert_eq!(layout["configById"]["Plot!energy"]["legendDisplay"], "top");
    let cam = &layout["configById"]["3D!sypka"]["cameraState"];
    let target: Vec<f64> = cam["targetOffset"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!((target[0] - 0.025).abs() < 2e-3 && target[1].abs() < 2e-3 && (target[2] - 0.03).abs() < 5e-3, "{target:?}");
    let d = cam["distance"].as_f64().unwrap();
    assert!((0.12..0.18).contains(&d), "camera distance {d} m");
}

#[test]
fn check_prints_the_derived_numbers() {
    let o = sypka().args(["check", root("scenarios/rebound.ron").to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let s = String::from_utf8_lossy(&o.stdout);
    for k in [
        "rayleigh time step",
        "time step",
        "steps",
        "hertz contact time",
        "glass–steel",
        "largest stable time step",
        "stability (≤ 1) normal",
    ] {
        assert!(s.contains(k), "missing `{k}` in:\n{s}");
    }
}

/// `sypka template` prints the fit and the entry of the shipped `rock8` (its source), and
/// refuses an open mesh with exit 2; `check` of the angular heap (which defines `rock`) prints its fit.
#[test]
fn template_fills_a_mesh_and_check_reports_the_fit() {
    let o = sypka().args(["template", root("assets/rock.stl").to_str().unwrap(), "--spheres", "8", "--name", "rock8"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let s = String::from_utf8_lossy(&o.stdout);
    let shipped: String = include_str!("../assets/templates.ron").lines().skip_while(|l| !l.contains("\"rock8\"")).map(str::trim).collect();
    let entry = s.lines().nth(1).unwrap().replace("), ((", "),((");
    assert!(shipped.starts_with(&entry), "{entry}\nvs\n{shipped}");
    assert!(s.starts_with(&format!("// {}: 8 spheres: union volume -35.0 %", root("assets/rock.stl").display())), "{s}");
    let o = sypka().args(["template", root("assets/plate.stl").to_str().unwrap(), "--spheres", "8"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not closed: 64 edges belong to one triangle only"));
    let o = sypka().args(["check", root("scenarios/angle_of_repose_angular.ron").to_str().unwrap()]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("rock.stl: 8 spheres: union volume -35.0 % of the mesh's"));
}

#[test]
fn a_step_that_makes_a_dashpot_unstable_is_refused_with_the_stable_step() {
    // rebound.ron's largest stable step is 6.0e-6 s (the glass–steel tangential spring).
    let out = tmp("unstable.mcap");
    for cmd in ["check", "run"] {
        let mut c = sypka();
        c.args([cmd, root("scenarios/rebound.ron").to_str().unwrap(), "--set", "time_step=Fixed(1e-5)"]);
        if cmd == "run" {
            c.arg("-o").arg(&out);
        }
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("time_step") && err.contains("largest stable step is 6.03") && err.contains("Auto(fraction: 0.79"), "{err}");
    }
    // Just under it the step is taken.
    let o = sypka().args(["check", root("scenarios/rebound.ron").to_str().unwrap(), "--set", "time_step=Fixed(6e-6)"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
}

#[test]
fn invalid_input_exits_2_before_running() {
    let o = sypka().args(["run", "no/such/scenario.ron"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/scenario.ron"));
    let bad = root("tests/scenarios/bad/many_errors.ron");
    let o = sypka().args(["check", bad.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&o.stderr).lines().filter(|l| l.starts_with("error:")).count(), 7);
    // A missing output folder is found before the run.
    let s = scenario("ok.ron", "0.001", "Auto(fraction: 0.2)", "4.8e10");
    let o = sypka().args(["run", s.to_str().unwrap(), "-o", "/no/such/folder/out.mcap"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/no/such/folder/out.mcap"));
    // Binary garbage is an error, not a panic.
    let g = tmp("garbage.ron");
    std::fs::write(&g, [0xff, 0xfe, 0x00, 0x41, 0x28]).unwrap();
    let o = sypka().args(["check", g.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
}

/// A scenario that would fail at once (a factory region and particles inside a solid
/// box) is refused by `check` and `run` with exit 2 and the way out; `--force` runs it.
#[test]
fn hazards_are_refused_unless_forced() {
    let f = root("tests/scenarios/bad/factory_in_a_box.ron");
    let f = f.to_str().unwrap();
    let o = sypka().args(["check", f]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("error:") && err.contains("factories[0].region") && err.contains("--force"), "{err}");
    let out = tmp("hazard.mcap");
    let _ = std::fs::remove_file(&out);
    let o = sypka().args(["run", f, "-q", "-o", out.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists(), "a refused run writes nothing");
    let o = sypka().args(["check", f, "--force"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}");
    assert!(text.contains("warning:") && text.contains("particles[0].position") && text.ends_with("ok\n"), "{text}");
}

#[test]
fn an_unstable_run_exits_1_and_keeps_its_output() {
    // E = 1e5 Pa at 2 m/s: the sphere sinks through half its radius.
    let s = scenario("soft.ron", "0.05", "Fixed(1e-5)", "1.0e5");
    let out = tmp("soft.mcap");
    let o = sypka().args(["run", s.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("particle 0") && err.contains("overlap"), "{err}");
    let t = topics(&out);
    assert!(t["/particles"] >= 2, "{t:?}");
}

#[cfg(unix)]
#[test]
fn interrupts_close_the_file_and_exit_130_or_143() {
    // SIGHUP (a closed terminal) and SIGQUIT as SIGTERM: before, SIGHUP killed the run like
    // kill -9 (a truncated file, no checkpoint).
    for (sig, code) in [("INT", 130), ("TERM", 143), ("HUP", 129), ("QUIT", 131)] {
        let s = scenario(&format!("long_{sig}.ron"), "1000.0", "Auto(fraction: 0.2)", "4.8e10");
        let out = tmp(&format!("long_{sig}.mcap"));
        let child = sypka()
            .args(["run", s.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(700));
        let k = Command::new("kill").args([&format!("-{sig}"), &child.id().to_string()]).status().unwrap();
        assert!(k.success());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(code), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains("interrupted"));
        let t = topics(&out);
        assert!(t["/particles"] >= 2 && t["/stats"] >= 2, "{t:?}");
    }
}

/// A full disk while running (`/dev/full` accepts the open and fails every write) is
/// exit code 3 with a sentence, not a panic.
#[cfg(target_os = "linux")]
#[test]
fn output_failure_while_running_exits_3() {
    let s = scenario("full.ron", "0.2", "Auto(fraction: 0.2)", "4.8e10");
    let o = sypka().args(["run", s.to_str().unwrap(), "-o", "/dev/full", "-q"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    // The OS's reason, and what a reader will find (before: "I/O error from writing" alone,
    // and the time the run reached, not what the file holds).
    assert!(err.contains("output failed") && err.contains("No space left on device") && !err.contains("panicked"), "{err}");
    assert!(err.contains("nothing readable was written"), "{err}");
}

/// The main job, short: it completes and every particle is accounted for
/// (inserted = in the domain + removed, to the particle).
#[test]
fn short_transfer_chute_run_accounts_for_every_particle() {
    let out = tmp("chute.mcap");
    let o = sypka()
        .args(["run", root("scenarios/transfer_chute.ron").to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"])
        .args(["--set", "duration=0.4", "--set", "output.frame_rate=10.0"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let line = stdout.lines().find(|l| l.starts_with("mass: inserted")).expect("mass line");
    // "mass: inserted M kg (N particles) = in the domain M kg (N) + removed M kg (N)"
    let nums: Vec<f64> =
        line.split(|c: char| !(c.is_ascii_digit() || c == '.')).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect();
    let (m_in, n_in, m_here, n_here, m_out, n_out) = (nums[0], nums[1], nums[2], nums[3], nums[4], nums[5]);
    assert!(n_in > 500.0, "{line}");
    assert_eq!(n_in, n_here + n_out, "{line}");
    assert!((m_in - (m_here + m_out)).abs() < 1e-5, "{line}");
    let t = topics(&out);
    for k in ["/sensors/feed_belt", "/sensors/chute_exit", "/surfaces/hood/load", "/surfaces/wear"] {
        assert!(t.get(k).copied().unwrap_or(0) > 0, "{k} missing: {t:?}");
    }
}

/// `sypka run … | head`: a closed stdout ends nothing early and panics nowhere; the run
/// finishes with its own exit code and a complete MCAP (before: exit 101, a panic).
#[test]
fn a_closed_stdout_does_not_end_the_run() {
    let s = scenario("pipe.ron", "0.2", "Auto(fraction: 0.2)", "4.8e10");
    let out = tmp("pipe.mcap");
    let mut child = sypka()
        .args(["run", s.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away before anything is written
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let t = topics(&out);
    assert!(t["/particles"] >= 2, "{t:?}");
}

/// Outputs cannot hurt inputs: `-o` onto the scenario, a mesh, its own checkpoint name or
/// (with `--resume`) a name whose checkpoint is the one being resumed is refused (exit 2)
/// and the file is untouched; an output that is a symbolic link is refused and its target
/// untouched; a second run on an output another run is writing is refused. Before, each
/// of these ran with exit 0 and overwrote the input (or, with `-o run.ckpt`, left no MCAP).
#[cfg(unix)]
#[test]
fn outputs_never_overwrite_inputs() {
    let s = scenario("guarded.ron", "0.05", "Auto(fraction: 0.2)", "4.8e10");
    let mesh_scn = root("scenarios/rebound.ron");
    let mesh = root("assets/plate.stl");
    let refused = |args: &[&str], keep: &Path| {
        let before = std::fs::read(keep).unwrap();
        let o = sypka().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(std::fs::read(keep).unwrap(), before, "{args:?} changed {}", keep.display());
        err.into_owned()
    };
    let err = refused(&["run", s.to_str().unwrap(), "-q", "-o", s.to_str().unwrap()], &s);
    assert!(err.contains("would overwrite") && err.contains("the scenario"), "{err}");
    let err = refused(&["run", mesh_scn.to_str().unwrap(), "-q", "-o", mesh.to_str().unwrap(), "--set", "duration=0.01"], &mesh);
    assert!(err.contains("a mesh"), "{err}");
    let ck = tmp("guarded_own.ckpt");
    std::fs::write(&ck, b"x").unwrap();
    let err = refused(&["run", s.to_str().unwrap(), "-q", "-o", ck.to_str().unwrap()], &ck);
    assert!(err.contains("its own checkpoint"), "{err}");
    // A real checkpoint, then a resume whose output would write its checkpoint over it.
    let first = tmp("guarded_first.mcap");
    let o = sypka()
        .args(["run", s.to_str().unwrap(), "-q", "-o", first.to_str().unwrap(), "--set", "output.checkpoint_every=Some(0.02)"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let ck = first.with_extension("ckpt");
    let err = refused(
        &["run", s.to_str().unwrap(), "-q", "-o", first.to_str().unwrap(), "--resume", ck.to_str().unwrap(), "--set", "duration=0.1"],
        &ck,
    );
    assert!(err.contains("the checkpoint being resumed"), "{err}");
    // A symbolic link at the output.
    let target = tmp("guarded_target.txt");
    std::fs::write(&target, b"precious").unwrap();
    let link = tmp("guarded_link.mcap");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let err = refused(&["run", s.to_str().unwrap(), "-q", "-o", link.to_str().unwrap()], &target);
    assert!(err.contains("symbolic link"), "{err}");
    // A symbolic link where the layout goes is replaced, its target untouched.
    let laid = tmp("guarded_laid.mcap");
    let layout = laid.with_extension("layout.json");
    let _ = std::fs::remove_file(&layout);
    std::os::unix::fs::symlink(&target, &layout).unwrap();
    let o = sypka().args(["run", s.to_str().unwrap(), "-q", "-o", laid.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&target).unwrap(), b"precious");
    assert!(std::fs::symlink_metadata(&layout).unwrap().is_file());
    // Two runs on one output: the second is refused while the first writes.
    let long = scenario("guarded_long.ron", "1000.0", "Auto(fraction: 0.2)", "4.8e10");
    let shared = tmp("guarded_shared.mcap");
    let mut first = sypka().args(["run", long.to_str().unwrap(), "-q", "-o", shared.to_str().unwrap()]).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(500));
    let o = sypka().args(["run", s.to_str().unwrap(), "-q", "-o", shared.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another Sypka run") && err.contains(&format!("process {}", first.id())), "{err}");
    Command::new("kill").args(["-TERM", &first.id().to_string()]).status().unwrap();
    assert_eq!(first.wait().unwrap().code(), Some(143));
    assert!(topics(&shared)["/particles"] >= 2, "the first run's file was damaged");
}

/// `bench` estimates its memory as `run` does and refuses a bed the machine cannot hold
/// (before, 5 M particles reached 4 GB unasked).
#[cfg(target_os = "linux")]
#[test]
fn bench_refuses_a_bed_beyond_memory() {
    if sypka::scenario::available_memory().is_none() {
        return; // no estimate to refuse with: never start a 10⁹-particle bed
    }
    let o = sypka().args(["bench", "--particles", "1000000000", "--steps", "1"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("needs about") && err.contains("--force"), "{err}");
}
