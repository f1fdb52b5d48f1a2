//! Sypka over MPI (`--features mpi`, OpenMPI's `mpirun`): the main job on 2 and 3 ranks
//! writes the MCAP one process writes, message for message; a silo discharge written to a
//! checkpoint on 3 ranks and resumed on 2 ends in the checkpoint of one uninterrupted
//! process, byte for byte, and so does the main job with clumps; SIGTERM stops every rank with the output closed; the bench bed
//! cut among 1, 2 and 3 ranks (and with two threads in each of two ranks) ends in the same
//! bits as one process, and so does a hot gas whose spheres cross every cut between 4
//! ranks' blocks; a rank that dies stops the others within seconds, naming it; commands
//! not cut among ranks refuse to start on several, with one message.
#![cfg(feature = "mpi")]

mod common;
use common::{sypka, tmp};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// One mpirun at a time: the ranks wait for messages by spinning, so two runs of several
/// ranks on 2 cores slow each other down many times over.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Holds [`ONE_AT_A_TIME`] (also after another test failed while holding it).
fn alone() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

/// `mpirun` with the settings this machine needs: run as root allowed, more ranks than
/// cores allowed, and OpenMPI's shared-memory single copy off (a container without ptrace
/// rights fails large messages with errno 14 otherwise).
fn mpirun_of(np: usize, program: &std::path::Path) -> Command {
    let mut c = Command::new("mpirun");
    c.args(["--oversubscribe", "-np", &np.to_string()])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
        .arg(program);
    c
}

/// [`mpirun_of`] the sypka binary.
fn mpirun(np: usize) -> Command {
    mpirun_of(np, std::path::Path::new(env!("CARGO_BIN_EXE_sypka")))
}

fn ok(out: Output, what: &str) -> String {
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{what} failed ({}):\n{stdout}\n{stderr}", out.status);
    stdout.into_owned()
}

/// The bench's result line, parsed.
fn bench(mut c: Command, particles: usize, steps: u64, threads: usize, what: &str) -> serde_json::Value {
    c.args(["bench", "--particles", &particles.to_string(), "--steps", &steps.to_string(), "--threads", &threads.to_string()]);
    let out = ok(c.output().expect("mpirun starts (OpenMPI's openmpi-bin)"), what);
    let line = out.lines().last().unwrap_or_else(|| panic!("{what} printed nothing"));
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{what}: {e}: {line}"))
}

/// The settled bed of 4,000 spheres, 200 + 1,300 steps (re-sorted, gathered and dealt
/// again at steps 0 and 1,000, the list rebuilt about 16 times, ghosts exchanged each
/// time): the final state's digest (every sphere's id, x, v, ω bit for bit, in row order)
/// is the one process's on 1, 2 and 3 ranks. One bit's difference in any sum changes it.
#[test]
fn the_bench_bed_ends_in_the_same_bits_on_any_number_of_ranks() {
    let _one = alone();
    let alone = bench(Command::new(env!("CARGO_BIN_EXE_sypka")), 4000, 1300, 1, "one process");
    assert_eq!(alone["ranks"], 1);
    for np in [1, 2, 3] {
        let r = bench(mpirun(np), 4000, 1300, 1, &format!("mpirun -np {np}"));
        assert_eq!(r["ranks"], np);
        for key in ["particles", "contacts", "state_digest"] {
            assert_eq!(r[key], alone[key], "{key} on {np} ranks");
        }
    }
}

/// Ranks × threads: 10,000 spheres on 2 ranks of 2 threads each (5,000 rows per rank, two
/// thread ranges in each) end as one process on one thread does.
#[test]
fn ranks_with_threads_end_in_the_same_bits() {
    let _one = alone();
    let alone = bench(Command::new(env!("CARGO_BIN_EXE_sypka")), 10_000, 900, 1, "one process");
    let r = bench(mpirun(2), 10_000, 900, 2, "mpirun -np 2 --threads 2");
    assert_eq!((r["ranks"].as_u64(), r["threads"].as_u64()), (Some(2), Some(2)));
    assert_eq!(r["state_digest"], alone["state_digest"]);
}

