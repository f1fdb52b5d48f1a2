//! Clumps (rigid multi-sphere particles) against rigid-body mechanics, at the steps users
//! run (the Auto step, 0.2 of the Rayleigh step: 20–40 steps per contact here).
//!
//! - A dumbbell dropped tilted onto a frictionless plane leaves with the spin and the
//!   contact-point restitution that impulse theory gives (Brach, "Mechanical Impact
//!   Dynamics", §4): J = (1 + e) m_eff v, m_eff = 1/(1/M + (d × n)·I⁻¹(d × n)), Δω = I⁻¹ (d × n) J.
//!   Tolerance 2 % (the issue's): the body turns by a few degrees during the contact, which
//!   moves the lever; measured below.
//! - A clump on an incline stays put below the angle at which statics says it tips (its
//!   centre of mass over the downhill edge of its support: tan θ = a/H) or slides (tan θ =
//!   μ), and moves above it (±0.5°, the issue's).
//! - Clumps in a box never gain energy; two clumps pressed together touch at several
//!   points; a member sphere never meets its own clump.

mod common;
use common::*;
use sypka::clump::{Member, Placement, Template};
use sypka::contact::ContactLaw;
use sypka::materials::Material;
use sypka::math::{DQuat, DVec3};
use sypka::world::World;

fn sphere(x: f64, y: f64, z: f64, r: f64) -> Member {
    Member { centre: DVec3::new(x, y, z), radius: r }
}

/// A world of ore (ρ 2500, E 1e8 Pa, ν 0.3) on a rigid floor z = 0, restitution `e`,
/// friction `mu`, gravity `g`, at 0.2 of the Rayleigh step of radius `r`.
fn floor_world(e: f64, mu: f64, g: DVec3, r: f64) -> World {
    let ore = Material::new("ore", 2500.0, 1e8, 0.3);
    let dt = 0.2 * ore.rayleigh_time_step(r);
    let mut w = world(vec![ore, rigid()], e, mu, ContactLaw::default(), dt, g);
    add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
    w
}

fn place(template: u16, position: DVec3, orientation: DQuat, velocity: DVec3) -> Placement {
    Placement { template, scale: 1.0, position, orientation, velocity, angular_velocity: DVec3::ZERO }
}

