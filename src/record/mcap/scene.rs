//! Scene drawing for Foxglove: the surfaces (planes, boxes and belts, cylinders, meshes) and
//! their motion, the particles with their colour legend, the force network and the wear map.

use super::convert::{pose, stamp};
use crate::math::{DQuat, DVec3};
use crate::record::{category, id_color, ramp, BeltLoop, ColorBy, Frame, Style, SurfaceGeometry, SurfacePose};
use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate,
    SpherePrimitive, TextPrimitive, TriangleListPrimitive, Vector3,
};

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn entity(id: &str, t: f64) -> SceneEntity {
    SceneEntity { timestamp: Some(stamp(t)), frame_id: "world".into(), id: id.into(), frame_locked: true, ..Default::default() }
}

/// Draws surfaces, particles and the wear map from the scene and the run's style.
pub(super) struct Drawer {
    surfaces: Vec<SurfaceGeometry>,
    reference: Vec<SurfacePose>,
    style: Style,
    present: Vec<bool>,
    wear_mesh: Vec<WearMesh>,
    line_width: f64,
}

/// What the wear map of one mesh needs that does not change: triangle areas (m²), the
/// drawn points (each triangle 1 mm off both faces of the two-sided liner, so that it shows
/// over /geometry; 6 points per triangle) and the label's place (m: 5 cm above the
/// highest vertex, over the vertex centroid, so that it does not hide the flow).
#[derive(Default)]
struct WearMesh {
    area: Vec<f64>,
    points: Vec<Point3>,
    centre: DVec3,
}

impl WearMesh {
    fn of(g: &SurfaceGeometry) -> Self {
        let Some((vertices, triangles)) = g.liner() else { return WearMesh::default() };
        let mut m = WearMesh { points: Vec::with_capacity(6 * triangles.len()), ..Default::default() };
        for t in triangles {
            let (a, b, c) = (vertices[t[0] as usize], vertices[t[1] as usize], vertices[t[2] as usize]);
            m.area.push(0.5 * (b - a).cross(c - a).length());
            let n = (b - a).cross(c - a).normalize_or_zero() * 1e-3;
            for side in [n, -n] {
                for p in [a, b, c] {
                    let p = p + side;
                    m.points.push(Point3 { x: p.x, y: p.y, z: p.z });
                }
            }
        }
        let centroid = vertices.iter().fold(DVec3::ZERO, |a, v| a + *v) / vertices.len().max(1) as f64;
        let top = vertices.iter().map(|v| v.z).fold(f64::NEG_INFINITY, f64::max);
        m.centre = DVec3::new(centroid.x, centroid.y, top + 0.05);
        m
    }
}

/// A conveyor's stripes at `t`: cross-belt lines every 0.25 m round its loop, 2 mm off its
/// outer face, travelling at the belt's speed.
fn belt_stripes(name: &str, b: &BeltLoop, t: f64) -> SceneEntity {
    let c = &b.conveyor;
    let length = c.loop_length();
    let n = (length / 0.25).round().max(1.0);
    let spacing = length / n;
    let shift = (b.speed * t).rem_euclid(spacing);
    let q = DQuat::from_array(b.rotation);
    let mut points = Vec::new();
    for k in 0..n as usize {
        let section = c.section(shift + k as f64 * spacing, 2e-3);
        for w in section.windows(2) {
            for p in w {
                let p = b.translation + q * *p;
                points.push(Point3 { x: p.x, y: p.y, z: p.z });
            }
        }
    }
    let mut e = entity(&format!("{name}:stripes"), t);
    e.lines.push(LinePrimitive {
        r#type: 2,
        pose: Some(pose(DVec3::ZERO, DQuat::IDENTITY)),
        thickness: 0.02,
        scale_invariant: false,
        points,
        color: color(0.95, 0.75, 0.2, 1.0),
        colors: vec![],
        indices: vec![],
    });
    e
}

fn rgba(c: [f64; 3], a: f64) -> Option<Color> {
    color(c[0], c[1], c[2], a)
}

/// A dark billboard text of `size` px at `at`.
fn label(at: DVec3, size: f64, text: String) -> TextPrimitive {
    TextPrimitive {
        pose: Some(pose(at, DQuat::IDENTITY)),
        billboard: true,
        font_size: size,
        scale_invariant: true,
        color: color(0.1, 0.1, 0.1, 1.0),
        text,
    }
}

fn f32r(x: f64) -> f64 {
    x as f32 as f64
}

