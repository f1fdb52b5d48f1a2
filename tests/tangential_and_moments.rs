//! Tangential stick → slip, the twisting cap and the patch shift's dissipation.
//!
//! - Stick → slip (Mindlin spring, `docs/physics.md` §3): a contact held at fixed overlap and
//!   sheared at constant speed u gives F_t = k_t u t (k_t = 8 G* a) until F_t = μ P, then
//!   exactly μ P. Tolerance 1e-9 relative (closed form, no integration error).
//! - Twisting (§4): the spin moment saturates at (3π/16) μ P a (`Spin`) and (2/3) μ P a
//!   (`Marshall`), to 1e-12.
//! - Patch shift dissipates: a sphere rolling down an incline accelerates at (5/7) g sin θ
//!   without the shift (0.5 %) and strictly slower with it; a spinning sphere set on a
//!   plane never gains energy with the shift on, and ends with less energy than without.
//!
//! Mutation check (by hand, 2026-12-22, issue 23): the tangential spring's increment with its
//! sign flipped: 4 of 7 tests fail.

mod common;
use common::*;
use sypka::contact::{Body, ContactGeometry, ContactHistory, ContactLaw, PairProperties, TwistingModel, Velocities};
use sypka::materials::Material;
use sypka::math::DVec3;

fn particle(m: &Material, r: f64, v: DVec3, w: DVec3) -> Body {
    Body::sphere(m, r, v, w)
}

fn wall() -> Body {
    Body {
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::ZERO,
        radius: 0.0,
        curvature: 0.0,
        mass: f64::INFINITY,
        inertia: f64::INFINITY,
        patch_shift: 0.0,
    }
}

#[test]
fn stick_then_slip_at_mu_p() {
    let m = Material::new("glass", 2500.0, 4.8e10, 0.2);
    let law = ContactLaw { damping: sypka::contact::DampingModel::None, ..ContactLaw::default() };
    let pair = PairProperties::new(&m, &rigid(), 1.0, 0.3, 0.0, law);
    let (r, delta, u, dt) = (0.005, 1e-6, 1e-3, 1e-7);
    // The wall moves at +u under a particle at rest: v_rel = +u x̂.
    let mut wl = wall();
    wl.velocity = DVec3::new(u, 0.0, 0.0);
    let b = particle(&m, r, DVec3::ZERO, DVec3::ZERO);
    let g = ContactGeometry::new(-DVec3::Z, delta, &b, &wl);
    let k_t = 8.0 * pair.g_star * g.a;
    let mut h = ContactHistory::default();
    let p = sypka::contact::hertz_force(pair.e_star, r, delta);
    let mut slipped = false;
    for step in 1..=20_000 {
        let f = law.evaluate(&g, &pair, &mut h, dt, Velocities::AtState);
        assert!(rel(f.normal, p) < 1e-12);
        let stick = k_t * u * dt * step as f64;
        if stick < 0.3 * p {
            assert!(rel(f.force.x, stick) < 1e-9, "step {step}: {} vs {}", f.force.x, stick);
        } else {
            slipped = true;
            assert!(rel(f.force.x, 0.3 * p) < 1e-9, "slip {} vs {}", f.force.x, 0.3 * p);
        }
    }
    assert!(slipped);
}

#[test]
fn twisting_moment_caps() {
    let m = Material::new("glass", 2500.0, 4.8e10, 0.2);
    for (model, c) in [(TwistingModel::Spin, 3.0 * std::f64::consts::PI / 16.0), (TwistingModel::Marshall, 2.0 / 3.0)] {
        let law = ContactLaw { twisting: model, ..ContactLaw::default() };
        let pair = PairProperties::new(&m, &rigid(), 1.0, 0.4, 0.0, law);
        let (b, w) = (particle(&m, 0.005, DVec3::ZERO, DVec3::new(0.0, 0.0, 50.0)), wall());
        let g = ContactGeometry::new(-DVec3::Z, 1e-6, &b, &w);
        let mut h = ContactHistory::default();
        let mut t = 0.0;
        for _ in 0..100_000 {
            t = law.evaluate(&g, &pair, &mut h, 1e-7, Velocities::AtState).torque_i.z;
        }
        let p = sypka::contact::hertz_force(pair.e_star, 0.005, 1e-6);
        let cap = c * 0.4 * p * g.a;
        assert!(rel(-t, cap) < 1e-12, "{model:?}: {t} vs {cap}");
    }
}

/// Rolls a sphere down a plane inclined by `deg`; returns its acceleration along the slope.
fn incline_acceleration(deg: f64, patch_shift: bool) -> f64 {
    let m = Material::new("steel", 7800.0, 2.1e11, 0.29);
    let law = ContactLaw { patch_shift, ..ContactLaw::default() };
    let (r, g) = (0.01, 9.81);
    let th = deg.to_radians();
    let n = DVec3::new(-th.sin(), 0.0, th.cos());
    let mut w = world(vec![m.clone(), m], 0.5, 0.5, law, 2e-7, DVec3::new(0.0, 0.0, -g));
    add_plane(&mut w, 1, DVec3::ZERO, n);
    // Start at the static overlap so there is no bounce.
    let d0 = resting_overlap(&w, r, 7800.0, g * th.cos());
    w.add_particle(0, r, n * (r - d0), DVec3::ZERO, DVec3::ZERO);
    mean_acceleration(&mut w, DVec3::new(th.cos(), 0.0, th.sin()), 2_000, 20_000)
}

