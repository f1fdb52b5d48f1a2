//! Surfaces: their shapes (meshes read from files), poses, motions and active spans.

use super::materials::Materials;
use super::problems::Problems;
use crate::math::{vec3, DQuat, DVec3};
use crate::scenario::spec::{MotionSpec, PoseSpec, Scenario, ShapeSpec, Triple};
use crate::surfaces::{mesh_io, mesh_shape, Active, Conveyor, Motion, SurfaceShape};
use parry3d_f64::math::Pose;
use std::path::{Path, PathBuf};

/// Rotation of a pose: degrees about x, then y, then z.
fn rotation_xyz(deg: Triple) -> DQuat {
    let r = |d: f64| d.to_radians();
    DQuat::from_rotation_z(r(deg.2)) * DQuat::from_rotation_y(r(deg.1)) * DQuat::from_rotation_x(r(deg.0))
}

/// The pose a `pose` field gives (none: the identity).
fn pose_of(p: Option<PoseSpec>) -> Pose {
    let p = p.unwrap_or_default();
    Pose::from_parts(vec3(p.translation), rotation_xyz(p.rotation))
}

/// One surface as the world takes it.
pub(super) struct Surface {
    /// Its name.
    pub(super) name: String,
    /// Its material's index.
    pub(super) material: usize,
    /// Its shape, in its own frame.
    pub(super) shape: SurfaceShape,
    /// Where the shape's frame sits at t = 0.
    pub(super) pose: Pose,
    /// How it moves.
    pub(super) motion: Motion,
    /// When it takes part.
    pub(super) active: Active,
}

/// The surfaces made, and what reading them gave.
pub(super) struct Surfaces {
    /// The surfaces, in scenario order (those with a problem left out).
    pub(super) list: Vec<Surface>,
    /// The fastest speed of a moving surface's farthest point.
    pub(super) speed: f64,
    /// Warnings to print before running (degenerate triangles dropped from meshes).
    pub(super) warnings: Vec<String>,
    /// The scenario file and every mesh file named.
    pub(super) inputs: Vec<PathBuf>,
}

