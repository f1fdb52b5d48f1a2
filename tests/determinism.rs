//! Determinism: the same world gives bit-identical particle state for 1, 2 and 3 worker
//! threads, and however often the Verlet list is rebuilt (a bigger skin rebuilds less).
//! Each test asserts how many thread ranges ran (`World::ranges_run`): raising
//! `MIN_ROWS_PER_THREAD` past the bed would otherwise compare one range with one.

use sypka::bench::{bed_world, fill_lattice};
use sypka::world::World;

fn settle(threads: usize, skin: f64, steps: usize) -> World {
    settle_n(3000, threads, skin, steps)
}

fn settle_n(n: usize, threads: usize, skin: f64, steps: usize) -> World {
    settle_by(n, threads, skin, |w| {
        for _ in 0..steps {
            w.step().unwrap();
        }
    })
}

/// The anchor bed of `n` particles with this skin, moved by `run` on `threads` threads.
fn settle_by(n: usize, threads: usize, skin: f64, run: impl FnOnce(&mut World) + Send) -> World {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut w = bed_world(n);
        fill_lattice(&mut w, n);
        w.neighbours.skin = skin;
        run(&mut w);
        w
    })
}

fn bits(w: &World) -> Vec<u64> {
    let p = &w.particles;
    (0..p.len()).flat_map(|i| [p.position[i], p.velocity[i], p.angular_velocity[i]]).flat_map(|v| v.to_array()).map(f64::to_bits).collect()
}

#[test]
fn identical_for_one_and_two_threads() {
    let a = settle(1, 0.001, 2500);
    let b = settle(2, 0.001, 2500);
    assert!(a.contact_count() > 500, "the bed must be in contact: {}", a.contact_count());
    assert_eq!((a.ranges_run(), b.ranges_run()), (1, 2), "the runs must use one and two thread ranges");
    assert_eq!(bits(&a), bits(&b));
}

/// Three ranges on two cores: a range waits for two lower ones, some of them not running.
#[test]
fn identical_for_three_threads_on_any_cores() {
    let a = settle_n(3200, 1, 0.001, 1500);
    let b = settle_n(3200, 3, 0.001, 1500);
    assert_eq!(b.ranges_run(), 3, "the run must use three thread ranges");
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn identical_whatever_the_rebuild_schedule() {
    let a = settle(2, 0.001, 2500);
    let b = settle(2, 0.0025, 2500);
    assert_ne!(a.neighbours.builds, b.neighbours.builds);
    assert_eq!(bits(&a), bits(&b));
}

/// A run's steps leave their final half kick to the next step's first pass
/// (`World::advance`), synced only where the state is read: the same bits as whole steps,
/// on two threads (the ghost copies are written by the fused pass).
#[test]
fn identical_with_the_final_kicks_deferred() {
    let a = settle(2, 0.001, 2500);
    let b = settle_by(3000, 2, 0.001, |w| {
        for k in 0..2500 {
            w.advance().unwrap();
            if k % 97 == 0 {
                w.sync().unwrap();
            }
        }
        w.sync().unwrap();
    });
    assert!(a.contact_count() > 500, "the bed must be in contact: {}", a.contact_count());
    assert_eq!((a.ranges_run(), b.ranges_run()), (2, 2), "both runs must use two thread ranges");
    assert_eq!(bits(&a), bits(&b));
}

/// Flow sensors count the same crossings, to the bit, on one thread and on two: they are
/// found in parallel over the thread ranges and summed in particle order. The falling
/// lattice crosses a plane 0.15 m up downwards (against its normal: negative counts).
#[test]
fn sensors_identical_for_one_and_two_threads() {
    use sypka::math::DVec3;
    use sypka::sensors::{FlowSensor, SensorShape};
    let run = |threads| {
        settle_by(3000, threads, 0.001, |w| {
            let plane = SensorShape::Plane { point: DVec3::new(0.0, 0.0, 0.15), normal: DVec3::Z };
            w.sensors.push(FlowSensor::new("mid", plane, 0.01));
            for _ in 0..1500 {
                w.step().unwrap();
            }
        })
    };
    let (a, b) = (run(1), run(2));
    let (sa, sb) = (&a.sensors[0].state, &b.sensors[0].state);
    assert!(sa.particles < -50, "the lattice must fall through the plane: {} net crossings", sa.particles);
    assert_eq!(
        (sa.particles, sa.cumulative_mass.to_bits(), sa.events.len()),
        (sb.particles, sb.cumulative_mass.to_bits(), sb.events.len())
    );
    let fields = |e: &sypka::sensors::Crossed| {
        [e.time, e.mass, e.forward_mass, e.momentum[0], e.momentum[1], e.momentum[2], e.speed_mass, e.speed2_mass].map(f64::to_bits)
    };
    assert!(sa.events.iter().zip(&sb.events).all(|(x, y)| fields(x) == fields(y)));
    assert_eq!(bits(&a), bits(&b));
}
