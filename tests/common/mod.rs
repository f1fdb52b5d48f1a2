//! Shared helpers for the tests: small worlds built in code, impact probes, and the
//! `sypka` binary with a scratch folder for its files.
#![allow(dead_code)]

use parry3d_f64::math::Pose;
use std::path::PathBuf;
use std::process::Command;
use sypka::contact::{ContactLaw, PairProperties, PairTable};
use sypka::materials::Material;
use sypka::math::{DQuat, DVec3};
use sypka::surfaces::SurfaceShape;
use sypka::world::World;

/// A world of `materials` where every pair uses `law` with restitution `e` and friction `mu`.
pub fn world(materials: Vec<Material>, e: f64, mu: f64, law: ContactLaw, dt: f64, gravity: DVec3) -> World {
    let n = materials.len();
    let mut pairs = PairTable::new(n);
    for a in 0..n {
        for b in a..n {
            if !(materials[a].rigid && materials[b].rigid) {
                pairs.set(a, b, PairProperties::new(&materials[a], &materials[b], e, mu, 0.0, law));
            }
        }
    }
    World::new(materials, pairs, dt, gravity)
}

/// A rigid surface material.
pub fn rigid() -> Material {
    Material { name: "rigid".into(), density: 1.0, youngs_modulus: 1.0, poisson_ratio: 0.0, rigid: true }
}

/// Adds the plane through `point` with free-side normal `normal`.
pub fn add_plane(w: &mut World, material: u16, point: DVec3, normal: DVec3) {
    let pose = Pose::from_parts(point, DQuat::from_rotation_arc(DVec3::Z, normal.normalize()));
    w.surfaces.add("plane", material, SurfaceShape::Plane, pose);
}

/// What one impact did: peak overlap (m), peak contact force (N), contact time (s), and
/// the velocities of particle 0 before and after.
#[derive(Debug, Clone, Copy)]
pub struct Impact {
    pub delta_max: f64,
    pub force_max: f64,
    pub contact_time: f64,
    pub v_in: DVec3,
    pub v_out: DVec3,
    pub w_out: DVec3,
}

/// Steps `w` until particle 0 has been in contact and left it (at most `max_steps`),
/// with gravity off; the overlap is read from the world's contact statistics.
pub fn impact(w: &mut World, max_steps: usize) -> Impact {
    let v_in = w.particles.velocity[0];
    let (mut dmax, mut fmax, mut steps_in_contact) = (0.0f64, 0.0f64, 0usize);
    let mut touched = false;
    for _ in 0..max_steps {
        w.step().expect("stable");
        let in_contact = w.contact_count() > 0;
        if in_contact {
            touched = true;
            steps_in_contact += 1;
            let r = w.particles.radius[0];
            dmax = dmax.max(w.stats.max_overlap_ratio * r);
            fmax = fmax.max((w.particles.force[0] - w.gravity * w.particles.mass[0]).length());
        } else if touched {
            break;
        }
    }
    assert!(touched, "no contact happened");
    Impact {
        delta_max: dmax,
        force_max: fmax,
        contact_time: steps_in_contact as f64 * w.dt,
        v_in,
        v_out: w.particles.velocity[0],
        w_out: w.particles.angular_velocity[0],
    }
}

/// Relative error |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Static Hertz overlap (m) of a sphere of radius `r` (m) and density `rho` (kg/m³) resting
/// on a flat surface of material pair (0, 1) of `w` under the normal load component `g_n`
/// (m/s²): δ₀ = (m g_n / ((4/3) E* √R))^(2/3). Tests start resting spheres there, so there
/// is no bounce.
pub fn resting_overlap(w: &World, r: f64, rho: f64, g_n: f64) -> f64 {
    let mass = rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let e_star = w.pairs.get(0, 1).unwrap().e_star;
    (mass * g_n / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0)
}

/// The mean acceleration of particle 0 along `dir` (m/s²) over `steps` steps, measured
/// after `settle` steps that let the start transient die out.
pub fn mean_acceleration(w: &mut World, dir: DVec3, settle: usize, steps: usize) -> f64 {
    for _ in 0..settle {
        w.step().unwrap();
    }
    let (t0, v0) = (w.time, w.particles.velocity[0].dot(dir));
    for _ in 0..steps {
        w.step().unwrap();
    }
    (w.particles.velocity[0].dot(dir) - v0) / (w.time - t0)
}

/// The `sypka` binary built for these tests.
pub fn sypka() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sypka"))
}

/// A path in this test crate's scratch folder (`<target tmp>/<crate>/<name>`), created.
pub fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(env!("CARGO_CRATE_NAME"));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Steps `w` for `steps` steps and returns (the largest rise of the total energy above its
/// running minimum over the largest kinetic + rotational energy since that minimum, the
/// total energy at the start and at the end, J).
pub fn energy_rises(w: &mut World, steps: usize) -> (f64, f64, f64) {
    w.prepare();
    let start = w.energy().total();
    let (mut lo, mut moving, mut worst, mut last) = (start, 0.0f64, 0.0f64, start);
    for _ in 0..steps {
        w.step().expect("stable");
        let e = w.energy();
        last = e.total();
        if last < lo {
            (lo, moving) = (last, 0.0);
        }
        moving = moving.max(e.kinetic + e.rotational);
        if last > lo {
            worst = worst.max((last - lo) / moving);
        }
    }
    (worst, start, last)
}
