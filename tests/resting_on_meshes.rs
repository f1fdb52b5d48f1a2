//! A sphere resting on a mesh stays on it as on the plane it approximates: on a vertex
//! shared by 4, 6 and 8 triangles, on an edge, and sliding slowly across a fine and a
//! coarse plate (`docs/physics.md` §6).
//!
//! Expected: the analytic plane's rest, the Hertz static overlap δ₀ = (m g / ((4/3) E* √R))^(2/3)
//! and a normal force m g. Tolerances: the overlap within 1e-6 R of δ₀ and the surface's
//! normal force within 0.1 % of m g (the resting contact's wobble after 10 s is below
//! 1e-9 of both; the bounds leave room for the step-to-step noise of sliding across
//! triangles). Fails on a merge rule that loses the contact off a vertex (the sphere falls
//! through: the overlap grows without bound) or counts a vertex twice (twice the force,
//! overlap 2^(2/3) δ₀ smaller).
//!
//! Mutation check (by hand, 2026-12-22, issue 23): 2× Hertz stiffness: 5 of 5 tests fail; a =
//! √δ (the missing √R*): 5 of 5 fail; the mesh's local-minimum rule off (`tol2 = 0`: a vertex
//! counted once per triangle): 1 of 5 fails.

mod common;
use common::*;
use sypka::contact::ContactLaw;
use sypka::materials::Material;
use sypka::math::DVec3;
use sypka::surfaces::mesh_shape;
use sypka::world::World;

const R: f64 = 0.05;
const G: f64 = 9.81;

fn mats() -> Vec<Material> {
    vec![Material::new("glass", 2500.0, 4.8e10, 0.2), Material::new("steel", 7800.0, 2.1e11, 0.29)]
}

/// A regular fan of `n` triangles around the vertex at the origin, radius 0.3 m, turned by
/// `turn` rad.
fn fan(n: usize, turn: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut v = vec![DVec3::ZERO];
    for k in 0..n {
        let a = turn + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        v.push(DVec3::new(0.3 * a.cos(), 0.3 * a.sin(), 0.0));
    }
    let t = (0..n as u32).map(|k| [0, 1 + k, 1 + (k + 1) % n as u32]).collect();
    (v, t)
}

