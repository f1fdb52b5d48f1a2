//! Checkpoint and resume, and crash-safe output.
//!
//! - A run resumed from a checkpoint ends in exactly the state (bit for bit) of the
//!   uninterrupted run — particles from a factory, belt and mesh contacts, a sink, sensors —
//!   and its MCAP continues the series without repeating a frame; a finished run's final
//!   checkpoint extends it with a longer duration.
//! - A region's blockage alarm, once raised, is kept by a checkpoint (a resumed run's
//!   summary and `/regions` samples still report it).
//! - A damaged checkpoint (any bit flipped), one of a changed scenario, or one at or past
//!   the duration is refused with a sentence (exit 2); before, 27 of 30 bit flips resumed
//!   silently.
//! - `kill -9` during a run leaves a file whose complete chunks are recoverable:
//!   `sypka inspect` says it is cut short (exit 1) and `--repair` writes a complete copy.

use std::path::{Path, PathBuf};

mod common;
use common::{sypka, tmp};

const SCENARIO: &str = r#"Scenario(version: 1, name: "ck", duration: 0.3, time_step: Fixed(2e-5),
    materials: { "glass": (density: 2500.0, youngs_modulus: 1.0e7, poisson_ratio: 0.3),
                 "steel": (density: 7800.0, youngs_modulus: 2.0e11, poisson_ratio: 0.3) },
    interactions: [ (materials: ("glass", "glass"), restitution: 0.5, friction: 0.5, rolling_friction: 0.05),
                    (materials: ("glass", "steel"), restitution: 0.5, friction: 0.5) ],
    surfaces: [ (name: "belt", material: "steel", shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0)),
                 motion: Belt(velocity: (0.5, 0.0, 0.0))),
                (name: "plate", material: "steel", shape: Mesh(file: "PLATE"), pose: (translation: (0.0, 0.0, 0.02), rotation: (20.0, 0.0, 0.0))) ],
    factories: [ (material: "glass", region: Box(center: (0.0, 0.0, 0.06), half_extents: (0.02, 0.02, 0.01)),
                  rate: Count(2000.0), radius: Uniform(min: 0.002, max: 0.003), velocity_spread: 0.2, seed: 9) ],
    sinks: [ (name: "edge", min: (0.05, -1.0, -1.0), max: (1.0, 1.0, 1.0)) ],
    sensors: [ (name: "line", shape: Plane(point: (0.03, 0.0, 0.0), normal: (1.0, 0.0, 0.0))),
               (name: "fall", shape: Plane(point: (0.0, 0.0, 0.045), normal: (0.0, 0.0, -1.0)), window: 0.02),
               (name: "bed", shape: Region(min: (-0.03, -0.03, -0.01), max: (0.03, 0.03, 0.045), inflow: Some("fall"), outflow: Some("line"),
                                           alarm_after: 0.03, outflow_share: 0.9)),
               (name: "plate", shape: Load(surface: "plate")) ],
    output: (frame_rate: 50.0, stats_rate: 100.0, checkpoint_every: CKPT))"#;

fn scenario(name: &str, ckpt: &str) -> PathBuf {
    let plate = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/plate.stl");
    let p = tmp(name);
    std::fs::write(&p, SCENARIO.replace("PLATE", plate.to_str().unwrap()).replace("CKPT", ckpt)).unwrap();
    p
}

fn run(args: &[&str]) -> std::process::Output {
    let o = sypka().args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// (time, data) of every /particles/state message, and the last JSON of each topic.
type States = (Vec<(u64, Vec<u8>)>, std::collections::BTreeMap<String, String>);

/// The [`States`] of the MCAP file at `path`.
fn states(path: &Path) -> States {
    let bytes = std::fs::read(path).unwrap();
    let mut v = Vec::new();
    let mut last = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/particles/state" {
            v.push((m.log_time, m.data.to_vec()));
        } else if m.channel.message_encoding == "json" {
            last.insert(m.channel.topic.clone(), String::from_utf8(m.data.to_vec()).unwrap());
        }
    }
    (v, last)
}

