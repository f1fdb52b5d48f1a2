//! The throughput benchmark of `sypka bench`: the settled polydisperse bed of the
//! LIGGGHTS anchor (`shared/anchors/liggghts/in.throughput`), built once and cached,
//! then a fixed number of timed steps.
//!
//! Bed: radii 2.5 / 3.75 / 5 mm in equal numbers, ρ 2500 kg/m³, E 1e7 Pa, ν 0.3, e 0.5,
//! μ 0.5 (particles and walls), Hertz–Mindlin with history and the pair model that
//! matches LIGGGHTS (`docs/physics.md` §7), Δt 4.3e-5 s, a floor and four side walls; base
//! 0.2 × 0.2 m for 10k particles, scaled as √N for other sizes so the bed height stays
//! the same (0.45 m at 50k).

use crate::contact::{ContactLaw, PairProperties, PairTable};
use crate::materials::Material;
use crate::math::{DQuat, DVec3};
use crate::surfaces::SurfaceShape;
use crate::world::{ExchangeRates, World};
use parry3d_f64::math::Pose;
use serde::Serialize;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Time step of the anchor bed, s (0.2 × the Rayleigh step of the 2.5 mm spheres).
pub const BED_DT: f64 = 4.3e-5;

/// The result line of `sypka bench`.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Particles in the bed (a clump counts once).
    pub particles: usize,
    /// Spheres in the bed (a clump's members each).
    pub spheres: usize,
    /// Contacts at the end (particle–particle + wall).
    pub contacts: usize,
    /// Particle–particle Verlet-list entries at the end.
    pub list_entries: usize,
    /// Verlet-list rebuilds during the timed steps.
    pub list_builds: u64,
    /// Timed steps.
    pub steps: u64,
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock seconds of the timed steps.
    pub wall_seconds: f64,
    /// Process CPU seconds (user + system) of the timed steps.
    pub cpu_seconds: f64,
    /// Particle-steps (clump-steps in a clump bed) per second, by wall and by CPU time.
    pub particle_steps_per_second: Rates,
    /// Peak resident memory of the process (the largest of the ranks'), bytes.
    pub peak_rss_bytes: u64,
    /// Processes (MPI ranks) the bed was cut among.
    pub ranks: usize,
    /// Per rank and timed step, the mean of what the ranks' exchanges carried (none in
    /// one process): messages, bytes, seconds in them (waiting included).
    pub exchange_per_rank_step: Option<ExchangeRates>,
    /// FNV-1a of the final state's bits (every sphere's id, x, v, ω in row order): equal
    /// digests, equal runs, whatever the threads and ranks.
    pub state_digest: String,
}

/// Particle-steps per second.
#[derive(Clone, Debug, Serialize)]
pub struct Rates {
    /// Per wall second.
    pub wall: f64,
    /// Per CPU second.
    pub cpu: f64,
}

/// Base side of the box for `n` particles, m: 0.2 √(n / 10⁴).
pub fn base_side(n: usize) -> f64 {
    0.2 * (n as f64 / 1e4).sqrt()
}

/// An empty world with the bed's material, LIGGGHTS-matching pair law and box walls.
pub fn bed_world(n: usize) -> World {
    let l = base_side(n);
    bed_world_rect(l, l)
}

/// As [`bed_world`], with a rectangular base `lx` × `ly` (m).
pub fn bed_world_rect(lx: f64, ly: f64) -> World {
    let m = Material::new("bed", 2500.0, 1e7, 0.3);
    let law = ContactLaw::LIGGGHTS;
    let mut pairs = PairTable::new(1);
    pairs.set(0, 0, PairProperties::new(&m, &m, 0.5, 0.5, 0.0, law));
    let mut w = World::new(vec![m], pairs, BED_DT, DVec3::new(0.0, 0.0, -9.81));
    for (p, nrm) in [
        (DVec3::ZERO, DVec3::Z),
        (DVec3::ZERO, DVec3::X),
        (DVec3::new(lx, 0.0, 0.0), -DVec3::X),
        (DVec3::ZERO, DVec3::Y),
        (DVec3::new(0.0, ly, 0.0), -DVec3::Y),
    ] {
        w.surfaces.add("wall", 0, SurfaceShape::Plane, Pose::from_parts(p, DQuat::from_rotation_arc(DVec3::Z, nrm)));
    }
    w
}

/// Beds above this size are built fast: multiples of 10k tile the settled 10k bed;
/// others use a tighter lattice (10.1 mm) and a short settle instead of a full pour.
pub const FAST_BED: usize = 50_000;

