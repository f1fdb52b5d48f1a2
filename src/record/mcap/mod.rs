//! MCAP output for Foxglove: [`McapRecorder`] hands each message to a writer thread (encoding
//! and zstd off the step loop) that draws it with foxglove's protobuf schemas and writes it
//! with the `mcap` crate, stamped with simulated time; the topics are in [`topics`].
//!
//! | file | holds |
//! |---|---|
//! | `mod.rs` | the recorder, the messages sent to the writer thread and what each becomes on which channel |
//! | `writer.rs` | the writer thread: the output file and its lock, channels, chunk flushes, syncs |
//! | `scene.rs` | drawing the surfaces, particles, contacts and wear map |
//! | `point_cloud.rs` | `/particles/state` |
//! | `topics.rs` | every topic name, JSON schema and JSON message type |
//! | `convert.rs` | simulated time and poses as foxglove's types |

mod convert;
mod point_cloud;
mod scene;
pub mod topics;
mod writer;

pub use scene::wear_values;
pub(crate) use writer::write_options;

use super::{Frame, RecordError, Recorder, Style, SurfaceGeometry, SurfacePose};
use crate::analysis::Stats;
use convert::nanos;
use foxglove::messages::{PointCloud, SceneUpdate};
use foxglove::Encode;
use scene::Drawer;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;
use writer::{Command, Out};

/// The surfaces at setup: as drawn now, and their poses (the reference for later pose updates).
struct Setup {
    /// Simulated time, s: a resumed run's timeline starts where it resumes.
    time: f64,
    surfaces: Vec<SurfaceGeometry>,
    poses: Vec<SurfacePose>,
}

/// A JSON sample on a named topic (a sensor or a surface load).
struct JsonSample {
    topic: String,
    schema: &'static str,
    json_schema: &'static str,
    time: f64,
    data: Vec<u8>,
}

/// What the recorder sends the writer thread.
enum Msg {
    Geometry(Setup),
    Frame(Box<Frame>),
    Stats(Stats),
    Json(JsonSample),
}

/// Writes a run to an MCAP file (zstd, 8 MiB chunks) from a background thread.
pub struct McapRecorder {
    path: PathBuf,
    tx: Option<SyncSender<Command<Msg>>>,
    worker: Option<JoinHandle<Result<(), String>>>,
}

