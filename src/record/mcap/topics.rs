//! Every topic Sypka writes, with the schema of each JSON topic and the types of its JSON messages.
//!
//! | topic | schema | content |
//! |---|---|---|
//! | [`GEOMETRY`] `/geometry` | foxglove.SceneUpdate | the surfaces at t = 0, then moving surfaces (and belt stripes) at every frame |
//! | [`SURFACE_WEAR`] `/surfaces/wear` | foxglove.SceneUpdate | meshes coloured per triangle by wear depth or shear work |
//! | [`PARTICLES`] `/particles` | foxglove.SceneUpdate | one entity, one sphere per particle (diameter), coloured by `output.color_by`, plus a legend |
//! | [`PARTICLE_STATE`] `/particles/state` | foxglove.PointCloud | float64 x y z vx vy vz wx wy wz radius qw qx qy qz, uint32 id material shape body |
//! | [`CONTACTS`] `/contacts` | foxglove.SceneUpdate | the force network (only with `output.contacts` > 0) |
//! | [`STATS`] `/stats` | JSON [`STATS_JSON`] | [`Stats`](crate::analysis::Stats): time, kinetic_energy, rotational_energy, particles, contacts, max_overlap_ratio |
//! | [`sensor_topic`] `/sensors/<name>` | JSON [`FLOW_JSON`] | [`FlowSample`](crate::sensors::FlowSample) of a flow sensor |
//! | [`surface_load_topic`] `/surfaces/<name>/load` | JSON [`LOAD_JSON`] | [`SurfaceLoadMessage`] of a load sensor |

use crate::world::SurfaceLoad;
use serde::Serialize;

/// The surfaces at t = 0, then the moving ones at every frame (foxglove.SceneUpdate).
pub const GEOMETRY: &str = "/geometry";
/// The particles as spheres, with the colour legend (foxglove.SceneUpdate).
pub const PARTICLES: &str = "/particles";
/// The particle state (foxglove.PointCloud; fields `point_cloud::STATE_FIELDS` then `point_cloud::STATE_INTS`).
pub const PARTICLE_STATE: &str = "/particles/state";
/// The wear map of the mesh surfaces (foxglove.SceneUpdate).
pub const SURFACE_WEAR: &str = "/surfaces/wear";
/// The force network (foxglove.SceneUpdate).
pub const CONTACTS: &str = "/contacts";
/// Run statistics (JSON, [`STATS_JSON`]).
pub const STATS: &str = "/stats";
/// What the sinks (by kind) and the domain bounds removed (JSON, [`SINKS_JSON`]).
pub const SINKS: &str = "/sinks";

/// Alarms raised during the run: a region blocking (JSON, [`EVENT_JSON`]).
pub const EVENTS: &str = "/events";

/// The mass balance: what came in, is in the world, was removed (JSON, [`MASS_JSON`]).
pub const MASS: &str = "/mass";

/// The run's scenario as parsed (`--set`s applied) and its derived time-step numbers, once
/// at its start (JSON, [`SCENARIO_JSON`]).
pub const SCENARIO: &str = "/scenario";

/// The topic of the hold-up region `name` (JSON, [`REGION_JSON`]).
///
/// # Example
/// ```
/// assert_eq!(sypka::record::topics::region_topic("chute"), "/regions/chute");
/// ```
pub fn region_topic(name: &str) -> String {
    format!("/regions/{name}")
}

/// The topic of the liner map of the mesh surface `name` (JSON, [`LINER_JSON`]).
///
/// # Example
/// ```
/// assert_eq!(sypka::record::topics::liner_topic("spoon"), "/surfaces/spoon/liner");
/// ```
pub fn liner_topic(name: &str) -> String {
    format!("/surfaces/{name}/liner")
}

/// The topic of the sink `name` (JSON, [`SINK_JSON`]).
///
/// # Example
/// ```
/// assert_eq!(sypka::record::topics::sink_topic("spill"), "/sinks/spill");
/// ```
pub fn sink_topic(name: &str) -> String {
    format!("/sinks/{name}")
}

/// The topic of the flow sensor `name` (JSON, [`FLOW_JSON`]).
///
/// # Example
/// ```
/// assert_eq!(sypka::record::topics::sensor_topic("exit"), "/sensors/exit");
/// ```
pub fn sensor_topic(name: &str) -> String {
    format!("/sensors/{name}")
}

