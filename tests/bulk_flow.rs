//! Bulk-flow features: factories, moving surfaces, sinks, bookkeeping.
//!
//! - A sphere on an incline made of a triangle mesh rolls with a = (5/7) g sin θ when
//!   tan θ < 3.5 μ and slides with a = g (sin θ − μ cos θ) otherwise (0.5 %, rigid-body
//!   theory; the contact's compliance adds < 0.1 %).
//! - A factory meets its mass rate within 2 % over a 0.5 s window.
//! - Mass bookkeeping closes to the particle: inserted = present + removed.
//! - Surface velocity: a sphere set on a belt ends rolling at (2/7) V (angular momentum
//!   about the contact point, 0.5 %); on a plane rotating about its normal, the first slip
//!   force points along ω × r; a translating pusher throws a free sphere at (1 + e) V (1 %);
//!   a gate that exists until t_g lets the sphere fall after t_g.
//!
//! Mutation check (by hand, 2026-12-22, issue 23): the belt's surface speed halved: the belt
//! test fails (a flipped tangential increment passes this file).

mod common;
use common::*;
use parry3d_f64::math::Pose;
use sypka::contact::ContactLaw;
use sypka::insertion::{Basis, Factory, FactoryState, RadiusDistribution, Rate, Region};
use sypka::materials::Material;
use sypka::math::{DQuat, DVec3};
use sypka::surfaces::{mesh_shape, Active, Motion, SurfaceShape};
use sypka::world::Sink;

fn glass() -> Material {
    Material::new("glass", 2500.0, 4.8e10, 0.2)
}