/// Two overlapping spheres (r 5 mm, centres 8 mm apart) tilted 30° about y, falling at
/// 1 m/s onto a frictionless plane with e = 0.5, no gravity: after the lower sphere's
/// contact the spin about y and the contact point's normal velocity are impulse theory's.
#[test]
fn a_tilted_dumbbell_leaves_a_plane_with_the_spin_impulse_theory_gives() {
    let (r, e, v0) = (0.005, 0.5, 1.0);
    let mut w = floor_world(e, 0.0, DVec3::ZERO, r);
    let t = w.add_template(Template::new(&[sphere(-0.004, 0.0, 0.0, r), sphere(0.004, 0.0, 0.0, r)]).unwrap());
    let tilt = DQuat::from_rotation_y(30f64.to_radians());
    // The lower member just clear of the floor.
    let low = tilt * DVec3::new(0.004, 0.0, 0.0);
    let c = w.add_clump(0, place(t, DVec3::new(0.0, 0.0, r + 1e-5 - low.z), tilt, DVec3::new(0.0, 0.0, -v0)));
    let (low_row, d) = (1, w.particles.position[1] - w.clumps.position[c]);
    assert!(d.z < 0.0 && (d - low).length() < 1e-12, "member 1 is the lower one");
    // Impulse theory at the lower member's contact point (lever d: the contact point's
    // offset along n adds nothing to d × n).
    let (m, n) = (w.clumps.mass[c], DVec3::Z);
    let inverse = w.clumps.inverse_inertia[c];
    let m_eff = 1.0 / (1.0 / m + inverse.quadratic(d.cross(n)));
    let j = (1.0 + e) * m_eff * v0;
    let expect_spin = {
        let u = d.cross(n) * j;
        let [xx, yy, zz, xy, xz, yz] = inverse.0;
        DVec3::new(xx * u.x + xy * u.y + xz * u.z, xy * u.x + yy * u.y + yz * u.z, xz * u.x + yz * u.y + zz * u.z)
    };
    let expect_vz = -v0 + j / m;
    let (mut touched, mut steps_in_contact) = (false, 0);
    for _ in 0..20_000 {
        w.step().expect("stable");
        if w.contact_count() > 0 {
            (touched, steps_in_contact) = (true, steps_in_contact + 1);
        } else if touched {
            break;
        }
    }
    assert!(touched && w.contact_count() == 0, "the contact ended");
    let spin = w.clumps.angular_velocity(c);
    let vz = w.clumps.velocity[c].z;
    // The contact point's normal velocity after over before (Newton's restitution).
    let point = w.particles.velocity[low_row] + spin.cross(-n * r);
    let restitution = point.z / v0;
    println!(
        "dumbbell: {steps_in_contact} steps in contact; spin_y {:.4} vs {:.4} rad/s ({:+.2} %); v_z {:.4} vs {:.4} m/s; e {:.4} vs {e}",
        spin.y,
        expect_spin.y,
        100.0 * (spin.y / expect_spin.y - 1.0),
        vz,
        expect_vz,
        restitution
    );
    assert!((10..=60).contains(&steps_in_contact), "{steps_in_contact} steps: a step users run");
    assert!(rel(spin.y, expect_spin.y) < 0.02, "spin {spin} vs {expect_spin}");
    assert!(spin.x.abs() + spin.z.abs() < 1e-9 * spin.y.abs(), "no spin off the y axis: {spin}");
    assert!(rel(vz + v0, expect_vz + v0) < 0.02, "Δv_z {} vs {}", vz + v0, expect_vz + v0);
    assert!((restitution - e).abs() < 0.02 * e, "restitution {restitution}");
}

/// A five-sphere grain: four spheres (r 5 mm) at (±6, ±6, 0) mm under a fifth at (0, 0, 12)
/// mm; on its base it stands on the four.
fn tower() -> Template {
    let r = 0.005;
    let mut s = vec![sphere(0.0, 0.0, 0.012, r)];
    for (x, y) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
        s.push(sphere(0.006 * x, 0.006 * y, 0.0, r));
    }
    Template::new(&s).unwrap()
}

/// The tower on its base on the floor, gravity tilted by `deg` about y (the floor an
/// incline falling towards +x), friction `mu`: how far its centre moved (m) and how far it
/// turned (rad) between 0.1 s (settled) and 0.4 s.
fn on_incline(deg: f64, mu: f64) -> (f64, f64) {
    let (r, th) = (0.005, deg.to_radians());
    let mut w = floor_world(0.3, mu, DVec3::new(th.sin(), 0.0, -th.cos()) * 9.81, r);
    let t = w.add_template(tower());
    let z = r + w.templates[t as usize].centre.z;
    let c = w.add_clump(0, place(t, DVec3::new(0.0, 0.0, z), DQuat::IDENTITY, DVec3::ZERO));
    let dt = w.dt;
    let steps = |s: f64| (s / dt).round() as usize;
    for _ in 0..steps(0.1) {
        w.step().expect("stable");
    }
    let (x0, q0) = (w.clumps.position[c], w.clumps.rotation[c].q);
    for _ in 0..steps(0.3) {
        w.step().expect("stable");
    }
    (w.clumps.position[c].distance(x0), w.clumps.rotation[c].q.angle_between(q0))
}

