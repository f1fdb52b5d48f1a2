//! Chung & Ooi, Granular Matter 13 (2011) 643–656, tests 1–3 (`docs/physics.md` §8), and an
//! e = 1 bounce series.
//!
//! Expected values are the paper's analytic Hertz results, each test at 400 steps per
//! contact and at the default step (0.2 of the Rayleigh step: 14–27 steps per contact
//! here). Tolerances: δ_max and F_max 1 %, t_c 2 % at 400 steps (the contact time is
//! counted in whole steps, so its resolution is 0.25 %), plus at the default step what
//! sampling at steps costs (`assert_published`); exit speed 0.5 % at e = 1; e_out = e_in
//! within 0.01 (e_in = 0: e_out ≤ 0.02). Velocity Verlet is far more accurate than these
//! bounds, so a wrong law (a missing √R*, a 2× stiffness, a wrong damping factor) fails
//! them.
//!
//! Mutation check (by hand, 2026-12-22, issue 23): 2× Hertz stiffness (`8/3` for `4/3` in
//! `ContactLaw`): 4 of 8 tests fail; a = √δ in place of √(R*δ) (the missing √R* in the contact
//! radius): 7 of 8 fail; the calibrated damper 1.5×: 3 of 8 fail.

mod common;
use common::*;
use sypka::contact::ContactLaw;
use sypka::materials::Material;
use sypka::math::DVec3;

/// Test 1: two equal spheres head-on, each at 10 m/s, e = 1; at 400 steps per contact and
/// at the default step.
fn test1(m: Material, delta: f64, force: f64, tc: f64) {
    let r = 0.01;
    for dt in [tc / 400.0, default_step(&m, r)] {
        test1_at(&m, r, dt, (delta, force, tc));
    }
}

fn test1_at(m: &Material, r: f64, dt: f64, (delta, force, tc): (f64, f64, f64)) {
    let m = m.clone();
    let mut w = world(vec![m], 1.0, 0.0, ContactLaw::default(), dt, DVec3::ZERO);
    w.add_particle(0, r, DVec3::new(-r - 1e-6, 0.0, 0.0), DVec3::new(10.0, 0.0, 0.0), DVec3::ZERO);
    w.add_particle(0, r, DVec3::new(r + 1e-6, 0.0, 0.0), DVec3::new(-10.0, 0.0, 0.0), DVec3::ZERO);
    let k = impact(&mut w, 10_000);
    // The overlap statistic is δ/R of the smaller sphere; δ is the total overlap.
    println!(
        "test 1 {} at {:.1} steps per contact: δmax {:.2} µm F {:.4} kN tc {:.2} µs vout {:.5}",
        w.materials[0].name,
        tc / dt,
        k.delta_max * 1e6,
        k.force_max / 1e3,
        k.contact_time * 1e6,
        k.v_out.x
    );
    assert_published(&k, (delta, force, tc), tc / dt);
    assert!(rel(-k.v_out.x, 10.0) < 0.005, "exit speed {}", k.v_out.x);
    assert!(rel(w.particles.velocity[1].x, 10.0) < 0.005);
}

/// The default step: 0.2 of the Rayleigh step of a sphere of radius `r` (m).
fn default_step(m: &Material, r: f64) -> f64 {
    0.2 * m.rayleigh_time_step(r)
}

/// Peak overlap and force within 1 %, contact time within 2 % of the published values, at
/// `n` steps per contact: the peaks are seen at steps, up to half a step from the true
/// peak, where δ falls as (π Δt/t_c)²/8 of δ_max (F 1.5× that), and the contact time is
/// counted in whole steps (±1 step).
fn assert_published(k: &Impact, (delta, force, tc): (f64, f64, f64), n: f64) {
    let sampling = (std::f64::consts::PI / n).powi(2) / 8.0;
    assert!(rel(k.delta_max, delta) < 0.01 + sampling, "δmax {} vs {}", k.delta_max, delta);
    assert!(rel(k.force_max, force) < 0.01 + 1.5 * sampling, "Fmax {} vs {}", k.force_max, force);
    assert!(rel(k.contact_time, tc) < 0.02 + 1.0 / n, "tc {} vs {}", k.contact_time, tc);
}