impl Drawer {
    pub(super) fn new(surfaces: Vec<SurfaceGeometry>, reference: Vec<SurfacePose>, style: Style) -> Self {
        let wear_mesh = surfaces.iter().map(WearMesh::of).collect();
        let present = vec![true; surfaces.len()];
        let line_width = 0.15 * style.size_range.0.max(1e-4);
        Drawer { surfaces, reference, style, present, wear_mesh, line_width }
    }

    /// The rigid motion from a surface's reference pose to `now`.
    fn delta(&self, index: usize, now: &SurfacePose) -> (DVec3, DQuat) {
        let Some(r0) = self.reference.get(index) else { return (DVec3::ZERO, DQuat::IDENTITY) };
        let dq = DQuat::from_array(now.rotation) * DQuat::from_array(r0.rotation).inverse();
        (now.translation - dq * r0.translation, dq)
    }

    /// One surface's entities at `t`, moved by `delta`; belts get stripes that travel with
    /// the belt, cylinders a marker line that shows their rotation.
    fn surface_entities(&self, k: usize, t: f64, delta: (DVec3, DQuat)) -> Vec<SceneEntity> {
        let (dt, dq) = delta;
        let mv = |p: DVec3, q: DQuat| (dq * p + dt, dq * q);
        let mut out = Vec::new();
        match &self.surfaces[k] {
            SurfaceGeometry::Plane { name, point, normal, extent } => {
                let thick = 1e-3 * extent;
                let (p, q) = mv(*point - *normal * (0.5 * thick), DQuat::from_rotation_arc(DVec3::Z, *normal));
                let mut e = entity(name, t);
                e.cubes.push(CubePrimitive {
                    pose: Some(pose(p, q)),
                    size: Some(Vector3 { x: 2.0 * extent, y: 2.0 * extent, z: thick }),
                    color: color(0.45, 0.47, 0.5, 0.6),
                });
                out.push(e);
            }
            SurfaceGeometry::Box { name, belt, center, rotation, size } => {
                let (p, q) = mv(*center, DQuat::from_array(*rotation));
                let mut e = entity(name, t);
                let c = if belt.is_some() { color(0.18, 0.18, 0.2, 0.9) } else { color(0.5, 0.52, 0.55, 0.55) };
                e.cubes.push(CubePrimitive { pose: Some(pose(p, q)), size: Some(Vector3 { x: size.x, y: size.y, z: size.z }), color: c });
                out.push(e);
                if let Some(v) = belt {
                    let v_local = q.inverse() * *v;
                    let spacing = 0.25f64.min(0.5 * size.x.max(1e-9));
                    let n = (size.x / spacing).floor() as i64;
                    let shift = (v_local.x * t).rem_euclid(spacing);
                    let mut st = entity(&format!("{name}:stripes"), t);
                    for i in 0..n {
                        let x = -0.5 * size.x + shift + i as f64 * spacing;
                        if x > 0.5 * size.x {
                            continue;
                        }
                        let local = DVec3::new(x, 0.0, 0.5 * size.z + 1e-3);
                        st.cubes.push(CubePrimitive {
                            pose: Some(pose(p + q * local, q)),
                            size: Some(Vector3 { x: 0.02, y: 0.95 * size.y, z: 0.002 }),
                            color: color(0.95, 0.75, 0.2, 1.0),
                        });
                    }
                    out.push(st);
                }
            }
            SurfaceGeometry::Cylinder { name, base, axis, radius, height, inside } => {
                let (p, q) = mv(*base + *axis * (0.5 * height), DQuat::from_rotation_arc(DVec3::Z, *axis));
                let mut e = entity(name, t);
                e.cylinders.push(CylinderPrimitive {
                    pose: Some(pose(p, q)),
                    size: Some(Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: *height }),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: color(0.55, 0.57, 0.6, if *inside { 0.25 } else { 1.0 }),
                });
                e.cubes.push(CubePrimitive {
                    pose: Some(pose(p + q * DVec3::new(*radius, 0.0, 0.0), q)),
                    size: Some(Vector3 { x: 0.02 * radius, y: 0.08 * radius, z: 1.01 * height }),
                    color: color(0.95, 0.75, 0.2, 1.0),
                });
                out.push(e);
            }
            SurfaceGeometry::Mesh { name, vertices, triangles, belt } => {
                if let Some(b) = belt {
                    out.push(belt_stripes(name, b, t));
                }
                let mut e = entity(name, t);
                e.triangles.push(TriangleListPrimitive {
                    pose: Some(pose(dt, dq)),
                    points: vertices.iter().map(|v| Point3 { x: v.x, y: v.y, z: v.z }).collect(),
                    color: if belt.is_some() { color(0.18, 0.18, 0.2, 0.9) } else { color(0.35, 0.45, 0.6, 0.45) },
                    colors: vec![],
                    indices: triangles.iter().flatten().copied().collect(),
                });
                out.push(e);
            }
        }
        out
    }

    /// Every surface at its reference pose (as set up), stamped `time` (s).
    pub(super) fn geometry(&self, time: f64) -> SceneUpdate {
        let ident = (DVec3::ZERO, DQuat::IDENTITY);
        SceneUpdate { deletions: vec![], entities: (0..self.surfaces.len()).flat_map(|k| self.surface_entities(k, time, ident)).collect() }
    }

    /// The moving and time-windowed surfaces at this frame (`None`: nothing moves).
    pub(super) fn moving(&mut self, f: &Frame) -> Option<SceneUpdate> {
        if f.surfaces.is_empty() {
            return None;
        }
        let mut u = SceneUpdate { deletions: vec![], entities: vec![] };
        for sp in &f.surfaces {
            let k = sp.index;
            if k >= self.surfaces.len() {
                continue;
            }
            if !sp.present {
                if self.present[k] {
                    for e in self.surface_entities(k, f.time, (DVec3::ZERO, DQuat::IDENTITY)) {
                        u.deletions.push(SceneEntityDeletion { timestamp: Some(stamp(f.time)), r#type: 0, id: e.id });
                    }
                    self.present[k] = false;
                }
                continue;
            }
            self.present[k] = true;
            if let SurfaceGeometry::Mesh { name, belt: Some(b), .. } = &self.surfaces[k] {
                // A conveyor stays put: only its stripes move.
                u.entities.push(belt_stripes(name, b, f.time));
                continue;
            }
            let d = self.delta(k, sp);
            u.entities.extend(self.surface_entities(k, f.time, d));
        }
        Some(u)
    }

    fn particle_color(&self, f: &Frame, i: usize) -> [f64; 3] {
        let st = &self.style;
        match st.color_by {
            ColorBy::Speed => ramp(f.velocity[i].length() / st.speed_scale.max(1e-12)),
            ColorBy::Material => category(f.material[i] as usize),
            ColorBy::Size => {
                let (a, b) = st.size_range;
                ramp(if b > a { (f.radius[i] - a) / (b - a) } else { 0.5 })
            }
            // A clump in one colour: its body id.
            ColorBy::Id => id_color(f.body.get(i).copied().unwrap_or(f.id[i])),
        }
    }

    fn legend(&self) -> String {
        let st = &self.style;
        match st.color_by {
            ColorBy::Speed => format!("colour: speed, blue 0 → red {:.2} m/s", st.speed_scale),
            ColorBy::Size => format!("colour: radius, blue {:.1} mm → red {:.1} mm", st.size_range.0 * 1e3, st.size_range.1 * 1e3),
            ColorBy::Id => "colour: particle id".into(),
            ColorBy::Material => {
                let names = ["blue", "orange", "red", "teal", "green", "yellow", "purple", "pink", "brown", "grey"];
                let parts: Vec<String> = st.materials.iter().enumerate().map(|(k, m)| format!("{m} = {}", names[k % 10])).collect();
                format!("colour: material, {}", parts.join(", "))
            }
        }
    }

    pub(super) fn particles(&self, f: &Frame) -> SceneUpdate {
        let mut e = entity("particles", f.time);
        e.spheres = (0..f.position.len())
            .map(|i| {
                let (p, d) = (f.position[i], 2.0 * f.radius[i]);
                SpherePrimitive {
                    pose: Some(Pose {
                        position: Some(Vector3 { x: f32r(p.x), y: f32r(p.y), z: f32r(p.z) }),
                        orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
                    }),
                    size: Some(Vector3 { x: f32r(d), y: f32r(d), z: f32r(d) }),
                    color: rgba(self.particle_color(f, i), 1.0),
                }
            })
            .collect();
        let mut legend = entity("legend", f.time);
        let top = f.position.iter().zip(&f.radius).map(|(p, r)| p.z + r).fold(f64::NEG_INFINITY, f64::max);
        let x0 = f.position.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        let y0 = f.position.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
        let at = if top.is_finite() { DVec3::new(x0, y0, top + 0.02) } else { DVec3::ZERO };
        legend.texts.push(label(at, 14.0, self.legend()));
        SceneUpdate { deletions: vec![], entities: vec![e, legend] }
    }

    /// `/contacts`: the force network as line segments between contacting centres, in four
    /// force classes (quartiles of the frame's strongest force) drawn thicker and redder
    /// (widths in metres, 0.15–0.6 of the smallest radius).
    pub(super) fn contacts(&self, f: &Frame) -> SceneUpdate {
        let mut e = entity("contacts", f.time);
        let fmax = f.contacts.iter().map(|c| c.2).fold(0.0, f64::max);
        for class in 0..4 {
            let (lo, hi) = (class as f64 / 4.0, (class + 1) as f64 / 4.0);
            let mut points = Vec::new();
            for (a, b, p) in &f.contacts {
                let s = if fmax > 0.0 { p / fmax } else { 0.0 };
                if (s > lo || class == 0) && (s <= hi || class == 3) {
                    points.push(Point3 { x: a.x, y: a.y, z: a.z });
                    points.push(Point3 { x: b.x, y: b.y, z: b.z });
                }
            }
            if points.is_empty() {
                continue;
            }
            e.lines.push(LinePrimitive {
                r#type: 2,
                pose: Some(pose(DVec3::ZERO, DQuat::IDENTITY)),
                thickness: self.line_width * (1.0 + class as f64),
                scale_invariant: false,
                points,
                color: rgba(ramp(hi), 1.0),
                colors: vec![],
                indices: vec![],
            });
        }
        SceneUpdate { deletions: vec![], entities: vec![e] }
    }

    /// `/surfaces/wear`: every surface's liner triangles that have taken load, coloured by
    /// Archard wear depth k·W_shear/(H·A) where its material has a wear law, else by shear
    /// work per area.
    pub(super) fn wear(&self, f: &Frame) -> Option<SceneUpdate> {
        if f.wear.is_empty() {
            return None;
        }
        let mut u = SceneUpdate { deletions: vec![], entities: vec![] };
        for (k, w) in &f.wear {
            let Some(name) = self.surfaces.get(*k).map(|g| g.name()) else { continue };
            let mesh = &self.wear_mesh[*k];
            if mesh.area.len() != w.len() {
                continue;
            }
            let law = self.style.wear_law.get(*k).copied().flatten();
            let value = wear_values(w, &mesh.area, law);
            let vmax = value.iter().cloned().fold(0.0, f64::max);
            if vmax <= 0.0 {
                continue;
            }
            let mut e = entity(&format!("{name}:wear"), f.time);
            // Only the triangles that have taken load: the rest show as /geometry.
            let (mut points, mut colors) = (Vec::new(), Vec::new());
            for (t, v) in value.iter().enumerate().filter(|(_, v)| **v > 0.0) {
                let c = ramp((v / vmax).sqrt());
                points.extend_from_slice(&mesh.points[6 * t..6 * t + 6]);
                colors.extend(std::iter::repeat_n(Color { r: c[0], g: c[1], b: c[2], a: 0.8 }, 6));
            }
            e.triangles.push(TriangleListPrimitive {
                pose: Some(pose(DVec3::ZERO, DQuat::IDENTITY)),
                points,
                color: None,
                colors,
                indices: vec![],
            });
            let what = if law.is_some() { format!("wear depth, max {vmax:.3e} m") } else { format!("shear work, max {vmax:.3e} J/m²") };
            e.texts.push(label(mesh.centre, 12.0, format!("{name}: {what}")));
            u.entities.push(e);
        }
        Some(u)
    }
}

/// Per-triangle load-map values: Archard wear depth k·W/(H·A) (m) with a wear law
/// (k −, H Pa), else shear work per area W/A (J/m²). `w` holds (shear work, impact
/// energy) per triangle, `area` the triangle areas (m²).
///
/// # Example
/// ```
/// use sypka::world::TriangleWear;
/// let w = TriangleWear { shear_work: 2.0, ..TriangleWear::default() };
/// let v = sypka::record::wear_values(&[w], &[0.5], Some((1e-4, 1e9)));
/// assert!((v[0] - 1e-4 * 2.0 / (1e9 * 0.5)).abs() < 1e-24);
/// ```
pub fn wear_values(w: &[crate::world::TriangleWear], area: &[f64], law: Option<(f64, f64)>) -> Vec<f64> {
    w.iter()
        .zip(area)
        .map(|(x, a)| match law {
            Some((k, h)) => k * x.shear_work / (h * a.max(1e-30)),
            None => x.shear_work / a.max(1e-30),
        })
        .collect()
}