/// Fills `w` with `n` spheres on a jittered lattice above the floor (spacing 10.5 mm, or
/// 10.1 mm for beds above [`FAST_BED`]), radii cycling 2.5 / 3.75 / 5 mm; deterministic.
pub fn fill_lattice(w: &mut World, n: usize) {
    let l = base_side(n);
    let s = if n > FAST_BED { 0.0101 } else { 0.0105 };
    let per_row = ((l - 0.002) / s).floor().max(1.0) as usize;
    let mut rng = 0x2545_F491_4F6C_DD1Du64;
    let mut rnd = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for k in 0..n {
        let (i, j, layer) = (k % per_row, (k / per_row) % per_row, k / (per_row * per_row));
        let r = [0.0025, 0.00375, 0.005][k % 3];
        let jitter = DVec3::new(rnd(), rnd(), 0.0) * (s - 2.0 * r - 1e-4).max(0.0);
        let x = DVec3::new(0.001 + s * (i as f64 + 0.5), 0.001 + s * (j as f64 + 0.5), 0.0055 + s * layer as f64) + jitter;
        w.add_particle(0, r, x, DVec3::ZERO, DVec3::ZERO);
    }
}

/// The cache file of the settled `n`-particle bed: `$HOME/.cache/sypka/bed_N.bin`.
pub fn cache_path(n: usize) -> PathBuf {
    let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("."));
    home.join(".cache").join("sypka").join(format!("bed_{n}.bin"))
}

const MAGIC: &[u8; 8] = b"SYPKBED1";

fn save(w: &World, path: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(path.parent().unwrap_or(Path::new(".")))?;
    let mut b = Vec::new();
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&(w.particles.len() as u64).to_le_bytes());
    let p = &w.particles;
    for i in 0..p.len() {
        for v in [p.position[i], p.velocity[i], p.angular_velocity[i]] {
            for x in v.to_array() {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        b.extend_from_slice(&p.radius[i].to_le_bytes());
    }
    let tmp = path.with_extension("tmp");
    std::fs::File::create(&tmp)?.write_all(&b)?;
    std::fs::rename(tmp, path)
}

fn load(n: usize, path: &Path) -> Option<World> {
    let mut b = Vec::new();
    std::fs::File::open(path).ok()?.read_to_end(&mut b).ok()?;
    if b.len() != 16 + n * 80 || &b[..8] != MAGIC || u64::from_le_bytes(b[8..16].try_into().ok()?) != n as u64 {
        return None;
    }
    let f = |o: usize| f64::from_le_bytes(b[o..o + 8].try_into().unwrap());
    let mut w = bed_world(n);
    for i in 0..n {
        let o = 16 + 80 * i;
        let v = |k: usize| DVec3::new(f(o + 24 * k), f(o + 24 * k + 8), f(o + 24 * k + 16));
        w.add_particle(0, f(o + 72), v(0), v(1), v(2));
    }
    Some(w)
}

/// Builds (or loads from the cache) the settled bed of `n` particles. `log` receives
/// progress lines. Settling: 16,000 steps (0.69 s) as the LIGGGHTS anchor, then saved;
/// above [`FAST_BED`] particles, 600 steps from a tighter lattice (a packed, not fully
/// settled bed: compare contacts per particle).
pub fn settled_bed(n: usize, log: &mut dyn FnMut(&str)) -> World {
    if tiled(n) {
        return tiled_bed(n, log);
    }
    let path = cache_path(n);
    if let Some(w) = load(n, &path) {
        log(&format!("loaded the settled bed from {}", path.display()));
        return w;
    }
    let mut w = bed_world(n);
    fill_lattice(&mut w, n);
    let settle_steps = if n > FAST_BED { 600 } else { 16_000 };
    log(&format!("settling {n} particles for {settle_steps} steps ({:.2} s simulated)…", settle_steps as f64 * BED_DT));
    // An unstable lattice is cached as far as it got (the bed is stable: it would be a defect).
    let _ = settle(&mut w, settle_steps, log);
    match save(&w, &path) {
        Ok(()) => log(&format!("cached the settled bed in {}", path.display())),
        Err(e) => log(&format!("could not cache the bed in {}: {e}", path.display())),
    }
    // A fresh world, as when loaded from the cache (no contact history).
    let mut fresh = bed_world(n);
    add_copy(&mut fresh, &w, DVec3::ZERO);
    fresh
}

/// Steps `w` `steps` times, logging every 4,000th step's kinetic energy and contacts.
fn settle(w: &mut World, steps: usize, log: &mut dyn FnMut(&str)) -> Result<(), crate::world::Instability> {
    let t0 = std::time::Instant::now();
    for k in 0..steps {
        w.step()?;
        if (k + 1) % 4000 == 0 {
            let (e, c, t) = (w.kinetic_energy(), w.contact_count(), t0.elapsed().as_secs_f64());
            log(&format!("  step {}: KE {e:.3e} J, {c} contacts, {t:.0} s", k + 1));
        }
    }
    Ok(())
}

/// Adds the particles of `from` to `to`, shifted by `offset` (m).
fn add_copy(to: &mut World, from: &World, offset: DVec3) {
    let p = &from.particles;
    for i in 0..p.len() {
        to.add_particle(0, p.radius[i], p.position[i] + offset, p.velocity[i], p.angular_velocity[i]);
    }
}

/// A large bed built fast: tx × ty copies of the settled 10k bed side by side (0.2 m
/// tiles, walls only around the whole), relaxed by the 200 untimed steps of
/// [`time_steps`]. Ids follow tile order.
fn tiled_bed(n: usize, log: &mut dyn FnMut(&str)) -> World {
    let Tiles { x: tx, y: ty } = tiles(n);
    let tile = settled_bed(10_000, log);
    log(&format!("tiling the settled 10k bed {tx} × {ty} into {n} particles"));
    let mut w = empty_bed(n);
    for a in 0..tx {
        for b in 0..ty {
            add_copy(&mut w, &tile, DVec3::new(0.2 * a as f64, 0.2 * b as f64, 0.0));
        }
    }
    w
}

/// The world [`settled_bed`] makes, without its particles (for a tiled bed, the walls
/// around all its tiles): what the ranks other than 0 hold until the bed is dealt.
pub fn empty_bed(n: usize) -> World {
    if tiled(n) {
        let t = tiles(n);
        bed_world_rect(0.2 * t.x as f64, 0.2 * t.y as f64)
    } else {
        bed_world(n)
    }
}

/// True when [`settled_bed`] tiles the settled 10k bed for n particles.
fn tiled(n: usize) -> bool {
    n > FAST_BED && n.is_multiple_of(10_000)
}

/// How many 10k tiles a tiled bed has along x and along y.
struct Tiles {
    x: usize,
    y: usize,
}

/// The tiles of a tiled bed of n particles, as near a square as n / 10,000 allows.
fn tiles(n: usize) -> Tiles {
    let m = n / 10_000;
    let mut x = (m as f64).sqrt().floor() as usize;
    while !m.is_multiple_of(x) {
        x -= 1;
    }
    Tiles { x, y: m / x }
}

/// Process CPU time (user + system), s, from `/proc/self/stat` (0 where unavailable).
pub fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else { return 0.0 };
    let Some(rest) = s.rsplit(')').next() else { return 0.0 };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| f.get(k).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

/// Peak resident set size, bytes, from `/proc/self/status` (0 where unavailable).
pub fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).map(|l| l.to_string()))
        .and_then(|l| l.split_whitespace().nth(1).and_then(|k| k.parse::<u64>().ok()))
        .map_or(0, |kb| kb * 1024)
}

