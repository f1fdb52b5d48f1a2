//! A world built in code: a steel sphere dropped on a steel plate, stepped, its contact
//! force read while it touches and its rebound speed compared with the restitution asked
//! for.
//!
//! Run: `cargo run --release --example drop_on_a_plate`

use sypka::contact::{ContactLaw, PairProperties, PairTable};
use sypka::materials::Material;
use sypka::math::DVec3;
use sypka::surfaces::SurfaceShape;
use sypka::world::World;

fn main() {
    // Steel: ρ = 7800 kg/m³, E = 210 GPa, ν = 0.3. One material, so one pair: e = 0.8,
    // μ = 0.3, no rolling resistance, the default contact law.
    let steel = Material::new("steel", 7800.0, 210e9, 0.3);
    let (e, radius, speed) = (0.8, 0.005, 1.0);
    let mut pairs = PairTable::new(1);
    pairs.set(0, 0, PairProperties::new(&steel, &steel, e, 0.3, 0.0, ContactLaw::default()));
    // No gravity, so that the rebound speed is the restitution's alone; Δt = 2 µs, about
    // 18 steps in the Hertz contact time (35 µs here), as a run would take.
    let mut world = World::new(vec![steel], pairs, 2e-6, DVec3::ZERO);
    world.surfaces.add("plate", 0, SurfaceShape::Plane, parry3d_f64::math::Pose::IDENTITY);
    world.add_particle(0, radius, DVec3::new(0.0, 0.0, radius + 1e-5), DVec3::new(0.0, 0.0, -speed), DVec3::ZERO);

    let mut peak = 0.0f64;
    let mut steps_touching = 0;
    for _ in 0..100 {
        world.step().expect("a stable step");
        // The force on the sphere (N), gravity included (here none): the plate's push.
        let f = world.particles.force[0];
        if world.contact_count() > 0 {
            steps_touching += 1;
        }
        peak = peak.max(f.z);
    }
    let v = world.particles.velocity[0];
    println!("peak contact force {peak:.1} N over {steps_touching} steps ({:.1} µs)", steps_touching as f64 * world.dt * 1e6);
    println!("rebound {:.4} m/s upwards: e = {:.4} (asked for {e})", v.z, v.z / speed);
    assert!((v.z / speed - e).abs() < 0.01, "the rebound must give the restitution asked for");
}
