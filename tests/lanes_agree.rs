//! The two-lane kernel the particle stage runs and the one-contact kernel the surface stage
//! and the scalar API run give the same bits (`src/lanes.rs`: every lane operation is the
//! IEEE f64 one), over 10,000 random contacts for each compiled law — touching, about to
//! touch, sliding and sticking, with random histories. Fails if a lane operation differs
//! from its f64 one (a fused multiply–add, a reciprocal estimate) or a lane reads another's
//! data.
//!
//! Mutation check (by hand, 2026-12-22, issue 23): the two-lane square root off by an ulp (`(x
//! (1 + ε)).sqrt()`): the test fails.

use sypka::contact::{BodyLanes, ContactHistory, ContactLaw, Geometry, HistoryLanes, PairLanes, PairProperties, Velocities};
use sypka::lanes::{Lanes, F2, V3};
use sypka::materials::Material;
use sypka::math::DVec3;
use sypka::rng::Rng;

fn v3<T: Lanes>(f: impl Fn(usize) -> DVec3) -> V3<T> {
    V3 { x: T::gather(|l| f(l).x), y: T::gather(|l| f(l).y), z: T::gather(|l| f(l).z) }
}

/// One random contact: bodies, normal, overlap and history.
struct Case {
    v: [DVec3; 2],
    w: [DVec3; 2],
    r: [f64; 2],
    m: [f64; 2],
    n: DVec3,
    delta: f64,
    loads: [f64; 2],
    h: ContactHistory,
}

fn case(rng: &mut Rng) -> Case {
    let mut vec = |s: f64| DVec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * (2.0 * s);
    let (v, w) = ([vec(2.0), vec(2.0)], [vec(50.0), vec(50.0)]);
    let n = vec(1.0).normalize();
    let r = [0.002 + 0.01 * rng.uniform(), 0.002 + 0.01 * rng.uniform()];
    let m = r.map(|r| 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r);
    let delta = (rng.uniform() - 0.2) * 1e-4;
    let h = ContactHistory {
        spring: [1e-6 * rng.normal(), 1e-6 * rng.normal(), 1e-6 * rng.normal()],
        twist: 1e-4 * rng.normal(),
        rolling: [1e-6 * rng.normal(), 1e-6 * rng.normal(), 1e-6 * rng.normal()],
        contact_radius: 1e-4 * rng.uniform(),
        unforced_rate: if rng.uniform() < 0.2 { 0.0 } else { rng.normal() },
    };
    Case { v, w, r, m, n, delta, loads: [3.0 * rng.uniform(), 3.0 * rng.uniform()], h }
}

fn body<T: Lanes>(cs: &[&Case], k: usize, patch: f64) -> BodyLanes<T> {
    BodyLanes {
        velocity: v3(|l| cs[l].v[k]),
        angular_velocity: v3(|l| cs[l].w[k]),
        radius: T::gather(|l| cs[l].r[k]),
        curvature: T::splat(0.0),
        mass: T::gather(|l| cs[l].m[k]),
        inertia: T::gather(|l| 0.4 * cs[l].m[k] * cs[l].r[k] * cs[l].r[k]),
        patch_shift: T::splat(patch),
    }
}

/// Forces (force, torques, P, |F_t|) and the updated history, as bits, of `cs` evaluated
/// together in lanes of `T`.
fn evaluate<T: Lanes>(law: ContactLaw, pair: &PairProperties, cs: &[&Case], dt: f64) -> Vec<Vec<u64>> {
    let patch = Material::new("m", 2500.0, 1e9, 0.3).patch_shift_factor();
    let (bi, bj) = (body::<T>(cs, 0, patch), body::<T>(cs, 1, patch));
    let g = Geometry::between_spheres(v3(|l| cs[l].n), T::gather(|l| cs[l].delta), &bi, &bj, true)
        .with_loads(T::gather(|l| cs[l].loads[0]), T::gather(|l| cs[l].loads[1]));
    let mut h = HistoryLanes {
        spring: v3(|l| DVec3::from_array(cs[l].h.spring)),
        twist: T::gather(|l| cs[l].h.twist),
        rolling: v3(|l| DVec3::from_array(cs[l].h.rolling)),
        contact_radius: T::gather(|l| cs[l].h.contact_radius),
        unforced_rate: T::gather(|l| cs[l].h.unforced_rate),
    };
    let f = law.evaluate_lanes(&g, &PairLanes::gather(|_| pair), &mut h, dt, Velocities::HalfStep);
    (0..cs.len())
        .map(|l| {
            let mut bits = Vec::new();
            for v in [f.force.lane(l), f.torque_i.lane(l), f.torque_j.lane(l), h.spring.lane(l), h.rolling.lane(l)] {
                bits.extend(v.to_array().map(f64::to_bits));
            }
            for x in [f.normal, f.tangential, h.twist, h.contact_radius, h.unforced_rate] {
                bits.push(x.lane(l).to_bits());
            }
            bits
        })
        .collect()
}

#[test]
fn two_lanes_and_one_give_the_same_bits() {
    let m = Material::new("m", 2500.0, 1e9, 0.3);
    for (k, law) in ContactLaw::COMPILED.into_iter().enumerate() {
        for e in [0.0, 0.3, 0.9] {
            let pair = PairProperties::new(&m, &m, e, 0.5, 0.2, law);
            let mut rng = Rng::new(11 + k as u64);
            for _ in 0..10_000 / 6 {
                let (a, b) = (case(&mut rng), case(&mut rng));
                let two = evaluate::<F2>(law, &pair, &[&a, &b], 1e-6);
                let one = [evaluate::<f64>(law, &pair, &[&a], 1e-6), evaluate::<f64>(law, &pair, &[&b], 1e-6)];
                assert_eq!(two[0], one[0][0], "law {k}, e {e}, lane 0");
                assert_eq!(two[1], one[1][0], "law {k}, e {e}, lane 1");
            }
        }
    }
}
