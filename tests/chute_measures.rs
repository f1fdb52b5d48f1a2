//! What a chute designer reads from a run (issue 24), each against a case whose answer is
//! known exactly.
//!
//! - A flow sensor's motion: particles in free flight with known, different velocities
//!   cross a plane; the sample's mass-weighted mean velocity, mean speed and speed spread
//!   are those of the particles that crossed along the normal within the window (1e-12
//!   relative: the same sums in another order), and those crossing back count in the net
//!   mass only. Fails if the mean is taken per particle instead of per kilogram (3 %
//!   here), or if backward crossings enter the motion.
//! - A surface's force and moment vectors: spheres of different sizes resting apart on a
//!   plate; once at rest the plate carries their weight, Σ F = −Σ m g, and the moment about
//!   a point p is Σ (x_i − p) × m_i g (1e-6 of m g and of m g L: a bed at rest to that).
//!   Fails if the contact couples are left out of the moment (the sphere's rolling
//!   resistance couple), or the force's sign is the particles'.
//! - A belt's work: a sphere set at rest on a belt moving at V is dragged until it rolls;
//!   the work the belt did is V · m v_final exactly (the belt's speed is constant, so its
//!   work is V · the impulse it gave, whatever was dissipated in the slip): 1e-6 of m V².
//!   Fails if the power is taken at the particle's velocity, not the belt's.
//! - A belt's drive power at steady state: ore fed onto a level belt at ṁ with no speed
//!   along it needs P = ṁ V² (half of it dissipated in the slip) within 3 %, and ore fed
//!   at the belt's speed needs almost none (< 3 % of ṁ V²). Fails if the power is taken
//!   per contact magnitude or at the particles' velocity.
//! - An inclined conveyor loop: ore fed at the belt's velocity onto a 10° troughed belt
//!   with pulleys rides 3.6 m up it and leaves over the head pulley; the belt's mean power
//!   is the lift alone, P = ṁ g Δh (Δh = 3.6 m · sin 10°), within 3 % (the 0.2 mm drop onto
//!   the belt costs 0.1 %), and the ore leaves over the head at the belt's velocity (V²/R
//!   = 20 m/s² > g: it takes off where the wrap begins): the mean horizontal speed of what
//!   crosses a plane beyond it is V cos 10° within 2 %. Fails if the power misses the work
//!   against gravity along the incline (it would be ≈ 0, as on the level belt fed at its
//!   speed), or if a transition or the pulley stands proud of the strand (the ore is
//!   kicked up). The
//!   pulleys' own motion (Ω = V/R about their axes) is checked in `surfaces::conveyor`.
//! - Sinks by kind: particles dropped into a product sink and a spill sink are counted by
//!   kind (`World::removals`), to the particle, and the `/sinks` samples carry the totals.
//! - A belt profile: spheres placed 50 mm off the centreline of a belt (three rows, at 30,
//!   50 and 70 mm) are dragged across its profile section; the load's centroid offset is
//!   50 mm within 1 mm, the cross-belt shares fall in the bins that hold 30–70 mm, the speed
//!   along the belt is the spheres' and the slip 1 − v/V, on a flat belt and on a 35°
//!   three-roll troughed conveyor alike. Fails with the across direction reversed (−50 mm)
//!   or the bins counted from the wrong edge.
//! - A troughed conveyor: a sphere set on its 35° wing rolls into the centre panel and
//!   rides there at the belt's speed (1e-3 m/s), the belt carrying its weight (1 %).
//! - A liner map: nine spheres resting on a meshed plate (a 6 × 6 grid, 72 triangles)
//!   for 1 s; Σ time-averaged pressure × triangle area is their weight within 1 % (the
//!   only departure is their first wobble, 1e-4), the pressure sits under the spheres alone,
//!   and the Archard depth and rate follow k W/(H A) and the throughput. Fails if the
//!   impulse is summed without Δt or divided by the area twice.
//! - Liner grids: the same nine spheres at rest on a box's top and on a solid cylinder's
//!   end cap; Σ pressure × area is their weight within 1 %, and only triangles of the top
//!   within a cell of a sphere are loaded. Fails if a contact is put on the wrong face's or
//!   cell's triangle, or the grid's areas do not match its numbering.
//! - The blockage alarm: a stream falls through a region at 4 kg/s, pauses from 0.8 to
//!   1.2 s and resumes; with the region's outlet closed meanwhile (a floor from 1.1 s) its
//!   hold-up rises with nothing leaving and the alarm is raised 1.0–1.5 s after the stream
//!   resumes (its `alarm_after` 1 s plus the sensors' 0.25 s window); with the outlet open
//!   it never is (the refill after the pause, outflow lagging, lasts less than 1 s).

