//! Every topic Sypka writes, with the schema of each JSON topic and the types of its JSON messages.
//!
//! | topic | schema | content |
//! |---|---|---|
//! | [`GEOMETRY`] `/geometry` | foxglove.SceneUpdate | the surfaces at t = 0, then moving surfaces (and belt stripes) at every frame |
//! | [`SURFACE_WEAR`] `/surfaces/wear` | foxglove.SceneUpdate | meshes coloured per triangle by wear depth or shear work |
//! | [`PARTICLES`] `/particles` | foxglove.SceneUpdate | one entity, one sphere per particle (diameter), coloured by `output.color_by`, plus a legend |
//! | [`PARTICLE_STATE`] `/particles/state` | foxglove.PointCloud | float64 x y z vx vy vz wx wy wz radius, uint32 id |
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
/// The particle state (foxglove.PointCloud; fields `point_cloud::STATE_FIELDS` then `id`).
pub const PARTICLE_STATE: &str = "/particles/state";
/// The wear map of the mesh surfaces (foxglove.SceneUpdate).
pub const SURFACE_WEAR: &str = "/surfaces/wear";
/// The force network (foxglove.SceneUpdate).
pub const CONTACTS: &str = "/contacts";
/// Run statistics (JSON, [`STATS_JSON`]).
pub const STATS: &str = "/stats";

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
"particles":{"type":"integer"},"contacts":{"type":"integer"},
"max_overlap_ratio":{"type":"number","description":"largest overlap / smaller radius"}}}"#;

/// JSON schema of `/sensors/<name>` ([`sensor_topic`]).
pub const FLOW_SCHEMA: &str = r#"{"type":"object","title":"sypka.FlowSensor","properties":{
"time":{"type":"number","description":"simulated time, s"},
"mass_flow_rate":{"type":"number","description":"net mass crossing per second over the window, kg/s"},
"cumulative_mass":{"type":"number","description":"net mass crossed since t = 0, kg"},
"particles":{"type":"integer","description":"net particles crossed since t = 0"},
"window":{"type":"number","description":"averaging window, s"}}}"#;

/// JSON schema of `/surfaces/<name>/load` ([`surface_load_topic`]).
pub const LOAD_SCHEMA: &str = r#"{"type":"object","title":"sypka.SurfaceLoad","properties":{
"time":{"type":"number","description":"simulated time, s"},
"normal_force":{"type":"number","description":"sum of contact normal forces, N"},
"tangential_force":{"type":"number","description":"sum of contact tangential forces, N"},
"impact_energy":{"type":"number","description":"normal kinetic energy of arriving contacts since t = 0, J"},
"shear_work":{"type":"number","description":"work of tangential forces since t = 0, J"}}}"#;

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
    /// Normal kinetic energy of arriving contacts since t = 0, J.
    pub impact_energy: f64,
    /// Sum of contact normal forces, N.
    pub normal_force: f64,
    /// Work of tangential forces since t = 0, J.
    pub shear_work: f64,
    /// Sum of contact tangential forces, N.
    pub tangential_force: f64,
    /// Simulated time, s.
    pub time: f64,
}

impl SurfaceLoadMessage {
    /// The message of load `l` at simulated time `time` (s).
    pub fn new(time: f64, l: &SurfaceLoad) -> Self {
        SurfaceLoadMessage {
            impact_energy: l.impact_energy,
            normal_force: l.normal_force,
            shear_work: l.shear_work,
            tangential_force: l.tangential_force,
            time,
        }
    }
}

/// A JSON message's bytes (any of [`Stats`](crate::analysis::Stats),
/// [`FlowSample`](crate::sensors::FlowSample), [`SurfaceLoadMessage`]).
pub fn to_json(message: &impl Serialize) -> Result<Vec<u8>, String> {
    serde_json::to_vec(message).map_err(|e| e.to_string())
}