/// A rank killed mid-run (SIGKILL to rank 1 of 3): mpirun stops the others and exits
/// non-zero within 10 s, naming the rank that died.
#[test]
fn a_rank_that_dies_stops_the_others() {
    let _one = alone();
    let mut c = mpirun(3);
    c.args(["bench", "--particles", "4000", "--steps", "1000000"]).stdout(Stdio::null()).stderr(Stdio::piped());
    let mut run = c.spawn().expect("mpirun starts");
    // Rank 1 is the sypka process whose environment says so.
    let t0 = Instant::now();
    let rank1 = loop {
        assert!(t0.elapsed() < Duration::from_secs(120), "rank 1 never started");
        std::thread::sleep(Duration::from_millis(200));
        let found = std::fs::read_dir("/proc").expect("/proc").flatten().find_map(|e| {
            let pid: u32 = e.file_name().to_str()?.parse().ok()?;
            let env = std::fs::read(e.path().join("environ")).ok()?;
            let exe = std::fs::read_link(e.path().join("exe")).ok()?;
            let ours = exe.file_name()? == "sypka" && env.split(|&b| b == 0).any(|v| v == b"OMPI_COMM_WORLD_RANK=1");
            ours.then_some(pid)
        });
        if let Some(pid) = found {
            break pid;
        }
    };
    // Well into the steps (the bed is dealt and stepping).
    std::thread::sleep(Duration::from_secs(3));
    assert!(Command::new("kill").args(["-KILL", &rank1.to_string()]).status().expect("kill").success());
    let killed = Instant::now();
    let status = loop {
        if let Some(s) = run.try_wait().expect("wait") {
            break s;
        }
        assert!(killed.elapsed() < Duration::from_secs(10), "the other ranks still run 10 s after rank 1 died");
        std::thread::sleep(Duration::from_millis(100));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(run.stderr.as_mut().expect("stderr"), &mut err).expect("stderr");
    assert!(!status.success(), "mpirun exited 0 after a rank died");
    assert!(err.contains("rank 1"), "the message does not name rank 1:\n{err}");
}

/// Every message of an MCAP file in the order written: topic, log and publish times, payload.
fn messages(path: &std::path::Path) -> Vec<(String, u64, u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    mcap::MessageStream::new(&bytes)
        .expect("an MCAP file")
        .map(|m| m.expect("a readable message"))
        .map(|m| (m.channel.topic.clone(), m.log_time, m.publish_time, m.data.to_vec()))
        .collect()
}

/// The main job to 1.3 s (1,230 particles in, the first on the hood from 1.18 s: its load
/// and wear, the flow sensors, the hold-up region), run by one process on two threads and
/// by 2 and 3 ranks of one thread: every message of the three MCAP files is the same, in
/// the same order (chunk boundaries follow the wall clock and do not count).
#[test]
fn the_main_job_writes_the_same_mcap_on_2_and_3_ranks() {
    let _one = alone();
    let run = |mut c: Command, name: &str, threads: &str| {
        let out = tmp(name);
        c.args(["run", "scenarios/transfer_chute.ron", "--set", "duration=1.3", "--quiet", "--threads", threads, "-o"]).arg(&out);
        ok(c.output().expect("sypka starts"), name);
        messages(&out)
    };
    let one = run(sypka(), "one.mcap", "2");
    let hood = one.iter().filter(|m| m.0 == "/surfaces/hood/load").any(|m| !String::from_utf8_lossy(&m.3).contains("\"normal_force\":0.0"));
    assert!(hood, "nothing reached the hood by 1.3 s: the run does not test the surface loads");
    for np in [2, 3] {
        let got = run(mpirun(np), &format!("ranks{np}.mcap"), "1");
        assert_eq!(got.len(), one.len(), "{np} ranks wrote another number of messages");
        for (a, b) in one.iter().zip(&got) {
            assert!(a == b, "{np} ranks: message on {} at {} ns differs from one process's", a.0, a.1);
        }
    }
}

/// The silo discharge with its plug pulled at 0.3 s (5,400 spheres filled by a factory,
/// 137 of them out through the orifice and the domain bounds by 0.6 s, the flow sensor
/// counting them): a checkpoint written at 0.45 s on 3 ranks, resumed on 2 ranks to 0.6 s,
/// ends in the final checkpoint of one process run to 0.6 s without a break, byte for byte.
#[test]
fn a_checkpoint_written_on_3_ranks_resumes_on_2_into_the_uninterrupted_state() {
    let _one = alone();
    let run = |mut c: Command, name: &str, duration: &str, resume: Option<&std::path::Path>| {
        let out = tmp(name);
        c.args(["run", "scenarios/hopper_discharge.ron", "--quiet", "--threads", "1", "--set", "surfaces[2].active.until=0.3"]);
        c.args(["--set", "output.checkpoint_every=0.25", "--set", &format!("duration={duration}"), "-o"]).arg(&out);
        if let Some(r) = resume {
            c.arg("--resume").arg(r);
        }
        let said = ok(c.output().expect("sypka starts"), name);
        (out.with_extension("ckpt"), said)
    };
    let (whole, said) = run(sypka(), "whole.mcap", "0.6", None);
    assert!(said.contains("left the domain bounds: 0.179333 kg (137 particles)"), "the discharge changed: {said}");
    let (cut, _) = run(mpirun(3), "first.mcap", "0.45", None);
    let (resumed, said) = run(mpirun(2), "second.mcap", "0.6", Some(&cut));
    assert!(said.contains("left the domain bounds: 0.179333 kg (137 particles)"), "{said}");
    assert!(std::fs::read(&whole).unwrap() == std::fs::read(&resumed).unwrap(), "the resumed run's final checkpoint differs");
}

/// Angular ore on ranks: the main job with clumps (`transfer_chute_angular.ron`: two-,
/// four- and eight-sphere grains from the feed belt's factory), its domain cut at x =
/// −1.2 m so that whole clumps leave from 0.45 s on (360 of them by 0.7 s). One process on
/// 2 threads against 2 ranks, with the contact network drawn: every MCAP message the
/// same (frames gather the world for the network, samples send rank 0 the rows, a
/// checkpoint every 0.25 s gathers and deals again); and a checkpoint written at
/// 0.45 s on 3 ranks, resumed on 2, ends in the one process's final checkpoint, byte for
/// byte. Clumps cross the ranks' cuts as ghosts (with their clump's body), are re-sorted
/// as whole bodies, inserted on the last rank and removed whole.
#[test]
fn clumps_run_on_ranks_as_in_one_process() {
    let _one = alone();
    let run = |mut c: Command, name: &str, threads: &str, duration: &str, resume: Option<&std::path::Path>| {
        let out = tmp(name);
        c.args(["run", "scenarios/transfer_chute_angular.ron", "--quiet", "--threads", threads, "--set", "domain.max=(-1.2, 3.9, 3.0)"]);
        c.args(["--set", "output.checkpoint_every=0.25", "--set", "output.contacts=100", "--set", &format!("duration={duration}"), "-o"]);
        c.arg(&out);
        if let Some(r) = resume {
            c.arg("--resume").arg(r);
        }
        let said = ok(c.output().expect("sypka starts"), name);
        (out, said)
    };
    let gone = "left the domain bounds: 25.761725 kg (360 particles)";
    let (whole, said) = run(sypka(), "clumps_one.mcap", "2", "0.7", None);
    assert!(said.contains(gone), "the flow changed: {said}");
    let (two, _) = run(mpirun(2), "clumps_two.mcap", "1", "0.7", None);
    let (one, two) = (messages(&whole), messages(&two));
    assert_eq!(one.len(), two.len(), "2 ranks wrote another number of messages");
    for (a, b) in one.iter().zip(&two) {
        assert!(a == b, "2 ranks: message on {} at {} ns differs from one process's", a.0, a.1);
    }
    let (cut, _) = run(mpirun(3), "clumps_first.mcap", "1", "0.45", None);
    let (resumed, said) = run(mpirun(2), "clumps_second.mcap", "1", "0.7", Some(&cut.with_extension("ckpt")));
    assert!(said.contains(gone), "{said}");
    let ckpt = |p: &std::path::Path| std::fs::read(p.with_extension("ckpt")).unwrap();
    assert!(ckpt(&whole) == ckpt(&resumed), "the resumed run's final checkpoint differs");
}

/// SIGTERM during the main job on 2 ranks, to the ranks (as a batch system's cancel sends
/// it) and to `mpirun` (which passes it on): every rank stops at the same step, rank 0
/// closes the MCAP with the last frame (`inspect` finds it complete) and says where it
/// stopped, once. Signalled ranks end mpirun with 143, as one process ends; mpirun
/// signalled itself exits 1 whatever the ranks return (OpenMPI's choice).
#[test]
fn sigterm_stops_every_rank_with_the_output_closed() {
    let _one = alone();
    for to_ranks in [true, false] {
        let out = tmp(&format!("stopped_{to_ranks}.mcap"));
        let _ = std::fs::remove_file(&out);
        let mut c = mpirun(2);
        c.args(["run", "scenarios/transfer_chute.ron", "--threads", "1", "-o"]).arg(&out).stdout(Stdio::null()).stderr(Stdio::piped());
        let mut run = c.spawn().expect("mpirun starts");
        let started = Instant::now();
        while !out.exists() && started.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(100));
        }
        std::thread::sleep(Duration::from_secs(3));
        let targets = if to_ranks { children_of(run.id()) } else { vec![run.id()] };
        assert!(!targets.is_empty(), "no ranks under mpirun");
        let _ = Command::new("kill").arg("-TERM").args(targets.iter().map(|p| p.to_string())).status();
        let status = run.wait().expect("mpirun ends");
        let mut err = String::new();
        std::io::Read::read_to_string(run.stderr.as_mut().expect("stderr"), &mut err).unwrap();
        assert_eq!(status.code(), Some(if to_ranks { 143 } else { 1 }), "{err}");
        assert_eq!(err.matches("interrupted by signal 15").count(), 1, "{err}");
        let inspect = sypka().arg("inspect").arg(&out).output().expect("inspect starts");
        assert!(inspect.status.success(), "the stopped run's MCAP is not complete:\n{}", String::from_utf8_lossy(&inspect.stdout));
    }
}

