//! The set of working surfaces, kept in rapier's body and collider sets.

use super::{Active, MeshScratch, Motion, SurfaceContact, SurfaceShape};
use crate::math::{DQuat, DVec3};
use parry3d_f64::math::Pose;
use parry3d_f64::shape::{SharedShape, TriMesh, TriMeshFlags};
use rapier3d_f64::prelude::{ColliderBuilder, ColliderHandle, ColliderSet, RigidBodyBuilder, RigidBodyHandle, RigidBodySet};

/// One working surface: a name, a material, a shape and the rapier body holding its pose.
#[derive(Clone)]
pub struct WorkingSurface {
    /// Name from the scenario (topic and log names).
    pub name: String,
    /// Index of its material.
    pub material: u16,
    /// Geometry in the local frame.
    pub shape: SurfaceShape,
    /// rapier body (fixed for static surfaces).
    pub body: RigidBodyHandle,
    /// rapier collider on that body.
    pub collider: ColliderHandle,
    /// World pose of the local frame at the current time (the rapier body follows it).
    pub pose: Pose,
    /// Pose at t = 0.
    pub initial_pose: Pose,
    /// Prescribed motion.
    pub motion: Motion,
    /// When the surface exists.
    pub active: Active,
    /// Whether it exists now.
    pub present: bool,
    /// World bounding box (min, max), m; `None` for planes (unbounded).
    pub aabb: Option<(DVec3, DVec3)>,
    /// The local z axis in world coordinates (a plane's free-side normal), kept with `pose`.
    pub up: DVec3,
}

impl WorkingSurface {
    /// A rotating surface's axis point and the distance from it to the farthest corner of
    /// its bounding box, m (`None` when it does not rotate or is unbounded).
    pub fn reach_from_axis(&self) -> Option<(DVec3, f64)> {
        match (self.motion, self.aabb) {
            (Motion::Rotating { axis_point, .. }, Some((lo, hi))) => {
                Some((axis_point, (lo - axis_point).abs().max((hi - axis_point).abs()).length()))
            }
            _ => None,
        }
    }

    /// True when a sphere (centre `c`, radius `r`, m) lies wholly outside the bounding box
    /// (never for a plane, which has none).
    #[inline]
    pub fn beyond_box(&self, c: DVec3, r: f64) -> bool {
        self.aabb.is_some_and(|(lo, hi)| {
            c.x + r < lo.x || c.y + r < lo.y || c.z + r < lo.z || c.x - r > hi.x || c.y - r > hi.y || c.z - r > hi.z
        })
    }

    /// For a plane: the height (m) of `c` above it and its free-side unit normal.
    #[inline]
    pub fn plane_height(&self, c: DVec3) -> (f64, DVec3) {
        ((c - self.pose.translation).dot(self.up), self.up)
    }
}

/// All working surfaces of a world.
#[derive(Default)]
pub struct SurfaceSet {
    /// rapier bodies of the surfaces.
    pub bodies: RigidBodySet,
    /// rapier colliders of the surfaces.
    pub colliders: ColliderSet,
    /// The surfaces, in scenario order.
    pub surfaces: Vec<WorkingSurface>,
}

impl SurfaceSet {
    /// Adds a surface with the local-frame shape `shape` at world `pose`; returns its index.
    pub fn add(&mut self, name: &str, material: u16, shape: SurfaceShape, pose: Pose) -> usize {
        self.add_moving(name, material, shape, pose, Motion::Fixed, Active::default())
    }

    /// Adds a surface with a prescribed motion and time window; moving surfaces are kinematic
    /// rapier bodies whose poses are set every step.
    pub fn add_moving(&mut self, name: &str, material: u16, shape: SurfaceShape, pose: Pose, motion: Motion, active: Active) -> usize {
        let builder = match motion {
            m if m.moves_pose() => RigidBodyBuilder::kinematic_position_based(),
            _ => RigidBodyBuilder::fixed(),
        };
        let body = self.bodies.insert(builder.pose(pose));
        let builder = match &shape {
            SurfaceShape::Plane => ColliderBuilder::new(SharedShape::halfspace(DVec3::Z)),
            SurfaceShape::Box { half_extents } => ColliderBuilder::cuboid(half_extents.x, half_extents.y, half_extents.z),
            SurfaceShape::Cylinder { radius, height, .. } => ColliderBuilder::cylinder(0.5 * height, *radius)
                .position(Pose::from_parts(DVec3::new(0.0, 0.0, 0.5 * height), DQuat::from_rotation_arc(DVec3::Y, DVec3::Z))),
            SurfaceShape::Mesh(mesh) => ColliderBuilder::new(mesh.clone()),
        };
        let collider = self.colliders.insert_with_parent(builder.user_data(self.surfaces.len() as u128), body, &mut self.bodies);
        let mut s = WorkingSurface {
            name: name.into(),
            material,
            shape,
            body,
            collider,
            pose,
            initial_pose: pose,
            motion,
            active,
            present: active.contains(0.0),
            aabb: None,
            up: pose.rotation * DVec3::Z,
        };
        s.aabb = world_aabb(&s);
        self.surfaces.push(s);
        self.surfaces.len() - 1
    }

