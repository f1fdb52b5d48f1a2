//! Contacts never create energy (`docs/physics.md` §2–3).
//!
//! - A bed poured with e = 0 settles: no particle is ever faster than free fall from the
//!   top of the pour allows (5 % for the lattice's jitter), and at 2 s it holds less than
//!   1e-5 of the potential energy it released as motion. Fails on the explicit damper (φ = s:
//!   an e = 0 pair overshoots and throws particles out) and without the contact-load share
//!   (each contact removing all of its approach rate, a particle with several contacts is
//!   kicked back and forth: 1e-4 J of motion left at 2 s, spikes to 1e-3 J).

mod common;
use common::*;
use sypka::contact::ContactLaw;
use sypka::materials::Material;
use sypka::math::DVec3;
use sypka::rng::Rng;
use sypka::world::World;

/// A jittered lattice of `nx` × `nx` × `nz` spheres of radius `r` falling into a box of
/// planes (floor z = 0, walls at ±w), restitution `e`, friction `mu`, at the Auto step.
fn pour(e: f64, mu: f64, nx: usize, nz: usize, r: f64) -> World {
    let m = Material::new("ore", 2500.0, 1.0e7, 0.3);
    let dt = 0.2 * m.rayleigh_time_step(r);
    let mut w = world(vec![m, rigid()], e, mu, ContactLaw::default(), dt, DVec3::new(0.0, 0.0, -9.81));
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
    let mut w = pour(0.0, 0.5, 6, 10, r);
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
    assert!(ke < 1e-5 * released, "the bed still holds {ke} J");
}