/// The processes whose parent is `pid` (mpirun's ranks on one machine), from /proc.
fn children_of(pid: u32) -> Vec<u32> {
    let parent = |stat: &str| stat.rsplit(") ").next().and_then(|rest| rest.split(' ').nth(1)).and_then(|p| p.parse::<u32>().ok());
    std::fs::read_dir("/proc")
        .expect("/proc")
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|&p| std::fs::read_to_string(format!("/proc/{p}/stat")).ok().and_then(|s| parent(&s)) == Some(pid))
        .collect()
}

/// A command not cut among ranks, started on 2: exit 2 and one message (rank 0's).
#[test]
fn other_commands_refuse_several_ranks() {
    let _one = alone();
    let mut c = mpirun(2);
    c.args(["check", "scenarios/rebound.ron"]);
    let out = c.output().expect("mpirun starts");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("only `sypka run` and `sypka bench` run on several ranks").count(), 1, "{err}");
}

/// A hot gas of 2,100 spheres in a 0.2 × 0.2 m box (floor and four walls, gravity),
/// velocity components uniform in ±1.5 m/s (faster ones overlap the soft bed material
/// beyond the limit), 10,000 steps (0.43 s): spheres cross the cuts between the ranks'
/// blocks (4 ranks cut the flat box 2 × 2 × 1), faces and corners; re-sorted every 500
/// steps, the list rebuilt every few steps. The digest of its final state, and on rank 0
/// the share of its last block's spheres that were not in its first (0 in one process).
fn gas_digest() -> String {
    let mut w = sypka::bench::bed_world_rect(0.2, 0.2);
    w.sort_interval = 500;
    let mut rng = sypka::rng::Rng::new(11);
    for k in 0..2100 {
        let (i, j, l) = (k % 15, (k / 15) % 14, k / 210);
        let x = sypka::math::DVec3::new(0.01 + 0.0128 * i as f64, 0.01 + 0.0128 * j as f64, 0.006 + 0.0128 * l as f64);
        let v = sypka::math::DVec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * 3.0;
        w.add_particle(0, [0.004, 0.005][k % 2], x, v, sypka::math::DVec3::ZERO);
    }
    sypka::cluster::join();
    w.deal(None).expect("the gas deals");
    let ids = |w: &sypka::world::World| w.particles.id[w.own_rows()].to_vec();
    let first = ids(&w);
    for _ in 0..10_000 {
        w.advance().expect("the gas stays stable");
    }
    w.sync().expect("stable");
    let last = ids(&w);
    let moved = last.iter().filter(|i| !first.contains(i)).count() as f64 / last.len().max(1) as f64;
    w.gather();
    let rank = sypka::cluster::place().rank;
    sypka::cluster::leave();
    if rank == 0 {
        format!("{:016x} {moved:.3}", sypka::bench::state_digest(&w.particles))
    } else {
        String::new()
    }
}

