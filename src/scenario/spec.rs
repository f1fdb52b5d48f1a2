//! The scenario file format (RON, `version: 1`): serde structs only.

use crate::contact::{DampingModel, NormalModel, RollingModel, TangentialModel, TwistingModel};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A vector triple `(x, y, z)`.
pub type Triple = (f64, f64, f64);

/// A whole scenario. Units SI: s, m, kg, Pa, m/s, rad/s.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Format version; must be 1.
    pub version: u32,
    /// Name of the run.
    pub name: String,
    /// Gravitational acceleration, m/s² (default (0, 0, −9.81)).
    #[serde(default = "default_gravity")]
    pub gravity: Triple,
    /// Simulated time, s.
    pub duration: f64,
    /// `Auto(fraction: 0.2)` (default) or `Fixed(seconds)`.
    #[serde(default)]
    pub time_step: TimeStepSpec,
    /// Materials by name.
    pub materials: BTreeMap<String, MaterialSpec>,
    /// Pair properties; every pair of materials that can meet.
    #[serde(default)]
    pub interactions: Vec<InteractionSpec>,
    /// Working surfaces.
    #[serde(default)]
    pub surfaces: Vec<SurfaceSpec>,
    /// Clump templates by name: rigid unions of overlapping spheres that particles and
    /// factories may take as their `shape`.
    #[serde(default)]
    pub templates: BTreeMap<String, TemplateSpec>,
    /// Particles placed one by one.
    #[serde(default)]
    pub particles: Vec<ParticleSpec>,
    /// Particle factories (inlets).
    #[serde(default)]
    pub factories: Vec<FactorySpec>,
    /// Particles leaving this box are removed and counted.
    #[serde(default)]
    pub domain: Option<DomainSpec>,
    /// Regions that remove particles entering them.
    #[serde(default)]
    pub sinks: Vec<SinkSpec>,
    /// Mass-flow and surface-load sensors.
    #[serde(default)]
    pub sensors: Vec<SensorSpec>,
    /// Output settings.
    #[serde(default)]
    pub output: OutputSpec,
    /// Highest impact speed to expect, m/s, for the time-step guard (default: derived).
    #[serde(default)]
    pub expected_speed: Option<f64>,
    /// Overlap over the smaller radius above which the run stops (default 0.25).
    #[serde(default = "default_overlap")]
    pub max_overlap_ratio: f64,
}

fn identity() -> (f64, f64, f64, f64) {
    (1.0, 0.0, 0.0, 0.0)
}
fn default_gravity() -> Triple {
    (0.0, 0.0, -9.81)
}
fn default_overlap() -> f64 {
    0.25
}

/// Time-step rule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum TimeStepSpec {
    /// A fraction of the Rayleigh step of the smallest radius.
    Auto {
        /// Fraction, −, in (0, 1].
        fraction: f64,
    },
    /// A fixed step, s.
    Fixed(f64),
}

impl Default for TimeStepSpec {
    fn default() -> Self {
        TimeStepSpec::Auto { fraction: 0.2 }
    }
}

/// A material.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// kg/m³.
    pub density: f64,
    /// Pa.
    pub youngs_modulus: f64,
    /// −, in (−1, 0.5).
    pub poisson_ratio: f64,
    /// Drops the material's compliance (a rigid plane).
    #[serde(default)]
    pub rigid: bool,
    /// Archard wear law of a liner material, for the wear map.
    #[serde(default)]
    pub wear: Option<WearSpec>,
}

/// Archard wear: depth = coefficient × shear work / (hardness × area).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WearSpec {
    /// Dimensionless wear coefficient k.
    pub coefficient: f64,
    /// Hardness H, Pa.
    pub hardness: f64,
}

/// What two materials do when they meet.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionSpec {
    /// The two material names (may be equal).
    pub materials: (String, String),
    /// Coefficient of restitution, [0, 1].
    pub restitution: f64,
    /// Sliding friction μ, ≥ 0.
    pub friction: f64,
    /// Rolling friction μ_r, ≥ 0 (default 0).
    #[serde(default)]
    pub rolling_friction: f64,
    /// Contact-law slots; unset slots take the defaults.
    #[serde(default)]
    pub model: ModelSpec,
}

/// Contact-law slots as written in a scenario; `None` fields take the defaults
/// (rolling: `Epsd` when `rolling_friction` > 0, else `None`).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// Normal slot.
    #[serde(default)]
    pub normal: Option<NormalModel>,
    /// Damping slot.
    #[serde(default)]
    pub damping: Option<DampingModel>,
    /// Tangential slot.
    #[serde(default)]
    pub tangential: Option<TangentialModel>,
    /// Twisting slot.
    #[serde(default)]
    pub twisting: Option<TwistingModel>,
    /// Rolling slot.
    #[serde(default)]
    pub rolling: Option<RollingModel>,
    /// Contact-patch shift switch (default true).
    #[serde(default)]
    pub patch_shift: Option<bool>,
}