mod common;
use common::*;
use parry3d_f64::math::Pose;
use sypka::contact::{ContactLaw, PairProperties, PairTable, RollingModel};
use sypka::materials::Material;
use sypka::math::DVec3;
use sypka::record::topics;
use sypka::record::MemoryRecorder;
use sypka::sensors::{FlowSensor, SensorShape};
use sypka::surfaces::{Active, Motion, SurfaceShape};
use sypka::world::{Sink, SinkKind, World};

fn ore() -> Material {
    Material::new("ore", 2700.0, 1.0e8, 0.25)
}

#[test]
fn a_flow_sensor_gives_the_mass_weighted_motion_of_what_crossed() {
    let mut w = world(vec![ore()], 0.5, 0.5, ContactLaw::default(), 1e-4, DVec3::ZERO);
    let window = 10.0;
    w.sensors.push(FlowSensor::new("gate", SensorShape::Plane { point: DVec3::ZERO, normal: DVec3::X }, window));
    // Particles of three sizes at x < 0 moving +x (and sideways), one moving back across
    // from x > 0; all apart, so that none touches another.
    let mut expected = (0.0, DVec3::ZERO, 0.0, 0.0);
    for k in 0..12 {
        let r = [0.005, 0.01, 0.02][k % 3];
        let v = DVec3::new(1.0 + 0.25 * k as f64, 0.1 * (k as f64 - 5.0), -0.05 * k as f64);
        let x = DVec3::new(-0.05 - 0.01 * k as f64, 0.1 * k as f64, 0.0);
        let i = w.add_particle(0, r, x, v, DVec3::ZERO);
        let m = w.particles.mass[i];
        expected = (expected.0 + m, expected.1 + v * m, expected.2 + m * v.length(), expected.3 + m * v.length_squared());
    }
    let back = w.add_particle(0, 0.01, DVec3::new(0.05, -0.5, 0.0), DVec3::new(-2.0, 0.0, 0.0), DVec3::ZERO);
    let m_back = w.particles.mass[back];
    for _ in 0..2000 {
        w.step().unwrap();
    }
    let s = w.sensors[0].sample(w.time);
    let (m, p, s1, s2) = expected;
    let (v, speed) = (p / m, s1 / m);
    let spread = (s2 / m - speed * speed).sqrt();
    assert!(rel(s.window_mass, m) < 1e-12, "{} vs {m} kg", s.window_mass);
    assert!(rel(s.cumulative_mass, m - m_back) < 1e-12, "net {} vs {}", s.cumulative_mass, m - m_back);
    for (got, want) in [(s.mean_vx, v.x), (s.mean_vy, v.y), (s.mean_vz, v.z), (s.mean_speed, speed), (s.speed_spread, spread)] {
        assert!((got - want).abs() < 1e-12 * speed, "{got} vs {want} m/s");
    }
    // Per particle, not per kilogram, the mean would differ: the test can tell.
    let per_particle: f64 = (0..12).map(|k| 1.0 + 0.25 * k as f64).sum::<f64>() / 12.0;
    assert!((per_particle - v.x).abs() > 0.02 * v.x, "{per_particle} vs {}", v.x);
}

#[test]
fn a_plate_carries_the_weight_and_its_moment() {
    let g = DVec3::new(0.0, 0.0, -9.81);
    // Rolling resistance, so that the spheres come to rest.
    let (ore, plate) = (ore(), rigid());
    let law = ContactLaw { rolling: RollingModel::Epsd, ..ContactLaw::default() };
    let mut pairs = PairTable::new(2);
    pairs.set(0, 0, PairProperties::new(&ore, &ore, 0.3, 0.5, 0.2, law));
    pairs.set(0, 1, PairProperties::new(&ore, &plate, 0.3, 0.5, 0.2, law));
    let mut w = World::new(vec![ore, plate], pairs, 2e-5, g);
    add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
    let mut spheres = Vec::new();
    for k in 0..9 {
        let r = [0.01, 0.015, 0.02][k % 3];
        let x = DVec3::new(0.3 * (k % 3) as f64 - 0.2, 0.25 * (k / 3) as f64 + 0.1, r * 0.999);
        spheres.push(w.add_particle(0, r, x, DVec3::new(0.05, -0.02, 0.0), DVec3::new(1.0, -2.0, 0.0)));
    }
    for _ in 0..60_000 {
        w.step().unwrap();
    }
    let p = DVec3::new(0.4, -0.3, 0.7);
    let l = w.surface_loads[0];
    let (mut weight, mut moment, mut scale) = (DVec3::ZERO, DVec3::ZERO, 0.0);
    for &i in &spheres {
        let m = w.particles.mass[i];
        weight += g * m;
        moment += (w.particles.position[i] - p).cross(g * m);
        scale += m * 9.81 * (w.particles.position[i] - p).length();
        assert!(w.particles.velocity[i].length() < 1e-6, "sphere {i} still moving at {}", w.particles.velocity[i]);
    }
    assert!((l.force - weight).length() < 1e-6 * weight.length(), "{} vs {weight} N", l.force);
    let got = l.moment_about(p);
    assert!((got - moment).length() < 1e-6 * scale, "{got} vs {moment} N m");
    assert!(l.power.abs() < 1e-12, "a fixed plate delivers no power: {}", l.power);
}

