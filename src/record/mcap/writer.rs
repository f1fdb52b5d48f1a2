//! The MCAP writer thread: the output file (opened without following links, under its
//! advisory lock), channels and messages written to it and to the live view, the chunk
//! flush timer and syncs on request.

use crate::record::live::Live;
use crate::record::RecordError;
use foxglove::Encode;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender};
use std::time::{Duration, Instant};

/// Wall-clock seconds between forced chunk flushes.
pub const FLUSH_SECONDS: f64 = 3.0;

/// How every Sypka MCAP is written: zstd chunks of 8 MiB.
pub(crate) fn write_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new().compression(Some(mcap::Compression::Zstd)).chunk_size(Some(8 << 20))
}

/// Opens the run's MCAP at `path` for writing: never through a symbolic link, and only
/// once this process holds its advisory lock (a second run on the same path is refused
/// before it truncates a byte of the first's file); then emptied.
pub(super) fn open_output(path: &Path) -> Result<File, RecordError> {
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new().write(true).create(true).truncate(false).custom_flags(libc::O_NOFOLLOW).open(path).map_err(
        |e| match e.raw_os_error() {
            Some(libc::ELOOP) => {
                RecordError(format!("{} is a symbolic link: Sypka does not write through links; give the file's real path", path.display()))
            }
            _ => RecordError(format!("cannot create {}: {e}", path.display())),
        },
    )?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let who = file.metadata().ok().and_then(|m| lock_holder(&m)).map_or(String::new(), |pid| format!(", process {pid},"));
            return Err(RecordError(format!(
                "{} is being written by another Sypka run{who} (it holds the file's lock): wait for it, or write elsewhere with -o",
                path.display()
            )));
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(RecordError(format!("cannot lock {}: {e}", path.display()))),
    }
    // Emptied if it is a file (a device such as /dev/full is written as it is).
    if file.metadata().is_ok_and(|m| m.is_file()) {
        file.set_len(0).map_err(|e| RecordError(format!("cannot create {}: {e}", path.display())))?;
    }
    Ok(file)
}

/// An error with every cause under it (the MCAP writer's "I/O error from writing" hides
/// "No space left on device" one level down).
fn reason(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        s += &format!(": {c}");
        cause = c.source();
    }
    s
}

/// The process holding a whole-file lock on the file of `meta`, from `/proc/locks`
/// (`1: FLOCK ADVISORY WRITE <pid> <major>:<minor>:<inode> 0 EOF`, numbers of the device in hex).
fn lock_holder(meta: &std::fs::Metadata) -> Option<u32> {
    use std::os::unix::fs::MetadataExt;
    let dev = meta.dev();
    let (major, minor) = (((dev >> 8) & 0xfff) | ((dev >> 32) & !0xfff), (dev & 0xff) | ((dev >> 12) & !0xff));
    let want = format!("{major:02x}:{minor:02x}:{}", meta.ino());
    let locks = std::fs::read_to_string("/proc/locks").ok()?;
    locks.lines().map(|l| l.split_whitespace().collect::<Vec<_>>()).find(|f| f.len() > 5 && f[1] == "FLOCK" && f[5] == want)?[4]
        .parse()
        .ok()
}

/// The MCAP writer and, optionally, the live server: every channel and message goes to both.
pub(super) struct Out {
    w: mcap::Writer<BufWriter<File>>,
    live: Option<Live>,
    seq: BTreeMap<u16, u32>,
}

impl Out {
    /// Adds a channel on `topic` with its schema; returns its id (the same in the file and the live view).
    pub(super) fn add(
        &mut self,
        topic: &str,
        schema: &str,
        schema_encoding: &str,
        schema_data: &[u8],
        encoding: &str,
    ) -> Result<u16, String> {
        let sid = self.w.add_schema(schema, schema_encoding, schema_data).map_err(|e| reason(&e))?;
        let id = self.w.add_channel(sid, topic, encoding, &BTreeMap::new()).map_err(|e| reason(&e))?;
        if let Some(l) = self.live.as_mut() {
            l.add_channel(id, topic, schema, schema_encoding, schema_data, encoding);
        }
        Ok(id)
    }