    /// The fastest point of any surface, m/s (a rotating one's at the farthest corner of its
    /// bounding box from the axis point; an unbounded rotating plane counts as still).
    pub fn fastest_speed(&self) -> f64 {
        let speed = |s: &WorkingSurface| s.motion.max_speed(s.reach_from_axis().map_or(0.0, |(_, reach)| reach));
        self.surfaces.iter().map(speed).fold(0.0, f64::max)
    }

    /// Number of surfaces.
    pub fn len(&self) -> usize {
        self.surfaces.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.surfaces.is_empty()
    }

    /// Moves every surface to its pose at time `t` (s): kinematic rapier bodies and their
    /// colliders are set, and the cached pose and bounding box follow.
    pub fn update(&mut self, t: f64) {
        for s in &mut self.surfaces {
            s.present = s.active.contains(t);
            if !s.motion.moves_pose() {
                continue;
            }
            let pose = s.motion.pose_at(&s.initial_pose, t);
            if let Some(b) = self.bodies.get_mut(s.body) {
                b.set_next_kinematic_position(pose);
                b.set_position(pose, false);
            }
            if let Some(c) = self.colliders.get_mut(s.collider) {
                let local = c.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
                c.set_position(pose * local);
            }
            s.pose = pose;
            s.up = pose.rotation * DVec3::Z;
            s.aabb = world_aabb(s);
        }
    }

    /// Appends to `out` the surfaces a sphere (centre `c`, radius `r`, m) may touch, in
    /// order: a translating surface always, a rotating one when the sphere reaches into the
    /// ball about its axis point that holds it at every angle, an absent one always (it may
    /// appear), any other when the sphere touches it ([`SurfaceSet::contacts`]: bounding
    /// box, then the shape): most particles are then left with no candidate, and the contact
    /// pass skips them (`docs/performance.md`, "surface candidates").
    pub fn candidates(&self, c: DVec3, r: f64, (mesh, found): &mut (MeshScratch, Vec<SurfaceContact>), out: &mut Vec<u16>) {
        for (k, s) in self.surfaces.iter().enumerate() {
            let near = !s.present
                || match (s.motion, s.reach_from_axis()) {
                    // Its points keep their distances to the axis point: within the farthest
                    // corner of its bounding box (none: unbounded, always a candidate).
                    (Motion::Rotating { .. }, Some((axis_point, reach))) => {
                        let reach = reach + r;
                        c.distance_squared(axis_point) < reach * reach
                    }
                    (motion, _) if motion.moves_pose() => true,
                    _ => {
                        !s.beyond_box(c, r) && {
                            found.clear();
                            self.contacts(k, c, r, mesh, found);
                            !found.is_empty()
                        }
                    }
                };
            if near {
                out.push(k as u16);
            }
        }
    }

    /// Appends the world-frame contacts of a sphere (centre `c`, radius `r`, m) with
    /// surface `s` to `out` (normals rotated to world, points transformed).
    #[inline]
    pub fn contacts(&self, s: usize, c: DVec3, r: f64, scratch: &mut MeshScratch, out: &mut Vec<SurfaceContact>) {
        self.contacts_within(s, c, r, 0.0, scratch, out);
    }

    /// [`SurfaceSet::contacts`] also for the patches up to `margin` (m) beyond the sphere,
    /// their overlap `delta` negative (the sphere's gap to them).
    #[inline]
    pub fn contacts_within(&self, s: usize, c: DVec3, r: f64, margin: f64, scratch: &mut MeshScratch, out: &mut Vec<SurfaceContact>) {
        let start = out.len();
        self.contacts_of_sphere(s, c, r + margin, scratch, out);
        if margin > 0.0 {
            for k in &mut out[start..] {
                k.delta -= margin;
            }
        }
    }