#[test]
fn a_belt_does_the_work_of_the_impulse_it_gives() {
    let mut w = world(vec![ore(), rigid()], 0.3, 0.6, ContactLaw::default(), 2e-5, DVec3::new(0.0, 0.0, -9.81));
    let belt = DVec3::new(2.0, 0.0, 0.0);
    w.surfaces.add_moving("belt", 1, SurfaceShape::Plane, Pose::IDENTITY, Motion::Belt { velocity: belt }, Active::default());
    let r = 0.01;
    w.add_particle(0, r, DVec3::new(0.0, 0.0, r * 0.999), DVec3::ZERO, DVec3::ZERO);
    for _ in 0..50_000 {
        w.step().unwrap();
    }
    let (m, v) = (w.particles.mass[0], w.particles.velocity[0]);
    let l = w.surface_loads[0];
    let expected = belt.dot(v * m);
    println!("belt work {:.6e} J, V·m v = {expected:.6e} J (v = {v})", l.work);
    assert!(v.x > 0.2 * belt.x, "the sphere must have been dragged along: {v}");
    assert!((l.work - expected).abs() < 1e-6 * m * belt.length_squared(), "{} vs {expected} J", l.work);
}

#[test]
fn sinks_count_product_and_spill_apart() {
    let mut w = world(vec![ore()], 0.3, 0.5, ContactLaw::default(), 1e-4, DVec3::new(0.0, 0.0, -9.81));
    let sink = |name: &str, kind, x: f64| Sink {
        name: name.into(),
        kind,
        min: DVec3::new(x - 0.5, -0.5, -1.0),
        max: DVec3::new(x + 0.5, 0.5, -0.5),
        removed: 0,
        removed_mass: 0.0,
    };
    w.sinks.push(sink("belt", SinkKind::Product, 0.0));
    w.sinks.push(sink("floor", SinkKind::Spill, 2.0));
    w.domain = Some((DVec3::splat(-5.0), DVec3::splat(5.0)));
    let (mut product, mut spill) = (0.0, 0.0);
    for k in 0..10 {
        let x = if k < 7 { 0.2 * (k as f64 - 3.0) / 3.0 } else { 2.0 + 0.1 * (k - 8) as f64 };
        let i = w.add_particle(0, 0.01 + 0.001 * k as f64, DVec3::new(x, 0.0, 0.1 * k as f64), DVec3::ZERO, DVec3::ZERO);
        if k < 7 {
            product += w.particles.mass[i];
        } else {
            spill += w.particles.mass[i];
        }
    }
    let plan = sypka::simulation::RunPlan { duration: 1.0, frame_rate: 10.0, stats_rate: 20.0, ..Default::default() };
    let mut rec = MemoryRecorder::default();
    sypka::simulation::run(&mut w, &plan, &mut rec, &std::sync::atomic::AtomicUsize::new(0), &mut ()).unwrap();
    let r = w.removals();
    assert_eq!((r.product.count, r.spill.count, r.domain.count), (7, 3, 0));
    assert!(rel(r.product.mass, product) < 1e-12 && rel(r.spill.mass, spill) < 1e-12);
    let last = rec.samples.iter().rev().find(|s| s.0 == topics::SINKS).expect("a /sinks sample");
    assert_eq!(last.2["spill_count"], 3);
    assert!(rel(last.2["spill_mass"].as_f64().unwrap(), spill) < 1e-12);
    let floor = rec.samples.iter().rev().find(|s| s.0 == topics::sink_topic("floor")).expect("a /sinks/floor sample");
    assert_eq!(floor.2["kind"], "Spill");
    // The rates integrate to the totals.
    let rates: f64 = {
        let s: Vec<_> = rec.samples.iter().filter(|s| s.0 == topics::SINKS).collect();
        s.windows(2).map(|p| p[1].2["spill_rate"].as_f64().unwrap() * (p[1].1 - p[0].1)).sum()
    };
    assert!(rel(rates, spill) < 1e-9, "{rates} vs {spill} kg");
}

