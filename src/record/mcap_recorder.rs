//! MCAP output for Foxglove: foxglove's protobuf schemas, written with the `mcap` crate
//! on a background thread (encoding and zstd off the step loop), stamped with simulated
//! time.
//!
//! | topic | schema | content |
//! |---|---|---|
//! | `/geometry` | foxglove.SceneUpdate | the surfaces, once at t = 0 |
//! | `/particles` | foxglove.SceneUpdate | one entity, one sphere per particle (diameter), coloured by speed |
//! | `/particles/state` | foxglove.PointCloud | float64 x y z vx vy vz wx wy wz radius, uint32 id |
//! | `/stats` | JSON (jsonschema) | time, kinetic_energy, rotational_energy, particles, contacts, max_overlap_ratio |

use super::{Frame, RecordError, Recorder, SurfaceGeometry};
use crate::analysis::Stats;
use crate::math::{DQuat, DVec3};
use foxglove::messages::{
    packed_element_field::NumericType, Color, CubePrimitive, CylinderPrimitive, PackedElementField, Point3, PointCloud,
    Pose, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, TriangleListPrimitive, Vector3,
};
use foxglove::Encode;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

const STATS_SCHEMA: &str = r#"{"type":"object","title":"sypka.Stats","properties":{
"time":{"type":"number","description":"simulated time, s"},
"kinetic_energy":{"type":"number","description":"translational kinetic energy, J"},
"rotational_energy":{"type":"number","description":"rotational kinetic energy, J"},
"particles":{"type":"integer"},"contacts":{"type":"integer"},
"max_overlap_ratio":{"type":"number","description":"largest overlap / smaller radius"}}}"#;

/// Wall-clock seconds between forced chunk flushes.
pub const FLUSH_SECONDS: f64 = 3.0;

enum Msg {
    Geometry(Vec<SurfaceGeometry>),
    Frame(Frame),
    Stats(Stats),
    Json { topic: String, schema: &'static str, json_schema: &'static str, time: f64, data: Vec<u8> },
}

/// Writes a run to an MCAP file (zstd, 8 MiB chunks) from a background thread.
pub struct McapRecorder {
    path: PathBuf,
    tx: Option<SyncSender<Msg>>,
    worker: Option<JoinHandle<Result<(), String>>>,
}

impl McapRecorder {
    /// Creates (or replaces) the file at `path` and starts the writer thread. Fails when
    /// the file cannot be created (a missing or unwritable folder).
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|e| RecordError(format!("cannot create {}: {e}", path.display())))?;
        let opts = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(8 << 20))
            .library(format!("sypka/{}", env!("CARGO_PKG_VERSION")));
        let writer = opts.create(BufWriter::new(file)).map_err(|e| RecordError(format!("{}: {e}", path.display())))?;
        let (tx, rx) = sync_channel::<Msg>(4);
        let worker = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || write_loop(writer, rx))
            .map_err(|e| RecordError(format!("cannot start the writer thread: {e}")))?;
        Ok(McapRecorder { path: path.to_path_buf(), tx: Some(tx), worker: Some(worker) })
    }

    fn send(&mut self, m: Msg) -> Result<(), RecordError> {
        let ok = self.tx.as_ref().is_some_and(|tx| tx.send(m).is_ok());
        if ok {
            Ok(())
        } else {
            // The writer stopped: report its error.
            Err(self.join().err().unwrap_or_else(|| RecordError(format!("{}: writer stopped", self.path.display()))))
        }
    }

    fn join(&mut self) -> Result<(), RecordError> {
        self.tx = None;
        match self.worker.take() {
            Some(h) => match h.join() {
                Ok(Ok(())) => Ok(()),
                Ok(Err(e)) => Err(RecordError(format!("writing {} failed: {e}", self.path.display()))),
                Err(_) => Err(RecordError(format!("writing {} failed: the writer thread panicked", self.path.display()))),
            },
            None => Ok(()),
        }
    }
}

impl Recorder for McapRecorder {
    fn setup(&mut self, surfaces: &[SurfaceGeometry]) -> Result<(), RecordError> {
        self.send(Msg::Geometry(surfaces.to_vec()))
    }
    fn frame(&mut self, frame: Frame) -> Result<(), RecordError> {
        self.send(Msg::Frame(frame))
    }
    fn stats(&mut self, stats: &Stats) -> Result<(), RecordError> {
        self.send(Msg::Stats(*stats))
    }
    fn sample(&mut self, topic: &str, schema: &'static str, json_schema: &'static str, time: f64, json: Vec<u8>) -> Result<(), RecordError> {
        self.send(Msg::Json { topic: topic.to_string(), schema, json_schema, time, data: json })
    }
    fn finish(&mut self) -> Result<(), RecordError> {
        self.join()
    }
}

impl Drop for McapRecorder {
    fn drop(&mut self) {
        let _ = self.join();
    }
}