/// Relaxes the bed for 200 untimed steps (contact history is not cached), then times `steps`;
/// stops at an instability (the bed is stable: one would be a defect).
/// On a world cut among ranks (collective), sums and wall and CPU times are over all of
/// them, and the world is gathered on rank 0 at the end for the digest.
pub fn time_steps(w: &mut World, steps: u64) -> Result<BenchResult, crate::world::Instability> {
    for _ in 0..200 {
        w.advance()?;
    }
    let (t0, c0, b0) = (std::time::Instant::now(), cpu_seconds(), w.neighbours.builds);
    w.take_traffic();
    for _ in 0..steps {
        w.advance()?;
    }
    w.sync()?;
    let (wall, cpu) = (t0.elapsed().as_secs_f64(), cpu_seconds() - c0);
    use crate::cluster::Reduce::{Max, Sum};
    let sum = |v: usize| w.across_ranks(v as f64, Sum) as usize;
    let particles = sum(w.own_body_count());
    let (spheres, contacts, list_entries) = (sum(w.own_sphere_count()), sum(w.contact_count()), sum(w.neighbours.len()));
    let (wall, cpu, rss) = (w.across_ranks(wall, Max), w.across_ranks(cpu, Sum), w.across_ranks(peak_rss_bytes() as f64, Max));
    let ps = particles as f64 * steps as f64;
    let ranks = crate::cluster::place().ranks;
    let exchange_per_rank_step = w.exchange_rates(steps);
    w.gather();
    Ok(BenchResult {
        particles,
        spheres,
        contacts,
        list_entries,
        list_builds: w.neighbours.builds - b0,
        steps,
        threads: rayon::current_num_threads(),
        wall_seconds: wall,
        cpu_seconds: cpu,
        particle_steps_per_second: Rates { wall: ps / wall.max(1e-12), cpu: ps / cpu.max(1e-12) },
        peak_rss_bytes: rss as u64,
        ranks,
        exchange_per_rank_step,
        state_digest: format!("{:016x}", state_digest(&w.particles)),
    })
}

