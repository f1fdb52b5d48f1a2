//! The world assembled from what the sections made: materials and pairs, the step and its
//! limits, surfaces, factories, sinks, domain, sensors and the placed particles.

use super::materials::Materials;
use super::surfaces::Surface;
use crate::contact::PairTable;
use crate::insertion::Factory;
use crate::math::{vec3, DVec3};
use crate::scenario::spec::Scenario;
use crate::sensors::FlowSensor;
use crate::world::{Sink, World};

/// What the world is made of, each part checked.
pub(super) struct Parts<'a> {
    /// The materials and the index of each name.
    pub(super) materials: Materials<'a>,
    /// The pair table.
    pub(super) pairs: PairTable,
    /// The time step.
    pub(super) dt: f64,
    /// The Rayleigh time step of the smallest particle.
    pub(super) rayleigh_step: f64,
    /// The expected impact speed (the speed limit is 50 times it, when positive).
    pub(super) speed: f64,
    /// The surfaces.
    pub(super) surfaces: Vec<Surface>,
    /// The factories.
    pub(super) factories: Vec<Factory>,
    /// The sinks.
    pub(super) sinks: Vec<Sink>,
    /// The box outside which particles are removed, if any.
    pub(super) domain: Option<(DVec3, DVec3)>,
    /// The flow sensors.
    pub(super) sensors: Vec<FlowSensor>,
    /// The clump templates.
    pub(super) templates: super::templates::Templates,
}

/// The world of `s` at t = 0: `parts`, and the placed particles of `s`.
pub(super) fn world(s: &Scenario, parts: Parts) -> World {
    let Parts { materials, pairs, dt, rayleigh_step, speed, surfaces, factories, sinks, domain, sensors, templates } = parts;
    let Materials { list: materials, index } = materials;
    let g = vec3(s.gravity);
    let mut world = World::new(materials, pairs, dt, g);
    world.max_overlap_ratio = s.max_overlap_ratio;
    world.rayleigh_step = rayleigh_step;
    if speed > 0.0 {
        world.speed_limit = 50.0 * speed;
    }
    for Surface { name, material: m, shape, pose, motion, active } in surfaces {
        world.surfaces.add_moving(&name, m as u16, shape, pose, motion, active);
    }
    world.factories = factories;
    world.sinks = sinks;
    world.domain = domain;
    world.sensors = sensors;
    world.templates = templates.list;
    for p in &s.particles {
        let m = index[p.material.as_str()];
        match p.shape.as_ref().map(|t| templates.index[t.as_str()]) {
            None => _ = world.add_particle(m as u16, p.radius, vec3(p.position), vec3(p.velocity), vec3(p.angular_velocity)),
            Some(t) => {
                let (w, x, y, z) = p.orientation;
                let placement = crate::clump::Placement {
                    template: t as u16,
                    scale: p.radius / world.templates[t].bounding_radius,
                    position: vec3(p.position),
                    orientation: crate::math::DQuat::from_xyzw(x, y, z, w).normalize(),
                    velocity: vec3(p.velocity),
                    angular_velocity: vec3(p.angular_velocity),
                };
                world.add_clump(m as u16, placement);
            }
        }
    }
    world
}