#[test]
fn resume_is_bit_identical_and_continues_the_series() {
    let full = scenario("full.ron", "None");
    let a = tmp("full.mcap");
    run(&["run", full.to_str().unwrap(), "-o", a.to_str().unwrap(), "-q", "--threads", "2"]);
    let cut = scenario("cut.ron", "Some(0.13)");
    let b = tmp("cut.mcap");
    run(&["run", cut.to_str().unwrap(), "-o", b.to_str().unwrap(), "-q", "--set", "duration=0.2", "--threads", "1"]);
    let ck = b.with_extension("ckpt");
    assert!(ck.is_file());
    let c = tmp("resumed.mcap");
    run(&["run", cut.to_str().unwrap(), "-o", c.to_str().unwrap(), "-q", "--resume", ck.to_str().unwrap(), "--threads", "2"]);
    let (sa, la) = states(&a);
    let (sc, lc) = states(&c);
    assert!(!sc.is_empty());
    assert_eq!(sa.last().unwrap().0, sc.last().unwrap().0, "same end time");
    assert!(sa.last().unwrap().1.len() > 84 * 50, "particles must have been inserted");
    assert_eq!(sa.last().unwrap().1, sc.last().unwrap().1, "final particle state must be bit-identical");
    for topic in ["/sensors/line", "/surfaces/plate/load", "/stats", "/regions/bed"] {
        assert_eq!(la[topic], lc[topic], "{topic}");
    }
    // The run cut at 0.2 s left its final checkpoint (after the one at 0.13 s), and the
    // resume at the scenario's own 0.3 s extends it: the resumed file starts after 0.2 s,
    // no repeated frame, and every later frame of the full run is there with its stamp.
    let t_ck = 200_000_000u64;
    assert!(sc.first().unwrap().0 > t_ck);
    // Its time line starts where it resumes: no message (the surfaces drawn at setup
    // included) is stamped before, which would open it on an empty span from t = 0.
    let bytes = std::fs::read(&c).unwrap();
    let earliest = mcap::MessageStream::new(&bytes).unwrap().map(|m| m.unwrap().log_time).min().unwrap();
    assert!(earliest >= t_ck, "the resumed file's first message is at {earliest} ns, before the resume at {t_ck} ns");
    let later: Vec<u64> = sa.iter().map(|x| x.0).filter(|&t| t > t_ck).collect();
    assert_eq!(later, sc.iter().map(|x| x.0).collect::<Vec<_>>());
}

#[test]
fn a_raised_blockage_alarm_survives_a_checkpoint() {
    let path = scenario("alarm.ron", "None");
    let src = std::fs::read_to_string(&path).unwrap();
    let build = || sypka::scenario::build(&sypka::scenario::parse(&src, &path).unwrap(), &src, &path).unwrap();
    let mut a = build();
    let alarm = sypka::sensors::Blockage { region: "bed".into(), time: 0.2, since: 0.1, mass: (0.01, 0.03), rates: (0.4, 0.1) };
    let mut watch = sypka::sensors::RegionWatch::default();
    watch.alarm = Some(alarm);
    a.world.region_watches = vec![watch];
    let ck = tmp("alarm.ckpt");
    a.world.checkpoint("ck").save(&ck).unwrap();
    let mut b = build();
    b.world.restore(sypka::world::Checkpoint::load(&ck).unwrap()).unwrap();
    assert_eq!(b.world.region_watches, a.world.region_watches);
}