/// Checks the surfaces of `s` (read from `file`; meshes are found beside it) and makes
/// them; `largest` is the largest particle radius, which a container must exceed.
pub(super) fn surfaces(pr: &mut Problems, s: &Scenario, materials: &Materials, file: &Path, largest: f64) -> Surfaces {
    let base = file.parent().unwrap_or(Path::new("."));
    let mut surfaces: Vec<Surface> = Vec::new();
    let mut surface_speed: f64 = 0.0;
    let mut warnings = Vec::new();
    let mut inputs = vec![file.to_path_buf()];
    for (k, sf) in s.surfaces.iter().enumerate() {
        let path = |f: &str| format!("surfaces[{k}].{f}");
        let m = materials.lookup(pr, path("material"), &sf.material);
        if let Some(p) = sf.pose {
            pr.finite(path("pose.translation"), p.translation);
            pr.finite(path("pose.rotation"), p.rotation);
        }
        let mut conveyor = None;
        let shape = match &sf.shape {
            ShapeSpec::Plane { point, normal } => {
                pr.finite(path("shape.point"), *point);
                pr.direction(path("shape.normal"), *normal);
                if sf.pose.is_some() {
                    pr.add(path("pose"), "a Plane is placed by its point and normal; pose applies to Mesh and Box");
                }
                let n = vec3(*normal).normalize_or(DVec3::Z);
                Some((SurfaceShape::Plane, Pose::from_parts(vec3(*point), DQuat::from_rotation_arc(DVec3::Z, n))))
            }
            ShapeSpec::Box { center, half_extents } => {
                pr.finite(path("shape.center"), *center);
                pr.positive(path("shape.half_extents.0"), half_extents.0);
                pr.positive(path("shape.half_extents.1"), half_extents.1);
                pr.positive(path("shape.half_extents.2"), half_extents.2);
                let pose = pose_of(sf.pose) * Pose::from_translation(vec3(*center));
                Some((SurfaceShape::Box { half_extents: vec3(*half_extents) }, pose))
            }
            ShapeSpec::Cylinder { base: b, axis, radius, height, inside } => {
                pr.finite(path("shape.base"), *b);
                pr.direction(path("shape.axis"), *axis);
                pr.positive(path("shape.radius"), *radius);
                pr.positive(path("shape.height"), *height);
                if *inside && *radius <= largest {
                    pr.add(path("shape.radius"), format!("a container of radius {radius} m cannot hold particles of radius {largest} m"));
                }
                if sf.pose.is_some() {
                    pr.add(path("pose"), "a Cylinder is placed by its base and axis; pose applies to Mesh and Box");
                }
                let ax = vec3(*axis).normalize_or(DVec3::Z);
                Some((
                    SurfaceShape::Cylinder { radius: *radius, height: *height, inside: *inside },
                    Pose::from_parts(vec3(*b), DQuat::from_rotation_arc(DVec3::Z, ax)),
                ))
            }
            ShapeSpec::Conveyor { width, length, trough_angle, rolls, pulley_radius } => {
                pr.positive(path("shape.width"), *width);
                pr.positive(path("shape.length"), *length);
                if !(0.0..=45.0).contains(trough_angle) {
                    pr.add(path("shape.trough_angle"), format!("must be within 0 and 45 degrees, got {trough_angle}"));
                }
                if ![1, 3, 5].contains(rolls) {
                    pr.add(path("shape.rolls"), format!("must be 1, 3 or 5, got {rolls}"));
                }
                if !(pulley_radius.is_finite() && *pulley_radius >= 0.0) {
                    pr.add(path("shape.pulley_radius"), format!("must be 0 (no pulleys) or a radius in m, got {pulley_radius}"));
                }
                if !matches!(sf.motion, None | Some(MotionSpec::Belt { .. })) {
                    pr.add(path("motion"), "a Conveyor moves as a belt: motion: Belt(velocity)");
                }
                let ok = *width > 0.0 && *length > 0.0 && [1, 3, 5].contains(rolls) && *pulley_radius >= 0.0;
                let c = Conveyor {
                    width: *width,
                    length: *length,
                    trough: trough_angle.clamp(0.0, 45.0).to_radians(),
                    rolls: *rolls,
                    pulley_radius: *pulley_radius,
                };
                conveyor = ok.then_some(c);
                let (v, t) = if ok { c.mesh() } else { (Vec::new(), Vec::new()) };
                if ok {
                    mesh_shape(v, t).ok().map(|shape| (shape, pose_of(sf.pose)))
                } else {
                    None
                }
            }
            ShapeSpec::Mesh { file: f, scale } => {
                pr.positive(path("shape.scale"), *scale);
                let full = base.join(f);
                inputs.push(full.clone());
                if !full.is_file() {
                    pr.add(path("shape.file"), format!("mesh file not found: {}", full.display()));
                    None
                } else if *scale > 0.0 && scale.is_finite() {
                    match mesh_io::load_mesh(&full, *scale) {
                        Ok(mesh) => {
                            if mesh.dropped > 0 {
                                warnings.push(format!(
                                    "{}: dropped {} degenerate triangle(s) of {}",
                                    path("shape.file"),
                                    mesh.dropped,
                                    full.display()
                                ));
                            }
                            match mesh_shape(mesh.vertices, mesh.triangles) {
                                Ok(shape) => Some((shape, pose_of(sf.pose))),
                                Err(e) => {
                                    pr.add(path("shape.file"), format!("{}: {e}", full.display()));
                                    None
                                }
                            }
                        }
                        Err(e) => {
                            pr.add(path("shape.file"), e);
                            None
                        }
                    }
                } else {
                    None
                }
            }
        };
        let motion = match sf.motion {
            None => Motion::Fixed,
            Some(MotionSpec::Belt { velocity }) => {
                pr.finite(path("motion.velocity"), velocity);
                let velocity = vec3(velocity);
                match (conveyor, &shape) {
                    (Some(conveyor), Some((_, frame))) => {
                        // A conveyor's belt runs along its length: the x of its frame.
                        let along = frame.rotation * DVec3::X;
                        let speed = velocity.dot(along);
                        if (velocity - along * speed).length() > 1e-3 * velocity.length().max(1e-12) {
                            let a = along * speed;
                            pr.add(
                                path("motion.velocity"),
                                format!(
                                    "a Conveyor's belt runs along its length (the x of its pose, here ({:.4}, {:.4}, {:.4})): give velocity ({:.4}, {:.4}, {:.4}) or turn the pose",
                                    along.x, along.y, along.z, a.x, a.y, a.z
                                ),
                            );
                        }
                        Motion::Conveyor { conveyor, frame: *frame, speed }
                    }
                    _ => Motion::Belt { velocity },
                }
            }
            Some(MotionSpec::Translating { velocity }) => {
                pr.finite(path("motion.velocity"), velocity);
                Motion::Translating { velocity: vec3(velocity) }
            }
            Some(MotionSpec::Rotating { axis_point, axis, angular_velocity }) => {
                pr.finite(path("motion.axis_point"), axis_point);
                pr.direction(path("motion.axis"), axis);
                if !angular_velocity.is_finite() {
                    pr.add(path("motion.angular_velocity"), format!("must be finite, got {angular_velocity}"));
                }
                Motion::Rotating { axis_point: vec3(axis_point), axis: vec3(axis).normalize_or(DVec3::Z), angular_velocity }
            }
        };
        let active = match sf.active {
            None => Active::default(),
            Some(a) => {
                if !(a.from.is_finite() && a.until > a.from) {
                    pr.add(path("active"), format!("needs from < until, got ({}, {})", a.from, a.until));
                }
                Active { from: a.from, until: a.until }
            }
        };
        if let (Some(m), Some((shape, pose))) = (m, shape) {
            let reach = shape.local_aabb().map_or(0.0, |(a, b)| {
                let c = match motion {
                    Motion::Rotating { axis_point, .. } => axis_point,
                    _ => pose.translation,
                };
                (pose.transform_point(a) - c).length().max((pose.transform_point(b) - c).length())
            });
            surface_speed = surface_speed.max(motion.max_speed(reach));
            surfaces.push(Surface { name: sf.name.clone(), material: m, shape, pose, motion, active });
        }
    }
    Surfaces { list: surfaces, speed: surface_speed, warnings, inputs }
}