#[test]
fn incline_roll_and_patch_shift_dissipates() {
    let deg = 20.0f64;
    let expected = -5.0 / 7.0 * 9.81 * deg.to_radians().sin();
    let off = incline_acceleration(deg, false);
    let on = incline_acceleration(deg, true);
    println!("incline {deg}°: a = {off:.6} (shift off), {on:.6} (shift on), rolling theory {expected:.6} m/s²");
    assert!(rel(off, expected) < 0.005, "{off} vs {expected}");
    assert!(rel(on, expected) < 0.005);
    // Downhill is −slope here: a slower roll has a smaller magnitude.
    assert!(on.abs() < off.abs(), "patch shift must slow the roll: {on} vs {off}");
}

/// A sphere spinning with ω₀ about y, set on a plane: friction brings it to rolling.
/// Returns the final velocity and the total energy (kinetic + rotational + potential)
/// sampled every 1000 steps.
fn spin_down(patch_shift: bool) -> (f64, Vec<f64>) {
    let m = Material::new("glass", 2500.0, 4.8e10, 0.2);
    let law = ContactLaw { patch_shift, ..ContactLaw::default() };
    let r = 0.005;
    let mut w = world(vec![m.clone(), m], 0.5, 0.3, law, 1e-6, DVec3::new(0.0, 0.0, -9.81));
    add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let d0 = resting_overlap(&w, r, 2500.0, 9.81);
    w.add_particle(0, r, DVec3::new(0.0, 0.0, r - d0), DVec3::ZERO, DVec3::new(0.0, 100.0, 0.0));
    let energy =
        |w: &sypka::world::World| w.particles.kinetic_energy() + w.particles.rotational_energy() + mass * 9.81 * w.particles.position[0].z;
    let mut samples = Vec::new();
    for k in 0..70_000 {
        w.step().unwrap();
        if k % 1000 == 999 {
            samples.push(energy(&w));
        }
    }
    (w.particles.velocity[0].x, samples)
}

/// The slip phase lasts (2/7) R ω₀ / (μ g) = 48.6 ms; the shift's moment opposes the
/// relative rolling rate, so with it on the sphere holds less energy at every sample
/// (applied along F_t instead, it would hold more: the sign error `docs/physics.md` §4 warns of).
#[test]
fn spin_down_dissipates_with_patch_shift() {
    let (v_off, e_off) = spin_down(false);
    let (v_on, e_on) = spin_down(true);
    let rolling = 2.0 / 7.0 * 0.005 * 100.0;
    let lost = e_off.last().unwrap() - e_on.last().unwrap();
    println!("spin-down: v = {v_off:.6} (off), {v_on:.6} (on), rigid theory {rolling:.6} m/s; extra loss from the shift {lost:.3e} J of {:.3e} J", e_off[0]);
    assert!(rel(v_off, rolling) < 0.005, "{v_off} vs {rolling}");
    assert!(rel(v_on, rolling) < 0.005, "{v_on} vs {rolling}");
    for (k, (a, b)) in e_on.iter().zip(&e_off).enumerate().take(45) {
        assert!(a < b, "sample {k}: energy with the shift {a} ≥ without {b}");
    }
}

/// Rolling resistance (`docs/physics.md` §4): a sphere rolling on a flat plane with a resisting
/// moment μ_r R P decelerates at a = (5/7) μ_r g (rigid-body rolling with I = (2/5) m R²),
/// for both `Cdt` and `Epsd` (whose spring saturates at the same moment while rolling).
/// Tolerance 1 %: the branch vector R − δ/2 and the static overlap shift it by < 0.1 %.
#[test]
fn rolling_resistance_decelerates_at_five_sevenths_mu_r_g() {
    use sypka::contact::RollingModel;
    for model in [RollingModel::Cdt, RollingModel::Epsd] {
        let m = Material::new("glass", 2500.0, 4.8e10, 0.2);
        let law = ContactLaw { rolling: model, patch_shift: false, ..ContactLaw::default() };
        let (r, mu_r, g) = (0.005, 0.02, 9.81);
        let mut pairs = sypka::contact::PairTable::new(2);
        pairs.set(0, 1, PairProperties::new(&m, &m, 0.5, 0.5, mu_r, law));
        let mut w = sypka::world::World::new(vec![m.clone(), m], pairs, 1e-6, DVec3::new(0.0, 0.0, -g));
        add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
        let d0 = resting_overlap(&w, r, 2500.0, g);
        let v0 = 0.5;
        w.add_particle(0, r, DVec3::new(0.0, 0.0, r - d0), DVec3::new(v0, 0.0, 0.0), DVec3::new(0.0, v0 / (r - d0), 0.0));
        let a = mean_acceleration(&mut w, DVec3::X, 5_000, 20_000);
        let expected = -5.0 / 7.0 * mu_r * g;
        println!("{model:?}: a = {a:.6} m/s², theory {expected:.6}");
        assert!(rel(a, expected) < 0.01, "{model:?}: {a} vs {expected}");
    }
}

