//! Contacts never create energy (`docs/physics.md` §2–3).
//!
//! - A bed poured with e = 0 (μ 0.5, EPSD rolling resistance 0.1, as the shipped chutes)
//!   settles: no particle is ever faster than free fall from the top of the pour allows
//!   (5 % for the lattice's jitter), and at 2 s it holds less than 1e-6 of the potential
//!   energy it released as motion (measured 1.2e-9). Fails on the explicit damper (φ = s:
//!   an e = 0 pair overshoots and throws particles out) and without the contact-load share
//!   (each contact removing all of its approach rate, a particle with several contacts is
//!   kicked back and forth: 1.2e-5 J of motion left at 2 s, 1e-4 of the released energy).
//!   Without rolling resistance a bed of spheres in a square box never quite settles
//!   (bottom-layer spheres roll and the bed re-packs in bursts, with either tangential law).
//! - A shaken box never gains energy (below).
//!
//! Mutation check (by hand, 2026-12-22, issue 23): 2× Hertz stiffness (the force no longer the
//! energy's derivative): 2 of 2 tests fail; the tangential spring's increment with its sign
//! flipped: 2 of 2 fail.

mod common;
use common::*;
use sypka::contact::{ContactLaw, PairProperties, RollingModel};
use sypka::materials::Material;
use sypka::math::DVec3;
use sypka::rng::Rng;
use sypka::world::World;

/// A jittered lattice of `nx` × `nx` × `nz` spheres of radius `r` falling into a box of
/// planes (floor z = 0, walls at ±w), restitution `e`, friction `mu`, EPSD rolling
/// resistance `mu_r`, at the Auto step.
fn pour(e: f64, mu: f64, mu_r: f64, nx: usize, nz: usize, r: f64) -> World {
    let m = Material::new("ore", 2500.0, 1.0e7, 0.3);
    let dt = 0.2 * m.rayleigh_time_step(r);
    let law = ContactLaw { rolling: RollingModel::Epsd, ..ContactLaw::default() };
    let mut w = world(vec![m, rigid()], e, mu, law, dt, DVec3::new(0.0, 0.0, -9.81));
    for (a, b) in [(0, 0), (0, 1)] {
        w.pairs.set(a, b, PairProperties::new(&w.materials[a], &w.materials[b], e, mu, mu_r, law));
    }
    let half = nx as f64 * 1.1 * r;
    add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
    for (p, n) in [(DVec3::X, -DVec3::X), (-DVec3::X, DVec3::X), (DVec3::Y, -DVec3::Y), (-DVec3::Y, DVec3::Y)] {
        add_plane(&mut w, 1, p * half, n);
    }
    let mut rng = Rng::new(7);
    let s = 2.2 * r;
    for k in 0..nz {
        for j in 0..nx {
            for i in 0..nx {
                let jitter = DVec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, 0.0) * 0.1 * r;
                let x = DVec3::new(-half + r * 1.1 + s * i as f64, -half + r * 1.1 + s * j as f64, 3.0 * r + s * k as f64);
                w.add_particle(0, r, x + jitter, DVec3::ZERO, DVec3::ZERO);
            }
        }
    }
    w
}

#[test]
fn a_bed_poured_with_zero_restitution_settles() {
    let r = 0.005;
    let mut w = pour(0.0, 0.5, 0.1, 6, 10, r);
    let top = w.particles.position.iter().map(|x| x.z).fold(0.0, f64::max);
    let v_fall = (2.0 * 9.81 * top).sqrt();
    let steps = (2.0 / w.dt) as usize;
    let mut fastest = 0.0f64;
    let height = |w: &World| w.particles.position.iter().zip(&w.particles.mass).map(|(x, m)| m * x.z).sum::<f64>();
    let released = 9.81 * height(&w);
    for _ in 0..steps {
        w.step().expect("stable");
        fastest = fastest.max(w.particles.velocity.iter().map(|v| v.length()).fold(0.0, f64::max));
    }
    let released = released - 9.81 * height(&w);
    let ke = w.particles.kinetic_energy() + w.particles.rotational_energy();
    println!(
        "e = 0 pour of {}: fastest {fastest:.4} m/s (free fall from the top {v_fall:.4}); at 2 s kinetic energy {ke:.3e} J of {released:.3e} J released",
        w.particles.len()
    );
    assert!(fastest <= 1.05 * v_fall, "a particle reached {fastest} m/s");
    assert!(ke < 1e-6 * released, "the bed still holds {ke} J");
}