/// A working surface.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    /// Name.
    pub name: String,
    /// Material name.
    pub material: String,
    /// Geometry.
    pub shape: ShapeSpec,
    /// Placement of a mesh or box (translation m, rotation degrees about x, then y, then z).
    #[serde(default)]
    pub pose: Option<PoseSpec>,
    /// Prescribed motion (default: fixed).
    #[serde(default)]
    pub motion: Option<MotionSpec>,
    /// When the surface exists (default: always).
    #[serde(default)]
    pub active: Option<ActiveSpec>,
}

/// Prescribed surface motion.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MotionSpec {
    /// A conveyor belt surface moving at `velocity` (m/s); the surface itself stays put.
    Belt {
        /// m/s.
        velocity: Triple,
    },
    /// Rotation about the axis through `axis_point` along `axis`, at `angular_velocity` rad/s.
    Rotating {
        /// m.
        axis_point: Triple,
        /// Direction.
        axis: Triple,
        /// rad/s, right-handed about `axis`.
        angular_velocity: f64,
    },
    /// Translation at `velocity` (m/s).
    Translating {
        /// m/s.
        velocity: Triple,
    },
}

/// A time window, s: the surface exists for `from` ≤ t < `until`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActiveSpec {
    /// s (default 0).
    #[serde(default)]
    pub from: f64,
    /// s (default: forever).
    #[serde(default = "forever")]
    pub until: f64,
}

fn forever() -> f64 {
    f64::INFINITY
}

/// An inlet region.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum RegionSpec {
    /// A box (whole particles inside).
    Box {
        /// m.
        center: Triple,
        /// m.
        half_extents: Triple,
    },
    /// A flat disk.
    Disk {
        /// m.
        center: Triple,
        /// Direction.
        normal: Triple,
        /// m.
        radius: f64,
    },
}

/// Insertion rate.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub enum RateSpec {
    /// kg/s.
    Mass(f64),
    /// Particles per second.
    Count(f64),
}

/// A radius distribution, m.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DistributionSpec {
    /// One radius.
    Mono(f64),
    /// Uniform in [min, max].
    Uniform {
        /// m.
        min: f64,
        /// m.
        max: f64,
    },
    /// Normal, truncated to [min, max].
    Normal {
        /// m.
        mean: f64,
        /// m.
        std: f64,
        /// m.
        min: f64,
        /// m.
        max: f64,
    },
    /// Radii with fractions.
    Table(Vec<(f64, f64)>),
}

/// What distribution fractions count.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub enum BasisSpec {
    /// Number fractions.
    #[default]
    Number,
    /// Mass fractions.
    Mass,
}

/// A particle factory.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FactorySpec {
    /// Name for logs (default `factories[k]`).
    #[serde(default)]
    pub name: Option<String>,
    /// Material name.
    pub material: String,
    /// Where particles appear.
    pub region: RegionSpec,
    /// How fast.
    pub rate: RateSpec,
    /// Radius distribution (of a clump: its bounding radius).
    pub radius: DistributionSpec,
    /// The template every particle takes (a clump), or leave out for spheres.
    #[serde(default)]
    pub shape: Option<String>,
    /// A mixture of templates with fractions, `[("grain4", 0.7), ("lump8", 0.3)]`
    /// (instead of `shape`).
    #[serde(default)]
    pub shapes: Vec<(String, f64)>,
    /// What the `shapes` fractions count: `Number` (default) or `Mass`.
    #[serde(default)]
    pub shapes_basis: BasisSpec,
    /// What the distribution's fractions count (default Number).
    #[serde(default)]
    pub basis: BasisSpec,
    /// Initial velocity, m/s.
    #[serde(default)]
    pub velocity: Triple,
    /// Random velocity added, uniform in a ball of this radius, m/s.
    #[serde(default)]
    pub velocity_spread: f64,
    /// Initial angular velocity, rad/s.
    #[serde(default)]
    pub angular_velocity: Triple,
    /// s (default 0).
    #[serde(default)]
    pub start: f64,
    /// s (default: never).
    #[serde(default)]
    pub stop: Option<f64>,
    /// kg after which it stops (default: no limit).
    #[serde(default)]
    pub total_mass: Option<f64>,
    /// Random seed (default 1).
    #[serde(default = "one_u64")]
    pub seed: u64,
}

fn one_u64() -> u64 {
    1
}

/// The domain box.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// Lower corner, m.
    pub min: Triple,
    /// Upper corner, m.
    pub max: Triple,
}

/// A removal region.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinkSpec {
    /// Name.
    pub name: String,
    /// Lower corner, m.
    pub min: Triple,
    /// Upper corner, m.
    pub max: Triple,
    /// What it takes: the product (the default) or spillage.
    #[serde(default)]
    pub kind: crate::world::SinkKind,
}