/// Statics: the tower tips when its centre of mass passes over the downhill edge of its
/// base, tan θ = a / H (a = 6 mm, H = r + z̄ the centre's height over the floor), if that
/// comes before sliding at tan θ = μ; and slides at tan θ = μ if that comes first. At 0.5°
/// below, it stays put (moves less than 0.05 mm, turns less than 0.2°); at 0.5° above, it
/// slides more than 1 mm (μ 0.4) or turns more than 10° (μ 1.5) in 0.3 s.
#[test]
fn a_clump_on_an_incline_tips_or_slides_at_the_angle_statics_gives() {
    let h = 0.005 + tower().centre.z;
    let tip = (0.006 / h).atan().to_degrees();
    let slide = 0.4f64.atan().to_degrees();
    assert!(tip > slide + 5.0 && 1.5f64.atan().to_degrees() > tip + 5.0);
    for (mu, angle, what) in [(0.4, slide, "slides"), (1.5, tip, "tips")] {
        let below = on_incline(angle - 0.5, mu);
        let above = on_incline(angle + 0.5, mu);
        println!(
            "tower, μ {mu}: {what} at {angle:.2}°; at −0.5°: moved {:.2e} m, turned {:.2e}°; at +0.5°: moved {:.2e} m, turned {:.1}°",
            below.0,
            below.1.to_degrees(),
            above.0,
            above.1.to_degrees()
        );
        assert!(below.0 < 5e-5 && below.1 < 0.2f64.to_radians(), "μ {mu}: moved below {angle}°: {below:?}");
        if what == "slides" {
            assert!(above.0 > 1e-3 && above.1 < 1f64.to_radians(), "μ {mu}: did not slide above {angle}°: {above:?}");
        } else {
            assert!(above.1 > 10f64.to_radians(), "μ {mu}: did not tip above {angle}°: {above:?}");
        }
    }
}

/// A closed box (six planes) of `n`³ clumps — dumbbells, tetrahedral grains and towers in
/// turn, at random orientations — e = 1, μ = 0.5, given random velocities (to 1 m/s) and
/// spins, then left alone under gravity.
fn shaken_clumps(n: usize) -> World {
    let r = 0.004;
    let mut w = floor_world(1.0, 0.5, DVec3::new(0.0, 0.0, -9.81), r);
    w.surfaces = Default::default();
    let half = n as f64 * 1.5 * 0.012;
    for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
        add_plane(&mut w, 1, axis * half, -axis);
        add_plane(&mut w, 1, -axis * half, axis);
    }
    let dumbbell = w.add_template(Template::new(&[sphere(-0.003, 0.0, 0.0, r), sphere(0.003, 0.0, 0.0, r)]).unwrap());
    let tetra = w.add_template(
        Template::new(&[
            sphere(0.003, 0.003, 0.003, r),
            sphere(-0.003, -0.003, 0.003, r),
            sphere(-0.003, 0.003, -0.003, r),
            sphere(0.003, -0.003, -0.003, r),
        ])
        .unwrap(),
    );
    let tower = w.add_template(tower());
    let mut rng = sypka::rng::Rng::new(5);
    let mut random = || DVec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
    let s = 2.0 * half / n as f64;
    let mut k = 0;
    for i in 0..n {
        for j in 0..n {
            for l in 0..n {
                let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, l as f64 + 0.5) * s - DVec3::splat(half);
                let t = [dumbbell, tetra, tower][k % 3];
                // Towers (bounding radius 14 mm) at 0.6 of their size: every grain fits its cell.
                let scale = if t == tower { 0.6 } else { 1.0 };
                let axis = random().normalize();
                let q = DQuat::from_axis_angle(axis, 6.0 * random().x);
                let p = Placement {
                    template: t,
                    scale,
                    position: x,
                    orientation: q,
                    velocity: random() * 2.0,
                    angular_velocity: random() * 200.0,
                };
                w.add_clump(0, p);
                k += 1;
            }
        }
    }
    w
}

