//! Triangle meshes against the analytic plane they approximate (`docs/physics.md` §6;
//! `docs/parry-surface-contacts.md` §3–4).
//!
//! - A flat mesh gives the same impact as the analytic plane — on a face, exactly on an
//!   axis-aligned edge, on a diagonal edge, on a vertex shared by 8 triangles, and in an
//!   oblique impact that crosses triangles during contact (the tangential history is
//!   matched by normal). Tolerance 1e-9 relative: the contact geometry is the same up to
//!   round-off, so anything larger means a duplicated or lost contact.
//! - A concave 90° corner gives two contacts whose forces equal the two analytic planes'
//!   (1e-9); a convex ridge gives one contact with the edge's normal.
//!
//! Mutation check (by hand, 2026-12-22, issue 23): the local-minimum rule off (`tol2 = 0`: an
//! edge or vertex counted once per triangle): 3 of 4 tests fail.

mod common;
use common::*;
use parry3d_f64::math::Pose;
use sypka::contact::ContactLaw;
use sypka::materials::Material;
use sypka::math::DVec3;
use sypka::surfaces::mesh_shape;
use sypka::world::World;

/// A flat n × n grid of `h`-sized quads at z = 0 from (−n h/2, −n h/2), diagonals alternating.
fn grid(n: usize, h: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut v = Vec::new();
    let o = -(n as f64) * h / 2.0;
    for j in 0..=n {
        for i in 0..=n {
            v.push(DVec3::new(o + i as f64 * h, o + j as f64 * h, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                t.push([a, b, c]);
                t.push([a, c, d]);
            } else {
                t.push([a, b, d]);
                t.push([b, c, d]);
            }
        }
    }
    (v, t)
}

fn materials() -> Vec<Material> {
    vec![Material::new("glass", 2500.0, 4.8e10, 0.2), Material::new("steel", 7800.0, 2.1e11, 0.29)]
}

fn drop_on(mesh: bool, x: DVec3, v: DVec3) -> Impact {
    let mut w = world(materials(), 0.5, 0.3, ContactLaw::default(), 2e-8, DVec3::ZERO);
    if mesh {
        let (vs, ts) = grid(8, 0.005);
        w.surfaces.add("mesh", 1, mesh_shape(vs, ts).unwrap(), Pose::IDENTITY);
    } else {
        add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
    }
    w.add_particle(0, 0.002, x, v, DVec3::ZERO);
    impact(&mut w, 1_000_000)
}

fn same(a: &Impact, b: &Impact) {
    assert!(rel(a.delta_max, b.delta_max) < 1e-9, "δ {} vs {}", a.delta_max, b.delta_max);
    assert!(rel(a.contact_time, b.contact_time) < 1e-9, "tc {} vs {}", a.contact_time, b.contact_time);
    assert!((a.v_out - b.v_out).length() < 1e-9 * b.v_out.length(), "v {} vs {}", a.v_out, b.v_out);
    assert!((a.w_out - b.w_out).length() <= 1e-9 * b.w_out.length().max(1.0), "ω {} vs {}", a.w_out, b.w_out);
}

#[test]
fn flat_mesh_rebounds_like_the_plane() {
    let r = 0.002;
    let z = r + 1e-7;
    let cases = [
        ("face", DVec3::new(0.0012, 0.0031, z)),
        ("axis-aligned edge", DVec3::new(0.0025, 0.0013, z)),
        ("diagonal edge", DVec3::new(0.001, 0.001, z)),
        ("vertex shared by 8", DVec3::new(0.0, 0.0, z)),
        ("vertex shared by 4", DVec3::new(0.005, 0.0, z)),
    ];
    let v = DVec3::new(0.0, 0.0, -1.0);
    for (name, x) in cases {
        let a = drop_on(true, x, v);
        let b = drop_on(false, x, v);
        println!("{name}: mesh e = {:.6}, plane e = {:.6}", a.v_out.z, b.v_out.z);
        same(&a, &b);
    }
    // Oblique, sliding across several triangles during the contact.
    let v = DVec3::new(0.8, 0.3, -0.5);
    let a = drop_on(true, DVec3::new(-0.0001, 0.0, z), v);
    let b = drop_on(false, DVec3::new(-0.0001, 0.0, z), v);
    println!("oblique: mesh v {:?} ω {:?}", a.v_out, a.w_out);
    same(&a, &b);
}

/// A sphere sliding into rolling (stick: the spring carries the force) across triangles under gravity: the same path as on
/// the analytic plane, because its tangential history follows it from triangle to triangle.
#[test]
fn sliding_across_triangles_keeps_history() {
    let run = |mesh: bool| {
        let mut w = world(materials(), 0.5, 0.3, ContactLaw::default(), 1e-6, DVec3::new(0.0, 0.0, -9.81));
        if mesh {
            let (vs, ts) = grid(16, 0.005);
            w.surfaces.add("mesh", 1, mesh_shape(vs, ts).unwrap(), Pose::IDENTITY);
        } else {
            add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
        }
        w.add_particle(0, 0.002, DVec3::new(-0.02, -0.013, 0.002 - 2e-7), DVec3::new(0.2, 0.1, 0.0), DVec3::ZERO);
        for _ in 0..60_000 {
            w.step().unwrap();
        }
        (w.particles.position[0], w.particles.velocity[0], w.particles.angular_velocity[0])
    };
    let (xa, va, wa) = run(true);
    let (xb, vb, wb) = run(false);
    println!("slide: mesh x {xa:?} v {va:?}; plane x {xb:?} v {vb:?}");
    assert!((xa - DVec3::new(-0.02, -0.013, 0.0)).length() > 0.008, "must cross several 5 mm triangles");
    assert!((xa - xb).length() < 1e-9 && (va - vb).length() < 1e-9 * vb.length() && (wa - wb).length() < 1e-9 * wb.length());
}

fn contacts_at(vs: Vec<DVec3>, ts: Vec<[u32; 3]>, x: DVec3) -> (usize, DVec3, World) {
    let mut w = world(materials(), 0.5, 0.3, ContactLaw::default(), 1e-7, DVec3::ZERO);
    w.surfaces.add("mesh", 1, mesh_shape(vs, ts).unwrap(), Pose::IDENTITY);
    w.add_particle(0, 0.005, x, DVec3::ZERO, DVec3::ZERO);
    w.compute_forces();
    (w.stats.surface_contacts, w.particles.force[0], w)
}

#[test]
fn concave_corner_gives_two_contacts() {
    // Floor z = 0 for x ∈ [0, 0.04] and wall x = 0 for z ∈ [0, 0.04], y ∈ [−0.02, 0.02].
    let vs = vec![
        DVec3::new(0.0, -0.02, 0.0),
        DVec3::new(0.04, -0.02, 0.0),
        DVec3::new(0.04, 0.02, 0.0),
        DVec3::new(0.0, 0.02, 0.0),
        DVec3::new(0.0, -0.02, 0.04),
        DVec3::new(0.0, 0.02, 0.04),
    ];
    let ts = vec![[0, 1, 2], [0, 2, 3], [0, 3, 5], [0, 5, 4]];
    let (r, d) = (0.005, 1e-5);
    let (n, f, _) = contacts_at(vs, ts, DVec3::new(r - d, 0.001, r - d));
    let mut w = world(materials(), 0.5, 0.3, ContactLaw::default(), 1e-7, DVec3::ZERO);
    add_plane(&mut w, 1, DVec3::ZERO, DVec3::Z);
    add_plane(&mut w, 1, DVec3::ZERO, DVec3::X);
    w.add_particle(0, r, DVec3::new(r - d, 0.001, r - d), DVec3::ZERO, DVec3::ZERO);
    w.compute_forces();
    println!("corner: {n} contacts, force {f:?} vs planes {:?}", w.particles.force[0]);
    assert_eq!(n, 2);
    assert!((f - w.particles.force[0]).length() < 1e-9 * f.length());
}

#[test]
fn convex_ridge_gives_one_contact() {
    // A roof of two 20° slopes meeting at the ridge x = 0, z = 0.
    let (s, t) = (20f64.to_radians().cos() * 0.02, 20f64.to_radians().sin() * 0.02);
    let vs = vec![
        DVec3::new(-s, -0.02, -t),
        DVec3::new(0.0, -0.02, 0.0),
        DVec3::new(0.0, 0.02, 0.0),
        DVec3::new(-s, 0.02, -t),
        DVec3::new(s, -0.02, -t),
        DVec3::new(s, 0.02, -t),
    ];
    let ts = vec![[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]];
    let (r, d) = (0.005, 1e-5);
    // Above the ridge: one contact on the edge, normal −z.
    let (n, f, _) = contacts_at(vs.clone(), ts.clone(), DVec3::new(0.0, 0.003, r - d));
    let p = sypka::contact::hertz_force(PairE::e_star(), r, d);
    println!("ridge: {n} contact(s), force {f:?}, Hertz {p}");
    assert_eq!(n, 1);
    assert!(rel(f.z, p) < 1e-9 && f.x.abs() < 1e-9 * p);
    // 12° off vertical, still on the edge: one contact along (sin 12°, 0, cos 12°).
    let a = 12f64.to_radians();
    let (n, f, _) = contacts_at(vs, ts, DVec3::new(a.sin(), 0.0, a.cos()) * (r - d));
    assert_eq!(n, 1);
    assert!((f.normalize() - DVec3::new(a.sin(), 0.0, a.cos())).length() < 1e-9);
}

struct PairE;
impl PairE {
    fn e_star() -> f64 {
        let m = materials();
        1.0 / (m[0].normal_compliance() + m[1].normal_compliance())
    }
}