/// A sensor.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Name: topic `/sensors/<name>` (flow) or `/surfaces/<surface>/load` (load).
    pub name: String,
    /// What it measures.
    pub shape: SensorShapeSpec,
    /// Flow-rate averaging window, s (default 0.5).
    #[serde(default = "half")]
    pub window: f64,
}

fn half() -> f64 {
    0.5
}

fn ten() -> usize {
    10
}

fn two() -> f64 {
    2.0
}

fn four_fifths() -> f64 {
    0.8
}

/// Sensor geometry, or a surface load.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SensorShapeSpec {
    /// Mass crossing an unbounded plane along `normal`.
    Plane {
        /// m.
        point: Triple,
        /// Counted direction.
        normal: Triple,
    },
    /// Mass crossing a rectangle: `axis` is the in-plane direction of `half_extents.0`.
    Rectangle {
        /// m.
        center: Triple,
        /// Counted direction.
        normal: Triple,
        /// In-plane direction.
        axis: Triple,
        /// m.
        half_extents: (f64, f64),
    },
    /// Mass crossing a disk.
    Disk {
        /// m.
        center: Triple,
        /// Counted direction.
        normal: Triple,
        /// m.
        radius: f64,
    },
    /// A belt's load profile at a cross-section `at` m from the belt's centre along its
    /// motion: the flow, the load's centroid across the belt, its distribution in `bins`,
    /// its mass per metre and its speed against the belt's (the belt a `Box` with
    /// `motion: Belt`).
    Belt {
        /// The belt surface's name.
        surface: String,
        /// Where along the belt, from its centre in the direction of motion, m.
        #[serde(default)]
        at: f64,
        /// Bins across the belt's width (default 10).
        #[serde(default = "ten")]
        bins: usize,
        /// How high above the belt the section reaches, m (default 0.5).
        #[serde(default = "half")]
        height: f64,
    },
    /// The mass inside a box over time (the hold-up), and with `inflow` and `outflow` (the
    /// names of the flow sensors measuring what enters and leaves) the blockage alarm.
    Region {
        /// Lower corner, m.
        min: Triple,
        /// Upper corner, m.
        max: Triple,
        /// The flow sensor measuring what enters.
        #[serde(default)]
        inflow: Option<String>,
        /// The flow sensor measuring what leaves.
        #[serde(default)]
        outflow: Option<String>,
        /// The alarm: how long the hold-up must rise with the outflow short, s (default 2).
        #[serde(default = "two")]
        alarm_after: f64,
        /// The alarm: the outflow share of the inflow below which it is short (default 0.8).
        #[serde(default = "four_fifths")]
        outflow_share: f64,
    },
    /// Forces, moment, power and energies on a working surface.
    Load {
        /// The surface's name.
        surface: String,
        /// The point the moment is taken about, m (default: the origin).
        #[serde(default)]
        about: Option<Triple>,
    },
}

/// Surface geometry.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ShapeSpec {
    /// Solid below the plane; `normal` points into the free side.
    Plane {
        /// A point on the plane, m.
        point: Triple,
        /// Normal into the free side.
        normal: Triple,
    },
    /// A solid box.
    Box {
        /// Centre, m.
        center: Triple,
        /// Half extents, m.
        half_extents: Triple,
    },
    /// A cylinder from `base` along `axis`.
    Cylinder {
        /// Centre of the base, m.
        base: Triple,
        /// Axis direction.
        axis: Triple,
        /// Radius, m.
        radius: f64,
        /// Height, m.
        height: f64,
        /// A container wall with particles inside (default false).
        #[serde(default)]
        inside: bool,
    },
    /// A conveyor belt, flat or troughed on three- or five-roll idler sets: in its own frame
    /// (`pose`) its carrying strand runs along x over `length` m, centred at the origin, its
    /// centre panel at z = 0; `rolls: 3` gives a centre panel and two wings at
    /// `trough_angle` degrees, each a third of the `width`; `rolls: 5` five panels of a fifth,
    /// the inner wings at half the angle. With a `pulley_radius` the belt is the whole loop:
    /// it wraps a head pulley (axis along y at x = length/2, z = −radius) and a tail pulley
    /// (x = −length/2), the trough flattening over one belt width before each, and returns
    /// underneath. Rigid: the belt does not sag between idlers. Give it
    /// `motion: Belt(velocity)` along its x to make it move.
    Conveyor {
        /// Belt width (along the troughed profile), m.
        width: f64,
        /// Length of the strand, m.
        length: f64,
        /// Trough angle of the wing rolls, degrees (0–45; default 0: flat).
        #[serde(default)]
        trough_angle: f64,
        /// Rolls per idler set: 1, 3 or 5 (default 3).
        #[serde(default = "three")]
        rolls: u32,
        /// Head and tail pulley radius, m (default 0: the carrying strand alone).
        #[serde(default)]
        pulley_radius: f64,
    },
    /// A triangle mesh file (STL binary/ASCII, OBJ), relative to the scenario file.
    Mesh {
        /// Path.
        file: String,
        /// Scale from file units to m (default 1).
        #[serde(default = "one")]
        scale: f64,
    },
}

