//! Reading a run back: what an MCAP file holds (`sypka inspect`), CSV export of its JSON
//! series, and recovery of a truncated file.

use std::collections::BTreeMap;
use std::path::Path;

/// What a run's MCAP file contains, verified chunk by chunk.
#[derive(Clone, Debug, Default)]
pub struct Inspection {
    /// Messages per topic of the verified chunks, with the schema name.
    pub topics: BTreeMap<String, (String, u64)>,
    /// First and last log time of the verified messages, s.
    pub span: (f64, f64),
    /// Every JSON message of the verified chunks: topic → rows.
    pub series: BTreeMap<String, Vec<serde_json::Value>>,
    /// True when the file has its summary, every chunk's CRC and decompression verified,
    /// and the summary's message and chunk counts agree with what was read.
    pub complete: bool,
    /// Whether a valid summary (statistics, index, footer) is present.
    pub summary: bool,
    /// Every problem found, in file order: where (byte offset) and what.
    pub damage: Vec<Damage>,
    /// Messages in verified chunks (the only ones reported, exported or repaired).
    pub messages: u64,
    /// Chunks read and verified, and chunks refused.
    pub chunks: (u64, u64),
}

impl Inspection {
    /// The last liner map of each `/surfaces/<name>/liner` topic, read back (a message
    /// that does not parse as one is left out).
    pub fn liners(&self) -> Vec<crate::analysis::liner::LinerReport> {
        self.series
            .iter()
            .filter(|(t, _)| t.starts_with("/surfaces/") && t.ends_with("/liner"))
            .filter_map(|(_, rows)| serde_json::from_value(rows.last()?.clone()).ok())
            .collect()
    }
}

/// One problem in a file: the byte `offset` of the record where it was found, and `what`.
#[derive(Clone, Debug, PartialEq)]
pub struct Damage {
    /// Byte offset of the record, from the start of the file.
    pub offset: u64,
    /// What is wrong, in a sentence.
    pub what: String,
}

/// A channel or schema record of a chunk, applied once the chunk has verified.
enum Definition {
    Schema(mcap::records::SchemaHeader, Vec<u8>),
    Channel(mcap::records::Channel),
}