/// Run on 4 ranks by [`the_hot_gas_crosses_every_cut_and_ends_in_the_same_bits`].
#[test]
#[ignore = "runs under mpirun, started by the_hot_gas_crosses_every_cut_and_ends_in_the_same_bits"]
fn hot_gas_on_ranks() {
    let d = gas_digest();
    if !d.is_empty() {
        println!("GAS_DIGEST {d} ");
    }
}

/// The hot gas on 4 ranks (this test binary run again under mpirun) ends in the bits of
/// one process, with at least a tenth of rank 0's last block come from other blocks.
#[test]
fn the_hot_gas_crosses_every_cut_and_ends_in_the_same_bits() {
    let _one = alone();
    let alone = gas_digest();
    let alone = alone.split(' ').next().expect("a digest");
    let mut c = mpirun_of(4, &std::env::current_exe().expect("the test binary"));
    c.args(["--ignored", "--exact", "hot_gas_on_ranks", "--nocapture", "--test-threads", "1"]);
    let out = ok(c.output().expect("mpirun starts"), "the hot gas on 4 ranks");
    // The ranks' harness lines interleave: the digest is the 16 digits after its tag.
    let got: Vec<&str> = out.split("GAS_DIGEST ").nth(1).unwrap_or_else(|| panic!("no digest:\n{out}")).split(' ').take(2).collect();
    assert_eq!(got[0], alone);
    let moved: f64 = got[1].parse().expect("a share");
    println!("moved between blocks: {moved}");
    assert!(moved >= 0.1, "only {moved} of rank 0's spheres came from other blocks");
}