/// A stream falling through a region watched for blockage, paused from 0.8 to 1.2 s;
/// `closed` puts a floor in the region from t = 1.1 s, when the region is empty.
fn falling_stream(closed: bool) -> (sypka::simulation::RunSummary, MemoryRecorder) {
    let floor = if closed {
        r#"(name: "gate", material: "steel", shape: Box(center: (0.0, 0.0, 0.3), half_extents: (0.3, 0.3, 0.01)), active: (from: 1.1)),"#
    } else {
        ""
    };
    let src = format!(
        r#"Scenario(
    version: 1, name: "stream", duration: 3.0, time_step: Auto(fraction: 0.2),
    materials: {{ "ore": (density: 2700.0, youngs_modulus: 1.0e7, poisson_ratio: 0.25),
                  "steel": (density: 7800.0, youngs_modulus: 2.0e11, poisson_ratio: 0.3) }},
    interactions: [ (materials: ("ore", "ore"), restitution: 0.3, friction: 0.5),
                    (materials: ("ore", "steel"), restitution: 0.3, friction: 0.5) ],
    surfaces: [ {floor} ],
    factories: [ (name: "feed", material: "ore", region: Box(center: (0.0, 0.0, 1.0), half_extents: (0.2, 0.2, 0.05)),
                  rate: Mass(4.0), radius: Mono(0.01), velocity: (0.0, 0.0, -1.0), seed: 3, stop: 0.8),
                 (name: "feed_again", material: "ore", region: Box(center: (0.0, 0.0, 1.0), half_extents: (0.2, 0.2, 0.05)),
                  rate: Mass(4.0), radius: Mono(0.01), velocity: (0.0, 0.0, -1.0), seed: 4, start: 1.2) ],
    domain: (min: (-1.0, -1.0, -1.0), max: (1.0, 1.0, 1.5)),
    sensors: [
        (name: "in", shape: Plane(point: (0.0, 0.0, 0.8), normal: (0.0, 0.0, -1.0)), window: 0.25),
        (name: "out", shape: Plane(point: (0.0, 0.0, 0.2), normal: (0.0, 0.0, -1.0)), window: 0.25),
        (name: "chute", shape: Region(min: (-0.5, -0.5, 0.2), max: (0.5, 0.5, 0.8), inflow: Some("in"), outflow: Some("out"), alarm_after: 1.0)),
    ],
    output: (file: "stream.mcap", frame_rate: 10.0, stats_rate: 50.0),
    expected_speed: 6.0,
)"#
    );
    let path = std::path::Path::new("stream.ron");
    let scenario = sypka::scenario::parse(&src, path).expect("the scenario parses");
    let mut built = sypka::scenario::build(&scenario, &src, path).expect("the scenario builds");
    let mut rec = MemoryRecorder::default();
    let summary =
        sypka::simulation::run(&mut built.world, &built.plan, &mut rec, &std::sync::atomic::AtomicUsize::new(0), &mut ()).unwrap();
    (summary, rec)
}

#[test]
fn a_closed_outlet_raises_the_blockage_alarm_and_an_open_one_does_not() {
    let (open, rec_open) = falling_stream(false);
    let (closed, rec_closed) = falling_stream(true);
    let last_mass =
        |rec: &MemoryRecorder| rec.samples.iter().rev().find(|s| s.0 == topics::region_topic("chute")).unwrap().2["mass"].as_f64().unwrap();
    println!(
        "open: hold-up {:.3} kg, {:?}; closed: hold-up {:.3} kg, {:?}",
        last_mass(&rec_open),
        open.blockages,
        last_mass(&rec_closed),
        closed.blockages
    );
    assert!(open.blockages.is_empty(), "the open outlet raised {:?}", open.blockages);
    assert_eq!(closed.blockages.len(), 1, "{:?}", closed.blockages);
    let b = &closed.blockages[0];
    assert!((2.2..=2.7).contains(&b.time), "raised at t = {} s", b.time);
    assert!(last_mass(&rec_closed) > 2.0 * last_mass(&rec_open));
    let event = rec_closed.samples.iter().find(|s| s.0 == topics::EVENTS).expect("an /events message");
    assert_eq!(event.2["kind"], "blockage");
    assert_eq!(event.2["source"], "chute");
}