impl McapRecorder {
    /// Creates (or replaces) the file at `path`, drawing with `style`, and starts the
    /// writer thread; with `live` (`HOST:PORT`; needs the `live` feature) every message is
    /// also streamed to Foxglove. Fails when the file cannot be created (a missing or
    /// unwritable folder).
    pub fn create(path: &Path, style: Style, live: Option<&str>) -> Result<Self, RecordError> {
        let live = match live {
            Some(addr) => Some(super::live::Live::start(addr).map_err(RecordError)?),
            None => None,
        };
        let file = writer::open_output(path)?;
        let disk = file.try_clone().map_err(|e| RecordError(format!("{}: {e}", path.display())))?;
        let opts = write_options().library(format!("sypka/{}", env!("CARGO_PKG_VERSION")));
        let w = opts.create(BufWriter::new(file)).map_err(|e| RecordError(format!("{}: {e}", path.display())))?;
        let (tx, rx) = sync_channel::<Command<Msg>>(4);
        let worker = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || writer::write_loop(w, disk, rx, live, |o| Drawing::open(o, style)))
            .map_err(|e| RecordError(format!("cannot start the writer thread: {e}")))?;
        Ok(McapRecorder { path: path.to_path_buf(), tx: Some(tx), worker: Some(worker) })
    }

    fn send(&mut self, m: Command<Msg>) -> Result<(), RecordError> {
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
    fn setup(&mut self, time: f64, surfaces: &[SurfaceGeometry], poses: &[SurfacePose]) -> Result<(), RecordError> {
        self.send(Command::Write(Msg::Geometry(Setup { time, surfaces: surfaces.to_vec(), poses: poses.to_vec() })))
    }
    fn frame(&mut self, frame: Frame) -> Result<(), RecordError> {
        self.send(Command::Write(Msg::Frame(Box::new(frame))))
    }
    fn stats(&mut self, stats: &Stats) -> Result<(), RecordError> {
        self.send(Command::Write(Msg::Stats(*stats)))
    }
    fn sample(
        &mut self,
        topic: &str,
        schema: &'static str,
        json_schema: &'static str,
        time: f64,
        json: Vec<u8>,
    ) -> Result<(), RecordError> {
        self.send(Command::Write(Msg::Json(JsonSample { topic: topic.to_string(), schema, json_schema, time, data: json })))
    }
    fn sync(&mut self) -> Result<(), RecordError> {
        let (tx, rx) = sync_channel(1);
        self.send(Command::Sync(tx))?;
        match rx.recv() {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(RecordError(format!("{}: {e}", self.path.display()))),
            Err(_) => Err(self.join().err().unwrap_or_else(|| RecordError(format!("{}: writer stopped", self.path.display())))),
        }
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

/// The channel ids of the fixed topics.
struct Channels {
    geometry: u16,
    particles: u16,
    state: u16,
    stats: u16,
    wear: u16,
    contacts: Option<u16>,
}

/// What the writer thread writes: each message drawn (scene, point cloud) or as it is
/// (JSON) on its channel; the JSON channels are added as their topics first appear.
struct Drawing {
    ch: Channels,
    style: Style,
    drawer: Option<Drawer>,
    json_channels: BTreeMap<String, u16>,
    buf: Vec<u8>,
}

/// Encodes `m` into `buf` and writes it on channel `chan` at `t` (ns).
fn put(o: &mut Out, buf: &mut Vec<u8>, chan: u16, t: u64, m: &impl Encode) -> Result<(), String> {
    buf.clear();
    m.encode(buf).map_err(|e| e.to_string())?;
    o.put(chan, t, buf)
}

impl Drawing {
    /// Adds the fixed channels to `o` (`/contacts` only when `style` draws contacts).
    fn open(o: &mut Out, style: Style) -> Result<Self, String> {
        let ch = Channels {
            geometry: o.channel::<SceneUpdate>(topics::GEOMETRY)?,
            particles: o.channel::<SceneUpdate>(topics::PARTICLES)?,
            state: o.channel::<PointCloud>(topics::PARTICLE_STATE)?,
            wear: o.channel::<SceneUpdate>(topics::SURFACE_WEAR)?,
            contacts: if style.contacts > 0 { Some(o.channel::<SceneUpdate>(topics::CONTACTS)?) } else { None },
            stats: o.json_channel(topics::STATS, topics::STATS_JSON.name, topics::STATS_JSON.schema)?,
        };
        Ok(Drawing { ch, style, drawer: None, json_channels: BTreeMap::new(), buf: Vec::new() })
    }
}

impl writer::Content for Drawing {
    type Message = Msg;

    fn write(&mut self, o: &mut Out, m: Msg) -> Result<(), String> {
        let Drawing { ch, style, drawer, json_channels, buf } = self;
        match m {
            Msg::Geometry(Setup { time, surfaces, poses }) => {
                let d = Drawer::new(surfaces, poses, style.clone());
                put(o, buf, ch.geometry, nanos(time), &d.geometry(time))?;
                *drawer = Some(d);
            }
            Msg::Frame(f) => {
                let t = nanos(f.time);
                let d = drawer.as_mut().ok_or("a frame before the geometry")?;
                put(o, buf, ch.particles, t, &d.particles(&f))?;
                put(o, buf, ch.state, t, &point_cloud::point_cloud(&f))?;
                if let Some(u) = d.moving(&f) {
                    put(o, buf, ch.geometry, t, &u)?;
                }
                if let Some(c) = ch.contacts {
                    put(o, buf, c, t, &d.contacts(&f))?;
                }
                if let Some(u) = d.wear(&f) {
                    put(o, buf, ch.wear, t, &u)?;
                }
            }
            Msg::Stats(s) => o.put(ch.stats, nanos(s.time), &topics::to_json(&s)?)?,
            Msg::Json(JsonSample { topic, schema, json_schema, time, data }) => {
                let id = match json_channels.get(&topic) {
                    Some(id) => *id,
                    None => {
                        let id = o.json_channel(&topic, schema, json_schema)?;
                        json_channels.insert(topic, id);
                        id
                    }
                };
                o.put(id, nanos(time), &data)?;
            }
        }
        Ok(())
    }
}