/// Reads every record of the file at `path` in order and verifies each chunk (its CRC over
/// the decompressed records, its decompression, its records' framing) before any of its
/// messages reaches `each` or the report: a damaged chunk is skipped whole and named, a
/// file cut short yields what its complete chunks hold, and the summary's counts are
/// checked against what was read.
pub fn inspect(path: &Path, mut each: impl FnMut(&mcap::Message)) -> Result<Inspection, String> {
    // A regular file only: a device such as /dev/full reads forever.
    let bytes = crate::files::read_input(path, "MCAP", u64::MAX)?;
    if bytes.len() < 8 || &bytes[..8] != mcap::MAGIC {
        return Err(format!("{} is not an MCAP file (no MCAP magic at its start)", path.display()));
    }
    let mut out = Inspection { span: (f64::INFINITY, f64::NEG_INFINITY), ..Default::default() };
    let mut channels = mcap::read::ChannelAccumulator::default();
    let mut deliver = |out: &mut Inspection, m: &mcap::Message| {
        out.messages += 1;
        let t = m.log_time as f64 * 1e-9;
        out.span = (out.span.0.min(t), out.span.1.max(t));
        let schema = m.channel.schema.as_ref().map_or(String::new(), |s| s.name.clone());
        out.topics.entry(m.channel.topic.clone()).or_insert((schema, 0)).1 += 1;
        if m.channel.message_encoding == "json" {
            if let Ok(v) = serde_json::from_slice::<serde_json::Value>(&m.data) {
                out.series.entry(m.channel.topic.clone()).or_default().push(v);
            }
        }
        each(m);
    };
    let mut pos = 8usize;
    let mut data_end = false;
    // Each chunk record seen: (offset, record length, first and last message time).
    let mut seen: Vec<(u64, u64, u64, u64)> = Vec::new();
    while pos < bytes.len() && !data_end {
        let offset = pos as u64;
        let damage = |what: String| Damage { offset, what };
        if bytes.len() - pos < 9 {
            out.damage.push(damage("the file ends inside a record header (cut short)".into()));
            break;
        }
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().expect("8 bytes"));
        let end = match usize::try_from(len).ok().and_then(|l| (pos + 9).checked_add(l)).filter(|&e| e <= bytes.len()) {
            Some(e) => e,
            None => {
                out.damage.push(damage(if len == u64::MAX {
                    "the last record was never finished (the run was killed, or the disk filled, while it was written)".into()
                } else {
                    format!("a record of {len} bytes runs past the end of the file (cut short, or its length is damaged)")
                }));
                break;
            }
        };
        match mcap::read::parse_record(op, &bytes[pos + 9..end]) {
            Ok(mcap::records::Record::Chunk { header, data }) => {
                seen.push((offset, (end - pos) as u64, header.message_start_time, header.message_end_time));
                match read_chunk(header, &data, &mut channels) {
                    Ok(msgs) => {
                        out.chunks.0 += 1;
                        msgs.iter().for_each(|m| deliver(&mut out, m));
                    }
                    Err(e) => {
                        out.chunks.1 += 1;
                        out.damage.push(damage(format!("chunk refused, its messages left out: {e}")));
                    }
                }
            }
            Ok(mcap::records::Record::Schema { header, data }) => {
                if let Err(e) = channels.add_schema(header, std::borrow::Cow::Owned(data.into_owned())) {
                    out.damage.push(damage(format!("schema record: {e}")));
                }
            }
            Ok(mcap::records::Record::Channel(c)) => {
                if let Err(e) = channels.add_channel(c) {
                    out.damage.push(damage(format!("channel record: {e}")));
                }
            }
            Ok(mcap::records::Record::Message { header, data }) => match channels.get(header.channel_id) {
                Some(channel) => {
                    let m = mcap::Message {
                        channel,
                        sequence: header.sequence,
                        log_time: header.log_time,
                        publish_time: header.publish_time,
                        data,
                    };
                    deliver(&mut out, &m);
                }
                None => out.damage.push(damage(format!("a message on channel {} that was never defined", header.channel_id))),
            },
            Ok(mcap::records::Record::DataEnd(d)) => {
                data_end = true;
                if d.data_section_crc != 0 && d.data_section_crc != crc32fast::hash(&bytes[..pos]) {
                    out.damage.push(damage(format!("the data section's CRC does not match: a byte before {pos} has changed")));
                }
            }
            Ok(_) => {}
            Err(e) => out.damage.push(damage(format!("record (opcode 0x{op:02x}) unreadable: {e}"))),
        }
        pos = end;
    }
    let ended = bytes.len() >= 16 && bytes.ends_with(mcap::MAGIC);
    match if ended { mcap::Summary::read(&bytes) } else { Ok(None) } {
        Ok(Some(s)) => {
            out.summary = true;
            let indexed: Vec<(u64, u64, u64, u64)> =
                s.chunk_indexes.iter().map(|c| (c.chunk_start_offset, c.chunk_length, c.message_start_time, c.message_end_time)).collect();
            if indexed != seen {
                let at = indexed.iter().zip(&seen).position(|(a, b)| a != b).unwrap_or(indexed.len().min(seen.len()));
                out.damage.push(Damage {
                    offset: seen.get(at).map_or(pos as u64, |c| c.0),
                    what: format!(
                        "the summary's chunk index ({} chunks) disagrees with the chunks in the file ({}) from chunk {at} on",
                        indexed.len(),
                        seen.len()
                    ),
                });
            }
            if let Ok(f) = mcap::read::footer(&bytes) {
                // The CRC runs from the summary's start to the footer's CRC field.
                let (start, stop) = (f.summary_start as usize, bytes.len() - 8 - 4);
                if f.summary_crc != 0 && (start > stop || f.summary_crc != crc32fast::hash(&bytes[start..stop])) {
                    out.damage.push(Damage { offset: f.summary_start, what: "the summary's CRC does not match".into() });
                }
            }
            if let Some(stats) = s.stats {
                if stats.message_count != out.messages {
                    out.damage.push(Damage {
                        offset: pos as u64,
                        what: format!("the summary counts {} messages, {} could be read and verified", stats.message_count, out.messages),
                    });
                }
            }
        }
        Ok(None) => out.damage.push(Damage { offset: pos as u64, what: "no summary: the run did not finish (killed or cut short)".into() }),
        Err(e) => out.damage.push(Damage { offset: pos as u64, what: format!("the summary is unreadable: {e}") }),
    }
    out.complete = out.summary && out.damage.is_empty();
    if out.messages == 0 {
        out.span = (0.0, 0.0);
    }
    Ok(out)
}

