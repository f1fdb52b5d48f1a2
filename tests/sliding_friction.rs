//! Friction is Coulomb's while a contact slides (`docs/physics.md` §3): in an impact that
//! slides throughout, the friction impulse is μ times the normal impulse, for every
//! restitution and tangential law — a sphere on a plane and two spheres of radii 1:2,
//! without and with spin (adding to the contact point's slide, so that it keeps sliding), e = 0.1, 0.5
//! and 0.9, incidence 20–85° from the normal where rigid-body theory says the contact
//! slides throughout (tan θ ≥ 3.5 μ (1 + e) for a sphere without spin on a plane, with a
//! fifth to spare for the spring's start), at 20 steps per contact.
//!
//! The impulses are summed along the contact's normal at each step (it turns as two spheres
//! slide past each other), wherever in a step the contact starts. Tolerance 1 %: in gross
//! sliding the ratio is 1 exactly; measured 1.0000 in every case. Fails on the slip rule that
//! keeps the dashpot's part in the spring (ξ = (F − γ_t v_t)/k_t: 0.94–0.95 at e = 0.5, 35°;
//! 0.76 with the explicit damper before), and on friction that waits for the contact to
//! start at a step's point (0.955 at e = 0.1).
//!
//! Mutation check (by hand, 2026-12-22, issue 23): the Coulomb cap at 0.9 μP: 3 of 3 tests fail
//! (a flipped tangential increment passes: in gross sliding the cap alone sets the force, which
//! is what this file checks).

mod common;
use common::*;
use sypka::contact::{hertz_contact_time, ContactLaw, TangentialModel};
use sypka::materials::Material;
use sypka::math::DVec3;

const MU: f64 = 0.1;

fn ore() -> Material {
    Material::new("ore", 2700.0, 5.0e10, 0.25)
}

/// |J_t| / (μ |J_n|) of particle 0 in one oblique impact at `theta_deg` (3 m/s) on a rigid
/// plane (`partner` None) or on a sphere `partner` times its radius (coming the other
/// way), with spin `spin` × v/R.
fn impulse_ratio(e: f64, theta_deg: f64, partner: Option<f64>, spin: f64, tangential: TangentialModel, phase: f64) -> f64 {
    let (r, v) = (0.005f64, 3.0f64);
    let law = ContactLaw { tangential, ..ContactLaw::default() };
    let mats = vec![ore(), rigid()];
    let th = theta_deg.to_radians();
    let (vt, vn) = (v * th.sin(), v * th.cos());
    let probe = world(mats.clone(), e, MU, law, 1.0, DVec3::ZERO);
    let m0 = 2700.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let (m_star, r_star, e_star) = match partner {
        None => (m0, r, probe.pairs.get(0, 1).unwrap().e_star),
        Some(k) => {
            let m1 = m0 * k.powi(3);
            (m0 * m1 / (m0 + m1), r * k * r / (r + k * r), probe.pairs.get(0, 0).unwrap().e_star)
        }
    };
    let dt = hertz_contact_time(m_star, r_star, e_star, vn) / 20.0;
    let mut w = world(mats, e, MU, law, dt, DVec3::ZERO);
    // Spin about −y: the contact point, ω × (−R ẑ), moves along +x with the slide, so the
    // contact keeps sliding.
    let w0 = DVec3::new(0.0, -spin * v / r, 0.0);
    match partner {
        None => {
            add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
            w.add_particle(0, r, DVec3::new(0.0, 0.0, r + (1.0 + phase) * vn * dt), DVec3::new(vt, 0.0, -vn), w0);
        }
        Some(k) => {
            // Particle 1 below, at rest; particle 0 comes down on it with (vt, −vn).
            w.add_particle(0, r, DVec3::new(0.0, 0.0, r + (1.0 + phase) * vn * dt), DVec3::new(vt, 0.0, -vn), w0);
            w.add_particle(0, k * r, DVec3::new(0.0, 0.0, -k * r), DVec3::ZERO, DVec3::ZERO);
        }
    }
    // The impulses along the contact's normal at each step (it turns as the spheres slide
    // past each other) and across it.
    let (mut j_n, mut j_t, mut touched) = (0.0, 0.0, false);
    for _ in 0..100_000 {
        w.step().expect("stable");
        let n = match partner {
            None => -DVec3::Z,
            Some(_) => (w.particles.position[1] - w.particles.position[0]).normalize(),
        };
        let f = w.particles.force[0];
        j_n += -f.dot(n) * dt;
        j_t += (f - n * f.dot(n)).length() * dt;
        if w.contact_count() > 0 {
            touched = true;
        } else if touched && f == DVec3::ZERO {
            break;
        }
    }
    assert!(touched);
    j_t / (MU * j_n)
}

fn sweep(partner: Option<f64>, spin: f64) {
    for tangential in [TangentialModel::Mindlin, TangentialModel::MindlinRescaled] {
        for e in [0.1, 0.5, 0.9] {
            let limit = (1.2 * 3.5 * MU * (1.0 + e)).atan().to_degrees();
            let mut line = format!("{tangential:?} e {e}, {partner:?}, spin {spin}:");
            for theta in [20.0f64, 35.0, 50.0, 65.0, 85.0].into_iter().filter(|&t| t >= limit) {
                // Wherever in a step the contact starts.
                for phase in [0.2, 0.45, 0.7, 0.95] {
                    let ratio = impulse_ratio(e, theta, partner, spin, tangential, phase);
                    line += &format!(" {theta}° {ratio:.4}");
                    assert!((ratio - 1.0).abs() < 0.01, "{line}");
                }
            }
            println!("{line}");
        }
    }
}

#[test]
fn sphere_on_a_plane_slides_with_the_full_coulomb_impulse() {
    sweep(None, 0.0);
}

#[test]
fn a_spinning_sphere_on_a_plane_slides_with_the_full_coulomb_impulse() {
    sweep(None, 0.5);
}

#[test]
fn spheres_of_radii_one_to_two_slide_with_the_full_coulomb_impulse() {
    sweep(Some(2.0), 0.0);
    sweep(Some(2.0), 0.5);
}