#[test]
fn a_belt_profile_finds_the_load_off_centre() {
    belt_profile(r#"Box(center: (0.0, 0.0, -0.01), half_extents: (1.5, 0.3, 0.01))"#);
}

#[test]
fn a_belt_profile_finds_the_load_off_centre_on_a_troughed_belt() {
    belt_profile(r#"Conveyor(width: 0.9, length: 3.0, trough_angle: 35.0, rolls: 3)"#);
}

#[test]
fn a_troughed_belt_gathers_a_sphere_from_its_wing_into_its_centre() {
    // Set on a 35° wing, it rolls down and across and comes to ride on the centre panel.
    let src = r#"Scenario(
    version: 1, name: "trough", duration: 3.0, time_step: Auto(fraction: 0.2),
    materials: { "ore": (density: 2700.0, youngs_modulus: 1.0e7, poisson_ratio: 0.25),
                 "rubber": (density: 1200.0, youngs_modulus: 5.0e7, poisson_ratio: 0.45) },
    interactions: [ (materials: ("ore", "rubber"), restitution: 0.2, friction: 0.8, rolling_friction: 0.3) ],
    surfaces: [ (name: "belt", material: "rubber", shape: Conveyor(width: 0.9, length: 3.0, trough_angle: 35.0, rolls: 3),
                 motion: Belt(velocity: (0.4, 0.0, 0.0))),
                (name: "load", material: "rubber", shape: Plane(point: (0.0, 0.0, -5.0), normal: (0.0, 0.0, 1.0))) ],
    particles: [ (material: "ore", radius: 0.02, position: (-1.3, 0.3, 0.25)) ],
    sensors: [ (name: "belt_load", shape: Load(surface: "belt")) ],
    output: (file: "trough.mcap", frame_rate: 10.0, stats_rate: 20.0),
    expected_speed: 3.0,
)"#;
    let path = std::path::Path::new("trough.ron");
    let scenario = sypka::scenario::parse(src, path).expect("the scenario parses");
    let mut built = sypka::scenario::build(&scenario, src, path).expect("the scenario builds");
    let mut rec = MemoryRecorder::default();
    sypka::simulation::run(&mut built.world, &built.plan, &mut rec, &std::sync::atomic::AtomicUsize::new(0), &mut ()).unwrap();
    let w = &built.world;
    let (x, v, m) = (w.particles.position[0], w.particles.velocity[0], w.particles.mass[0]);
    println!("after 3 s: x = {x}, v = {v}");
    assert!((v - DVec3::new(0.4, 0.0, 0.0)).length() < 1e-3, "it must ride with the belt: {v}");
    // The centre panel spans |y| ≤ 0.15 m; resting on it the centre sits r above it.
    assert!(x.y.abs() < 0.15 && (x.z - 0.02).abs() < 1e-3, "{x}");
    let l = w.surface_loads[0];
    assert!(rel(-l.force.z, m * 9.81) < 0.01, "the belt carries {} N of {} N", -l.force.z, m * 9.81);
}

fn belt_profile(belt: &str) {
    let mut particles = String::new();
    for k in 0..12 {
        for y in [0.03, 0.05, 0.07] {
            let x = -0.9 + 0.06 * k as f64;
            particles += &format!("(material: \"ore\", radius: 0.01, position: ({x}, {y}, 0.00999)),\n");
        }
    }
    let src = format!(
        r#"Scenario(
    version: 1, name: "belt", duration: 3.0, time_step: Auto(fraction: 0.2),
    materials: {{ "ore": (density: 2700.0, youngs_modulus: 1.0e7, poisson_ratio: 0.25),
                  "rubber": (density: 1200.0, youngs_modulus: 5.0e7, poisson_ratio: 0.45) }},
    interactions: [ (materials: ("ore", "ore"), restitution: 0.3, friction: 0.5, rolling_friction: 0.1),
                    (materials: ("ore", "rubber"), restitution: 0.3, friction: 0.8, rolling_friction: 0.1) ],
    surfaces: [ (name: "belt", material: "rubber", shape: {belt},
                 motion: Belt(velocity: (2.0, 0.0, 0.0))) ],
    particles: [ {particles} ],
    sensors: [ (name: "profile", shape: Belt(surface: "belt", at: 0.5, bins: 6), window: 3.0) ],
    output: (file: "belt.mcap", frame_rate: 10.0, stats_rate: 20.0),
    expected_speed: 3.0,
)"#
    );
    let path = std::path::Path::new("belt.ron");
    let scenario = sypka::scenario::parse(&src, path).expect("the scenario parses");
    let mut built = sypka::scenario::build(&scenario, &src, path).expect("the scenario builds");
    let mut rec = MemoryRecorder::default();
    sypka::simulation::run(&mut built.world, &built.plan, &mut rec, &std::sync::atomic::AtomicUsize::new(0), &mut ()).unwrap();
    let s = built.world.sensors[0].sample(built.world.time);
    let b = s.belt.clone().expect("a belt sample");
    println!("{b:?}, {} kg crossed", s.window_mass);
    let total: f64 = built.world.particles.mass.iter().sum();
    assert!(rel(s.window_mass, total) < 1e-12, "every sphere must have crossed: {} of {total} kg", s.window_mass);
    assert!((b.centroid_offset - 0.05).abs() < 1e-3, "centroid {} m", b.centroid_offset);
    // Six bins across (0.1 m from −0.3 m on the box, 0.13 m from −0.40 m on the trough):
    // 30–70 mm lies in the fourth.
    assert!((b.cross_belt[3] - 1.0).abs() < 1e-12, "{:?}", b.cross_belt);
    assert!((b.along_speed - s.mean_vx).abs() < 1e-12 && b.along_speed > 0.1, "{} vs {}", b.along_speed, s.mean_vx);
    assert!((b.slip - (1.0 - b.along_speed / 2.0)).abs() < 1e-12 && b.belt_speed == 2.0);
    assert!(rel(b.mass_per_metre, s.window_mass / s.window / b.along_speed) < 1e-12);
}