/// Between two particles of different materials the patch-shift moments are one couple:
/// they cancel (angular momentum kept) and their power on the pair is never positive.
#[test]
fn patch_shift_between_unlike_particles_conserves_and_dissipates() {
    let soft = Material::new("soft", 2500.0, 1e7, 0.45);
    let hard = Material::new("hard", 2500.0, 1e9, 0.1);
    for (wi, wj) in [(1.0, 2.0), (2.0, 1.0), (-1.0, 3.0)] {
        let run = |patch_shift: bool| {
            let law = ContactLaw { patch_shift, twisting: TwistingModel::None, ..ContactLaw::default() };
            let pair = PairProperties::new(&soft, &hard, 0.5, 0.5, 0.0, law);
            let i = particle(&soft, 0.005, DVec3::ZERO, DVec3::new(0.0, wi, 0.0));
            let j = particle(&hard, 0.005, DVec3::new(0.01, 0.0, 0.0), DVec3::new(0.0, wj, 0.0));
            let g = ContactGeometry::new(-DVec3::Z, 1e-5, &i, &j);
            law.evaluate(&g, &pair, &mut ContactHistory::default(), 1e-6, Velocities::AtState)
        };
        let (on, off) = (run(true), run(false));
        let (di, dj) = (on.torque_i - off.torque_i, on.torque_j - off.torque_j);
        assert!(di.length() > 0.0);
        assert!((di + dj).length() <= 1e-15 * di.length(), "{di:?} {dj:?}");
        let power = di.y * wi + dj.y * wj;
        assert!(power <= 0.0, "ω {wi}, {wj}: power {power}");
    }
}

/// The work a tangential spring takes in a load cycle: displaced by x₀ at a low overlap,
/// loaded to 4× the overlap standing still, returned by x₀ and unloaded. The net work done
/// on it must not be negative (it would be energy made from nothing). The total-
/// displacement spring (`Mindlin`, LIGGGHTS') gives back ½(k_high − k_low) x₀² more than it
/// took: measured and stated, not asserted away. The force-incremental spring
/// (`Incremental`, Thornton et al. 2013) takes net work ≥ 0.
#[test]
fn a_load_cycle_gives_out_no_more_work_than_it_took_with_the_incremental_spring() {
    let m = Material::new("glass", 2500.0, 4.8e10, 0.2);
    let cycle = |tangential: sypka::contact::TangentialModel| {
        let law = ContactLaw {
            tangential,
            damping: sypka::contact::DampingModel::None,
            twisting: TwistingModel::None,
            patch_shift: false,
            ..ContactLaw::default()
        };
        let pair = PairProperties::new(&m, &rigid(), 1.0, 10.0, 0.0, law);
        let (r, dt, u, steps) = (0.005, 1e-7, 1e-3, 2_000);
        let mut h = ContactHistory::default();
        let mut work = 0.0;
        let at = |delta: f64, v: f64, h: &mut ContactHistory, work: &mut f64| {
            let mut wl = wall();
            wl.velocity = DVec3::new(v, 0.0, 0.0);
            let g = ContactGeometry::new(-DVec3::Z, delta, &particle(&m, r, DVec3::ZERO, DVec3::ZERO), &wl);
            let f = law.evaluate(&g, &pair, h, dt, Velocities::AtState);
            // The work the moving wall does on the contact: minus the force on the wall, F_i.
            *work += f.force.x * v * dt;
        };
        let (lo, hi) = (1e-6, 4e-6);
        for _ in 0..steps {
            at(lo, u, &mut h, &mut work);
        }
        for k in 0..=100 {
            at(lo + (hi - lo) * k as f64 / 100.0, 0.0, &mut h, &mut work);
        }
        for _ in 0..steps {
            at(hi, -u, &mut h, &mut work);
        }
        for k in 0..=100 {
            at(hi - (hi - lo) * k as f64 / 100.0, 0.0, &mut h, &mut work);
        }
        // The energy left in the spring at the end (½ F²/k_t at the low overlap).
        let k_t = 8.0 * pair.g_star * (r * lo).sqrt();
        let f_end = match tangential {
            sypka::contact::TangentialModel::Incremental => h.spring[0],
            _ => k_t * h.spring[0],
        };
        (work, 0.5 * f_end * f_end / k_t)
    };
    let (w_total, left_total) = cycle(sypka::contact::TangentialModel::Mindlin);
    let (w_inc, left_inc) = cycle(sypka::contact::TangentialModel::Incremental);
    println!("load cycle: net work on the spring: Mindlin {w_total:.4e} J (stored at the end {left_total:.3e} J), Incremental {w_inc:.4e} J (stored {left_inc:.3e} J)");
    assert!(w_total < 0.0, "the total-displacement spring should show its flaw: {w_total}");
    assert!(w_inc - left_inc >= -1e-12 * w_inc.abs().max(1e-20), "the incremental spring made energy: {w_inc} J with {left_inc} J stored");
}
