//! What a recorder receives: particle snapshots and surface geometry, copied out of the
//! world so that encoding can run on another thread.

use crate::math::DVec3;
use crate::world::World;

/// A snapshot of all particles at `time` (s). Units as in [`crate::particles::Particles`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Simulated time, s.
    pub time: f64,
    /// Centres, m.
    pub position: Vec<DVec3>,
    /// Velocities, m/s.
    pub velocity: Vec<DVec3>,
    /// Angular velocities, rad/s.
    pub angular_velocity: Vec<DVec3>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Stable ids.
    pub id: Vec<u32>,
    /// Material indices.
    pub material: Vec<u16>,
    /// Orientation of the body each sphere belongs to (w, x, y, z; identity for a free
    /// sphere; a member's: its clump's template frame → world, as the scenario gives it).
    pub orientation: Vec<[f64; 4]>,
    /// The body's shape: 0 a free sphere, k the k-th template (1-based).
    pub shape: Vec<u32>,
    /// The body's id: a free sphere's own, a member's clump's.
    pub body: Vec<u32>,
    /// Poses of the surfaces that move or appear and disappear.
    pub surfaces: Vec<SurfacePose>,
    /// Per mesh surface: its index and per-triangle (shear work, impact energy), J.
    pub wear: Vec<(usize, Vec<crate::world::TriangleWear>)>,
    /// The strongest contacts (centres m, normal force N), when `/contacts` is on.
    pub contacts: Vec<(DVec3, DVec3, f64)>,
}

/// Where a moving (or time-windowed) surface is: its index, world pose and presence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePose {
    /// Surface index.
    pub index: usize,
    /// Translation, m.
    pub translation: DVec3,
    /// Orientation (x, y, z, w).
    pub rotation: [f64; 4],
    /// Whether it exists now.
    pub present: bool,
}

impl Frame {
    /// Copies the world's particles, moving-surface poses and wear accumulators.
    pub fn of(world: &World) -> Self {
        use crate::surfaces::Motion;
        let p = &world.particles;
        let surfaces = world
            .surfaces
            .surfaces
            .iter()
            .enumerate()
            .filter(|(_, s)| !matches!(s.motion, Motion::Fixed) || s.active != crate::surfaces::Active::default())
            .map(|(index, s)| SurfacePose::of(index, s))
            .collect();
        let wear = world.surface_wear.iter().enumerate().filter(|(_, w)| !w.is_empty()).map(|(i, w)| (i, w.clone())).collect();
        Frame {
            time: world.time,
            position: p.position.clone(),
            velocity: p.velocity.clone(),
            angular_velocity: p.angular_velocity.clone(),
            radius: p.radius.clone(),
            id: p.id.clone(),
            material: p.material.clone(),
            orientation: p.clump.iter().map(|&c| body_orientation(world, c)).collect(),
            shape: p
                .clump
                .iter()
                .map(|&c| if c == crate::clump::FREE { 0 } else { u32::from(world.clumps.template[c as usize]) + 1 })
                .collect(),
            body: p
                .clump
                .iter()
                .zip(&p.id)
                .map(|(&c, &id)| if c == crate::clump::FREE { id } else { world.clumps.id[c as usize] })
                .collect(),
            surfaces,
            wear,
            contacts: Vec::new(),
        }
    }
}

/// How a run is drawn: the particle colouring and its scale, the material names for the
/// legend, and per surface the wear law (coefficient k, hardness H in Pa) if given.
#[derive(Clone, Debug, PartialEq)]
pub struct Style {
    /// What colours the particles.
    pub color_by: super::ColorBy,
    /// Speed at the red end of the ramp, m/s.
    pub speed_scale: f64,
    /// Smallest and largest radius, m.
    pub size_range: (f64, f64),
    /// Material names by index.
    pub materials: Vec<String>,
    /// Per surface: Archard wear (k, H in Pa), if its material has one.
    pub wear_law: Vec<Option<(f64, f64)>>,
    /// Draw the strongest this many contacts on `/contacts` (0: off).
    pub contacts: usize,
}

/// A working surface as drawn: name and world-frame geometry at t = 0 (m).
#[derive(Clone, Debug, PartialEq)]
pub enum SurfaceGeometry {
    /// An infinite plane through `point` with unit `normal` (drawn as a large thin box).
    Plane {
        /// Name.
        name: String,
        /// A point on the plane, m.
        point: DVec3,
        /// Unit normal into the free side.
        normal: DVec3,
        /// Half-size of the drawn square, m.
        extent: f64,
    },
    /// A solid box.
    Box {
        /// Name.
        name: String,
        /// Belt velocity, m/s, when the box is a conveyor belt (drawn with moving stripes).
        belt: Option<DVec3>,
        /// Centre, m.
        center: DVec3,
        /// Orientation (x, y, z, w).
        rotation: [f64; 4],
        /// Full size, m.
        size: DVec3,
    },
    /// A cylinder from `base` along `axis` (unit).
    Cylinder {
        /// Name.
        name: String,
        /// Centre of the base disk, m.
        base: DVec3,
        /// Unit axis.
        axis: DVec3,
        /// Radius, m.
        radius: f64,
        /// Height, m.
        height: f64,
        /// Container wall (drawn translucent).
        inside: bool,
    },
    /// A triangle list in world coordinates.
    Mesh {
        /// Name.
        name: String,
        /// Vertices, m.
        vertices: Vec<DVec3>,
        /// Triangles.
        triangles: Vec<[u32; 3]>,
        /// The belt, when the mesh is a moving conveyor (drawn with stripes travelling round
        /// its loop).
        belt: Option<BeltLoop>,
    },
}