#[test]
fn a_liner_map_carries_the_weight_on_its_triangles() {
    let g = 9.81;
    let (vs, ts) = {
        let (mut v, mut t) = (Vec::new(), Vec::new());
        let (cells, h) = (6, 0.2);
        for j in 0..=cells {
            for i in 0..=cells {
                v.push(DVec3::new(-0.6 + h * i as f64, -0.6 + h * j as f64, 0.0));
            }
        }
        for j in 0..cells {
            for i in 0..cells {
                let a = (j * (cells + 1) + i) as u32;
                let (b, c, d) = (a + 1, a + cells as u32 + 2, a + cells as u32 + 1);
                t.push([a, b, c]);
                t.push([a, c, d]);
            }
        }
        (v, t)
    };
    let mut w = world(vec![ore(), rigid()], 0.3, 0.5, ContactLaw::default(), 2e-5, DVec3::new(0.0, 0.0, -g));
    w.surfaces.add("plate", 1, sypka::surfaces::mesh_shape(vs, ts).unwrap(), Pose::IDENTITY);
    let weight = nine_at_rest(&mut w, (0.1, 0.1), g);
    let law = Some((1e-5, 2e9));
    let liner = sypka::analysis::liner::LinerReport::of(&w, 0, law, 2.0e6).expect("a mesh");
    assert_eq!(liner.triangles.len(), 72);
    let f = liner.mean_normal_force();
    println!("Σ p A = {f:.6} N against the weight {weight:.6} N");
    assert!(rel(f, weight) < 0.01, "{f} vs {weight} N");
    let loaded = liner.triangles.iter().filter(|t| t.pressure > 0.0).count();
    assert!((9..=36).contains(&loaded), "{loaded} triangles under nine spheres");
    for t in &liner.triangles {
        let wear = w.surface_wear[0][t.triangle as usize];
        let depth = 1e3 * 1e-5 * wear.shear_work / (2e9 * t.area);
        assert!(
            (t.wear_depth_mm - depth).abs() <= 1e-12 * depth.max(1e-30)
                && (t.wear_rate_mm_per_mt - depth / 2e-3).abs() <= 1e-9 * depth / 2e-3 + 1e-300
        );
    }
}

/// Places nine ore spheres (r 20 mm) on a 3 × 3 grid of 0.2 m pitch from (x0 − 0.3,
/// y0 − 0.3) at their resting overlap on z = 0, lets them settle for 1 s (50,000 steps of
/// 20 µs) and returns their weight, N.
fn nine_at_rest(w: &mut sypka::world::World, (x0, y0): (f64, f64), g: f64) -> f64 {
    let mut weight = 0.0;
    for k in 0..9 {
        let r = 0.02;
        let d0 = resting_overlap(w, r, 2700.0, g);
        let x = DVec3::new(x0 + 0.2 * (k % 3) as f64 - 0.3, y0 + 0.2 * (k / 3) as f64 - 0.3, r - d0);
        let i = w.add_particle(0, r, x, DVec3::ZERO, DVec3::ZERO);
        weight += w.particles.mass[i] * g;
    }
    for _ in 0..50_000 {
        w.step().unwrap();
    }
    weight
}

/// Nine spheres (r 20 mm) at rest for 1 s on the top, at z = 0, of a box or a solid
/// cylinder standing on its axis: the surface's liner report and their weight.
fn bed_on_grid(shape: SurfaceShape, pose: Pose) -> (sypka::analysis::liner::LinerReport, f64) {
    let g = 9.81;
    let mut w = world(vec![ore(), rigid()], 0.3, 0.5, ContactLaw::default(), 2e-5, DVec3::new(0.0, 0.0, -g));
    w.surfaces.add("plate", 1, shape, pose);
    let weight = nine_at_rest(&mut w, (0.13, 0.07), g);
    (sypka::analysis::liner::LinerReport::of(&w, 0, None, 0.0).expect("a liner grid"), weight)
}

#[test]
fn boxes_and_cylinders_get_liner_maps_that_carry_the_weight() {
    let top = |z: f64| Pose::from_translation(DVec3::new(0.0, 0.0, z));
    for (what, shape, pose) in [
        ("box", SurfaceShape::Box { half_extents: DVec3::new(0.6, 0.5, 0.05) }, top(-0.05)),
        ("cylinder", SurfaceShape::Cylinder { radius: 0.55, height: 0.3, inside: false }, top(-0.3)),
    ] {
        let (liner, weight) = bed_on_grid(shape, pose);
        let f = liner.mean_normal_force();
        let loaded: Vec<_> = liner.triangles.iter().filter(|t| t.pressure > 0.0).collect();
        println!("{what}: {} triangles, Σ p A = {f:.6} N against the weight {weight:.6} N on {}", liner.triangles.len(), loaded.len());
        assert!(rel(f, weight) < 0.01, "{what}: {f} vs {weight} N");
        // Each sphere's load sits on the top: on the box, on a triangle whose centroid is
        // within a cell (0.075 m) of it; on the cylinder's cap (a fan of 48), on the sectors
        // that hold the nine spheres (two share one).
        assert!((8..=18).contains(&loaded.len()), "{what}: {} triangles under nine spheres", loaded.len());
        for t in loaded {
            let near = (0..9).any(|k| {
                let (x, y) = (0.13 + 0.2 * (k % 3) as f64 - 0.3, 0.07 + 0.2 * (k / 3) as f64 - 0.3);
                (t.x - x).hypot(t.y - y) < 0.08
            });
            assert!(
                t.z.abs() < 1e-9 && (near || what == "cylinder"),
                "{what}: triangle {} at ({}, {}, {}) is loaded",
                t.triangle,
                t.x,
                t.y,
                t.z
            );
        }
    }
}