#[test]
fn test1_glass() {
    test1(Material::new("glass", 2800.0, 4.8e10, 0.20), 274.1e-6, 10.70e3, 40.3e-6);
}

#[test]
fn test1_limestone() {
    test1(Material::new("limestone", 2500.0, 2.0e10, 0.25), 368.3e-6, 7.11e3, 54.2e-6);
}

/// Test 2: a sphere R = 0.1 m at 0.2 m/s on a rigid plane, e = 1; at 400 steps per contact
/// and at the default step.
fn test2(m: Material, delta: f64, force: f64, tc: f64) {
    let r = 0.1;
    for dt in [tc / 400.0, default_step(&m, r)] {
        test2_at(&m, r, dt, (delta, force, tc));
    }
}

fn test2_at(m: &Material, r: f64, dt: f64, (delta, force, tc): (f64, f64, f64)) {
    let mut w = world(vec![m.clone(), rigid()], 1.0, 0.0, ContactLaw::default(), dt, DVec3::ZERO);
    add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
    w.add_particle(0, r, DVec3::new(0.0, 0.0, r + 1e-7), DVec3::new(0.0, 0.0, -0.2), DVec3::ZERO);
    let k = impact(&mut w, 10_000);
    println!(
        "test 2 {} at {:.1} steps per contact: δmax {:.2} µm F {:.4} kN tc {:.1} µs vout {:.6}",
        w.materials[0].name,
        tc / dt,
        k.delta_max * 1e6,
        k.force_max / 1e3,
        k.contact_time * 1e6,
        k.v_out.z
    );
    assert_published(&k, (delta, force, tc), tc / dt);
    assert!(rel(k.v_out.z, 0.2) < 0.005, "exit speed {}", k.v_out.z);
}

#[test]
fn test2_aluminium() {
    test2(Material::new("al", 2700.0, 7.0e10, 0.33), 49.3e-6, 11.47e3, 726e-6);
}

#[test]
fn test2_magnesium() {
    test2(Material::new("mg", 1800.0, 4.0e10, 0.35), 52.1e-6, 7.23e3, 767e-6);
}

/// Test 3: R = 2.5 mm at 3.9 m/s on a rigid plane, e_in = 0, 0.2 … 1.0; at 400 steps per
/// contact and at the default step, there starting 1e-9 m off the plane (the contact
/// begins in the run's first step, whose first half kick alone covers it: taken as a whole
/// step's, e_in = 0 came back at 0.13) and 0.3 and 0.7 of a step's travel away.
fn test3(m: Material) {
    let r: f64 = 0.0025;
    let probe = world(vec![m.clone(), rigid()], 0.5, 0.0, ContactLaw::default(), 1.0, DVec3::ZERO);
    let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let tc = sypka::contact::hertz_contact_time(mass, r, probe.pairs.get(0, 1).unwrap().e_star, 3.9);
    let default = default_step(&m, r);
    let runs = [(tc / 400.0, 1e-9), (default, 1e-9), (default, 0.3 * 3.9 * default), (default, 0.7 * 3.9 * default)];
    for e_in in [0.0, 0.2, 0.4, 0.6, 0.8, 1.0] {
        for (dt, gap) in runs {
            let mut w = world(vec![m.clone(), rigid()], e_in, 0.0, ContactLaw::default(), dt, DVec3::ZERO);
            add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
            w.add_particle(0, r, DVec3::new(0.0, 0.0, r + gap), DVec3::new(0.0, 0.0, -3.9), DVec3::ZERO);
            let k = impact(&mut w, 100_000);
            let e_out = k.v_out.z / 3.9;
            println!("test 3 {} at {:.1} steps per contact, {gap:.1e} m off: e_in {e_in} e_out {e_out:.5}", m.name, tc / dt);
            if e_in == 0.0 {
                assert!(e_out <= 0.02, "e_out {e_out}");
            } else {
                assert!((e_out - e_in).abs() < 0.01, "e_in {e_in} e_out {e_out}");
            }
        }
    }
}