/// The topic of the load sensor on the surface `surface` (JSON, [`LOAD_JSON`]).
///
/// # Example
/// ```
/// assert_eq!(sypka::record::topics::surface_load_topic("hood"), "/surfaces/hood/load");
/// ```
pub fn surface_load_topic(surface: &str) -> String {
    format!("/surfaces/{surface}/load")
}

/// Foxglove's message path of the field `field` of a JSON `topic` (what a plot shows).
///
/// # Example
/// ```
/// use sypka::record::topics;
/// assert_eq!(topics::field_path(topics::STATS, "contacts"), "/stats.contacts");
/// ```
pub fn field_path(topic: &str, field: &str) -> String {
    format!("{topic}.{field}")
}

/// A JSON topic's schema: its name and its JSON schema (encoding `jsonschema`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JsonSchema {
    /// Schema name, such as `sypka.Stats`.
    pub name: &'static str,
    /// The JSON schema text.
    pub schema: &'static str,
}

/// JSON schema of [`STATS`].
pub const STATS_SCHEMA: &str = r#"{"type":"object","title":"sypka.Stats","properties":{
"time":{"type":"number","description":"simulated time, s"},
"kinetic_energy":{"type":"number","description":"translational kinetic energy, J"},
"rotational_energy":{"type":"number","description":"rotational kinetic energy, J"},
"particles":{"type":"integer","description":"particles in the world (a clump counts once)"},"contacts":{"type":"integer"},
"max_overlap_ratio":{"type":"number","description":"largest overlap / smaller radius"}}}"#;

/// JSON schema of `/sensors/<name>` ([`sensor_topic`]).
pub const FLOW_SCHEMA: &str = r#"{"type":"object","title":"sypka.FlowSensor","properties":{
"time":{"type":"number","description":"simulated time, s"},
"mass_flow_rate":{"type":"number","description":"net mass crossing per second over the window, kg/s"},
"cumulative_mass":{"type":"number","description":"net mass crossed since t = 0, kg"},
"particles":{"type":"integer","description":"net particles crossed since t = 0"},
"window":{"type":"number","description":"averaging window, s"},
"window_mass":{"type":"number","description":"mass crossed along the normal in the window, kg"},
"mean_vx":{"type":"number","description":"its mass-weighted mean velocity, x, m/s"},
"mean_vy":{"type":"number","description":"its mass-weighted mean velocity, y, m/s"},
"mean_vz":{"type":"number","description":"its mass-weighted mean velocity, z, m/s"},
"mean_speed":{"type":"number","description":"its mass-weighted mean speed, m/s"},
"speed_spread":{"type":"number","description":"mass-weighted standard deviation of its speed, m/s"},
"centroid_offset":{"type":"number","description":"belt profiles: the load's centroid across the belt from its centreline, m (+ to its left looking downstream)"},
"cross_belt":{"type":"array","description":"belt profiles: the load's share per bin across the belt, from its right edge","items":{"type":"number"}},
"mass_per_metre":{"type":"number","description":"belt profiles: mass per metre of belt, kg/m"},
"along_speed":{"type":"number","description":"belt profiles: mass-weighted mean speed along the belt, m/s"},
"belt_speed":{"type":"number","description":"belt profiles: the belt's speed, m/s"},
"slip":{"type":"number","description":"belt profiles: 1 - along_speed / belt_speed"}}}"#;

/// JSON schema of `/surfaces/<name>/load` ([`surface_load_topic`]).
pub const LOAD_SCHEMA: &str = r#"{"type":"object","title":"sypka.SurfaceLoad","properties":{
"time":{"type":"number","description":"simulated time, s"},
"normal_force":{"type":"number","description":"sum of the magnitudes of the contact normal forces, N"},
"tangential_force":{"type":"number","description":"sum of the magnitudes of the contact tangential forces, N"},
"impact_energy":{"type":"number","description":"normal kinetic energy of arriving contacts since t = 0, J"},
"shear_work":{"type":"number","description":"work of tangential forces since t = 0, J"},
"force_x":{"type":"number","description":"force on the surface, x, N"},
"force_y":{"type":"number","description":"force on the surface, y, N"},
"force_z":{"type":"number","description":"force on the surface, z, N"},
"moment_x":{"type":"number","description":"moment on the surface about the sensor's point, x, N m"},
"moment_y":{"type":"number","description":"moment on the surface about the sensor's point, y, N m"},
"moment_z":{"type":"number","description":"moment on the surface about the sensor's point, z, N m"},
"power":{"type":"number","description":"power the surface's motion delivers to the particles, W"},
"work":{"type":"number","description":"that power's work since t = 0, J"}}}"#;