/// Ore fed at 5 kg/s onto a level belt at 2 m/s with `speed` along it, taken off at the
/// head by a product sink; the belt's mean power from 2 to 3 s and the feed rate then.
fn belt_drive(speed: f64) -> (f64, f64) {
    let src = format!(
        r#"Scenario(
    version: 1, name: "drive", duration: 3.0, time_step: Auto(fraction: 0.2),
    materials: {{ "ore": (density: 2700.0, youngs_modulus: 1.0e7, poisson_ratio: 0.25),
                  "rubber": (density: 1200.0, youngs_modulus: 5.0e7, poisson_ratio: 0.45) }},
    interactions: [ (materials: ("ore", "ore"), restitution: 0.2, friction: 0.6, rolling_friction: 0.3),
                    (materials: ("ore", "rubber"), restitution: 0.2, friction: 0.8, rolling_friction: 0.3) ],
    surfaces: [ (name: "belt", material: "rubber", shape: Box(center: (0.0, 0.0, -0.01), half_extents: (1.5, 0.3, 0.01)),
                 motion: Belt(velocity: (2.0, 0.0, 0.0))) ],
    factories: [ (name: "feed", material: "ore", region: Box(center: (-1.2, 0.0, 0.05), half_extents: (0.1, 0.2, 0.02)),
                  rate: Mass(5.0), radius: Uniform(min: 0.008, max: 0.012), velocity: ({speed}, 0.0, 0.0), seed: 5) ],
    sinks: [ (name: "head", min: (1.5, -1.0, -1.0), max: (3.0, 1.0, 1.0)) ],
    domain: (min: (-2.0, -1.0, -1.0), max: (3.0, 1.0, 1.0)),
    sensors: [ (name: "fed", shape: Plane(point: (-0.8, 0.0, 0.0), normal: (1.0, 0.0, 0.0)), window: 1.0),
               (name: "belt", shape: Load(surface: "belt")) ],
    output: (file: "drive.mcap", frame_rate: 10.0, stats_rate: 50.0),
    expected_speed: 3.0,
)"#
    );
    let (built, rec, summary) = run_in_memory(&src, "drive.ron");
    let p = belt_power(&rec, 2.0, 3.0);
    // The run summary's mean power is the same difference, over its last second of samples.
    let l = &summary.loads[0];
    assert!(rel(l.mean_power, p) < 1e-9 && (l.span - 1.0).abs() < 0.03, "summary {} W over {} s, samples {p} W", l.mean_power, l.span);
    (p, built.world.sensors[0].sample(built.world.time).mass_flow_rate)
}

#[test]
fn a_belt_needs_mass_rate_times_speed_squared_to_bring_the_feed_up_to_speed() {
    let v: f64 = 2.0;
    let (p, m) = belt_drive(0.0);
    println!("fed at rest: P = {p:.3} W, ṁ V² = {:.3} W (ṁ = {m:.3} kg/s)", m * v * v);
    assert!(rel(p, m * v * v) < 0.03, "{p} W against {} W", m * v * v);
    let (p, m) = belt_drive(v);
    println!("fed at belt speed: P = {p:.3} W against ṁ V² = {:.3} W", m * v * v);
    assert!(p.abs() < 0.03 * m * v * v, "{p} W");
}