/// FNV-1a over every sphere's id and the bits of x, v and ω, in row order.
pub fn state_digest(p: &crate::particles::Particles) -> u64 {
    let mut h = crate::digest::Fnv1a::default();
    for i in 0..p.len() {
        h.write(&(p.id[i] as u64).to_le_bytes());
        for v in [p.position[i], p.velocity[i], p.angular_velocity[i]] {
            v.to_array().into_iter().for_each(|x| h.write(&x.to_bits().to_le_bytes()));
        }
    }
    h.finish()
}

/// The box, material, pair law, time step and template of [`settled_clump_bed`], without
/// its clumps (what the ranks other than 0 hold before the bed is dealt).
pub fn empty_clump_bed(shape: &str, n: usize) -> Result<World, String> {
    let all = crate::clump::shipped();
    let members = all
        .get(shape)
        .ok_or_else(|| format!("no shipped template '{shape}' (shipped: {})", all.keys().cloned().collect::<Vec<_>>().join(", ")))?;
    let template = crate::clump::Template::new(members).ok_or_else(|| format!("the shipped template '{shape}' has no volume"))?;
    let l = 2.5 * base_side(n);
    let mut w = bed_world_rect(l, l);
    let m = w.materials[0].clone();
    w.pairs.set(0, 0, PairProperties::new(&m, &m, 0.5, 0.5, 0.0, ContactLaw::default()));
    let smallest = 0.004 * template.smallest_radius() / template.bounding_radius;
    w.dt = 0.2 * w.materials[0].rayleigh_time_step(smallest);
    w.add_template(template);
    Ok(w)
}

/// A settled bed of `n` clumps of the shipped template `shape` (`assets/templates.ron`),
/// built once and cached (`~/.cache/sypka/bed_<shape>_<n>.ckpt`, a checkpoint): the bed's
/// material with Sypka's default pair law (e 0.5, μ 0.5), bounding radii 4 / 6 / 8 mm in
/// equal numbers (member spheres about the sphere bed's sizes), random orientations, on a
/// lattice of 16.8 mm in a box 2.5 times the sphere bed's side (a bed as high as the
/// sphere bed's), Δt 0.2 of the smallest member's Rayleigh step; settled as the sphere bed
/// is (16,000 steps).
pub fn settled_clump_bed(shape: &str, n: usize, log: &mut dyn FnMut(&str)) -> Result<World, String> {
    let l = 2.5 * base_side(n);
    let fresh = || -> Result<World, String> {
        let mut w = empty_clump_bed(shape, n)?;
        let template = w.templates[0].clone();
        let (s, per_row) = (0.0168, ((l - 0.002) / 0.0168).floor().max(1.0) as usize);
        let mut rng = crate::rng::Rng::new(3);
        for k in 0..n {
            let (i, j, layer) = (k % per_row, (k / per_row) % per_row, k / (per_row * per_row));
            let r = [0.004, 0.006, 0.008][k % 3];
            let x = DVec3::new(0.001 + s * (i as f64 + 0.5), 0.001 + s * (j as f64 + 0.5), 0.0085 + s * layer as f64);
            let orientation = rng.orientation();
            let p = crate::clump::Placement {
                template: 0,
                scale: r / template.bounding_radius,
                position: x,
                orientation,
                velocity: DVec3::ZERO,
                angular_velocity: DVec3::ZERO,
            };
            w.add_clump(0, p);
        }
        Ok(w)
    };
    let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("."));
    let path = home.join(".cache").join("sypka").join(format!("bed_{shape}_{n}.ckpt"));
    let mut w = fresh()?;
    if let Ok(c) = crate::world::Checkpoint::load(&path) {
        if w.restore(c).is_ok() {
            log(&format!("loaded the settled clump bed from {}", path.display()));
            return Ok(w);
        }
        w = fresh()?;
    }
    log(&format!("settling {n} '{shape}' clumps ({} spheres) for 16000 steps of {:.3e} s…", w.particles.len(), w.dt));
    settle(&mut w, 16_000, log).map_err(|e| format!("the clump bed is unstable: {e}"))?;
    std::fs::create_dir_all(path.parent().unwrap_or(Path::new("."))).map_err(|e| e.to_string())?;
    match w.checkpoint("bench").save(&path) {
        Ok(()) => log(&format!("cached the settled clump bed in {}", path.display())),
        Err(e) => log(&format!("could not cache the clump bed: {e}")),
    }
    Ok(w)
}