fn one() -> f64 {
    1.0
}

fn three() -> u32 {
    3
}

/// A rigid placement.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// m.
    #[serde(default)]
    pub translation: Triple,
    /// Degrees about x, then y, then z.
    #[serde(default)]
    pub rotation: Triple,
}

/// A clump template: its member spheres in the template's own frame (the engine moves
/// them into the principal frame of their union), `(spheres: [((x, y, z), r), …])`; or a
/// closed mesh filled with N spheres, `FromMesh(file: "rock.stl", spheres: 8)`
/// (`clump::fill`; the file beside the scenario, in any units: a particle scales it).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(rename = "FromMesh", deny_unknown_fields)]
pub struct TemplateSpec {
    /// A closed STL or OBJ mesh to fill, relative to the scenario's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The member spheres, ((x, y, z) centre m, radius m) each; with `file`, how many.
    pub spheres: TemplateSpheres,
    /// With `file`: the smallest sphere, as a fraction of the largest inscribed one's
    /// radius (default `clump::SMALLEST_DEFAULT`, 0.7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smallest: Option<f64>,
}

/// A template's spheres: given, or how many to fill its mesh with.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum TemplateSpheres {
    /// ((x, y, z) centre, radius) of each member sphere, m.
    Given(Vec<(Triple, f64)>),
    /// The number of spheres to fill the mesh with.
    Count(u64),
}

impl<'de> Deserialize<'de> for TemplateSpheres {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Either;
        impl<'de> serde::de::Visitor<'de> for Either {
            type Value = TemplateSpheres;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a list of spheres [((x, y, z), radius), …], or with `file:` a number of spheres")
            }
            fn visit_u64<E: serde::de::Error>(self, n: u64) -> Result<Self::Value, E> {
                Ok(TemplateSpheres::Count(n))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut list = Vec::new();
                while let Some(s) = seq.next_element()? {
                    list.push(s);
                }
                Ok(TemplateSpheres::Given(list))
            }
        }
        d.deserialize_any(Either)
    }
}

/// One particle: a sphere, or a clump when it names a `shape`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Material name.
    pub material: String,
    /// m: a sphere's radius; a clump's bounding radius (its template scaled to it).
    pub radius: f64,
    /// A template of `templates`: the particle is that clump (default: a sphere).
    #[serde(default)]
    pub shape: Option<String>,
    /// The clump's orientation, a unit quaternion (w, x, y, z) turning the frame its
    /// template was written in into the world's (default identity; normalised); the
    /// clump's `position` is its centre of mass.
    #[serde(default = "identity")]
    pub orientation: (f64, f64, f64, f64),
    /// Centre (a clump's: its centre of mass), m.
    pub position: Triple,
    /// m/s.
    #[serde(default)]
    pub velocity: Triple,
    /// rad/s.
    #[serde(default)]
    pub angular_velocity: Triple,
}

/// Output settings.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// MCAP path, relative to the current folder (default `<name>.mcap`).
    #[serde(default)]
    pub file: Option<String>,
    /// Particle frames per simulated second (default 25).
    #[serde(default = "default_frame_rate")]
    pub frame_rate: f64,
    /// `/stats` samples per simulated second (default 200).
    #[serde(default = "default_stats_rate")]
    pub stats_rate: f64,
    /// Draw the force network of the strongest N particle contacts on `/contacts` (default 0: off).
    #[serde(default)]
    pub contacts: usize,
    /// What colours the particles: `Speed` (default), `Material`, `Size` or `Id`.
    #[serde(default)]
    pub color_by: crate::record::ColorBy,
    /// Simulated seconds between checkpoints (default: none); written next to the MCAP as
    /// `<name>.ckpt`, and also when the run is interrupted.
    #[serde(default)]
    pub checkpoint_every: Option<f64>,
    /// The flow sensor whose cumulative mass is the throughput the liners' wear rates are
    /// taken per (mm per million tonnes; default: none).
    #[serde(default)]
    pub throughput: Option<String>,
}

fn default_frame_rate() -> f64 {
    25.0
}
fn default_stats_rate() -> f64 {
    200.0
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            file: None,
            frame_rate: default_frame_rate(),
            stats_rate: default_stats_rate(),
            color_by: crate::record::ColorBy::Speed,
            contacts: 0,
            checkpoint_every: None,
            throughput: None,
        }
    }
}