struct Channels {
    geometry: u16,
    particles: u16,
    state: u16,
    stats: u16,
}

fn channel<T: Encode>(w: &mut mcap::Writer<BufWriter<File>>, topic: &str) -> Result<u16, String> {
    let schema = T::get_schema().ok_or("message type without schema")?;
    let sid = w.add_schema(&schema.name, &schema.encoding, &schema.data).map_err(|e| e.to_string())?;
    w.add_channel(sid, topic, &T::get_message_encoding(), &BTreeMap::new()).map_err(|e| e.to_string())
}

fn write_loop(mut w: mcap::Writer<BufWriter<File>>, rx: Receiver<Msg>) -> Result<(), String> {
    let result = (|| -> Result<(), String> {
        let ch = Channels {
            geometry: channel::<SceneUpdate>(&mut w, "/geometry")?,
            particles: channel::<SceneUpdate>(&mut w, "/particles")?,
            state: channel::<PointCloud>(&mut w, "/particles/state")?,
            stats: {
                let sid = w.add_schema("sypka.Stats", "jsonschema", STATS_SCHEMA.as_bytes()).map_err(|e| e.to_string())?;
                w.add_channel(sid, "/stats", "json", &BTreeMap::new()).map_err(|e| e.to_string())?
            },
        };
        let mut seq = [0u32; 4];
        let mut json_channels: BTreeMap<String, (u16, u32)> = BTreeMap::new();
        let mut last_flush = std::time::Instant::now();
        let mut buf = Vec::new();
        let mut put = |w: &mut mcap::Writer<BufWriter<File>>, chan: u16, k: usize, t: u64, data: &[u8]| {
            seq[k] += 1;
            let h = mcap::records::MessageHeader { channel_id: chan, sequence: seq[k], log_time: t, publish_time: t };
            w.write_to_known_channel(&h, data).map_err(|e| e.to_string())
        };
        for m in rx {
            // Crash safety: close the current chunk every few seconds of wall time, so that a
            // kill -9 or a power cut loses at most that much (the chunks before stay readable).
            if last_flush.elapsed().as_secs_f64() > FLUSH_SECONDS {
                w.flush().map_err(|e| e.to_string())?;
                last_flush = std::time::Instant::now();
            }
            buf.clear();
            match m {
                Msg::Geometry(g) => {
                    geometry_update(&g).encode(&mut buf).map_err(|e| e.to_string())?;
                    put(&mut w, ch.geometry, 0, 0, &buf)?;
                }
                Msg::Frame(f) => {
                    let t = nanos(f.time);
                    particle_update(&f).encode(&mut buf).map_err(|e| e.to_string())?;
                    put(&mut w, ch.particles, 1, t, &buf)?;
                    buf.clear();
                    point_cloud(&f).encode(&mut buf).map_err(|e| e.to_string())?;
                    put(&mut w, ch.state, 2, t, &buf)?;
                }
                Msg::Stats(s) => {
                    let json = serde_json::to_vec(&s).map_err(|e| e.to_string())?;
                    put(&mut w, ch.stats, 3, nanos(s.time), &json)?;
                }
                Msg::Json { topic, schema, json_schema, time, data } => {
                    if !json_channels.contains_key(&topic) {
                        let sid = w.add_schema(schema, "jsonschema", json_schema.as_bytes()).map_err(|e| e.to_string())?;
                        let id = w.add_channel(sid, &topic, "json", &BTreeMap::new()).map_err(|e| e.to_string())?;
                        json_channels.insert(topic.clone(), (id, 0));
                    }
                    let (id, n) = json_channels.get_mut(&topic).expect("channel just added");
                    *n += 1;
                    let t = nanos(time);
                    let h = mcap::records::MessageHeader { channel_id: *id, sequence: *n, log_time: t, publish_time: t };
                    w.write_to_known_channel(&h, &data).map_err(|e| e.to_string())?;
                }
            }
        }
        Ok(())
    })();
    // Close the file whatever happened, so that what was written stays readable.
    let finished = w.finish().map_err(|e| e.to_string());
    result.and(finished.map(|_| ()))
}

