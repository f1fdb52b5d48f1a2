//! What watches the particles and what removes them: the domain, sinks and sensors.

use super::problems::Problems;
use super::surfaces::Surface;
use crate::math::{vec3, DVec3};
use crate::scenario::spec::{Scenario, SensorShapeSpec};
use crate::sensors::{BeltProfile, FlowSensor, HoldUpRegion, SensorShape};
use crate::simulation::LoadSensor;
use crate::surfaces::{Motion, SurfaceShape};
use crate::world::Sink;

/// The domain, sinks and sensors made.
pub(super) struct Sensing {
    /// The box outside which particles are removed, if given.
    pub(super) domain: Option<(DVec3, DVec3)>,
    /// The sinks, in scenario order.
    pub(super) sinks: Vec<Sink>,
    /// The flow sensors (those on a plane, rectangle or disk).
    pub(super) sensors: Vec<FlowSensor>,
    /// The load sensors.
    pub(super) loads: Vec<LoadSensor>,
    /// The hold-up regions.
    pub(super) regions: Vec<HoldUpRegion>,
    /// The flow sensor (index) whose mass is the liners' throughput.
    pub(super) throughput: Option<usize>,
}

/// Checks the domain, sinks and sensors of `s` and makes them; a load sensor names one of
/// `surfaces`.
pub(super) fn sensing(pr: &mut Problems, s: &Scenario, surfaces: &[Surface]) -> Sensing {
    let domain = s.domain.map(|d| {
        pr.bounds("domain", d.min, d.max);
        (vec3(d.min), vec3(d.max))
    });
    let mut sinks = Vec::new();
    for (k, sk) in s.sinks.iter().enumerate() {
        pr.bounds(&format!("sinks[{k}]"), sk.min, sk.max);
        sinks.push(Sink { name: sk.name.clone(), kind: sk.kind, min: vec3(sk.min), max: vec3(sk.max), removed: 0, removed_mass: 0.0 });
    }
    let mut sensors = Vec::new();
    let mut loads = Vec::new();
    let mut regions = Vec::new();

    let flow_index = |name: &str| {
        s.sensors
            .iter()
            .filter(|x| {
                matches!(
                    x.shape,
                    SensorShapeSpec::Plane { .. }
                        | SensorShapeSpec::Rectangle { .. }
                        | SensorShapeSpec::Disk { .. }
                        | SensorShapeSpec::Belt { .. }
                )
            })
            .position(|x| x.name == name)
    };
    for (k, se) in s.sensors.iter().enumerate() {
        let path = |x: &str| format!("sensors[{k}].{x}");
        pr.positive(path("window"), se.window);
        let mut profile: Option<BeltProfile> = None;
        let shape = match &se.shape {
            SensorShapeSpec::Plane { point, normal } => {
                pr.finite(path("shape.point"), *point);
                pr.direction(path("shape.normal"), *normal);
                Some(SensorShape::Plane { point: vec3(*point), normal: vec3(*normal).normalize_or(DVec3::Z) })
            }
            SensorShapeSpec::Rectangle { center, normal, axis, half_extents } => {
                pr.finite(path("shape.center"), *center);
                pr.direction(path("shape.normal"), *normal);
                pr.direction(path("shape.axis"), *axis);
                pr.positive(path("shape.half_extents.0"), half_extents.0);
                pr.positive(path("shape.half_extents.1"), half_extents.1);
                let n = vec3(*normal).normalize_or(DVec3::Z);
                let a = vec3(*axis).normalize_or_zero();
                // The rectangle's long side is the axis's part across the normal: none when
                // they are parallel (within 0.1°).
                if a != DVec3::ZERO && a.cross(n).length() < 1.75e-3 {
                    pr.add(
                        path("shape.axis"),
                        format!(
                            "({}, {}, {}) is parallel to the normal: the axis gives the direction of the rectangle's first side, across the normal; give one at right angles to it",
                            axis.0, axis.1, axis.2
                        ),
                    );
                }
                let u = crate::math::tangential(vec3(*axis), n).normalize_or(n.any_orthonormal_vector());
                Some(SensorShape::Rectangle { center: vec3(*center), normal: n, u, half_extents: *half_extents })
            }
            SensorShapeSpec::Disk { center, normal, radius } => {
                pr.finite(path("shape.center"), *center);
                pr.direction(path("shape.normal"), *normal);
                pr.positive(path("shape.radius"), *radius);
                Some(SensorShape::Disk { center: vec3(*center), normal: vec3(*normal).normalize_or(DVec3::Z), radius: *radius })
            }
            SensorShapeSpec::Belt { surface, at, bins, height } => {
                pr.positive(path("shape.height"), *height);
                if *bins == 0 {
                    pr.add(path("shape.bins"), "must be at least 1");
                }
                match surfaces.iter().find(|x| &x.name == surface) {
                    None => {
                        pr.add(path("shape.surface"), format!("no surface named '{surface}'"));
                        None
                    }
                    Some(belt) => match belt_section(belt, *at, (*bins).max(1), *height) {
                        Ok((shape, p)) => {
                            profile = Some(p);
                            Some(shape)
                        }
                        Err(e) => {
                            pr.add(path("shape.surface"), e);
                            None
                        }
                    },
                }
            }
            SensorShapeSpec::Region { min, max, inflow, outflow, alarm_after, outflow_share } => {
                pr.bounds(&path("shape"), *min, *max);
                pr.positive(path("shape.alarm_after"), *alarm_after);
                if !(*outflow_share > 0.0 && *outflow_share <= 1.0) {
                    pr.add(path("shape.outflow_share"), format!("must be in (0, 1], got {outflow_share}"));
                }
                let mut find = |field: &str, name: &Option<String>| {
                    let found = name.as_deref().map(|n| (n, flow_index(n)));
                    if let Some((n, None)) = found {
                        pr.add(path(field), format!("no flow sensor named '{n}' (a Plane, Rectangle or Disk sensor)"));
                    }
                    found.and_then(|f| f.1)
                };
                let (i, o) = (find("shape.inflow", inflow), find("shape.outflow", outflow));
                if inflow.is_some() != outflow.is_some() {
                    pr.add(path("shape"), "the blockage alarm needs both inflow and outflow (or neither)");
                }
                regions.push(HoldUpRegion {
                    name: se.name.clone(),
                    min: vec3(*min),
                    max: vec3(*max),
                    flows: i.zip(o),
                    after: *alarm_after,
                    outflow_share: *outflow_share,
                });
                None
            }
            SensorShapeSpec::Load { surface, about } => {
                if let Some(a) = about {
                    pr.finite(path("shape.about"), *a);
                }
                let about = about.map_or(DVec3::ZERO, vec3);
                match surfaces.iter().position(|x| &x.name == surface) {
                    Some(i) => loads.push(LoadSensor { topic: crate::record::topics::surface_load_topic(surface), surface: i, about }),
                    None => pr.add(path("shape.surface"), format!("no surface named '{surface}'")),
                }
                None
            }
        };
        if let Some(sh) = shape {
            sensors.push(FlowSensor { profile, ..FlowSensor::new(&se.name, sh, se.window) });
        }
    }
    let throughput = s.output.throughput.as_deref().and_then(|name| {
        let k = flow_index(name);
        if k.is_none() {
            pr.add("output.throughput", format!("no flow sensor named '{name}' (a Plane, Rectangle, Disk or Belt sensor)"));
        }
        k
    });
    Sensing { domain, sinks, sensors, loads, regions, throughput }
}

