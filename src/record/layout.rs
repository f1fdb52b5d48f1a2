//! A Foxglove Studio layout fitted to one run: a 3D panel aimed at the scene with the
//! surfaces and particles visible, and plots of the run's statistics.

use super::topics::{self, field_path};
use crate::math::DVec3;
use crate::world::World;
use serde_json::json;

/// The centre and half-size (m) of what a run shows at t = 0: particles and bounded
/// surfaces (planes are unbounded and left out), at least 5 cm.
pub fn scene_bounds(world: &World) -> (DVec3, f64) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for (x, r) in world.particles.position.iter().zip(&world.particles.radius) {
        lo = lo.min(*x - DVec3::splat(*r));
        hi = hi.max(*x + DVec3::splat(*r));
    }
    for s in &world.surfaces.surfaces {
        if let Some((a, b)) = s.aabb {
            lo = lo.min(a);
            hi = hi.max(b);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (DVec3::ZERO, 0.5);
    }
    (0.5 * (lo + hi), (0.5 * (hi - lo).max_element()).max(0.05))
}

/// What a run measures, for the layout's plots: the flow sensors, the belt profile sensors
/// among them, the hold-up regions, and whether it has sinks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measured {
    /// Flow sensors (`/sensors/<name>`).
    pub sensors: Vec<String>,
    /// Those on a belt's cross-section.
    pub belts: Vec<String>,
    /// Hold-up regions (`/regions/<name>`).
    pub regions: Vec<String>,
    /// Whether there are sinks (`/sinks`).
    pub sinks: bool,
}

/// Layout JSON (Studio's `LayoutData`) for a scene centred at `center` with half-size
/// `extent` (m): the 3D panel with surfaces, particles and the wear map, a plot of the
/// energies, and one of contacts — or, when the run has flow sensors (`/sensors/<name>`),
/// of their mass-flow rates, with a plot of their mean speeds against the belts' speeds and
/// one of the hold-up regions' masses and the spillage, where the run has them.
///
/// # Example
/// ```
/// use sypka::record::{layout_json, Measured};
/// let m = Measured { sensors: vec!["exit".into()], ..Measured::default() };
/// let l = layout_json(sypka::math::DVec3::ZERO, 0.1, &m);
/// assert!(l.contains("\"/particles\"") && l.contains("/sensors/exit.mass_flow_rate") && l.contains("/sensors/exit.mean_speed"));
/// ```
pub fn layout_json(center: DVec3, extent: f64, measured: &Measured) -> String {
    let sensors = &measured.sensors;
    // A time plot of the message paths `paths`.
    let plot = |paths: Vec<String>| {
        let paths: Vec<serde_json::Value> =
            paths.into_iter().map(|p| json!({ "value": p, "enabled": true, "timestampMethod": "receiveTime" })).collect();
        json!({ "paths": paths, "showLegend": true, "isSynced": true, "xAxisVal": "timestamp", "showXAxisLabels": true, "showYAxisLabels": true })
    };
    let flow: Vec<String> = sensors.iter().map(|s| field_path(&topics::sensor_topic(s), "mass_flow_rate")).collect();
    let second_plot = plot(if flow.is_empty() { vec![field_path(topics::STATS, "contacts")] } else { flow });
    let mut speeds: Vec<String> = sensors.iter().map(|s| field_path(&topics::sensor_topic(s), "mean_speed")).collect();
    speeds.extend(measured.belts.iter().map(|s| field_path(&topics::sensor_topic(s), "belt_speed")));
    let mut held: Vec<String> = measured.regions.iter().map(|r| field_path(&topics::region_topic(r), "mass")).collect();
    if measured.sinks {
        held.push(field_path(topics::SINKS, "spill_mass"));
    }
    let grid = (extent * 4.0 * 10.0).round().max(1.0) / 10.0;
    let v = json!({
        "configById": {
            "3D!sypka": {
                "followTf": "world",
                "scene": { "transforms": { "axisScale": 0.3 * extent, "showLabel": false } },
                "transforms": { "frame:world": { "visible": false } },
                "cameraState": {
                    "distance": 3.5 * extent, "perspective": true, "phi": 60, "thetaOffset": 35, "fovy": 45,
                    "target": [0, 0, 0], "targetOffset": [center.x, center.y, center.z], "targetOrientation": [0, 0, 0, 1],
                    "near": (extent * 1e-3).min(0.01), "far": extent * 1000.0
                },
                "topics": {
                    (topics::GEOMETRY): { "visible": true },
                    (topics::PARTICLES): { "visible": true },
                    (topics::PARTICLE_STATE): { "visible": false },
                    (topics::SURFACE_WEAR): { "visible": true },
                    (topics::CONTACTS): { "visible": true }
                },
                "layers": {
                    "grid": {
                        "layerId": "foxglove.Grid", "instanceId": "grid", "label": "Grid", "visible": true, "frameLocked": true,
                        "size": grid, "divisions": 20, "lineWidth": 1, "color": "#248eff",
                        "position": [0, 0, 0], "rotation": [0, 0, 0], "order": 1
                    }
                }
            },
            "Plot!energy": plot(vec![field_path(topics::STATS, "kinetic_energy"), field_path(topics::STATS, "rotational_energy")]),
            "Plot!contacts": second_plot,
            "Plot!speeds": plot(speeds),
            "Plot!holdup": plot(held)
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 0.1 },
        "layout": {
            "first": "3D!sypka",
            "second": if sensors.is_empty() {
                json!({ "first": "Plot!energy", "second": "Plot!contacts", "direction": "column", "splitPercentage": 50 })
            } else {
                json!({
                    "first": { "first": "Plot!energy", "second": "Plot!contacts", "direction": "column", "splitPercentage": 50 },
                    "second": { "first": "Plot!speeds", "second": "Plot!holdup", "direction": "column", "splitPercentage": 50 },
                    "direction": "column",
                    "splitPercentage": 50
                })
            },
            "direction": "row",
            "splitPercentage": 65
        }
    });
    serde_json::to_string_pretty(&v).expect("layout serialises")
}