    #[inline]
    fn contacts_of_sphere(&self, s: usize, c: DVec3, r: f64, scratch: &mut MeshScratch, out: &mut Vec<SurfaceContact>) {
        let surf = &self.surfaces[s];
        if !surf.present {
            return;
        }
        if surf.beyond_box(c, r) {
            return;
        }
        if let SurfaceShape::Plane = surf.shape {
            // The half-space directly in world coordinates: one rotation instead of three.
            let (h, up) = surf.plane_height(c);
            if h < r {
                out.push(SurfaceContact { normal: -up, delta: r - h, point: c - up * h, curvature: 0.0, feature: 0 });
            }
            return;
        }
        let start = out.len();
        surf.shape.contacts(surf.pose.inverse_transform_point(c), r, scratch, out);
        for k in &mut out[start..] {
            k.normal = surf.pose.rotation * k.normal;
            k.point = surf.pose.transform_point(k.point);
        }
    }
}

/// Builds a mesh shape from vertices and triangles (the rule of `mesh_contacts` needs no
/// topology flags: it works on unwelded STL soups).
pub fn mesh_shape(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<SurfaceShape, String> {
    let mesh = TriMesh::with_flags(vertices, triangles, TriMeshFlags::empty()).map_err(|e| format!("{e:?}"))?;
    Ok(SurfaceShape::Mesh(SharedShape::new(mesh)))
}

fn world_aabb(s: &WorkingSurface) -> Option<(DVec3, DVec3)> {
    let (lo, hi) = s.shape.local_aabb()?;
    let mut wlo = DVec3::splat(f64::INFINITY);
    let mut whi = DVec3::splat(f64::NEG_INFINITY);
    for k in 0..8 {
        let p =
            DVec3::new(if k & 1 == 0 { lo.x } else { hi.x }, if k & 2 == 0 { lo.y } else { hi.y }, if k & 4 == 0 { lo.z } else { hi.z });
        let w = s.pose.transform_point(p);
        wlo = wlo.min(w);
        whi = whi.max(w);
    }
    Some((wlo, whi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sphere is a candidate of a mesh exactly when it touches one of its triangles (not
    /// merely its bounding box), of a fixed plane when it crosses it, and of a rotating
    /// surface when it reaches into the ball the surface sweeps: a triangle in z = 0
    /// spanning (0..1, 0..1), a 10 mm sphere (grown radius) at heights 9 and 11 mm above it,
    /// in the bounding box's corner beyond the triangle's hypotenuse (0.57 m from the
    /// triangle), 5 mm above a plane 1 m below, and beside a spinning cube.
    #[test]
    fn candidates_are_the_surfaces_the_grown_sphere_touches() {
        let mut set = SurfaceSet::default();
        let tri = mesh_shape(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]).unwrap();
        set.add("tri", 0, tri, Pose::IDENTITY);
        set.add("floor", 0, SurfaceShape::Plane, Pose::from_parts(DVec3::new(0.0, 0.0, -1.0), DQuat::IDENTITY));
        let spin = crate::surfaces::Motion::Rotating { axis_point: DVec3::splat(50.0), axis: DVec3::Z, angular_velocity: 1.0 };
        set.add_moving(
            "far",
            0,
            SurfaceShape::Box { half_extents: DVec3::splat(0.1) },
            Pose::from_parts(DVec3::splat(50.0), DQuat::IDENTITY),
            spin,
            Active::default(),
        );
        let mut scratch = (MeshScratch::default(), Vec::new());
        let of = |c: DVec3, r: f64, scratch: &mut (MeshScratch, Vec<SurfaceContact>)| {
            let mut out = Vec::new();
            set.candidates(c, r, scratch, &mut out);
            out
        };
        assert_eq!(of(DVec3::new(0.2, 0.2, 0.009), 0.01, &mut scratch), vec![0]);
        assert_eq!(of(DVec3::new(0.2, 0.2, 0.011), 0.01, &mut scratch), Vec::<u16>::new());
        assert_eq!(of(DVec3::new(0.9, 0.9, 0.0), 0.01, &mut scratch), Vec::<u16>::new(), "inside the bounding box, far from the triangle");
        assert_eq!(of(DVec3::new(0.2, 0.2, -0.995), 0.01, &mut scratch), vec![1], "crossing the plane");
        // The spinning box (0.2 m cube at (50, 50, 50), turning about the z axis through its
        // centre): a candidate where a corner of it passes at some angle, though outside
        // its bounding box now, and not beyond the ball its corners sweep (√3 · 0.1 m).
        assert_eq!(of(DVec3::new(50.135, 50.0, 50.0), 0.01, &mut scratch), vec![2], "within the swept ball");
        assert_eq!(of(DVec3::new(50.0, 50.0, 50.185), 0.01, &mut scratch), Vec::<u16>::new(), "beyond the swept ball");
    }
}