/// The messages of one chunk, once all of it has read back: decompressed, its CRC over
/// the records matched, every record whole; its channel and schema records are applied to
/// `channels` only then.
fn read_chunk(
    header: mcap::records::ChunkHeader,
    data: &[u8],
    channels: &mut mcap::read::ChannelAccumulator<'static>,
) -> Result<Vec<mcap::Message<'static>>, String> {
    let mut defs = Vec::new();
    let mut raw = Vec::new();
    for r in mcap::read::ChunkReader::new(header, data).map_err(|e| e.to_string())? {
        match r.map_err(|e| e.to_string())? {
            mcap::records::Record::Schema { header, data } => defs.push(Definition::Schema(header, data.into_owned())),
            mcap::records::Record::Channel(c) => defs.push(Definition::Channel(c)),
            mcap::records::Record::Message { header, data } => raw.push((header, data.into_owned())),
            _ => {}
        }
    }
    for d in defs {
        match d {
            Definition::Schema(h, data) => channels.add_schema(h, std::borrow::Cow::Owned(data)),
            Definition::Channel(c) => channels.add_channel(c),
        }
        .map_err(|e| e.to_string())?;
    }
    raw.into_iter()
        .map(|(h, data)| {
            let channel =
                channels.get(h.channel_id).ok_or_else(|| format!("a message on channel {} that was never defined", h.channel_id))?;
            Ok(mcap::Message {
                channel,
                sequence: h.sequence,
                log_time: h.log_time,
                publish_time: h.publish_time,
                data: std::borrow::Cow::Owned(data),
            })
        })
        .collect()
}

/// The unit of a field by its name — of a JSON series or of `/particles/state` — for CSV
/// headers (`mass_flow_rate [kg/s]`); `None` for counts, flags and names.
pub fn unit(field: &str) -> Option<&'static str> {
    let f = field;
    Some(match f {
        "time" | "since" | "window" => "s",
        "x" | "y" | "z" | "a" | "b" | "c" | "centroid_offset" | "radius" => "m",
        "vx" | "vy" | "vz" => "m/s",
        "wx" | "wy" | "wz" => "rad/s",
        "area" => "m2",
        "pressure" => "Pa",
        "power" => "W",
        "work" | "impact_energy" | "shear_work" => "J",
        "impact_energy_density" | "shear_work_density" => "J/m2",
        "wear_depth_mm" => "mm",
        "wear_rate_mm_per_mt" => "mm/Mt",
        "mass_per_metre" => "kg/m",
        "mass" | "inserted" | "present" | "removed" => "kg",
        "slip" | "max_overlap_ratio" | "cross_belt" => "-",
        _ if f.starts_with("force_") || f.ends_with("_force") => "N",
        _ if f.starts_with("moment_") => "N m",
        _ if f.starts_with("mean_v") || f.ends_with("_speed") || f == "speed_spread" => "m/s",
        _ if f.ends_with("_energy") => "J",
        _ if f.ends_with("_mass") => "kg",
        _ if f.ends_with("_rate") => "kg/s",
        _ => return None,
    })
}

/// A column's header: the field and its unit (`mass_flow_rate [kg/s]`).
pub fn with_unit(field: &str) -> String {
    unit(field).map_or_else(|| field.to_string(), |u| format!("{field} [{u}]"))
}