/// Simulated seconds to nanoseconds.
fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn stamp(t: f64) -> Timestamp {
    let ns = nanos(t);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn pose(p: DVec3, q: DQuat) -> Pose {
    Pose {
        position: Some(Vector3 { x: p.x, y: p.y, z: p.z }),
        orientation: Some(Quaternion { x: q.x, y: q.y, z: q.z, w: q.w }),
    }
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn entity(id: &str, t: f64) -> SceneEntity {
    SceneEntity { timestamp: Some(stamp(t)), frame_id: "world".into(), id: id.into(), frame_locked: true, ..Default::default() }
}

fn geometry_update(surfaces: &[SurfaceGeometry]) -> SceneUpdate {
    let entities = surfaces
        .iter()
        .map(|s| match s {
            SurfaceGeometry::Plane { name, point, normal, extent } => {
                let thick = 1e-3 * extent;
                let q = DQuat::from_rotation_arc(DVec3::Z, *normal);
                let mut e = entity(name, 0.0);
                e.cubes.push(CubePrimitive {
                    pose: Some(pose(*point - *normal * (0.5 * thick), q)),
                    size: Some(Vector3 { x: 2.0 * extent, y: 2.0 * extent, z: thick }),
                    color: color(0.45, 0.47, 0.5, 0.6),
                });
                e
            }
            SurfaceGeometry::Box { name, center, rotation, size } => {
                let mut e = entity(name, 0.0);
                e.cubes.push(CubePrimitive {
                    pose: Some(pose(*center, DQuat::from_array(*rotation))),
                    size: Some(Vector3 { x: size.x, y: size.y, z: size.z }),
                    color: color(0.5, 0.52, 0.55, 0.55),
                });
                e
            }
            SurfaceGeometry::Cylinder { name, base, axis, radius, height, inside } => {
                let mut e = entity(name, 0.0);
                e.cylinders.push(CylinderPrimitive {
                    pose: Some(pose(*base + *axis * (0.5 * height), DQuat::from_rotation_arc(DVec3::Z, *axis))),
                    size: Some(Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: *height }),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: color(0.55, 0.57, 0.6, if *inside { 0.25 } else { 1.0 }),
                });
                e
            }
            SurfaceGeometry::Mesh { name, vertices, triangles } => {
                let mut e = entity(name, 0.0);
                e.triangles.push(TriangleListPrimitive {
                    pose: Some(pose(DVec3::ZERO, DQuat::IDENTITY)),
                    points: vertices.iter().map(|v| Point3 { x: v.x, y: v.y, z: v.z }).collect(),
                    color: color(0.35, 0.45, 0.6, 1.0),
                    colors: vec![],
                    indices: triangles.iter().flatten().copied().collect(),
                });
                e
            }
        })
        .collect();
    SceneUpdate { deletions: vec![], entities }
}

/// Blue → cyan → yellow → red over [0, 1].
fn speed_color(s: f64) -> Option<Color> {
    let s = s.clamp(0.0, 1.0);
    let (r, g, b) = if s < 0.33 {
        let u = s / 0.33;
        (0.1, 0.3 + 0.6 * u, 0.9)
    } else if s < 0.66 {
        let u = (s - 0.33) / 0.33;
        (0.1 + 0.85 * u, 0.9, 0.9 - 0.8 * u)
    } else {
        let u = (s - 0.66) / 0.34;
        (0.95, 0.9 - 0.75 * u, 0.1)
    };
    color(r, g, b, 1.0)
}

fn f32r(x: f64) -> f64 {
    x as f32 as f64
}

fn particle_update(f: &Frame) -> SceneUpdate {
    let vmax = f.velocity.iter().map(|v| v.length()).fold(1e-9, f64::max);
    let mut e = entity("particles", f.time);
    e.spheres = (0..f.position.len())
        .map(|i| {
            let (p, d) = (f.position[i], 2.0 * f.radius[i]);
            SpherePrimitive {
                pose: Some(Pose {
                    position: Some(Vector3 { x: f32r(p.x), y: f32r(p.y), z: f32r(p.z) }),
                    orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
                }),
                size: Some(Vector3 { x: f32r(d), y: f32r(d), z: f32r(d) }),
                color: speed_color(f.velocity[i].length() / vmax),
            }
        })
        .collect();
    SceneUpdate { deletions: vec![], entities: vec![e] }
}

/// Field names of `/particles/state`, all float64, followed by uint32 `id`.
pub const STATE_FIELDS: [&str; 10] = ["x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "radius"];

fn point_cloud(f: &Frame) -> PointCloud {
    let stride = 8 * STATE_FIELDS.len() + 4;
    let mut fields: Vec<PackedElementField> = STATE_FIELDS
        .iter()
        .enumerate()
        .map(|(k, n)| PackedElementField { name: (*n).into(), offset: 8 * k as u32, r#type: NumericType::Float64 as i32 })
        .collect();
    fields.push(PackedElementField { name: "id".into(), offset: 80, r#type: NumericType::Uint32 as i32 });
    let mut data = Vec::with_capacity(stride * f.position.len());
    for i in 0..f.position.len() {
        let (p, v, w) = (f.position[i], f.velocity[i], f.angular_velocity[i]);
        for x in [p.x, p.y, p.z, v.x, v.y, v.z, w.x, w.y, w.z, f.radius[i]] {
            data.extend_from_slice(&x.to_le_bytes());
        }
        data.extend_from_slice(&f.id[i].to_le_bytes());
    }
    PointCloud {
        timestamp: Some(stamp(f.time)),
        frame_id: "world".into(),
        pose: Some(pose(DVec3::ZERO, DQuat::IDENTITY)),
        point_stride: stride as u32,
        fields,
        data: data.into(),
    }
}