/// JSON schema of [`SINKS`].
pub const SINKS_SCHEMA: &str = r#"{"type":"object","title":"sypka.Sinks","properties":{
"time":{"type":"number","description":"simulated time, s"},
"product_mass":{"type":"number","description":"mass removed by the product sinks since t = 0, kg"},
"product_count":{"type":"integer","description":"particles removed by the product sinks since t = 0"},
"product_rate":{"type":"number","description":"product mass removed per second since the last sample, kg/s"},
"spill_mass":{"type":"number","description":"mass removed by the spill sinks since t = 0 (spillage), kg"},
"spill_count":{"type":"integer","description":"particles removed by the spill sinks since t = 0"},
"spill_rate":{"type":"number","description":"spillage per second since the last sample, kg/s"},
"domain_mass":{"type":"number","description":"mass that left the domain bounds since t = 0, kg"},
"domain_count":{"type":"integer","description":"particles that left the domain bounds since t = 0"}}}"#;

/// JSON schema of `/sinks/<name>` ([`sink_topic`]).
pub const SINK_SCHEMA: &str = r#"{"type":"object","title":"sypka.Sink","properties":{
"time":{"type":"number","description":"simulated time, s"},
"kind":{"type":"string","description":"Product or Spill"},
"mass":{"type":"number","description":"mass removed since t = 0, kg"},
"count":{"type":"integer","description":"particles removed since t = 0"},
"mass_rate":{"type":"number","description":"mass removed per second since the last sample, kg/s"}}}"#;

/// JSON schema of `/regions/<name>` ([`region_topic`]).
pub const REGION_SCHEMA: &str = r#"{"type":"object","title":"sypka.Region","properties":{
"time":{"type":"number","description":"simulated time, s"},
"mass":{"type":"number","description":"mass of the particles whose centre is inside (the hold-up), kg"},
"count":{"type":"integer","description":"particles inside"},
"inflow_rate":{"type":"number","description":"the inflow sensor's mass-flow rate, kg/s"},
"outflow_rate":{"type":"number","description":"the outflow sensor's mass-flow rate, kg/s"},
"blocked":{"type":"boolean","description":"the blockage alarm has been raised"}}}"#;

/// JSON schema of [`EVENTS`].
pub const EVENT_SCHEMA: &str = r#"{"type":"object","title":"sypka.Event","properties":{
"time":{"type":"number","description":"simulated time, s"},
"kind":{"type":"string","description":"what happened: blockage"},
"source":{"type":"string","description":"the region (or other part) it concerns"},
"message":{"type":"string","description":"the warning, in a sentence"}}}"#;

/// JSON schema of `/surfaces/<name>/liner` ([`liner_topic`]).
pub const LINER_SCHEMA: &str = r#"{"type":"object","title":"sypka.Liner","properties":{
"time":{"type":"number","description":"simulated time, s"},
"surface":{"type":"string"},
"throughput_mass":{"type":"number","description":"the throughput the wear rate is taken per, kg"},
"triangles":{"type":"array","description":"one entry per liner triangle (a mesh's, or a box's or cylinder's grid)","items":{"type":"object","properties":{
"triangle":{"type":"integer","description":"index in the mesh or grid"},
"x":{"type":"number","description":"centroid x, m"},"y":{"type":"number","description":"centroid y, m"},"z":{"type":"number","description":"centroid z, m"},
"a":{"type":"array","items":{"type":"number"},"description":"corner (x, y, z), m"},
"b":{"type":"array","items":{"type":"number"},"description":"corner (x, y, z), m"},
"c":{"type":"array","items":{"type":"number"},"description":"corner (x, y, z), m"},
"area":{"type":"number","description":"m2"},
"pressure":{"type":"number","description":"time-averaged normal pressure, Pa"},
"impact_energy_density":{"type":"number","description":"impact energy per area since t = 0, J/m2"},
"shear_work_density":{"type":"number","description":"shear work per area since t = 0, J/m2"},
"wear_depth_mm":{"type":"number","description":"Archard wear depth, mm"},
"wear_rate_mm_per_mt":{"type":"number","description":"wear depth per million tonnes of throughput, mm/Mt"}}}}}}"#;

