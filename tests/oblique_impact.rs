//! Chung & Ooi (2011) test 4: oblique impacts of an Al₂O₃ sphere (R 2.5 mm, 3.9 m/s,
//! μ 0.092, e 0.98) on a rigid plane at incidence angles 5–85° from the normal, at 1000
//! steps per contact and at the default step (22).
//!
//! - Sliding regime, tan θ ≥ 3.5 μ (1+e) (θ ≥ 32.5°): rigid-body theory is exact,
//!   e_t = 1 − μ(1+e)/tan θ and ‖ω‖ = 2.5 μ (1+e) v_n / R, within 1 % (`docs/physics.md` §8).
//!   Measured: e_t to 1e-5, ω 0.03–0.16 % low (the branch vector is R − δ/2, not R).
//! - Micro-slip (10–30°; 15–30° at the default step): Mindlin's tangential compliance reverses the contact point's
//!   tangential velocity, so the contact-point rebound angle is negative (Chung & Ooi
//!   fig. 7); a history-free (rigid, no-spring) model cannot produce this.
//!
//! Mutation check (by hand, 2026-12-22, issue 23): the tangential spring's increment with its
//! sign flipped (`- v_t k_t Δt`): 2 of 2 tests fail.

mod common;
use common::*;
use sypka::contact::{hertz_contact_time, ContactLaw};
use sypka::materials::Material;
use sypka::math::DVec3;

struct Rebound {
    e_t: f64,
    omega: f64,
    contact_point_angle_deg: f64,
}

/// One impact at `theta_deg` from the normal, at 1000 steps per contact (`fine`) or the
/// default step (0.2 of the Rayleigh step, 22 steps per contact).
fn oblique(theta_deg: f64, fine: bool) -> Rebound {
    let (r, v, mu, e) = (0.0025f64, 3.9f64, 0.092, 0.98);
    let m = Material::new("alumina", 4000.0, 3.8e11, 0.23);
    let probe = world(vec![m.clone(), rigid()], e, mu, ContactLaw::default(), 1.0, DVec3::ZERO);
    let mass = 4000.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let th = theta_deg.to_radians();
    let (vt, vn) = (v * th.sin(), v * th.cos());
    let tc = hertz_contact_time(mass, r, probe.pairs.get(0, 1).unwrap().e_star, vn);
    let dt = if fine { tc / 1000.0 } else { 0.2 * m.rayleigh_time_step(r) };
    let mut w = world(vec![m, rigid()], e, mu, ContactLaw::default(), dt, DVec3::ZERO);
    add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
    w.add_particle(0, r, DVec3::new(0.0, 0.0, r + 1e-9), DVec3::new(vt, 0.0, -vn), DVec3::ZERO);
    let k = impact(&mut w, 1_000_000);
    // Contact-point velocity: v + ω × (−R ẑ); its x part is v_x − R ω_y.
    let vc = k.v_out.x - r * k.w_out.y;
    Rebound { e_t: k.v_out.x / vt, omega: k.w_out.length(), contact_point_angle_deg: (vc / k.v_out.z).atan().to_degrees() }
}

#[test]
fn sliding_regime_matches_rigid_body_theory() {
    let (mu, e, r, v) = (0.092f64, 0.98f64, 0.0025f64, 3.9f64);
    for (theta, fine) in [35.0f64, 40.0, 45.0, 55.0, 65.0, 75.0, 85.0].into_iter().flat_map(|t| [(t, true), (t, false)]) {
        let b = oblique(theta, fine);
        let th = theta.to_radians();
        let e_t = 1.0 - mu * (1.0 + e) / th.tan();
        let omega = 2.5 * mu * (1.0 + e) * v * th.cos() / r;
        println!("θ {theta:>4}° (fine {fine}): e_t {:.5} (rigid {:.5}), ω {:.3} (rigid {:.3}) rad/s", b.e_t, e_t, b.omega, omega);
        let tol = 0.01;
        assert!(rel(b.e_t, e_t) < tol, "θ {theta}: e_t {} vs {}", b.e_t, e_t);
        assert!(rel(b.omega, omega) < tol, "θ {theta}: ω {} vs {}", b.omega, omega);
    }
}

#[test]
fn micro_slip_reverses_the_contact_point() {
    for (theta, fine) in [5.0, 10.0, 15.0, 20.0, 25.0, 30.0].into_iter().flat_map(|t| [(t, true), (t, false)]) {
        let b = oblique(theta, fine);
        println!("θ {theta:>4}° (fine {fine}): contact-point rebound angle {:.3}°, e_t {:.4}", b.contact_point_angle_deg, b.e_t);
        // The reversal begins near 10° (−0.22° there at 1000 steps per contact, +0.04° at
        // the default step).
        if (if fine { 10.0 } else { 15.0 }..=30.0).contains(&theta) {
            assert!(b.contact_point_angle_deg < 0.0, "θ {theta}: rebound angle {}", b.contact_point_angle_deg);
        }
    }
}