    /// Adds a channel of foxglove's message type `T` on `topic`.
    pub(super) fn channel<T: Encode>(&mut self, topic: &str) -> Result<u16, String> {
        let schema = T::get_schema().ok_or("message type without schema")?;
        self.add(topic, &schema.name, &schema.encoding, &schema.data, &T::get_message_encoding())
    }

    /// Adds a JSON channel on `topic` with the schema `name` and JSON schema `json_schema`.
    pub(super) fn json_channel(&mut self, topic: &str, name: &str, json_schema: &str) -> Result<u16, String> {
        self.add(topic, name, "jsonschema", json_schema.as_bytes(), "json")
    }

    /// Writes one encoded message on channel `chan` stamped `t` (ns).
    pub(super) fn put(&mut self, chan: u16, t: u64, data: &[u8]) -> Result<(), String> {
        let n = self.seq.entry(chan).or_insert(0);
        *n += 1;
        let h = mcap::records::MessageHeader { channel_id: chan, sequence: *n, log_time: t, publish_time: t };
        self.w.write_to_known_channel(&h, data).map_err(|e| reason(&e))?;
        if let Some(l) = &self.live {
            l.publish(chan, t, data);
        }
        Ok(())
    }
}

/// What the writer thread is sent: a message of the content, or a sync request.
pub(super) enum Command<M> {
    /// A message for [`Content::write`].
    Write(M),
    /// Close the current chunk, sync the file, then answer.
    Sync(SyncSender<Result<(), String>>),
}

/// What the writer thread writes: turns each message it is sent into records on its channels.
pub(super) trait Content {
    /// The messages it is sent.
    type Message;
    /// Writes `m` to `out`.
    fn write(&mut self, out: &mut Out, m: Self::Message) -> Result<(), String>;
}

/// The writer thread: `open` adds the channels to the output and gives the content, which
/// then writes each message; closes the current chunk every [`FLUSH_SECONDS`] of wall time
/// while anything is unflushed, whether or not messages keep arriving (a run writing a
/// frame a minute still loses at most that much to a kill -9); `disk` is the file, for
/// syncing. The file is closed whatever happened, so that what was written stays readable.
pub(super) fn write_loop<C: Content>(
    w: mcap::Writer<BufWriter<File>>,
    disk: File,
    rx: Receiver<Command<C::Message>>,
    live: Option<Live>,
    open: impl FnOnce(&mut Out) -> Result<C, String>,
) -> Result<(), String> {
    let mut o = Out { w, live, seq: BTreeMap::new() };
    let result = (|| -> Result<(), String> {
        let mut content = open(&mut o)?;
        let period = Duration::from_secs_f64(FLUSH_SECONDS);
        let mut last_flush = Instant::now();
        let mut dirty = false;
        loop {
            let m = match rx.recv_timeout(period.saturating_sub(last_flush.elapsed())) {
                Ok(m) => m,
                Err(RecvTimeoutError::Timeout) => {
                    // Crash safety: what was written is in closed chunks within a few seconds.
                    if dirty {
                        o.w.flush().map_err(|e| reason(&e))?;
                        dirty = false;
                    }
                    last_flush = Instant::now();
                    continue;
                }
                Err(RecvTimeoutError::Disconnected) => break,
            };
            dirty = true;
            match m {
                Command::Sync(reply) => {
                    let r = o.w.flush().map_err(|e| reason(&e)).and_then(|_| disk.sync_data().map_err(|e| e.to_string()));
                    (dirty, last_flush) = (false, Instant::now());
                    let failed = r.clone().err();
                    let _ = reply.send(r);
                    if let Some(e) = failed {
                        return Err(e);
                    }
                }
                Command::Write(m) => content.write(&mut o, m)?,
            }
        }
        Ok(())
    })();
    let finished = o.w.finish().map_err(|e| reason(&e));
    result.and(finished.map(|_| ()))
}
