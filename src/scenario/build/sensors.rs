//! What watches the particles and what removes them: the domain, sinks and sensors.

use super::problems::Problems;
use super::surfaces::Surface;
use crate::math::{vec3, DVec3};
use crate::scenario::spec::{Scenario, SensorShapeSpec};
use crate::sensors::{FlowSensor, SensorShape};
use crate::simulation::LoadSensor;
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
    for (k, se) in s.sensors.iter().enumerate() {
        let path = |x: &str| format!("sensors[{k}].{x}");
        pr.positive(path("window"), se.window);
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
                let u = crate::math::tangential(vec3(*axis), n).normalize_or(n.any_orthonormal_vector());
                Some(SensorShape::Rectangle { center: vec3(*center), normal: n, u, half_extents: *half_extents })
            }
            SensorShapeSpec::Disk { center, normal, radius } => {
                pr.finite(path("shape.center"), *center);
                pr.direction(path("shape.normal"), *normal);
                pr.positive(path("shape.radius"), *radius);
                Some(SensorShape::Disk { center: vec3(*center), normal: vec3(*normal).normalize_or(DVec3::Z), radius: *radius })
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
            sensors.push(FlowSensor::new(&se.name, sh, se.window));
        }
    }
    Sensing { domain, sinks, sensors, loads }
}
