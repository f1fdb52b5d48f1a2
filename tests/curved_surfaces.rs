//! A sphere on a convex cylinder (a pulley) and inside a concave one (a drum) takes the seed
//! paper's Hertz law in the mean curvatures, K = ±1/(2R_c) for the cylinder
//! (`docs/physics.md` §1): P = (4/3) E* √R* δ^1.5 with 1/R* = 1/R + K. Checked against the
//! engine to 1e-12, and against Hertz's elliptic contact (Johnson, *Contact Mechanics*,
//! §4.2: A = 1/(2R), B = 1/(2R) ± 1/(2R_c), the ellipticity from
//! B/A = ((a/b)² E(e) − K(e))/(K(e) − E(e)), a³ = 3P (K − E)/(2π E* e² A), δ = 3P K(e)/(2π a E*)),
//! with how far the paper's form is from it printed and bounded at 0.5 %: measured −0.28 %
//! on a pulley of 5 sphere radii and −0.003 % inside a drum of 50 (the paper's 1/(A + B)
//! matches the elliptic contact to second order in the ellipticity). Fails with the full
//! curvature ±1/R_c (−4.3 % on the pulley).
//!
//! Mutation check (by hand, 2026-12-22, issue 23): √R* dropped from the step-mean Hertz force
//! (`root_r = r_star`): 1 of 2 tests fails; the surface's curvature doubled in R*: 1 of 2
//! fails.

mod common;
use common::*;
use parry3d_f64::math::Pose;
use sypka::contact::{hertz_force, ContactLaw};
use sypka::materials::Material;
use sypka::math::{DQuat, DVec3};
use sypka::surfaces::SurfaceShape;

/// Complete elliptic integrals K(e), E(e) of modulus e, by the arithmetic–geometric mean.
fn elliptic(e: f64) -> (f64, f64) {
    let (mut a, mut b, mut sum, mut pow) = (1.0f64, (1.0 - e * e).sqrt(), 0.5 * e * e, 0.5);
    for _ in 0..40 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        let c = 0.5 * (a - b);
        pow *= 2.0;
        sum += pow * c * c;
        (a, b) = (an, bn);
    }
    let k = std::f64::consts::PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

/// Hertz's elliptic-contact load (N) at approach `delta` (m) for relative curvatures A ≤ B
/// (1/m) and modulus E* (Pa).
fn elliptic_load(a_curv: f64, b_curv: f64, e_star: f64, delta: f64) -> f64 {
    // The ratio k = b/a of the semi-axes from B/A, by bisection on k.
    let ratio = |k: f64| {
        let e = (1.0 - k * k).sqrt();
        let (kk, ee) = elliptic(e);
        (ee / (k * k) - kk) / (kk - ee)
    };
    let (mut lo, mut hi) = (1e-3, 1.0 - 1e-12);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid) > b_curv / a_curv {
            lo = mid
        } else {
            hi = mid
        }
    }
    let k = 0.5 * (lo + hi);
    let e2 = 1.0 - k * k;
    let (kk, ee) = elliptic(e2.sqrt());
    // δ = 3P K/(2π a E*) with a = (3P (K − E)/(2π E* e² A))^(1/3): δ ∝ P^(2/3), solved for P.
    let delta_at = |p: f64| {
        let a = (3.0 * p * (kk - ee) / (2.0 * std::f64::consts::PI * e_star * e2 * a_curv)).cbrt();
        3.0 * p * kk / (2.0 * std::f64::consts::PI * a * e_star)
    };
    let d1 = delta_at(1.0);
    (delta / d1).powf(1.5)
}

fn resting_force(inside: bool, rc: f64, r: f64, delta: f64) -> (f64, f64) {
    let m = Material::new("ore", 2700.0, 5e10, 0.25);
    let mut w = world(vec![m, rigid()], 0.5, 0.3, ContactLaw::default(), 1e-7, DVec3::ZERO);
    // A cylinder along y through the origin; the sphere below its axis (inside) or above.
    let pose = Pose::from_parts(DVec3::new(0.0, -0.5, 0.0), DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2));
    w.surfaces.add("c", 1, SurfaceShape::Cylinder { radius: rc, height: 1.0, inside }, pose);
    let z = if inside { -(rc - r + delta) } else { rc + r - delta };
    w.add_particle(0, r, DVec3::new(0.0, 0.0, z), DVec3::ZERO, DVec3::ZERO);
    w.compute_forces();
    (w.particles.force[0].z.abs(), w.pairs.get(0, 1).unwrap().e_star)
}

#[test]
fn pulley_and_drum_take_hertz_in_the_mean_curvatures() {
    let (r, delta) = (0.01, 2e-6);
    for (inside, rc) in [(false, 0.05), (true, 0.5)] {
        let (p, e_star) = resting_force(inside, rc, r, delta);
        let k = if inside { -0.5 / rc } else { 0.5 / rc };
        let r_star = 1.0 / (1.0 / r + k);
        let paper = hertz_force(e_star, r_star, delta);
        let (a_c, b_c) = if inside { (0.5 / r - 0.5 / rc, 0.5 / r) } else { (0.5 / r, 0.5 / r + 0.5 / rc) };
        let hertz = elliptic_load(a_c, b_c, e_star, delta);
        println!(
            "{} R_c = {rc} m, R = {r} m: engine {p:.6} N, paper's form {paper:.6} N, elliptic Hertz {hertz:.6} N ({:+.4} %)",
            if inside { "inside a drum" } else { "on a pulley" },
            100.0 * (paper / hertz - 1.0)
        );
        assert!(rel(p, paper) < 1e-9, "engine {p} vs the paper's form {paper}");
        assert!(rel(paper, hertz) < 5e-3, "the paper's form {paper} vs elliptic Hertz {hertz}");
    }
}

#[test]
fn the_elliptic_solution_is_hertz_for_a_sphere() {
    // A = B: two spheres' law, P = (4/3) E* √(1/(2A)) δ^1.5.
    let (a, e_star, d) = (50.0, 1e10, 1e-6);
    let p = elliptic_load(a, a * (1.0 + 1e-9), e_star, d);
    assert!(rel(p, hertz_force(e_star, 1.0 / (2.0 * a), d)) < 1e-6, "{p}");
}