/// A moving conveyor as drawn: its shape, frame and speed.
#[derive(Clone, Debug, PartialEq)]
pub struct BeltLoop {
    /// The belt's shape in its own frame.
    pub conveyor: crate::surfaces::Conveyor,
    /// The frame's origin, m.
    pub translation: DVec3,
    /// The frame's orientation (x, y, z, w).
    pub rotation: [f64; 4],
    /// Belt speed along the carrying strand's +x, m/s.
    pub speed: f64,
}

impl SurfacePose {
    /// The current pose of every surface of `world`.
    pub fn all(world: &World) -> Vec<SurfacePose> {
        world.surfaces.surfaces.iter().enumerate().map(|(index, s)| SurfacePose::of(index, s)).collect()
    }

    /// The pose of surface `index` now.
    pub fn of(index: usize, s: &crate::surfaces::WorkingSurface) -> SurfacePose {
        SurfacePose { index, translation: s.pose.translation, rotation: s.pose.rotation.to_array(), present: s.present }
    }
}

impl SurfaceGeometry {
    /// The surface's name.
    pub fn name(&self) -> &str {
        match self {
            SurfaceGeometry::Plane { name, .. }
            | SurfaceGeometry::Box { name, .. }
            | SurfaceGeometry::Cylinder { name, .. }
            | SurfaceGeometry::Mesh { name, .. } => name,
        }
    }

    /// The liner map's triangles in world coordinates at t = 0 (vertices m, triangles), as
    /// `SurfaceShape::liner` numbers them; `None` for a plane.
    pub fn liner(&self) -> Option<(Vec<DVec3>, Vec<[u32; 3]>)> {
        use crate::surfaces::{BoxGrid, CylinderGrid};
        let (local, pose) = match self {
            SurfaceGeometry::Plane { .. } => return None,
            SurfaceGeometry::Mesh { vertices, triangles, .. } => return Some((vertices.clone(), triangles.clone())),
            SurfaceGeometry::Box { center, rotation, size, .. } => {
                (BoxGrid::new(*size * 0.5).mesh(), (*center, crate::math::DQuat::from_array(*rotation)))
            }
            SurfaceGeometry::Cylinder { base, axis, radius, height, inside, .. } => {
                (CylinderGrid::new(*radius, *height, !*inside).mesh(), (*base, crate::math::DQuat::from_rotation_arc(DVec3::Z, *axis)))
            }
        };
        let (v, t) = local;
        Some((v.into_iter().map(|p| pose.0 + pose.1 * p).collect(), t))
    }

    /// Builds the drawable geometry of every surface in `world`.
    pub fn of(world: &World) -> Vec<SurfaceGeometry> {
        use crate::surfaces::SurfaceShape;
        let extent = world_extent(world);
        world
            .surfaces
            .surfaces
            .iter()
            .map(|s| {
                let name = s.name.clone();
                let pose = s.pose;
                match &s.shape {
                    SurfaceShape::Plane => {
                        SurfaceGeometry::Plane { name, point: pose.translation, normal: pose.rotation * DVec3::Z, extent }
                    }
                    SurfaceShape::Box { half_extents } => SurfaceGeometry::Box {
                        name,
                        belt: match s.motion {
                            crate::surfaces::Motion::Belt { velocity } => Some(velocity),
                            _ => None,
                        },
                        center: pose.translation,
                        rotation: pose.rotation.to_array(),
                        size: *half_extents * 2.0,
                    },
                    SurfaceShape::Cylinder { radius, height, inside } => SurfaceGeometry::Cylinder {
                        name,
                        base: pose.translation,
                        axis: pose.rotation * DVec3::Z,
                        radius: *radius,
                        height: *height,
                        inside: *inside,
                    },
                    SurfaceShape::Mesh(m) => {
                        let m = m.as_trimesh().expect("mesh surface holds a TriMesh");
                        SurfaceGeometry::Mesh {
                            name,
                            vertices: m.vertices().iter().map(|v| pose.transform_point(*v)).collect(),
                            triangles: m.indices().to_vec(),
                            belt: match s.motion {
                                crate::surfaces::Motion::Conveyor { conveyor, frame, speed } => {
                                    Some(BeltLoop { conveyor, translation: frame.translation, rotation: frame.rotation.to_array(), speed })
                                }
                                _ => None,
                            },
                        }
                    }
                }
            })
            .collect()
    }
}

/// Half-size for drawing unbounded planes: the extent of particles and bounded surfaces,
/// at least 0.1 m.
fn world_extent(world: &World) -> f64 {
    let mut e: f64 = 0.1;
    for (x, r) in world.particles.position.iter().zip(&world.particles.radius) {
        e = e.max(x.abs().max_element() + r);
    }
    for s in &world.surfaces.surfaces {
        if let Some((lo, hi)) = s.aabb {
            e = e.max(lo.abs().max_element()).max(hi.abs().max_element());
        }
    }
    1.5 * e
}

/// The orientation (w, x, y, z) of clump `c`'s body, identity for [`crate::clump::FREE`].
fn body_orientation(world: &World, c: u32) -> [f64; 4] {
    if c == crate::clump::FREE {
        return [1.0, 0.0, 0.0, 0.0];
    }
    // The template's own frame, as the scenario gave the orientation.
    let c = c as usize;
    let q = world.clumps.rotation[c].q * world.templates[world.clumps.template[c] as usize].rotation;
    [q.w, q.x, q.y, q.z]
}
