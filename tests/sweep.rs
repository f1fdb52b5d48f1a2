//! `sypka sweep` runs the cartesian product of its `--vary` lists and tabulates each
//! sensor's mean per variant (issue: results where engineers look).
//!
//! - A 3 × 2 sweep of `tests/scenarios/good/drop_through_sensor.ron` (particles poured at a
//!   factory rate, thrown down at 1 m/s from z = 0.5 m, falling freely through a flow sensor
//!   at z = 0.2 m): over the last half of each run the sensor's mean flow is the factory's
//!   rate (within 2 %: whole particles cross a 0.1 s window, 60 to 1,500 of them) and the
//!   mean speed √(1 + 2 g · 0.3) = 2.624 m/s (within 1 %: the centres start within ±27 mm
//!   of z = 0.5 m), whatever the radius.
//! - Run again, it runs nothing and gives the same table; with another `--set` it runs every
//!   variant again; another `--window` recomputes the table. A scenario that would fail at
//!   once is refused before any variant runs.
//! - Interrupted (SIGINT to the sweep), it starts no further variant and exits 130; run
//!   again, it runs exactly the variants without their `.done` marker.

use std::path::{Path, PathBuf};

mod common;
use common::{sypka, tmp};

fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenarios/good/drop_through_sensor.ron")
}

const VARY: [&str; 4] =
    ["--vary", "factories[0].rate=Mass(0.5),Mass(1.0),Mass(2.0)", "--vary", "factories[0].radius=Mono(0.004),Mono(0.006)"];

fn sweep(out: &Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let o = sypka().arg("sweep").arg(scenario()).args(VARY).args(["-o", out.to_str().unwrap()]).args(extra).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// The CSV's rows as (header, rows of cells).
fn table(out: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = text.lines().map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
    (lines.next().unwrap(), lines.collect())
}

#[test]
fn a_sweep_tabulates_each_variant_and_reruns_nothing_finished() {
    let out = tmp("sweep_3x2");
    let _ = std::fs::remove_dir_all(&out);
    let (code, stdout, stderr) = sweep(&out, &["-j", "2"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("6 variants, 6 to run"), "{stderr}");
    assert!(stdout.contains("| `factories[0].rate` | `Mass(0.5)` |"), "{stdout}");
    let (header, rows) = table(&out);
    assert_eq!(rows.len(), 6);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    let (flow, speed) = (col("/sensors/through.mass_flow_rate [kg/s]"), col("/sensors/through.mean_speed [m/s]"));
    let v_free = (1.0f64 + 2.0 * 9.81 * 0.3).sqrt();
    for (k, r) in rows.iter().enumerate() {
        let rate: f64 = r[1].trim_start_matches("Mass(").trim_end_matches(')').parse().unwrap();
        assert_eq!(
            r[1],
            ["Mass(0.5)", "Mass(0.5)", "Mass(1.0)", "Mass(1.0)", "Mass(2.0)", "Mass(2.0)"][k],
            "the first --vary varies slowest"
        );
        let (q, v): (f64, f64) = (r[flow].parse().unwrap(), r[speed].parse().unwrap());
        assert!((q - rate).abs() < 0.02 * rate, "variant {k}: flow {q} kg/s, rate {rate}");
        assert!((v - v_free).abs() < 0.01 * v_free, "variant {k}: speed {v} m/s, free fall {v_free}");
        assert!(out.join(format!("variant_{k:02}.mcap")).is_file());
    }
    // Again: nothing to run, the same table.
    let before = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let (code, _, stderr) = sweep(&out, &[]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("6 variants, 0 to run"), "{stderr}");
    assert_eq!(std::fs::read_to_string(out.join("sweep.csv")).unwrap(), before);
    // Another --set for all: every variant runs again (its marker names the settings).
    let (code, _, stderr) = sweep(&out, &["--set", "duration=0.5"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("6 variants, 6 to run"), "{stderr}");
    // Another window: the means of its span (nothing crosses before the first particle,
    // from z ≥ 0.47 m at 1 m/s down, reaches the sensor: 0.27 = t + g t²/2 at t = 0.15 s).
    let (code, _, stderr) = sweep(&out, &["--window", "0.0..0.1"]);
    assert_eq!(code, Some(0), "{stderr}");
    let (_, rows) = table(&out);
    assert!(rows.iter().all(|r| r[flow].parse::<f64>().unwrap() == 0.0), "{rows:?}");
}

#[test]
fn a_sweep_of_a_hazard_runs_nothing() {
    let out = tmp("sweep_hazard");
    let bad = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenarios/bad/factory_in_a_box.ron");
    let o = sypka().arg("sweep").arg(bad).args(["--vary", "duration=0.01,0.02", "-o", out.to_str().unwrap()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("factories[0].region") && stderr.contains("--force"), "{stderr}");
    assert!(!out.join("variant_00.mcap").exists());
}

#[test]
fn an_interrupted_sweep_goes_on_where_it_stopped() {
    let out = tmp("sweep_interrupted");
    let _ = std::fs::remove_dir_all(&out);
    let child = sypka()
        .arg("sweep")
        .arg(scenario())
        .args(VARY)
        .args(["-o", out.to_str().unwrap(), "--set", "duration=1.5"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let first = out.join("variant_00.done");
    let t0 = std::time::Instant::now();
    while !first.exists() {
        assert!(t0.elapsed().as_secs() < 120, "the first variant never finished");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("run the same sweep again"), "{stderr}");
    let done = (0..6).filter(|k| out.join(format!("variant_{k:02}.done")).exists()).count();
    assert!((1..6).contains(&done), "{done} variants done");
    let o = sypka().arg("sweep").arg(scenario()).args(VARY).args(["-o", out.to_str().unwrap(), "--set", "duration=1.5"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains(&format!("6 variants, {} to run", 6 - done)), "{done} were done: {stderr}");
    assert_eq!(table(&out).1.len(), 6);
}