/// Clumps never create energy: a shaken box of e = 1, μ = 0.5 clumps left alone (the test
/// of `tests/energy.rs` for spheres) never rises above its running minimum by more than
/// velocity Verlet's wobble, (ω Δt)²/4 of the energy in motion, ω = π/t_c of two member
/// spheres (r 4 mm) meeting at 1 m/s.
#[test]
fn a_shaken_box_of_clumps_never_gains_energy() {
    let mut w = shaken_clumps(4);
    let r: f64 = 0.004;
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let t_c = sypka::contact::hertz_contact_time(0.5 * mass, 0.5 * r, 1e8 / (2.0 * (1.0 - 0.09)), 1.0);
    let bound = (std::f64::consts::PI * w.dt / t_c).powi(2) / 4.0;
    let (worst, start, end) = energy_rises(&mut w, 40_000);
    println!("shaken clumps: {:.1} steps per contact; largest rise {worst:.3e} of the energy in motion (bound {bound:.3e}); total {start:.5e} -> {end:.5e} J", t_c / w.dt);
    assert!(worst <= bound, "clumps gained {worst} of the energy in motion");
    assert!(end < start, "{end} J after {start} J");
}

/// Clumps from a factory (a mixture of two templates) and one placed, on a moving belt
/// plane and a tilted mesh plate, with a sink and a flow sensor: `CKPT` the checkpoint
/// interval.
const POUR: &str = r#"Scenario(version: 1, name: "clumps", duration: 0.3, time_step: Fixed(2e-5),
    materials: { "ore": (density: 2500.0, youngs_modulus: 1.0e7, poisson_ratio: 0.3),
                 "steel": (density: 7800.0, youngs_modulus: 2.0e11, poisson_ratio: 0.3) },
    interactions: [ (materials: ("ore", "ore"), restitution: 0.5, friction: 0.5),
                    (materials: ("ore", "steel"), restitution: 0.5, friction: 0.5) ],
    templates: { "grain2": (spheres: [((-0.4, 0.0, 0.0), 0.6), ((0.4, 0.0, 0.0), 0.6)]),
                 "grain4": (spheres: [((0.26, 0.26, 0.26), 0.55), ((-0.26, -0.26, 0.26), 0.55),
                                      ((-0.26, 0.26, -0.26), 0.55), ((0.26, -0.26, -0.26), 0.55)]) },
    surfaces: [ (name: "belt", material: "steel", shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0)),
                 motion: Belt(velocity: (0.5, 0.0, 0.0))),
                (name: "plate", material: "steel", shape: Mesh(file: "PLATE"), pose: (translation: (0.0, 0.0, 0.02), rotation: (20.0, 0.0, 0.0))) ],
    particles: [ (material: "ore", shape: "grain4", radius: 0.004, position: (0.0, 0.03, 0.01), orientation: (0.9, 0.1, 0.3, 0.2)) ],
    factories: [ (material: "ore", region: Box(center: (0.0, 0.0, 0.06), half_extents: (0.02, 0.02, 0.01)),
                  rate: Count(4000.0), radius: Uniform(min: 0.002, max: 0.003), shapes: [("grain2", 1.0), ("grain4", 1.0)],
                  velocity_spread: 0.2, angular_velocity: (0.0, 0.0, 50.0), seed: 9) ],
    sinks: [ (name: "edge", min: (0.05, -1.0, -1.0), max: (1.0, 1.0, 1.0)) ],
    sensors: [ (name: "line", shape: Plane(point: (0.03, 0.0, 0.0), normal: (1.0, 0.0, 0.0))) ],
    output: (frame_rate: 50.0, stats_rate: 100.0, checkpoint_every: CKPT))"#;

fn pour_scenario(name: &str, ckpt: &str) -> std::path::PathBuf {
    let plate = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/plate.stl");
    let p = tmp(name);
    std::fs::write(&p, POUR.replace("PLATE", plate.to_str().unwrap()).replace("CKPT", ckpt)).unwrap();
    p
}

/// The last `/particles/state` message of an MCAP file.
fn last_state(path: &std::path::Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap();
    let mut last = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/particles/state" {
            last = m.data.to_vec();
        }
    }
    last
}