/// The cross-section of the belt `belt` (a box or a conveyor with a belt motion) `at` m
/// from its centre along its motion, `height` m high, and its frame: the rectangle a flow
/// sensor counts through and the profile's centreline, across direction, width and speed.
fn belt_section(belt: &Surface, at: f64, bins: usize, height: f64) -> Result<(SensorShape, BeltProfile), String> {
    let not_a_belt = || format!("'{}' is not a belt: a Box or a Conveyor with motion: Belt(velocity)", belt.name);
    let r = belt.pose.rotation;
    let normal = r * DVec3::Z;
    // The belt's direction and speed, the top's centre and the half width across: a box's
    // from its extents, a conveyor's (its frame's origin on the centre panel) from its profile.
    let (along, speed, top, half_width) = match (&belt.motion, &belt.shape) {
        (Motion::Belt { velocity }, SurfaceShape::Box { half_extents }) => {
            let along = crate::math::tangential(*velocity, normal);
            let across = normal.cross(along.normalize_or_zero());
            let hw = (0..3).map(|k| (r * (DVec3::AXES[k] * half_extents[k])).dot(across).abs()).sum::<f64>();
            (along.normalize_or_zero(), along.length(), belt.pose.translation + normal * half_extents.z, hw)
        }
        (Motion::Conveyor { conveyor, frame, speed }, _) => {
            (frame.rotation * DVec3::X * speed.signum(), speed.abs(), frame.translation, conveyor.half_span())
        }
        _ => return Err(not_a_belt()),
    };
    if speed <= 0.0 {
        return Err(format!("belt '{}' does not move along its top face", belt.name));
    }
    let across = normal.cross(along);
    let centre = top + along * at;
    let shape = SensorShape::Rectangle {
        center: centre + normal * (0.5 * height),
        normal: along,
        u: across,
        half_extents: (half_width, 0.5 * height),
    };
    Ok((shape, BeltProfile { centre, across, along, half_width, bins, belt_speed: speed }))
}