/// A closed box (six planes) of `n`³ spheres of radius `r`, e = 1, μ = 0.5, the `law`'s
/// springs, at `fraction` of the Rayleigh step, given the
/// random velocities (to 1 m/s) and spins of a shake and then left alone under gravity.
fn shaken_box(law: ContactLaw, n: usize, r: f64, fraction: f64) -> World {
    let m = Material::new("glass", 2500.0, 1.0e7, 0.3);
    let dt = fraction * m.rayleigh_time_step(r);
    let mut w = world(vec![m, rigid()], 1.0, 0.5, law, dt, DVec3::new(0.0, 0.0, -9.81));
    let half = n as f64 * 1.2 * r;
    for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
        add_plane(&mut w, 1, axis * half, -axis);
        add_plane(&mut w, 1, -axis * half, axis);
    }
    let mut rng = Rng::new(11);
    let s = 2.4 * r;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let x = DVec3::new(i as f64, j as f64, k as f64) * s - DVec3::splat(half - 1.2 * r);
                let v = DVec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * 2.0;
                let spin = DVec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * (2.0 / r);
                w.add_particle(0, r, x, v, spin);
            }
        }
    }
    w
}

/// A closed box of e = 1, μ = 0.5 spheres, shaken and left alone, never gains energy over
/// 10⁵ steps: kinetic + rotational + gravity + Hertz + tangential and twisting springs
/// (`World::energy`) never rises above its running minimum by more than velocity Verlet's
/// energy wobble, (ω Δt)²/4 of the energy in motion (the shadow energy of an oscillator of
/// frequency ω; ω = π/t_c of the shortest contact, two spheres meeting at 1 m/s: 11.8 steps
/// per contact at the default step). Measured: 4.2e-3 of a bound of 1.8e-2. Fails with the total-displacement springs
/// (`Mindlin`, twist θ), whose force at fixed displacement grows with the load: their
/// rises reach 8e-2 of the energy in motion, and the box never comes to rest.
#[test]
fn a_shaken_box_left_alone_never_gains_energy() {
    let r: f64 = 0.005;
    let m = Material::new("glass", 2500.0, 1.0e7, 0.3);
    let (mass, e_star) = (2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3), 1.0e7 / (2.0 * (1.0 - 0.09)));
    let t_c = sypka::contact::hertz_contact_time(0.5 * mass, 0.5 * r, e_star, 1.0);
    let dt = 0.2 * m.rayleigh_time_step(r);
    let bound = (std::f64::consts::PI * dt / t_c).powi(2) / 4.0;
    let mindlin = ContactLaw { tangential: sypka::contact::TangentialModel::Mindlin, ..ContactLaw::default() };
    let mut results = Vec::new();
    for law in [ContactLaw::default(), mindlin] {
        let mut w = shaken_box(law, 6, r, 0.2);
        let (worst, start, end) = energy_rises(&mut w, 100_000);
        println!(
            "shaken box, {:?} springs, {:.1} steps per contact: largest rise {worst:.3e} of the energy in motion (bound {bound:.3e}); total {start:.5e} -> {end:.5e} J",
            law.tangential,
            t_c / dt
        );
        results.push(worst);
    }
    assert!(results[0] <= bound, "the default law gained {} of the energy in motion", results[0]);
    assert!(results[1] > bound, "the total-displacement springs no longer create energy here: the test lost its witness");
}
