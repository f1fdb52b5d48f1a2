//! Restitution at the step a user runs: a single normal impact returns e_out within ±0.01
//! of the requested e_in (never above e_in + 0.01) for e_in from 0 to 1, at 10, 20 and 50
//! steps per Hertz contact time, at 0.1, 1 and 10 m/s, wherever in a step the contact
//! starts, for a sphere on a plane, on a mesh, and two spheres (equal, radii 1:3, unlike
//! materials); the normal force is never attractive (`docs/physics.md` §2).
//!
//! Why ±0.01: the calibration of α is exact for the continuous contact; the step mean of
//! the force and the damper's removed fraction leave at most ±0.006 at 10 steps per
//! contact (measured on the dimensionless contact, `docs/physics.md` §2), and the
//! tolerance is the issue's. A wrong implementation fails it: the half-step velocity in
//! the damper with the force sampled at the step's point gives 0.27–0.31 for e_in = 0.3 at
//! 10 steps; the explicit damper φ = s returns an e = 0 drop at 1.69× its speed; a damper
//! without the predicted approach rate gives +0.02.
//!
//! Mutation check (by hand, 2026-12-22, issue 23): 2× Hertz stiffness: 5 of 6 tests fail; the
//! calibrated damper 1.5× (`1.5 * alpha_for_restitution`): 5 of 6 fail.

mod common;
use common::*;
use sypka::contact::{hertz_contact_time, ContactLaw};
use sypka::materials::Material;
use sypka::math::DVec3;
use sypka::surfaces::mesh_shape;

const E_IN: [f64; 8] = [0.0, 0.01, 0.05, 0.1, 0.3, 0.5, 0.8, 1.0];
const STEPS_PER_CONTACT: [f64; 3] = [10.0, 20.0, 50.0];
const SPEEDS: [f64; 3] = [0.1, 1.0, 10.0];
/// Where in a step the contact starts: the start gap in steps of travel (fractions).
const PHASES: [f64; 4] = [0.05, 0.3, 0.55, 0.8];

fn steel() -> Material {
    Material::new("steel", 7800.0, 2.1e11, 0.3)
}

fn glass() -> Material {
    Material::new("glass", 2500.0, 6.0e10, 0.23)
}

/// The target of an impact.
#[derive(Clone, Copy, Debug)]
enum Target {
    Plane,
    /// A plate of two triangles, hit at the middle of its diagonal edge.
    MeshEdge,
    /// A sphere of radius ratio `ratio` and the same (`false`) or another material.
    Sphere {
        ratio: f64,
        unlike: bool,
    },
}