/// The schema of every [`liner_topic`].
pub const LINER_JSON: JsonSchema = JsonSchema { name: "sypka.Liner", schema: LINER_SCHEMA };

/// The schema of every [`region_topic`].
pub const REGION_JSON: JsonSchema = JsonSchema { name: "sypka.Region", schema: REGION_SCHEMA };
/// The schema of [`EVENTS`].
pub const EVENT_JSON: JsonSchema = JsonSchema { name: "sypka.Event", schema: EVENT_SCHEMA };

/// One [`EVENTS`] message.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EventMessage {
    /// What happened: `blockage`.
    pub kind: &'static str,
    /// The warning, in a sentence.
    pub message: String,
    /// The region (or other part) it concerns.
    pub source: String,
    /// Simulated time, s.
    pub time: f64,
}

/// The schema of [`SINKS`].
pub const SINKS_JSON: JsonSchema = JsonSchema { name: "sypka.Sinks", schema: SINKS_SCHEMA };
/// The schema of [`MASS`].
pub const MASS_JSON: JsonSchema = JsonSchema {
    name: "sypka.MassBalance",
    schema: r#"{"type":"object","title":"sypka.MassBalance","properties":{
"time":{"type":"number","description":"simulated time, s"},
"inserted":{"type":"number","description":"placed at t = 0 plus inserted by factories, kg"},
"inserted_count":{"type":"integer"},
"present":{"type":"number","description":"in the world now, kg"},
"present_count":{"type":"integer"},
"removed":{"type":"number","description":"removed by sinks and the domain bounds, kg"},
"removed_count":{"type":"integer"}}}"#,
};
/// The schema of [`SCENARIO`].
pub const SCENARIO_JSON: JsonSchema = JsonSchema {
    name: "sypka.Scenario",
    schema: r#"{"type":"object","title":"sypka.Scenario","properties":{
"file":{"type":"string","description":"the scenario file"},
"scenario":{"type":"object","description":"the scenario as parsed, --set values applied","properties":{"name":{"type":"string"},"duration":{"type":"number","description":"s"}}},
"sets":{"type":"array","items":{"type":"string"},"description":"the --set values"},
"time_step":{"type":"number","description":"the chosen step, s"},
"rayleigh_step":{"type":"number","description":"the Rayleigh step of the smallest radius, s"},
"steps":{"type":"integer"},
"contacts":{"type":"array","description":"per material pair","items":{"type":"object","properties":{
"materials":{"type":"array","items":{"type":"string"}},"contact_time":{"type":"number","description":"Hertz contact time, s"},
"steps_per_contact":{"type":"number"}}}}}}"#,
};
/// The schema of every [`sink_topic`].
pub const SINK_JSON: JsonSchema = JsonSchema { name: "sypka.Sink", schema: SINK_SCHEMA };

/// One [`MASS`] message (fields in alphabetical order).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MassMessage {
    /// Placed at t = 0 plus inserted by factories, kg.
    pub inserted: f64,
    /// Particles placed or inserted.
    pub inserted_count: u64,
    /// In the world now, kg.
    pub present: f64,
    /// Particles in the world.
    pub present_count: u64,
    /// Removed by sinks and the domain bounds, kg.
    pub removed: f64,
    /// Particles removed.
    pub removed_count: u64,
    /// Simulated time, s.
    pub time: f64,
}

impl MassMessage {
    /// The balance `m` at `time` (s).
    pub fn new(time: f64, m: &crate::world::MassBalance) -> Self {
        MassMessage {
            inserted: m.inserted,
            inserted_count: m.inserted_count,
            present: m.present,
            present_count: m.present_count,
            removed: m.removed,
            removed_count: m.removed_count,
            time,
        }
    }
}