/// A square plate of side 2 m in `cells` × `cells` squares, each split along a diagonal.
fn plate(cells: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let (mut v, mut t) = (Vec::new(), Vec::new());
    let h = 2.0 / cells as f64;
    for j in 0..=cells {
        for i in 0..=cells {
            v.push(DVec3::new(-1.0 + h * i as f64, -1.0 + h * j as f64, 0.0));
        }
    }
    let at = |i: usize, j: usize| (j * (cells + 1) + i) as u32;
    for j in 0..cells {
        for i in 0..cells {
            t.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            t.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    (v, t)
}

/// A glass sphere set at rest at the static overlap above (x, y) on the mesh (or the plane
/// z = 0 when `mesh` is `None`), with horizontal velocity `v` and friction `mu`.
fn resting(mesh: Option<(Vec<DVec3>, Vec<[u32; 3]>)>, x: f64, y: f64, v: f64, mu: f64) -> World {
    let mut w = world(mats(), 0.5, mu, ContactLaw::default(), 0.0, DVec3::new(0.0, 0.0, -G));
    let dt = 0.2 * w.materials[0].rayleigh_time_step(R);
    w.dt = dt;
    match mesh {
        Some((vs, ts)) => {
            w.surfaces.add("mesh", 1, mesh_shape(vs, ts).unwrap(), Default::default());
        }
        None => add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z),
    }
    let d0 = resting_overlap(&w, R, 2500.0, G);
    w.add_particle(0, R, DVec3::new(x, y, R - d0), DVec3::new(v, 0.0, 0.0), DVec3::ZERO);
    w
}

/// Steps `w` for `seconds`, and returns the largest deviation of the overlap from δ₀ (m)
/// and of the surface's normal force from m g (relative), over the last half.
fn rest_for(w: &mut World, seconds: f64) -> (f64, f64) {
    let d0 = resting_overlap(w, R, 2500.0, G);
    let mg = w.particles.mass[0] * G;
    let steps = (seconds / w.dt) as usize;
    let (mut dd, mut df) = (0.0f64, 0.0f64);
    for k in 0..steps {
        w.step().expect("stable");
        if k > steps / 2 {
            let delta = R - w.particles.position[0].z;
            dd = dd.max((delta - d0).abs());
            df = df.max((w.surface_loads[0].normal_force - mg).abs() / mg);
        }
    }
    (dd, df)
}

fn assert_rests(name: &str, (dd, df): (f64, f64)) {
    println!("{name}: overlap off δ₀ by {:.3e} R, normal force off m g by {:.3e}", dd / R, df);
    assert!(dd < 1e-6 * R, "{name}: overlap off by {dd} m");
    assert!(df < 1e-3, "{name}: normal force off by {df}");
}

#[test]
fn resting_on_the_plane() {
    assert_rests("plane", rest_for(&mut resting(None, 0.0, 0.0, 0.0, 0.3), 10.0));
}

#[test]
fn resting_on_vertices_of_4_6_and_8_triangles() {
    for n in [4, 6, 8] {
        // A hair off the vertex, as a sphere that drifted there.
        let mut w = resting(Some(fan(n, 0.1)), 1e-12, 4.5e-10, 0.0, 0.3);
        assert_rests(&format!("vertex of {n}"), rest_for(&mut w, 10.0));
        assert_eq!(w.stats.surface_contacts, 1, "one contact on the vertex of {n}");
    }
}

#[test]
fn resting_on_an_edge() {
    let mut w = resting(Some(plate(2)), 0.5, 0.5 + 1e-10, 0.0, 0.3);
    assert_rests("edge", rest_for(&mut w, 10.0));
    assert_eq!(w.stats.surface_contacts, 1);
}

#[test]
fn sliding_across_fine_and_coarse_plates() {
    // Frictionless, at 2 cm/s along a line through vertices, edges and faces.
    for cells in [2, 40] {
        let mut w = resting(Some(plate(cells)), -0.4, 0.0, 0.02, 0.0);
        assert_rests(&format!("sliding on {cells}×{cells}"), rest_for(&mut w, 10.0));
        assert!((w.particles.velocity[0].x - 0.02).abs() < 1e-6, "speed {}", w.particles.velocity[0].x);
    }
}

/// A sphere rolling at 2 cm/s (μ 0.3) across the seam of two plates butted together, and
/// of a plate and a box whose top is the plate's plane: one contact on the seam, the
/// normal force (summed over both surfaces) m g within 0.1 % at every step.
#[test]
fn rolling_across_a_seam_between_two_surfaces() {
    use parry3d_f64::math::Pose;
    use sypka::surfaces::SurfaceShape;
    let half_plate = |x0: f64| {
        let v = vec![DVec3::new(x0, -1.0, 0.0), DVec3::new(x0 + 1.0, -1.0, 0.0), DVec3::new(x0 + 1.0, 1.0, 0.0), DVec3::new(x0, 1.0, 0.0)];
        mesh_shape(v, vec![[0, 1, 2], [0, 2, 3]]).unwrap()
    };
    for with_box in [false, true] {
        let mut w = world(mats(), 0.5, 0.3, ContactLaw::default(), 0.0, DVec3::new(0.0, 0.0, -G));
        w.dt = 0.2 * w.materials[0].rayleigh_time_step(R);
        w.surfaces.add("left", 1, half_plate(-1.0), Default::default());
        if with_box {
            let b = SurfaceShape::Box { half_extents: DVec3::new(0.5, 1.0, 0.1) };
            w.surfaces.add("right", 1, b, Pose::from_parts(DVec3::new(0.5, 0.0, -0.1), Default::default()));
        } else {
            w.surfaces.add("right", 1, half_plate(0.0), Default::default());
        }
        let d0 = resting_overlap(&w, R, 2500.0, G);
        let v = 0.02;
        w.add_particle(0, R, DVec3::new(-0.01, 0.0, R - d0), DVec3::new(v, 0.0, 0.0), DVec3::new(0.0, v / R, 0.0));
        let mg = w.particles.mass[0] * G;
        let (mut worst, mut both) = (0.0f64, 0usize);
        for _ in 0..(1.0 / w.dt) as usize {
            w.step().expect("stable");
            let p: f64 = w.surface_loads.iter().map(|l| l.normal_force).sum();
            worst = worst.max((p - mg).abs() / mg);
            both = both.max(w.stats.surface_contacts);
        }
        println!(
            "seam (box: {with_box}): normal force off m g by {worst:.3e}, at most {both} contact(s), x {:.4}",
            w.particles.position[0].x
        );
        assert!(w.particles.position[0].x > 0.005, "the sphere crossed the seam");
        assert!(worst < 1e-3, "normal force off by {worst}");
        assert_eq!(both, 1);
    }
}