/// A pour of clumps run on two threads, and the same run cut by a checkpoint at 0.13 s
/// and resumed on one thread, end in the same bits; the state reports each sphere's body
/// (members of one clump share its id, shape and unit orientation, and keep their
/// template's distances), and the sink took whole clumps.
#[test]
fn a_pour_of_clumps_is_bit_identical_across_threads_and_a_resume() {
    let run = |args: &[&str]| {
        let o = sypka().args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let full = pour_scenario("clumps_full.ron", "None");
    let a = tmp("clumps_full.mcap");
    let summary = run(&["run", full.to_str().unwrap(), "-o", a.to_str().unwrap(), "--threads", "2"]);
    let cut = pour_scenario("clumps_cut.ron", "Some(0.13)");
    let b = tmp("clumps_cut.mcap");
    run(&["run", cut.to_str().unwrap(), "-o", b.to_str().unwrap(), "-q", "--set", "duration=0.2", "--threads", "1"]);
    let c = tmp("clumps_resumed.mcap");
    let ck = b.with_extension("ckpt");
    run(&["run", cut.to_str().unwrap(), "-o", c.to_str().unwrap(), "-q", "--resume", ck.to_str().unwrap(), "--threads", "1"]);
    let (sa, sc) = (last_state(&a), last_state(&c));
    assert_eq!(sa, sc, "final particle state must be bit-identical");
    let f = sypka::record::particle_frame::ParticleFrame::decode(0.3, &sa).unwrap();
    let int = |n: &str| f.ints.iter().find(|(k, _)| k == n).unwrap().1.clone();
    let fl = |n: &str| f.float(n).unwrap().to_vec();
    let (body, shape) = (int("body"), int("shape"));
    let (x, y, z) = (fl("x"), fl("y"), fl("z"));
    let q = [fl("qw"), fl("qx"), fl("qy"), fl("qz")];
    println!("pour: {} spheres in {} bodies; run summary:\n{summary}", f.len(), {
        let mut b = body.clone();
        b.sort();
        b.dedup();
        b.len()
    });
    assert!(f.len() > 2048, "enough spheres for two thread ranges: {}", f.len());
    let mut members = std::collections::BTreeMap::<u32, Vec<usize>>::new();
    for i in 0..f.len() {
        assert!(shape[i] == 1 || shape[i] == 2, "every particle is a clump: shape {}", shape[i]);
        let norm: f64 = q.iter().map(|c| c[i] * c[i]).sum();
        assert!((norm - 1.0).abs() < 1e-12);
        members.entry(body[i]).or_default().push(i);
    }
    for (id, rows) in &members {
        let expect = if shape[rows[0]] == 1 { 2 } else { 4 };
        assert_eq!(rows.len(), expect, "body {id}: a clump is whole or gone");
        for &i in rows {
            assert!(shape[i] == shape[rows[0]] && q.iter().all(|c| c[i] == c[rows[0]]), "body {id}: one shape, one orientation");
        }
        // Member centres 0.8 (grain2) or 0.735 (grain4) of the template's units apart
        // scaled by the bounding radius: the distance over the largest is a template constant.
        let d = |i: usize, j: usize| ((x[i] - x[j]).powi(2) + (y[i] - y[j]).powi(2) + (z[i] - z[j]).powi(2)).sqrt();
        if rows.len() == 4 {
            let ds: Vec<f64> =
                rows.iter().flat_map(|&i| rows.iter().map(move |&j| (i, j))).filter(|(i, j)| i < j).map(|(i, j)| d(i, j)).collect();
            let (lo, hi) = (ds.iter().cloned().fold(f64::INFINITY, f64::min), ds.iter().cloned().fold(0.0, f64::max));
            assert!(hi - lo < 1e-12 * hi, "body {id}: a regular tetrahedron stays one: {ds:?}");
        }
    }
    assert!(summary.contains("edge"), "{summary}");
}

/// The angle of repose of the heap in the last `/particles/state` of `mcap`, degrees:
/// `tools/analyze_heap.py`'s flank fit (the surface the highest sphere top in each cell of
/// one-diameter rings × 16 sectors about the heap's axis, a ring's height the median of its
/// sectors, the heap's edge where that falls below a diameter, the angle the least-squares
/// slope over 30–75 % of the edge radius). `None` when no flank stands (a spread layer).
fn heap_angle(mcap: &std::path::Path) -> Option<f64> {
    let f = sypka::record::particle_frame::ParticleFrame::decode(0.0, &last_state(mcap)).unwrap();
    let (x, y, z, r) = (f.float("x")?, f.float("y")?, f.float("z")?, f.float("radius")?);
    let keep: Vec<usize> = (0..f.len()).filter(|&i| z[i] > -0.01).collect();
    let n = keep.len() as f64;
    let d = 2.0 * keep.iter().map(|&i| r[i]).sum::<f64>() / n;
    let (cx, cy) = (keep.iter().map(|&i| x[i]).sum::<f64>() / n, keep.iter().map(|&i| y[i]).sum::<f64>() / n);
    let rho = |i: usize| (x[i] - cx).hypot(y[i] - cy);
    let rings = ((keep.iter().map(|&i| rho(i)).fold(0.0, f64::max) + d) / d) as usize + 1;
    let mut top = vec![[0.0f64; 16]; rings];
    for &i in &keep {
        let s = (((y[i] - cy).atan2(x[i] - cx) + std::f64::consts::PI) / std::f64::consts::TAU * 16.0) as usize % 16;
        let cell = &mut top[(rho(i) / d) as usize][s];
        *cell = cell.max(z[i] + r[i]);
    }
    let ring: Vec<f64> = top
        .iter()
        .map(|row| {
            let mut v = row.to_vec();
            v.sort_by(f64::total_cmp);
            0.5 * (v[7] + v[8])
        })
        .collect();
    let edge = ring.iter().position(|&h| h < d).unwrap_or(rings) as f64 * d;
    let sel: Vec<(f64, f64)> =
        (0..rings).map(|i| ((i as f64 + 0.5) * d, ring[i])).filter(|(at, _)| (0.30 * edge..=0.75 * edge).contains(at)).collect();
    if sel.len() < 3 {
        return None;
    }
    let m = sel.len() as f64;
    let (xb, yb) = (sel.iter().map(|s| s.0).sum::<f64>() / m, sel.iter().map(|s| s.1).sum::<f64>() / m);
    let slope = sel.iter().map(|(a, h)| (a - xb) * (h - yb)).sum::<f64>() / sel.iter().map(|(a, _)| (a - xb).powi(2)).sum::<f64>();
    Some((-slope).atan().to_degrees())
}

/// A heap of tetrahedral clumps stands steeper than one of spheres with the same friction
/// (μ 0.6), on the heap set-up of `scenarios/angle_of_repose.ron` (3 kg poured, 4.5 s; a
/// 1 kg heap is too small: both flanks measure 16–17°): the spheres with EPSD rolling
/// resistance 0.1 (their shipped calibration), the
/// clumps with none (`scenarios/angle_of_repose_angular.ron`): the grains' interlocking
/// holds the heap where spheres need a fitted rolling friction. Measured at 3 kg: clumps
/// 26.2°, spheres 21.8° (μ_r 0.1) and no heap at all with μ_r 0 (a layer two spheres deep,
/// 28 % of the mass off the 1 m floor). Asserted: clumps at least 3° steeper.
#[test]
fn a_heap_of_clumps_stands_steeper_than_a_heap_of_spheres() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let runs: Vec<_> = ["angle_of_repose", "angle_of_repose_angular"]
        .iter()
        .map(|name| {
            let out = tmp(&format!("heap_{name}.mcap"));
            let scenario = root.join(format!("scenarios/{name}.ron"));
            let child =
                sypka().args(["run", scenario.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q", "--threads", "1"]).spawn().unwrap();
            (child, out)
        })
        .collect();
    let angles: Vec<f64> = runs
        .into_iter()
        .map(|(mut child, out)| {
            assert!(child.wait().unwrap().success());
            heap_angle(&out).expect("a heap stands")
        })
        .collect();
    println!("heap, 3 kg: spheres (μ_r 0.1) {:.1}°, clumps (μ_r 0) {:.1}°", angles[0], angles[1]);
    assert!(angles[1] > angles[0] + 3.0, "clumps {:.1}° vs spheres {:.1}°", angles[1], angles[0]);
}

/// A three-sphere tripod (r 4 mm, centres 10 mm apart in a horizontal triangle) dropped
/// flat at 1 m/s onto a plane with e = 0, no gravity: its three contacts share the clump's
/// inertia (each member's damper is clamped by the clump's contact load, Σ of its
/// members'), so it hardly rebounds: measured 1.3 % of the impact speed, 1.7e-4 of the
/// energy left (asserted: 3 %, 1e-3; the contact loads' ½ per surface contact let three
/// dampers take a little more than the approach rate together). With each member's damper
/// clamped by its own sphere's load the three take three times the approach rate and throw
/// it back up at 17.5 % of the impact speed (3.1e-2 of the energy).
#[test]
fn a_clump_landing_on_three_spheres_with_zero_restitution_does_not_rebound() {
    let r = 0.004;
    let mut w = floor_world(0.0, 0.5, DVec3::ZERO, r);
    let a = 0.01 / 3f64.sqrt();
    let members: Vec<Member> = (0..3)
        .map(|k| {
            let phi = std::f64::consts::TAU * k as f64 / 3.0;
            sphere(a * phi.cos(), a * phi.sin(), 0.0, r)
        })
        .collect();
    let t = w.add_template(Template::new(&members).unwrap());
    let c = w.add_clump(0, place(t, DVec3::new(0.0, 0.0, r + 1e-5), DQuat::IDENTITY, DVec3::new(0.0, 0.0, -1.0)));
    let before = w.kinetic_energy() + w.rotational_energy();
    let mut touched = false;
    for _ in 0..20_000 {
        w.step().expect("stable");
        touched |= w.contact_count() > 0;
        if touched && w.clumps.velocity[c].z >= 0.0 && w.contact_count() == 0 {
            break;
        }
    }
    for _ in 0..200 {
        w.step().expect("stable");
    }
    let (vz, after) = (w.clumps.velocity[c].z, w.kinetic_energy() + w.rotational_energy());
    println!("tripod, e = 0: v_z after {vz:.3e} m/s, energy after/before {:.3e}", after / before);
    assert!(vz < 0.03, "it rebounds at {vz} m/s");
    assert!(after < 1e-3 * before, "{after} J of {before} J left");
}

/// A factory's mixture by mass: `shapes: [("grain2", 1), ("lump8", 3)]` with `shapes_basis:
/// Mass` inserts a quarter and three quarters of its mass as each (2,000 grains, radius
/// 4–8 mm: within 5 %, the sampling's spread at this count being about 2 %); by number
/// (the default) the counts split a quarter and three quarters instead.
#[test]
fn a_factory_mixture_counts_by_mass_or_by_number() {
    let src = |basis: &str| {
        format!(
            r#"Scenario(version: 1, name: "mix", duration: 1.0,
    materials: {{ "ore": (density: 2700.0, youngs_modulus: 1.0e8, poisson_ratio: 0.25) }},
    interactions: [ (materials: ("ore", "ore"), restitution: 0.3, friction: 0.5) ],
    factories: [ (material: "ore", region: Box(center: (0.0, 0.0, 1.0), half_extents: (1.0, 1.0, 1.0)), rate: Count(2000.0),
                  radius: Uniform(min: 0.004, max: 0.008), shapes: [("grain2", 1.0), ("lump8", 3.0)], shapes_basis: {basis}) ])"#
        )
    };
    for basis in ["Mass", "Number"] {
        let (text, path) = (src(basis), std::path::Path::new("mix.ron"));
        let mut built = sypka::scenario::build(&sypka::scenario::parse(&text, path).unwrap(), &text, path).unwrap();
        let mut out = Vec::new();
        built.world.factories[0].insert(1.0, &[], &[], 0.0, &mut out);
        assert_eq!(out.len(), 2000);
        // Templates in name order: grain2 is 0, lump8 is 1.
        let lump = |by: fn(&sypka::insertion::Inserted) -> f64| {
            let of = |t: u16| out.iter().filter(|n| n.template == Some(t)).map(by).sum::<f64>();
            of(1) / (of(0) + of(1))
        };
        let (mass_share, count_share) = (lump(|n| n.mass), lump(|_| 1.0));
        println!("mixture by {basis}: lump8 {:.3} of the mass, {:.3} of the number", mass_share, count_share);
        let share = if basis == "Mass" { mass_share } else { count_share };
        assert!((share - 0.75).abs() < 0.05 * 0.75, "{basis}: {share}");
    }
}

/// The shipped crushed-rock template `rock8` is the fill of its polyhedron asset
/// (`sypka template assets/rock.stl --spheres 8`, written to 1e-7 m), and a scenario's
/// `FromMesh(file: "…/rock.stl", spheres: 8)` makes the same template. More spheres fit the
/// mesh better: the greedy fill only adds volume (each sphere covers points not yet
/// covered; shown without a smallest size, which would end the fill early).
#[test]
fn the_crushed_rock_template_is_the_fill_of_its_polyhedron() {
    let mesh = sypka::surfaces::mesh_io::load_mesh(std::path::Path::new("assets/rock.stl"), 1.0).unwrap();
    let fill = sypka::clump::fill(&mesh.vertices, &mesh.triangles, 8, sypka::clump::SMALLEST_DEFAULT).unwrap();
    let shipped = &sypka::clump::shipped()["rock8"];
    assert_eq!(fill.members.len(), shipped.len());
    for (a, b) in fill.members.iter().zip(shipped) {
        assert!((a.centre - b.centre).abs().max_element() <= 5.1e-8 && (a.radius - b.radius).abs() <= 5.1e-8, "{a:?} vs {b:?}");
    }
    let mut last = -1.0;
    for n in [1, 2, 4, 8, 16, 32] {
        let q = sypka::clump::fill(&mesh.vertices, &mesh.triangles, n, 0.0).unwrap().quality;
        println!("rock.stl, {}", q.describe(n));
        assert!(q.volume_error() > last && q.volume_error() < 0.0, "{n}: {}", q.volume_error());
        last = q.volume_error();
    }
    let text = r#"Scenario(version: 1, name: "rocks", duration: 0.1,
        materials: { "ore": (density: 2700.0, youngs_modulus: 1.0e8, poisson_ratio: 0.25) },
        interactions: [ (materials: ("ore", "ore"), restitution: 0.3, friction: 0.5) ],
        templates: { "rock": FromMesh(file: "../assets/rock.stl", spheres: 8) },
        particles: [ (material: "ore", shape: "rock", radius: 0.02, position: (0.0, 0.0, 0.5)),
                     (material: "ore", shape: "rock8", radius: 0.02, position: (0.1, 0.0, 0.5)) ])"#;
    let path = std::path::Path::new("tests/rocks.ron");
    let built = sypka::scenario::build(&sypka::scenario::parse(text, path).unwrap(), text, path).unwrap();
    let (t, shipped) = (&built.world.templates[0], &built.world.templates[1]);
    assert!((t.volume / shipped.volume - 1.0).abs() < 1e-5 && (t.inertia / shipped.inertia - DVec3::ONE).abs().max_element() < 1e-4);
    assert!(built.inputs.iter().any(|p| p.ends_with("assets/rock.stl")), "{:?}", built.inputs);
    assert!(
        built.notes[0].starts_with("template rock from tests/../assets/rock.stl: 8 spheres: union volume -35.0 %"),
        "{:?}",
        built.notes
    );
}