/// e_out of one normal impact of a 5 mm glass sphere at `speed` m/s on `target`, the step
/// making `spc` steps per Hertz contact time, the contact starting `phase` of a step in.
/// Also asserts that no step's contact force is attractive.
fn rebound(target: Target, e: f64, speed: f64, spc: f64, phase: f64) -> f64 {
    let r: f64 = 0.005;
    let mats = vec![glass(), steel()];
    let m_i = glass().density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let (m_star, r_star, e_star, rj) = match target {
        Target::Plane | Target::MeshEdge => {
            let w = world(mats.clone(), e, 0.0, ContactLaw::default(), 1.0, DVec3::ZERO);
            (m_i, r, w.pairs.get(0, 1).unwrap().e_star, 0.0)
        }
        Target::Sphere { ratio, unlike } => {
            let rj = r * ratio;
            let mat = if unlike { steel() } else { glass() };
            let w = world(mats.clone(), e, 0.0, ContactLaw::default(), 1.0, DVec3::ZERO);
            let m_j = mat.density * 4.0 / 3.0 * std::f64::consts::PI * rj.powi(3);
            let e_star = w.pairs.get(0, unlike as usize).unwrap().e_star;
            (m_i * m_j / (m_i + m_j), r * rj / (r + rj), e_star, rj)
        }
    };
    let dt = hertz_contact_time(m_star, r_star, e_star, speed) / spc;
    let mut w = world(mats, e, 0.0, ContactLaw::default(), dt, DVec3::ZERO);
    // Start one step plus `phase` of a step of travel away.
    let gap = (1.0 + phase) * speed * dt;
    match target {
        Target::Plane => {
            add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
            w.add_particle(0, r, DVec3::new(0.0, 0.0, r + gap), DVec3::new(0.0, 0.0, -speed), DVec3::ZERO);
        }
        Target::MeshEdge => {
            let v = vec![DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 0.0), DVec3::new(-1.0, 1.0, 0.0)];
            w.surfaces.add("plate", 1, mesh_shape(v, vec![[0, 1, 2], [0, 2, 3]]).unwrap(), Default::default());
            w.add_particle(0, r, DVec3::new(0.1, 0.1, r + gap), DVec3::new(0.0, 0.0, -speed), DVec3::ZERO);
        }
        Target::Sphere { unlike, .. } => {
            // Both move: the approach speed is `speed`, the centre of mass at rest.
            let mj = w.materials[unlike as usize].density * 4.0 / 3.0 * std::f64::consts::PI * rj.powi(3);
            let (vi, vj) = (speed * mj / (m_i + mj), speed * m_i / (m_i + mj));
            w.add_particle(0, r, DVec3::new(-(r + 0.5 * gap), 0.0, 0.0), DVec3::new(vi, 0.0, 0.0), DVec3::ZERO);
            w.add_particle(unlike as u16, rj, DVec3::new(rj + 0.5 * gap, 0.0, 0.0), DVec3::new(-vj, 0.0, 0.0), DVec3::ZERO);
        }
    }
    let n_in = match target {
        Target::Sphere { .. } => DVec3::X,
        _ => -DVec3::Z,
    };
    let mut touched = false;
    for _ in 0..(200.0 * spc) as usize {
        w.step().expect("stable");
        let f = w.particles.force[0].dot(n_in);
        assert!(f <= 1e-12 * m_i * speed / dt, "attractive contact force {f} N (e {e}, {speed} m/s, {spc} steps)");
        let rel = match target {
            Target::Sphere { .. } => w.particles.velocity[1].x - w.particles.velocity[0].x,
            _ => -w.particles.velocity[0].z,
        };
        if w.contact_count() > 0 {
            touched = true;
        } else if touched && rel > 0.0 {
            // Apart, and no longer approaching (a fully damped contact leaves at ~0).
            let gap_now = match target {
                Target::Sphere { .. } => w.particles.position[1].x - w.particles.position[0].x - r - rj,
                _ => w.particles.position[0].z - r,
            };
            if gap_now > 2.0 * speed * dt {
                break;
            }
        }
    }
    assert!(touched, "no contact");
    let rel = match target {
        Target::Sphere { .. } => w.particles.velocity[1].x - w.particles.velocity[0].x,
        _ => w.particles.velocity[0].z,
    };
    rel / speed
}

fn table(target: Target) {
    let mut worst: f64 = 0.0;
    for e in E_IN {
        let mut line = format!("{target:?} e_in {e:.2}:");
        for spc in STEPS_PER_CONTACT {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in SPEEDS {
                for ph in PHASES {
                    let out = rebound(target, e, v, spc, ph);
                    lo = lo.min(out);
                    hi = hi.max(out);
                }
            }
            worst = worst.max((lo - e).abs()).max((hi - e).abs());
            line += &format!("  {spc} steps {lo:.4}..{hi:.4}");
            assert!(hi <= e + 0.01 && lo >= e - 0.01, "{line}");
        }
        println!("{line}");
    }
    println!("{target:?}: worst |e_out - e_in| {worst:.4}");
}

#[test]
fn sphere_on_plane() {
    table(Target::Plane);
}

#[test]
fn sphere_on_mesh_edge() {
    table(Target::MeshEdge);
}

#[test]
fn equal_spheres() {
    table(Target::Sphere { ratio: 1.0, unlike: false });
}

#[test]
fn spheres_one_to_three() {
    table(Target::Sphere { ratio: 3.0, unlike: false });
}

#[test]
fn unlike_spheres() {
    table(Target::Sphere { ratio: 1.0, unlike: true });
}

/// The case: a glass sphere (R 5 mm) dropped at 1 m/s on a steel plane with
/// e = 0 at the default step (`Auto(fraction: 0.2)`, about 25 steps per contact) comes
/// back at no more than 0.01 m/s (the explicit damper returned it at 1.69 m/s).
#[test]
fn a_zero_restitution_drop_stays_down() {
    let r = 0.005;
    let mats = vec![Material::new("glass", 2500.0, 4.8e10, 0.2), Material::new("steel", 7800.0, 2.1e11, 0.29)];
    let dt = 0.2 * mats[0].rayleigh_time_step(r);
    for phase in PHASES {
        let mut w = world(mats.clone(), 0.0, 0.3, ContactLaw::default(), dt, DVec3::ZERO);
        add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
        w.add_particle(0, r, DVec3::new(0.0, 0.0, r + (1.0 + phase) * dt), DVec3::new(0.0, 0.0, -1.0), DVec3::ZERO);
        for _ in 0..20_000 {
            w.step().expect("stable");
        }
        let v = w.particles.velocity[0].z;
        println!("e = 0 drop at 1 m/s, phase {phase}: leaves at {v:.2e} m/s");
        assert!(v <= 0.01, "came back at {v} m/s");
    }
}