#[cfg(unix)]
#[test]
fn kill_9_leaves_recoverable_chunks() {
    let (out, text) = killed_after("long", &["--set", "output.frame_rate=500.0"]);
    assert!(text.contains("complete: NO") && text.contains("no summary"), "{text}");
    let fixed = tmp("repaired.mcap");
    let o = sypka().args(["inspect", out.to_str().unwrap(), "--repair", fixed.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let bytes = std::fs::read(&fixed).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("the repaired copy has a summary");
    let n = summary.stats.unwrap().message_count;
    assert!(n > 10, "recovered only {n} messages");
}

/// kill -9 at five points of a run with checkpoints, then `--resume`: the killed file (its
/// verified chunks) and the resumed one together hold every frame time of an uninterrupted
/// run, a frame in both is the same message, and the resumed run ends bit-identical. The
/// log is synced before each checkpoint is put in place; before, a checkpoint could be newer
/// than the file on disk, and the span between was in neither file (4 of 12 trials).
#[cfg(unix)]
#[test]
fn kill_9_and_resume_lose_no_frame() {
    let full = scenario("union_full.ron", "None");
    let a = tmp("union_full.mcap");
    run(&["run", full.to_str().unwrap(), "-o", a.to_str().unwrap(), "-q", "--threads", "1"]);
    let (sa, _) = states(&a);
    let cut = scenario("union_cut.ron", "Some(0.01)");
    // The kills are timed on a whole run with its checkpoints (each one synced to disk).
    let timed = tmp("union_timed.mcap");
    let t0 = std::time::Instant::now();
    run(&["run", cut.to_str().unwrap(), "-o", timed.to_str().unwrap(), "-q", "--threads", "1"]);
    let wall = t0.elapsed().as_secs_f64();
    let mut trials = 0;
    for (k, when) in [0.2, 0.35, 0.5, 0.65, 0.8].into_iter().enumerate() {
        let b = tmp(&format!("union_killed{k}.mcap"));
        let ck = b.with_extension("ckpt");
        let _ = std::fs::remove_file(&ck);
        let mut child = sypka().args(["run", cut.to_str().unwrap(), "-o", b.to_str().unwrap(), "-q", "--threads", "1"]).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_secs_f64(when * wall));
        child.kill().unwrap(); // SIGKILL
        let status = child.wait().unwrap();
        if status.success() || !ck.is_file() {
            continue; // finished first, or killed before its first checkpoint
        }
        trials += 1;
        let fixed = tmp(&format!("union_fixed{k}.mcap"));
        let o = sypka().args(["inspect", b.to_str().unwrap(), "--repair", fixed.to_str().unwrap()]).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
        let c = tmp(&format!("union_resumed{k}.mcap"));
        run(&["run", cut.to_str().unwrap(), "-o", c.to_str().unwrap(), "-q", "--resume", ck.to_str().unwrap(), "--threads", "1"]);
        let (sb, _) = states(&fixed);
        let (sc, _) = states(&c);
        for (t, data) in &sa {
            let in_b = sb.iter().find(|x| x.0 == *t);
            let in_c = sc.iter().find(|x| x.0 == *t);
            assert!(in_b.is_some() || in_c.is_some(), "trial {k}: the frame at {t} ns is in neither file");
            for x in [in_b, in_c].into_iter().flatten() {
                assert_eq!(&x.1, data, "trial {k}: the frame at {t} ns differs from the uninterrupted run's");
            }
        }
        assert_eq!(sc.last().unwrap().1, sa.last().unwrap().1, "trial {k}: the resumed run's end is not bit-identical");
    }
    assert!(trials >= 3, "only {trials} kills landed between a checkpoint and the end (full run {wall:.2} s)");
}

#[test]
fn damaged_or_foreign_checkpoints_are_refused() {
    let cut = scenario("refuse.ron", "Some(0.05)");
    let b = tmp("refuse.mcap");
    run(&["run", cut.to_str().unwrap(), "-o", b.to_str().unwrap(), "-q", "--set", "duration=0.06"]);
    let ck = b.with_extension("ckpt");
    let bytes = std::fs::read(&ck).unwrap();
    let resume = |ck: &Path, extra: &[&str]| {
        let c = tmp("refuse_resumed.mcap");
        let o = sypka()
            .args(["run", cut.to_str().unwrap(), "-o", c.to_str().unwrap(), "-q", "--resume", ck.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    // It resumes as written.
    assert_eq!(resume(&ck, &[]).0, Some(0));
    // Any bit flipped, anywhere: 30 spread over the file.
    for k in 0..30 {
        let mut b = bytes.clone();
        let at = k * (b.len() - 1) / 29;
        b[at] ^= 1 << (k % 8);
        let bad = tmp("refuse_bad.ckpt");
        std::fs::write(&bad, &b).unwrap();
        let (code, err) = resume(&bad, &[]);
        assert_eq!(code, Some(2), "a flip at byte {at} resumed: {err}");
        assert!(err.contains("damaged") || err.contains("not a Sypka checkpoint") || err.contains("version"), "{err}");
    }
    // Another scenario: a friction changed.
    let (code, err) = resume(&ck, &["--set", "interactions[0].friction=0.6"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("different version of scenario"), "{err}");
    // Nothing left to run.
    let (code, err) = resume(&ck, &["--set", "duration=0.06"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("nothing left to run"), "{err}");
}

/// A run that writes rarely (a frame and a stats sample every 10 s of simulated time) and
/// is killed after 4.5 s of wall time still leaves its start readable: the writer closes
/// its chunk on a 3 s timer, not when the next message comes (before, a kill -9 after 12 s
/// recovered nothing).
#[cfg(unix)]
#[test]
fn a_rarely_writing_run_killed_leaves_its_start() {
    let (_, text) = killed_after("rare", &["--set", "output.frame_rate=0.1", "--set", "output.stats_rate=0.1"]);
    let line = text.lines().find(|l| l.starts_with("readable:")).unwrap();
    let n: u64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(n >= 3, "{text}"); // the geometry, the first frame and stats
}

/// Runs the test scenario for ever (with `sets`) as `<name>.mcap`, kills it with SIGKILL
/// after 4.5 s of wall time, and returns the file and what `sypka inspect` says of it (exit
/// 1: cut short).
#[cfg(unix)]
fn killed_after(name: &str, sets: &[&str]) -> (PathBuf, String) {
    let s = scenario(&format!("{name}.ron"), "None");
    let out = tmp(&format!("{name}.mcap"));
    let mut child = sypka()
        .args(["run", s.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q", "--set", "duration=1000.0"])
        .args(sets)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(4500));
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let o = sypka().args(["inspect", out.to_str().unwrap()]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(1), "{text}{}", String::from_utf8_lossy(&o.stderr));
    (out, text)
}