/// One [`SINKS`] message: the removals by kind (fields in alphabetical order, as every
/// JSON message's).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SinksMessage {
    /// Particles that left the domain bounds since t = 0.
    pub domain_count: u64,
    /// Mass that left the domain bounds since t = 0, kg.
    pub domain_mass: f64,
    /// Particles removed by product sinks since t = 0.
    pub product_count: u64,
    /// Mass removed by product sinks since t = 0, kg.
    pub product_mass: f64,
    /// Product mass per second since the last sample, kg/s.
    pub product_rate: f64,
    /// Particles removed by spill sinks since t = 0.
    pub spill_count: u64,
    /// Spillage since t = 0, kg.
    pub spill_mass: f64,
    /// Spillage per second since the last sample, kg/s.
    pub spill_rate: f64,
    /// Simulated time, s.
    pub time: f64,
}

/// One [`sink_topic`] message.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SinkMessage {
    /// Particles removed since t = 0.
    pub count: u64,
    /// Product or spill.
    pub kind: crate::world::SinkKind,
    /// Mass removed since t = 0, kg.
    pub mass: f64,
    /// Mass removed per second since the last sample, kg/s.
    pub mass_rate: f64,
    /// Simulated time, s.
    pub time: f64,
}

impl SinkMessage {
    /// The message of sink `s` at `time` (s), removing `mass_rate` kg/s.
    pub fn new(time: f64, s: &crate::world::Sink, mass_rate: f64) -> Self {
        SinkMessage { count: s.removed, kind: s.kind, mass: s.removed_mass, mass_rate, time }
    }
}

/// The schema of [`STATS`].
pub const STATS_JSON: JsonSchema = JsonSchema { name: "sypka.Stats", schema: STATS_SCHEMA };
/// The schema of every [`sensor_topic`].
pub const FLOW_JSON: JsonSchema = JsonSchema { name: "sypka.FlowSensor", schema: FLOW_SCHEMA };
/// The schema of every [`surface_load_topic`].
pub const LOAD_JSON: JsonSchema = JsonSchema { name: "sypka.SurfaceLoad", schema: LOAD_SCHEMA };

/// One `/surfaces/<name>/load` message ([`LOAD_SCHEMA`]): the surface's load at `time`.
///
/// The fields are in alphabetical order, the order these messages have always been written
/// in (`sypka inspect --csv` takes its columns from the first message's keys).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SurfaceLoadMessage {
    /// Force on the surface, x, N.
    pub force_x: f64,
    /// Force on the surface, y, N.
    pub force_y: f64,
    /// Force on the surface, z, N.
    pub force_z: f64,
    /// Normal kinetic energy of arriving contacts since t = 0, J.
    pub impact_energy: f64,
    /// Moment on the surface about the sensor's point, x, N·m.
    pub moment_x: f64,
    /// Moment on the surface about the sensor's point, y, N·m.
    pub moment_y: f64,
    /// Moment on the surface about the sensor's point, z, N·m.
    pub moment_z: f64,
    /// Sum of the magnitudes of the contact normal forces, N.
    pub normal_force: f64,
    /// Power the surface's motion delivers to the particles, W.
    pub power: f64,
    /// Work of tangential forces since t = 0, J.
    pub shear_work: f64,
    /// Sum of the magnitudes of the contact tangential forces, N.
    pub tangential_force: f64,
    /// Simulated time, s.
    pub time: f64,
    /// The power's work since t = 0, J.
    pub work: f64,
}

impl SurfaceLoadMessage {
    /// The message of load `l` at simulated time `time` (s), its moment about `about` (m).
    pub fn new(time: f64, l: &SurfaceLoad, about: crate::math::DVec3) -> Self {
        let m = l.moment_about(about);
        SurfaceLoadMessage {
            force_x: l.force.x,
            force_y: l.force.y,
            force_z: l.force.z,
            impact_energy: l.impact_energy,
            moment_x: m.x,
            moment_y: m.y,
            moment_z: m.z,
            normal_force: l.normal_force,
            power: l.power,
            shear_work: l.shear_work,
            tangential_force: l.tangential_force,
            time,
            work: l.work,
        }
    }
}

/// A JSON message's bytes (any of [`Stats`](crate::analysis::Stats),
/// [`FlowSample`](crate::sensors::FlowSample), [`SurfaceLoadMessage`]).
pub fn to_json(message: &impl Serialize) -> Result<Vec<u8>, String> {
    serde_json::to_vec(message).map_err(|e| e.to_string())
}