/// Ore (r 10 mm) fed at 5 kg/s, at the belt's velocity, 0.2 mm above the centre panel of a
/// 10° inclined 3-roll conveyor loop (20° trough, pulleys r 0.2 m, 4 m between them,
/// 2 m/s), 3.6 m from its head; the belt's mean power from 2.2 to 3.2 s, the feed rate then
/// and the mean horizontal velocity of the ore thrown over the head pulley.
fn inclined_drive() -> (f64, f64, f64) {
    let (c, s) = (10f64.to_radians().cos(), 10f64.to_radians().sin());
    // The belt's frame: local x along the belt (rising), z its normal.
    let at = |x: f64, z: f64| (x * c - z * s, x * s + z * c);
    let (fx, fz) = at(-1.6, 0.0102);
    let (ex, ez) = at(2.0, 0.0);
    let src = format!(
        r#"Scenario(
    version: 1, name: "lift", duration: 3.2, time_step: Auto(fraction: 0.2),
    materials: {{ "ore": (density: 2700.0, youngs_modulus: 1.0e7, poisson_ratio: 0.25),
                  "rubber": (density: 1200.0, youngs_modulus: 5.0e7, poisson_ratio: 0.45) }},
    interactions: [ (materials: ("ore", "ore"), restitution: 0.2, friction: 0.6, rolling_friction: 0.3),
                    (materials: ("ore", "rubber"), restitution: 0.2, friction: 0.8, rolling_friction: 0.3) ],
    surfaces: [ (name: "belt", material: "rubber",
                 shape: Conveyor(width: 0.6, length: 4.0, trough_angle: 20.0, rolls: 3, pulley_radius: 0.2),
                 pose: (rotation: (0.0, -10.0, 0.0)), motion: Belt(velocity: ({vx}, 0.0, {vz}))) ],
    factories: [ (name: "feed", material: "ore", region: Disk(center: ({fx}, 0.0, {fz}), normal: ({nx}, 0.0, {nz}), radius: 0.08),
                  rate: Mass(5.0), radius: Mono(0.01), velocity: ({vx}, 0.0, {vz}), seed: 5) ],
    sinks: [ (name: "head", min: ({sx}, -1.0, -1.5), max: (3.5, 1.0, 1.5)) ],
    domain: (min: (-2.5, -1.0, -1.5), max: (3.5, 1.0, 1.5)),
    sensors: [ (name: "fed", shape: Rectangle(center: ({ux}, 0.0, {uz}), normal: ({c}, 0.0, {s}), axis: (0.0, 1.0, 0.0), half_extents: (0.3, 0.1)), window: 1.0),
               (name: "thrown", shape: Rectangle(center: ({tx}, 0.0, {tz}), normal: (1.0, 0.0, 0.0), axis: (0.0, 1.0, 0.0), half_extents: (0.3, 0.15)), window: 1.0),
               (name: "belt", shape: Load(surface: "belt")) ],
    output: (file: "lift.mcap", frame_rate: 10.0, stats_rate: 50.0),
    expected_speed: 3.0,
)"#,
        vx = 2.0 * c,
        vz = 2.0 * s,
        nx = -s,
        nz = c,
        ux = at(-1.2, 0.0).0,
        uz = at(-1.2, 0.0).1,
        // 0.25 m beyond the pulley's top, from the belt's level up.
        tx = ex + 0.25,
        tz = ez + 0.12,
        sx = ex + 0.4,
    );
    let (built, rec, _) = run_in_memory(&src, "lift.ron");
    let t = built.world.time;
    let (fed, thrown) = (built.world.sensors[0].sample(t), built.world.sensors[1].sample(t));
    (belt_power(&rec, 2.2, 3.2), fed.mass_flow_rate, thrown.mean_vx)
}

#[test]
fn an_inclined_belt_needs_the_lift_and_its_pulley_throws_at_belt_speed() {
    let (p, m, vx) = inclined_drive();
    let (g, dh, v) = (9.81, 3.6 * 10f64.to_radians().sin(), 2.0);
    let lift = m * g * dh;
    println!(
        "inclined belt: P = {p:.3} W, ṁ g Δh = {lift:.3} W (ṁ = {m:.3} kg/s); thrown at vx = {vx:.4} m/s, V cos 10° = {:.4}",
        v * 10f64.to_radians().cos()
    );
    assert!(rel(p, lift) < 0.03, "{p} W against {lift} W");
    assert!(rel(vx, v * 10f64.to_radians().cos()) < 0.02, "{vx} m/s");
}

/// Builds the scenario `src` (named `name` in messages) and runs it, recorded in memory.
fn run_in_memory(src: &str, name: &str) -> (sypka::scenario::Built, MemoryRecorder, sypka::simulation::RunSummary) {
    let path = std::path::Path::new(name);
    let scenario = sypka::scenario::parse(src, path).expect("the scenario parses");
    let mut built = sypka::scenario::build(&scenario, src, path).expect("the scenario builds");
    let mut rec = MemoryRecorder::default();
    let summary =
        sypka::simulation::run(&mut built.world, &built.plan, &mut rec, &std::sync::atomic::AtomicUsize::new(0), &mut ()).unwrap();
    (built, rec, summary)
}

/// The mean power the surface `belt` delivered between the load samples nearest `from`
/// and `to` (s): their work's difference over their times', W.
fn belt_power(rec: &MemoryRecorder, from: f64, to: f64) -> f64 {
    let work_at = |t: f64| {
        let s = rec
            .samples
            .iter()
            .filter(|s| s.0 == topics::surface_load_topic("belt"))
            .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))
            .unwrap();
        (s.1, s.2["work"].as_f64().unwrap())
    };
    let ((t0, w0), (t1, w1)) = (work_at(from), work_at(to));
    (w1 - w0) / (t1 - t0)
}