/// A JSON value as a CSV field: strings unquoted, a value holding a comma or a quote (a
/// list) in double quotes, a negative zero as 0.
fn csv_field(v: &serde_json::Value) -> String {
    let s = match v {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Number(n) if n.as_f64() == Some(0.0) => "0".into(),
        v => v.to_string(),
    };
    csv_quote(&s)
}

/// `s` as one CSV field: in double quotes (its own doubled) when it holds a comma or a quote.
pub fn csv_quote(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A CSV of `rows` (JSON objects) in the columns `cols`, with a header line.
fn csv_table(cols: &[&String], rows: &[serde_json::Value]) -> String {
    let mut s = cols.iter().map(|k| with_unit(k)).collect::<Vec<_>>().join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = cols.iter().map(|k| r.get(k.as_str()).map_or(String::new(), csv_field)).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// Writes one CSV per JSON topic into `dir` (`/sensors/exit` → `sensors_exit.csv`),
/// columns in the order of the first message's keys.
pub fn write_csv(ins: &Inspection, dir: &Path) -> Result<Vec<std::path::PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut written = Vec::new();
    for (topic, rows) in &ins.series {
        let Some(serde_json::Value::Object(first)) = rows.first() else { continue };
        // Lists of objects get CSVs of their own (below).
        let mut keys: Vec<&String> =
            first.keys().filter(|k| !first[k.as_str()].as_array().is_some_and(|a| a.iter().any(|x| x.is_object()))).collect();
        if let Some(p) = keys.iter().position(|k| *k == "time") {
            let t = keys.remove(p);
            keys.insert(0, t);
        }
        let name = topic.trim_start_matches('/').replace('/', "_");
        let p = dir.join(format!("{name}.csv"));
        std::fs::write(&p, csv_table(&keys, rows)).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        written.push(p);
        // A field holding a list of objects (a liner's triangles) gets a CSV of its own, one
        // row per object of the last message.
        for (key, value) in rows.last().and_then(|r| r.as_object()).into_iter().flatten() {
            let Some(items) = value.as_array().filter(|a| a.first().is_some_and(|x| x.is_object())) else { continue };
            let cols: Vec<&String> = items[0].as_object().map(|o| o.keys().collect()).unwrap_or_default();
            let p = dir.join(format!("{name}_{key}.csv"));
            std::fs::write(&p, csv_table(&cols, items)).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
            written.push(p);
        }
    }
    Ok(written)
}

/// Copies every message of `from` whose chunk verified into a complete, indexed MCAP at
/// `to`, written under a temporary name beside it and renamed over `to` only when finished.
/// Refused when `to` is `from` itself (the same file, by any path or link): a failed repair
/// must never cost the only copy.
pub fn repair(from: &Path, to: &Path) -> Result<Inspection, String> {
    if crate::files::same_file(from, to) {
        return Err(format!("--repair {}: that is the file being repaired; write the copy to another path", to.display()));
    }
    if to.file_name().is_none() {
        return Err(format!("--repair {}: not a file path", to.display()));
    }
    let part = crate::files::temporary_beside(to);
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&part)
        .map_err(|e| format!("cannot create {}: {e}", part.display()))?;
    let written = (|| {
        let mut w = super::mcap::write_options().create(std::io::BufWriter::new(file)).map_err(|e| e.to_string())?;
        let mut err = None;
        let ins = inspect(from, |m| {
            if err.is_none() {
                if let Err(e) = w.write(m) {
                    err = Some(e.to_string());
                }
            }
        })?;
        if let Some(e) = err {
            return Err(format!("cannot write {}: {e}", part.display()));
        }
        let file = w.finish().and_then(|_| w.into_inner().into_inner().map_err(|e| e.into_error().into())).map_err(|e| e.to_string())?;
        file.sync_all().map_err(|e| format!("cannot write {}: {e}", part.display()))?;
        Ok(ins)
    })();
    match written.and_then(|ins| {
        std::fs::rename(&part, to).map(|_| ins).map_err(|e| format!("cannot rename {} to {}: {e}", part.display(), to.display()))
    }) {
        Ok(ins) => Ok(ins),
        Err(e) => {
            let _ = std::fs::remove_file(&part);
            Err(e)
        }
    }
}