/// A 1 m × 1 m mesh square (4 × 4 quads) tilted by `deg` about y, through the origin.
fn incline_mesh(deg: f64) -> (SurfaceShape, Pose) {
    let mut v = Vec::new();
    for j in 0..=4 {
        for i in 0..=4 {
            v.push(DVec3::new(-0.5 + 0.25 * i as f64, -0.5 + 0.25 * j as f64, 0.0));
        }
    }
    let mut t = Vec::new();
    for j in 0..4u32 {
        for i in 0..4u32 {
            let (a, b, c, d) = (j * 5 + i, j * 5 + i + 1, (j + 1) * 5 + i + 1, (j + 1) * 5 + i);
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    (mesh_shape(v, t).unwrap(), Pose::from_parts(DVec3::ZERO, DQuat::from_rotation_y(-deg.to_radians())))
}

fn incline_acceleration(deg: f64, mu: f64) -> f64 {
    let g = 9.81;
    let mut w = world(vec![glass(), glass()], 0.5, mu, ContactLaw::default(), 2e-6, DVec3::new(0.0, 0.0, -g));
    let (shape, pose) = incline_mesh(deg);
    w.surfaces.add("incline", 1, shape, pose);
    let th = deg.to_radians();
    let n = pose.rotation * DVec3::Z;
    let r = 0.005;
    let d0 = resting_overlap(&w, r, 2500.0, g * th.cos());
    w.add_particle(0, r, n * (r - d0) + pose.rotation * DVec3::new(0.3, 0.013, 0.0), DVec3::ZERO, DVec3::ZERO);
    mean_acceleration(&mut w, pose.rotation * -DVec3::X, 2_000, 50_000)
}

#[test]
fn incline_mesh_rolls_or_slides() {
    let g = 9.81f64;
    // tan 20° = 0.364 < 3.5 × 0.3: rolls.
    let a = incline_acceleration(20.0, 0.3);
    let roll = 5.0 / 7.0 * g * 20f64.to_radians().sin();
    println!("20°, μ 0.3: a = {a:.5}, rolling {roll:.5}");
    assert!(rel(a, roll) < 0.005);
    // tan 40° = 0.839 > 3.5 × 0.1: slides.
    let a = incline_acceleration(40.0, 0.1);
    let th = 40f64.to_radians();
    let slide = g * (th.sin() - 0.1 * th.cos());
    println!("40°, μ 0.1: a = {a:.5}, sliding {slide:.5}");
    assert!(rel(a, slide) < 0.005);
}

fn factory(rate: Rate, region: Region) -> Factory {
    Factory {
        name: "f".into(),
        material: 0,
        density: 2500.0,
        region,
        rate,
        radius: RadiusDistribution::Uniform(0.004, 0.008),
        basis: Basis::Mass,
        velocity: DVec3::new(0.0, 0.0, -1.0),
        velocity_spread: 0.1,
        angular_velocity: DVec3::ZERO,
        start: 0.1,
        stop: f64::INFINITY,
        total_mass: f64::INFINITY,
        shapes: Vec::new(),
        state: FactoryState::new(3),
    }
}

#[test]
fn factory_keeps_its_mass_rate_and_bookkeeping_closes() {
    let mut w = world(vec![glass()], 0.5, 0.5, ContactLaw::default(), 2e-5, DVec3::new(0.0, 0.0, -9.81));
    add_plane(&mut w, 0, DVec3::ZERO, DVec3::Z);
    w.factories.push(factory(Rate::Mass(2.0), Region::Box { center: DVec3::new(0.0, 0.0, 0.5), half_extents: DVec3::new(0.1, 0.1, 0.05) }));
    w.sinks.push(Sink {
        name: "pit".into(),
        kind: sypka::world::SinkKind::Product,
        min: DVec3::new(-1.0, -1.0, -0.1),
        max: DVec3::new(1.0, 1.0, 0.25),
        removed: 0,
        removed_mass: 0.0,
    });
    w.domain = Some((DVec3::splat(-2.0), DVec3::splat(2.0)));
    w.add_particle(0, 0.005, DVec3::new(0.5, 0.5, 1.0), DVec3::ZERO, DVec3::ZERO);
    let mut m_at = Vec::new();
    while w.time < 1.2 {
        w.step().unwrap();
        if (w.time - 0.6).abs() < 1e-5 || (w.time - 1.1).abs() < 1e-5 {
            m_at.push(w.factories[0].state.inserted_mass);
        }
    }
    let rate = (m_at[1] - m_at[0]) / 0.5;
    let b = w.mass_balance();
    println!(
        "rate {rate:.4} kg/s (2.0); inserted {} = present {} + removed {}; sink took {}",
        b.inserted_count, b.present_count, b.removed_count, w.sinks[0].removed
    );
    assert!(rel(rate, 2.0) < 0.02, "{rate}");
    assert!(w.sinks[0].removed > 100, "particles must reach the sink");
    assert_eq!(b.inserted_count, b.present_count + b.removed_count);
    assert!(rel(b.inserted, b.present + b.removed) < 1e-12);
    assert_eq!(w.factories[0].state.crowded_steps, 0);
}

#[test]
fn a_crowded_inlet_says_so() {
    let mut w = world(vec![glass()], 0.5, 0.5, ContactLaw::default(), 1e-5, DVec3::ZERO);
    w.factories.push(factory(Rate::Mass(500.0), Region::Box { center: DVec3::ZERO, half_extents: DVec3::splat(0.02) }));
    while w.time < 0.15 {
        w.step().unwrap();
    }
    assert!(w.factories[0].state.crowded_steps > 0 && w.factories[0].state.max_backlog > 0.0);
    assert!(w.log.iter().any(|l| l.contains("too crowded")), "{:?}", w.log);
}

#[test]
fn belt_sets_a_sphere_rolling_at_two_sevenths_of_its_speed() {
    let mut w = world(vec![glass(), glass()], 0.5, 0.4, ContactLaw::default(), 1e-6, DVec3::new(0.0, 0.0, -9.81));
    let pose = Pose::from_parts(DVec3::ZERO, DQuat::IDENTITY);
    w.surfaces.add_moving("belt", 1, SurfaceShape::Plane, pose, Motion::Belt { velocity: DVec3::new(1.0, 0.0, 0.0) }, Active::default());
    let r = 0.005;
    let d0 = resting_overlap(&w, r, 2500.0, 9.81);
    w.add_particle(0, r, DVec3::new(0.0, 0.0, r - d0), DVec3::ZERO, DVec3::ZERO);
    for _ in 0..150_000 {
        w.step().unwrap();
    }
    let v = w.particles.velocity[0].x;
    println!("on a 1 m/s belt: v = {v:.5} (2/7 = {:.5})", 2.0 / 7.0);
    assert!(rel(v, 2.0 / 7.0) < 0.005);
}

#[test]
fn rotating_surface_drags_along_omega_cross_r() {
    let mut w = world(vec![glass(), glass()], 0.5, 0.4, ContactLaw::default(), 1e-6, DVec3::new(0.0, 0.0, -9.81));
    let motion = Motion::Rotating { axis_point: DVec3::ZERO, axis: DVec3::Z, angular_velocity: 2.0 };
    w.surfaces.add_moving("turntable", 1, SurfaceShape::Plane, Pose::IDENTITY, motion, Active::default());
    let r = 0.005;
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let d0 = resting_overlap(&w, r, 2500.0, 9.81);
    w.add_particle(0, r, DVec3::new(0.3, 0.0, r - d0), DVec3::ZERO, DVec3::ZERO);
    for _ in 0..1000 {
        w.step().unwrap();
    }
    let a = w.particles.force[0] / mass;
    println!("turntable: a = {a:?} (μ g = {:.4} along +y)", 0.4 * 9.81);
    assert!(rel(a.y, 0.4 * 9.81) < 0.005 && a.x.abs() < 1e-3 * a.y);
}

#[test]
fn translating_pusher_throws_at_one_plus_e_times_its_speed() {
    let mut w = world(vec![glass(), glass()], 0.5, 0.0, ContactLaw::default(), 2e-7, DVec3::ZERO);
    let motion = Motion::Translating { velocity: DVec3::new(0.5, 0.0, 0.0) };
    let pose = Pose::from_parts(DVec3::new(-0.1, 0.0, 0.0), DQuat::IDENTITY);
    w.surfaces.add_moving("pusher", 1, SurfaceShape::Box { half_extents: DVec3::splat(0.05) }, pose, motion, Active::default());
    w.add_particle(0, 0.005, DVec3::new(-0.044, 0.0, 0.0), DVec3::ZERO, DVec3::ZERO);
    for _ in 0..100_000 {
        w.step().unwrap();
    }
    let v = w.particles.velocity[0].x;
    println!("pusher at 0.5 m/s, e 0.5: v = {v:.5} (0.75)");
    assert!(rel(v, 0.75) < 0.01);
}

#[test]
fn a_gate_that_opens_lets_particles_fall() {
    let mut w = world(vec![glass(), glass()], 0.5, 0.4, ContactLaw::default(), 1e-5, DVec3::new(0.0, 0.0, -9.81));
    let gate = Active { from: 0.0, until: 0.05 };
    w.surfaces.add_moving("gate", 1, SurfaceShape::Plane, Pose::IDENTITY, Motion::Fixed, gate);
    w.add_particle(0, 0.005, DVec3::new(0.0, 0.0, 0.005), DVec3::ZERO, DVec3::ZERO);
    while w.time < 0.045 {
        w.step().unwrap();
    }
    assert!((w.particles.position[0].z - 0.005).abs() < 1e-4, "held by the gate");
    while w.time < 0.25 {
        w.step().unwrap();
    }
    let fallen = 0.005 - w.particles.position[0].z;
    let expected = 0.5 * 9.81 * (0.25f64 - 0.05).powi(2);
    assert!(rel(fallen, expected) < 0.01, "{fallen} vs {expected}");
}

/// The load map: a sphere sliding across a mesh leaves shear work only on the triangles it
/// crossed, and the per-triangle sums add up to the surface's total (1e-12).
#[test]
fn load_map_accumulates_per_triangle() {
    let mut w = world(vec![glass(), glass()], 0.5, 0.3, ContactLaw::default(), 2e-6, DVec3::new(0.0, 0.0, -9.81));
    let (shape, _) = incline_mesh(0.0);
    w.surfaces.add("liner", 1, shape, Pose::IDENTITY);
    let r = 0.005;
    w.add_particle(0, r, DVec3::new(-0.4, -0.3, r), DVec3::new(2.0, 0.0, 0.0), DVec3::ZERO);
    for _ in 0..100_000 {
        w.step().unwrap();
    }
    let wear = &w.surface_wear[0];
    let total: f64 = wear.iter().map(|x| x.shear_work).sum();
    let load = w.surface_loads[0].shear_work;
    let touched = wear.iter().filter(|x| x.shear_work > 0.0).count();
    println!("shear work {load:.4e} J over {touched} of {} triangles", wear.len());
    assert!(load > 0.0 && rel(total, load) < 1e-12);
    // It slides ~0.33 m (μ g decelerates it to rolling) along y = −0.3 in the bottom row of quads.
    assert!((2..=8).contains(&touched), "{touched}");
}

/// Particles a factory inserts are taken into the Verlet list, and those that leave the
/// domain dropped from it, without a rebuild, and the run ends in the bits of one whose
/// list is rebuilt at every step: 0.25 s of an inlet pouring 3,000 soft particles/s (E 1e7
/// Pa) onto a plate, into the pile it makes, which sheds particles over the domain's edge.
/// The list must hold every pair that can touch before the next rebuild (a pair left out
/// changes the forces), and it must spare most rebuilds.
#[test]
fn insertions_join_the_list_with_the_bits_of_a_rebuild() {
    let run = |rebuild_every_step: bool| {
        let soft = Material::new("soft", 2500.0, 1e7, 0.3);
        let mut w = world(vec![soft], 0.5, 0.5, ContactLaw::default(), 2e-5, DVec3::new(0.0, 0.0, -9.81));
        add_plane(&mut w, 0, DVec3::ZERO, DVec3::Z);
        let mut f =
            factory(Rate::Count(3000.0), Region::Box { center: DVec3::new(0.0, 0.0, 0.04), half_extents: DVec3::new(0.03, 0.03, 0.03) });
        f.start = 0.0;
        w.factories.push(f);
        // Particles that roll off the pile's 16 cm square leave the domain.
        w.domain = Some((DVec3::new(-0.08, -0.08, -0.01), DVec3::new(0.08, 0.08, 0.2)));
        // A skin of 1.5 radii: the list lasts ~100 steps, a step with insertions comes every ~40.
        w.neighbours.skin = 0.006;
        let mut changes = 0;
        while w.time < 0.25 {
            let (inserted, removed) = (w.mass_balance().inserted_count, w.mass_balance().removed_count);
            if rebuild_every_step {
                w.neighbours.invalidate();
            }
            w.step().unwrap();
            let b = w.mass_balance();
            changes += (b.inserted_count > inserted) as u64 + (b.removed_count > removed) as u64;
        }
        let p = &w.particles;
        let bits: Vec<u64> = (0..p.len())
            .flat_map(|i| [p.position[i], p.velocity[i], p.angular_velocity[i]])
            .flat_map(|v| v.to_array())
            .map(f64::to_bits)
            .collect();
        (bits, w.neighbours.builds, w.neighbours.updates, changes, w.contact_count(), w.mass_balance().removed_count)
    };
    let (rebuilt, builds_every_step, ..) = run(true);
    let (kept, builds, updates, changes, contacts, removed) = run(false);
    println!("{} particles ({removed} removed), {contacts} contacts, {builds} builds and {updates} updates for {changes} insertions or removals ({builds_every_step} builds when rebuilt every step)", kept.len() / 9);
    assert!(kept.len() / 9 > 250 && contacts > 80 && removed > 50, "the pile must form and shed particles");
    assert!(
        builds * 3 < changes && updates * 10 > changes * 9,
        "{builds} builds and {updates} updates for {changes} insertions or removals"
    );
    assert_eq!(kept, rebuilt);
}
