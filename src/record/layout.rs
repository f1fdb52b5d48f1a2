//! A Foxglove Studio layout fitted to one run: a 3D panel aimed at the scene with the
//! surfaces and particles visible, and plots of the run's statistics.

use super::topics::{self, field_path};
use crate::math::DVec3;
use crate::world::World;
use serde_json::json;

/// An axis-aligned box grown to hold what it is given (m); empty at first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Lower corner, m.
    pub lo: DVec3,
    /// Upper corner, m.
    pub hi: DVec3,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds { lo: DVec3::splat(f64::INFINITY), hi: DVec3::splat(f64::NEG_INFINITY) }
    }
}

impl Bounds {
    /// Grows to hold the box `lo`–`hi`.
    pub fn include(&mut self, lo: DVec3, hi: DVec3) {
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
    }

    /// Grows to hold every particle of `world` as it is now.
    pub fn include_particles(&mut self, world: &World) {
        for (x, r) in world.particles.position.iter().zip(&world.particles.radius) {
            self.include(*x - DVec3::splat(*r), *x + DVec3::splat(*r));
        }
    }

    /// The centre and half-diagonal (m, at least 5 cm) a camera frames; `None` while empty.
    pub fn view(&self) -> Option<(DVec3, f64)> {
        (self.lo.is_finite() && self.hi.is_finite()).then(|| (0.5 * (self.lo + self.hi), (0.5 * (self.hi - self.lo).length()).max(0.05)))
    }
}

/// What a run shows at t = 0: its particles and bounded surfaces (planes are unbounded and
/// left out).
pub fn scene_bounds(world: &World) -> Bounds {
    let mut b = Bounds::default();
    b.include_particles(world);
    for s in &world.surfaces.surfaces {
        if let Some((lo, hi)) = s.aabb {
            b.include(lo, hi);
        }
    }
    b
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

/// Layout JSON (Studio's `LayoutData`) for a run of `duration` s whose camera frames the
/// sphere at `center` of radius `extent` (m): the 3D panel with surfaces, particles and the
/// wear map, a plot of the energies, and one of contacts — or, when the run has flow
/// sensors (`/sensors/<name>`), of their mass-flow rates, with a plot of their mean speeds
/// against the belts' speeds and one of the hold-up regions' masses and the spillage, where
/// the run has them. It plays at a speed of duration / 30 s (so that a run plays in about
/// half a minute, within Studio's 0.01–5×), legends above the plots.
///
/// # Example
/// ```
/// use sypka::record::{layout_json, Measured};
/// let m = Measured { sensors: vec!["exit".into()], ..Measured::default() };
/// let l = layout_json(sypka::math::DVec3::ZERO, 0.1, 4.0, &m);
/// assert!(l.contains("\"/particles\"") && l.contains("/sensors/exit.mass_flow_rate") && l.contains("/sensors/exit.mean_speed"));
/// let v: serde_json::Value = serde_json::from_str(&l).unwrap();
/// assert_eq!(v["playbackConfig"]["speed"], 0.133);
/// ```
pub fn layout_json(center: DVec3, extent: f64, duration: f64, measured: &Measured) -> String {
    let sensors = &measured.sensors;
    // A time plot of the message paths `paths`, each labelled in the legend by its topic's
    // last part and its field.
    let plot = |paths: Vec<String>| {
        let label = |p: &str| p.rsplit('/').next().unwrap_or(p).replace('.', " ");
        let paths: Vec<serde_json::Value> = paths
            .into_iter()
            .map(|p| json!({ "value": p, "label": label(&p), "enabled": true, "timestampMethod": "receiveTime" }))
            .collect();
        json!({
            "paths": paths, "showLegend": true, "legendDisplay": "top", "showPlotValuesInLegend": false, "isSynced": true,
            "xAxisVal": "timestamp", "showXAxisLabels": true, "showYAxisLabels": true, "sidebarDimension": 240
        })
    };
    let flow: Vec<String> = sensors.iter().map(|s| field_path(&topics::sensor_topic(s), "mass_flow_rate")).collect();
    let second_plot = plot(if flow.is_empty() { vec![field_path(topics::STATS, "contacts")] } else { flow });
    let mut speeds: Vec<String> = sensors.iter().map(|s| field_path(&topics::sensor_topic(s), "mean_speed")).collect();
    speeds.extend(measured.belts.iter().map(|s| field_path(&topics::sensor_topic(s), "belt_speed")));
    let mut held: Vec<String> = measured.regions.iter().map(|r| field_path(&topics::region_topic(r), "mass")).collect();
    if measured.sinks {
        held.push(field_path(topics::SINKS, "spill_mass"));
    }
    let grid = (extent * 3.0 * 10.0).round().max(1.0) / 10.0;
    // The sphere fits the panel's width: distance = radius / sin(fov / 2) with the
    // horizontal fov of a panel 0.8 times as wide as tall at fovy 45° (2 atan(0.8 tan 22.5°)
    // = 36.6°).
    let distance = extent / (18.3f64).to_radians().sin();
    let speed = ((duration / 30.0).clamp(0.01, 5.0) * 1000.0).round() / 1000.0;
    let v = json!({
        "configById": {
            "3D!sypka": {
                "followTf": "world",
                "scene": { "transforms": { "axisScale": 0.3 * extent, "showLabel": false } },
                "transforms": { "frame:world": { "visible": false } },
                "cameraState": {
                    "distance": distance, "perspective": true, "phi": 60, "thetaOffset": 35, "fovy": 45,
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
        "playbackConfig": { "speed": speed },
        "layout": {
            "first": "3D!sypka",
            "second": if sensors.is_empty() {
                json!({ "first": "Plot!energy", "second": "Plot!contacts", "direction": "column", "splitPercentage": 50 })
            } else {
                // Two columns of two: each plot tall enough for its legend above the curves.
                json!({
                    "first": { "first": "Plot!energy", "second": "Plot!contacts", "direction": "column", "splitPercentage": 50 },
                    "second": { "first": "Plot!speeds", "second": "Plot!holdup", "direction": "column", "splitPercentage": 50 },
                    "direction": "row",
                    "splitPercentage": 50
                })
            },
            "direction": "row",
            "splitPercentage": if sensors.is_empty() { 65 } else { 55 }
        }
    });
    serde_json::to_string_pretty(&v).expect("layout serialises")
}
