//! Reading a run back: what an MCAP file holds (`sypka inspect`), CSV export of its JSON
//! series, and recovery of a truncated file.

use std::collections::BTreeMap;
use std::path::Path;

/// What a run's MCAP file contains.
#[derive(Clone, Debug, Default)]
pub struct Inspection {
    /// Messages per topic, with the schema name.
    pub topics: BTreeMap<String, (String, u64)>,
    /// First and last log time, s.
    pub span: (f64, f64),
    /// Every JSON message: topic → rows.
    pub series: BTreeMap<String, Vec<serde_json::Value>>,
    /// False when the file has no valid summary (unfinished or cut short).
    pub complete: bool,
    /// Why reading stopped early, for a truncated file.
    pub stopped: Option<String>,
    /// Messages recovered.
    pub messages: u64,
}

/// Reads every message of the file at `path` in order; a file cut short (no summary, or a
/// last chunk that never finished) yields what its complete chunks hold.
pub fn inspect(path: &Path, mut each: impl FnMut(&mcap::Message)) -> Result<Inspection, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if bytes.len() < 8 || &bytes[..8] != mcap::MAGIC {
        return Err(format!("{} is not an MCAP file", path.display()));
    }
    let mut out = Inspection { span: (f64::INFINITY, f64::NEG_INFINITY), ..Default::default() };
    out.complete = matches!(mcap::Summary::read(&bytes), Ok(Some(_)));
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| e.to_string())?;
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                out.stopped = Some(e.to_string());
                break;
            }
        };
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
        each(&m);
    }
    if out.messages == 0 {
        out.span = (0.0, 0.0);
    }
    Ok(out)
}

/// Writes one CSV per JSON topic into `dir` (`/sensors/exit` → `sensors_exit.csv`),
/// columns in the order of the first message's keys.
pub fn write_csv(ins: &Inspection, dir: &Path) -> Result<Vec<std::path::PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut written = Vec::new();
    for (topic, rows) in &ins.series {
        let Some(serde_json::Value::Object(first)) = rows.first() else { continue };
        let mut keys: Vec<&String> = first.keys().collect();
        if let Some(p) = keys.iter().position(|k| *k == "time") {
            let t = keys.remove(p);
            keys.insert(0, t);
        }
        let mut s = keys.iter().map(|k| k.as_str()).collect::<Vec<_>>().join(",");
        s.push('\n');
        for r in rows {
            let line: Vec<String> = keys.iter().map(|k| r.get(k.as_str()).map_or(String::new(), |v| v.to_string())).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        let name = topic.trim_start_matches('/').replace('/', "_") + ".csv";
        let p = dir.join(name);
        std::fs::write(&p, s).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        written.push(p);
    }
    Ok(written)
}

/// Copies every recoverable message of `from` into a complete, indexed MCAP at `to`.
pub fn repair(from: &Path, to: &Path) -> Result<Inspection, String> {
    let file = std::fs::File::create(to).map_err(|e| format!("cannot create {}: {e}", to.display()))?;
    let mut w = super::mcap_recorder::write_options().create(std::io::BufWriter::new(file)).map_err(|e| e.to_string())?;
    let mut err = None;
    let ins = inspect(from, |m| {
        if err.is_none() {
            if let Err(e) = w.write(m) {
                err = Some(e.to_string());
            }
        }
    })?;
    if let Some(e) = err {
        return Err(e);
    }
    w.finish().map_err(|e| e.to_string())?;
    Ok(ins)
}