/// Run on 2 ranks by [`ranks_that_built_different_worlds_refuse_to_deal`]: rank 1 builds
/// its world with another time step.
#[test]
#[ignore = "runs under mpirun, started by ranks_that_built_different_worlds_refuse_to_deal"]
fn different_worlds_on_ranks() {
    sypka::cluster::join();
    let rank = sypka::cluster::place().rank;
    let mut w = sypka::bench::bed_world(2100);
    if rank == 1 {
        w.dt *= 0.5;
    }
    if let Err(e) = w.deal(None) {
        println!("REFUSED rank {rank}: {e}");
    }
    sypka::cluster::leave();
}

/// Ranks whose worlds differ (here the time step) are refused on every rank before
/// anything is dealt, instead of running a wrong mix or waiting for each other forever.
#[test]
fn ranks_that_built_different_worlds_refuse_to_deal() {
    let _one = alone();
    let mut c = mpirun_of(2, &std::env::current_exe().expect("the test binary"));
    c.args(["--ignored", "--exact", "different_worlds_on_ranks", "--nocapture", "--test-threads", "1"]);
    let out = ok(c.output().expect("mpirun starts"), "two ranks with different worlds");
    assert_eq!(out.matches("REFUSED rank").count(), 2, "{out}");
    assert!(out.contains("the ranks built different worlds"), "{out}");
}