#[test]
fn test3_alumina() {
    test3(Material::new("alumina", 4000.0, 3.8e11, 0.23));
}

#[test]
fn test3_cast_iron() {
    test3(Material::new("cast_iron", 7000.0, 1.0e11, 0.25));
}

/// e = 1 under gravity: a sphere bouncing on a rigid floor keeps its energy over a series
/// of bounces (≤ 0.5 % drift of the total energy after 5 bounces) and its rebound height.
#[test]
fn elastic_bounce_series_conserves_energy() {
    let m = Material::new("glass", 2500.0, 4.8e10, 0.2);
    let r = 0.005;
    let mut w = world(vec![m, rigid()], 1.0, 0.3, ContactLaw::default(), 2e-7, DVec3::new(0.0, 0.0, -9.81));
    add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
    w.add_particle(0, r, DVec3::new(0.0, 0.0, 0.01), DVec3::ZERO, DVec3::ZERO);
    let energy = |w: &sypka::world::World| {
        let p = &w.particles;
        0.5 * p.mass[0] * p.velocity[0].length_squared() + p.mass[0] * 9.81 * p.position[0].z
    };
    let e0 = energy(&w);
    let (mut bounces, mut was) = (0, false);
    let mut peak = 0.0f64;
    while bounces < 5 {
        w.step().unwrap();
        let c = w.contact_count() > 0;
        if was && !c {
            bounces += 1;
        }
        was = c;
        if bounces == 4 {
            peak = peak.max(w.particles.position[0].z);
        }
    }
    let e1 = energy(&w);
    println!("bounce series: E0 {e0:.6e} E5 {e1:.6e} drift {:.2e}, apex after 4 bounces {peak:.6} m", rel(e1, e0));
    assert!(rel(e1, e0) < 0.005);
    assert!((peak - 0.01).abs() < 0.01 * 0.005 + 1e-5, "apex {peak}");
}

/// Two Al₂O₃ spheres (R 10 mm) meeting head-on at 200 m/s each, e_in = 0, 0.1 … 1, at 400
/// steps per contact and at the default step: e_out = e_in within 0.01 (e_in = 0: ≤ 0.02),
/// both spheres alike. The peak overlap is 0.15 R, where the damping's rate ⟨δ^¼⟩ and the
/// step means are far from a gentle impact's.
#[test]
fn restitution_sweep_head_on_at_200_m_s() {
    let (m, r, v) = (Material::new("alumina", 4000.0, 3.8e11, 0.23), 0.01f64, 200.0);
    let probe = world(vec![m.clone()], 0.5, 0.0, ContactLaw::default(), 1.0, DVec3::ZERO);
    let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let tc = sypka::contact::hertz_contact_time(0.5 * mass, 0.5 * r, probe.pairs.get(0, 0).unwrap().e_star, 2.0 * v);
    for e_in in (0..=10).map(|k| k as f64 / 10.0) {
        for dt in [tc / 400.0, default_step(&m, r)] {
            let mut w = world(vec![m.clone()], e_in, 0.0, ContactLaw::default(), dt, DVec3::ZERO);
            w.add_particle(0, r, DVec3::new(-r - 1e-9, 0.0, 0.0), DVec3::new(v, 0.0, 0.0), DVec3::ZERO);
            w.add_particle(0, r, DVec3::new(r + 1e-9, 0.0, 0.0), DVec3::new(-v, 0.0, 0.0), DVec3::ZERO);
            let k = impact(&mut w, 100_000);
            let (e0, e1) = (-k.v_out.x / v, w.particles.velocity[1].x / v);
            println!(
                "200 m/s head-on at {:.1} steps per contact: e_in {e_in} e_out {e0:.5} / {e1:.5}, δ_max {:.3} R",
                tc / dt,
                k.delta_max / r
            );
            for e_out in [e0, e1] {
                if e_in == 0.0 {
                    assert!(e_out.abs() <= 0.02, "e_out {e_out}");
                } else {
                    assert!((e_out - e_in).abs() < 0.01, "e_in {e_in} e_out {e_out}");
                }
            }
        }
    }
}
