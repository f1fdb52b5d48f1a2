//! Parameter sweeps (`sypka sweep SCENARIO --vary PATH=v1,v2 …`): the cartesian product of
//! the `--vary` lists, each variant run as its own `sypka run … --set PATH=v` child process
//! (`-j` at once), one MCAP each in the output folder, and a table of each sensor's mean
//! per variant over a window (`sweep.csv`, `sweep.md`). A variant whose run finished has a
//! `variant_<k>.done` beside its MCAP naming its scenario, the scenario's source and its
//! `--set`s: a sweep run again (after an interrupt, or with another window) reruns only the
//! variants without a matching one.

use crate::record::inspect::{csv_quote, inspect, with_unit};
use crate::record::report::{window_mean, Window};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

/// One `--vary PATH=v1,v2,…`: a scenario field path (as for `--set`) and its values (RON).
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The field path.
    pub path: String,
    /// Its values, in RON.
    pub values: Vec<String>,
}

impl std::str::FromStr for Vary {
    type Err = String;
    /// Values are split at the commas outside brackets and quotes, so that tuples and
    /// enums stay whole: `surfaces[0].pose.translation=(0,0,1),(0,0,2)`.
    fn from_str(s: &str) -> Result<Self, String> {
        let (path, list) = s.split_once('=').ok_or_else(|| format!("--vary takes PATH=v1,v2,…, not '{s}'"))?;
        let (mut values, mut depth, mut quoted, mut cur) = (Vec::new(), 0i32, false, String::new());
        for c in list.chars() {
            match c {
                '"' => quoted = !quoted,
                '(' | '[' | '{' if !quoted => depth += 1,
                ')' | ']' | '}' if !quoted => depth -= 1,
                ',' if depth == 0 && !quoted => {
                    values.push(std::mem::take(&mut cur).trim().to_string());
                    continue;
                }
                _ => {}
            }
            cur.push(c);
        }
        values.push(cur.trim().to_string());
        if path.trim().is_empty() || values.iter().any(String::is_empty) {
            return Err(format!("--vary {s}: give a field path and values separated by commas (PATH=v1,v2)"));
        }
        Ok(Vary { path: path.trim().to_string(), values })
    }
}

/// One variant: its number and its settings (path, RON value), one per `--vary`.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// Its number, from 0, in the product's order (the first `--vary` slowest).
    pub index: usize,
    /// Its settings.
    pub sets: Vec<(String, String)>,
}

impl Variant {
    /// The `--set` arguments of its run.
    fn set_args(&self) -> Vec<String> {
        self.sets.iter().map(|(p, v)| format!("{p}={v}")).collect()
    }
}

/// The cartesian product of `vary`, the first list varying slowest.
pub fn variants(vary: &[Vary]) -> Vec<Variant> {
    let mut out = vec![Vec::new()];
    for v in vary {
        out = out
            .into_iter()
            .flat_map(|sets: Vec<(String, String)>| {
                v.values.iter().map(move |x| [sets.clone(), vec![(v.path.clone(), x.clone())]].concat())
            })
            .collect();
    }
    out.into_iter().enumerate().map(|(index, sets)| Variant { index, sets }).collect()
}

/// The fields a sweep tabulates per topic kind: flow sensors' rate and speed (and a belt
/// profile's centring and slip), regions' hold-up, loads' force and power.
fn tabulated(topic: &str) -> &'static [&'static str] {
    if topic.starts_with("/sensors/") {
        &["mass_flow_rate", "mean_speed", "centroid_offset", "slip"]
    } else if topic.starts_with("/regions/") {
        &["mass"]
    } else if topic.starts_with("/surfaces/") && topic.ends_with("/load") {
        &["force_x", "force_y", "force_z", "power"]
    } else {
        &[]
    }
}

/// One column of a sweep's table: `topic.field [unit]`, and its mean over the window.
#[derive(Clone, Debug, PartialEq)]
pub struct Mean {
    /// `topic.field [unit]`.
    pub column: String,
    /// The mean of the samples in the window (NaN when none fell in it).
    pub value: f64,
}

/// The means over `window` of the tabulated fields of the run at `mcap`, and the spill
/// (`/sinks` `spill_mass`, kg) at the window's end.
pub fn means(mcap: &Path, window: Window) -> Result<Vec<Mean>, String> {
    let ins = inspect(mcap, |_| {})?;
    let end = ins.span.1;
    let (from, to) = window.span(ins.span.0, end)?;
    let time = |r: &serde_json::Value| r.get("time").and_then(|t| t.as_f64());
    let mut out = Vec::new();
    for (topic, rows) in &ins.series {
        let column = |f: &str| format!("{topic}.{}", with_unit(f));
        for field in tabulated(topic) {
            if rows.iter().any(|r| r.get(*field).is_some()) {
                let value = window_mean(rows, field, from, to).map_or(f64::NAN, |m| m.0);
                out.push(Mean { column: column(field), value });
            }
        }
        if topic == crate::record::topics::SINKS {
            let last =
                rows.iter().rfind(|r| time(r).is_some_and(|t| t <= to + 1e-9)).and_then(|r| r.get("spill_mass")).and_then(|x| x.as_f64());
            out.push(Mean { column: column("spill_mass"), value: last.unwrap_or(f64::NAN) });
        }
    }
    Ok(out)
}

/// What a sweep runs.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The lists varied.
    pub vary: Vec<Vary>,
    /// `--set`s every variant takes.
    pub sets: Vec<String>,
    /// Variants run at once.
    pub jobs: usize,
    /// Threads per variant.
    pub threads: usize,
    /// The means' span.
    pub window: Window,
    /// The output folder.
    pub out: PathBuf,
    /// Run variants that would fail at once (`sypka run --force`).
    pub force: bool,
}

/// A sweep's results: each variant with its means, and the variants that failed (with
/// their log).
#[derive(Clone, Debug, Default)]
pub struct Table {
    /// The `--vary` paths, the table's first columns.
    pub varied: Vec<String>,
    /// Each variant that finished, with its means.
    pub rows: Vec<(Variant, Vec<Mean>)>,
    /// Each variant that failed: its number and why.
    pub failed: Vec<(usize, String)>,
}

impl Table {
    /// Every mean column, in the order first met.
    fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = Vec::new();
        for m in self.rows.iter().flat_map(|(_, m)| m) {
            if !c.contains(&m.column) {
                c.push(m.column.clone());
            }
        }
        c
    }

    /// The value of `column` in a row, as written in a table.
    fn cell(m: &[Mean], column: &str, digits: Option<usize>) -> String {
        m.iter().find(|x| x.column == column).map_or(String::new(), |x| match digits {
            Some(d) => format!("{:.d$}", x.value),
            None => format!("{}", x.value),
        })
    }

    /// The table as CSV, one row per variant (values holding commas quoted).
    pub fn csv(&self) -> String {
        let cols = self.columns();
        let header: Vec<String> =
            ["variant".to_string()].into_iter().chain(self.varied.iter().cloned()).chain(cols.iter().cloned()).collect();
        let mut s = header.iter().map(|h| csv_quote(h)).collect::<Vec<_>>().join(",") + "\n";
        for (v, m) in &self.rows {
            let row: Vec<String> = [v.index.to_string()]
                .into_iter()
                .chain(v.sets.iter().map(|x| csv_quote(&x.1)))
                .chain(cols.iter().map(|c| Self::cell(m, c, None)))
                .collect();
            s += &(row.join(",") + "\n");
        }
        s
    }

    /// The table as Markdown, one column per variant (so that many measures read down the
    /// page): the varied values first, then each mean to four decimals.
    pub fn markdown(&self) -> String {
        let line = |r: Vec<String>| format!("| {} |\n", r.join(" | "));
        let head = ["".to_string()].into_iter().chain(self.rows.iter().map(|(v, _)| format!("variant {}", v.index))).collect();
        let mut s = line(head) + &line(vec!["---".to_string(); self.rows.len() + 1]);
        for (k, path) in self.varied.iter().enumerate() {
            s += &line([format!("`{path}`")].into_iter().chain(self.rows.iter().map(|(v, _)| format!("`{}`", v.sets[k].1))).collect());
        }
        for c in self.columns() {
            s += &line([c.clone()].into_iter().chain(self.rows.iter().map(|(_, m)| Self::cell(m, &c, Some(4)))).collect());
        }
        s
    }
}

/// Sends signal `sig` to a running variant so that it closes its files and stops (through
/// the `kill` utility: the crate's only `unsafe` code is its threading); where `kill`
/// cannot be run, the variant is killed outright (it is rerun next time).
fn stop(child: &mut Child, sig: usize) {
    let sent = Command::new("kill").arg(format!("-{sig}")).arg(child.id().to_string()).status().is_ok_and(|s| s.success());
    if !sent {
        let _ = child.kill();
    }
}

/// Runs the variants of `s` that have not finished (as `exe run …` children, `s.jobs` at
/// once, each one's output in `variant_<k>.log`), then tabulates every finished one. A
/// variant has finished when its MCAP is there and its `variant_<k>.done` names the same
/// scenario file, source and `--set`s. `interrupt` holds a signal's number once one asked
/// the sweep to stop: no variant is started after it, the running ones get the signal
/// (they close their files), and the error says how to go on. On any other error the
/// running ones are stopped too. `log` gets a line per variant started or done.
pub fn run_sweep(exe: &Path, s: &Sweep, interrupt: &AtomicUsize, mut log: impl FnMut(&str)) -> Result<Table, String> {
    std::fs::create_dir_all(&s.out).map_err(|e| format!("cannot create {}: {e}", s.out.display()))?;
    let source = std::fs::read(&s.scenario).map_err(|e| format!("cannot read {}: {e}", s.scenario.display()))?;
    let all = variants(&s.vary);
    let file = |v: &Variant, ext: &str| s.out.join(format!("variant_{:02}.{ext}", v.index));
    let args = |v: &Variant| -> Vec<String> { s.sets.iter().cloned().chain(v.set_args()).collect() };
    let marker = |v: &Variant| {
        format!("scenario {}\nsource fnv1a {:016x}\n{}\n", s.scenario.display(), crate::digest::fnv1a(&source), args(v).join("\n"))
    };
    let finished = |v: &Variant| file(v, "mcap").is_file() && std::fs::read_to_string(file(v, "done")).is_ok_and(|m| m == marker(v));
    let mut pending: Vec<&Variant> = all.iter().filter(|v| !finished(v)).collect();
    pending.reverse();
    log(&format!("{} variants, {} to run, {} at once, {} threads each", all.len(), pending.len(), s.jobs, s.threads));
    let mut running: Vec<(&Variant, Child)> = Vec::new();
    let mut failed = Vec::new();
    let mut signalled = false;
    let result = (|| -> Result<(), String> {
        loop {
            while running.len() < s.jobs && interrupt.load(Ordering::Relaxed) == 0 {
                let Some(v) = pending.pop() else { break };
                let _ = std::fs::remove_file(file(v, "done"));
                // A fresh log: never written through whatever was at its name.
                let _ = std::fs::remove_file(file(v, "log"));
                let logfile = std::fs::OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(file(v, "log"))
                    .map_err(|e| format!("cannot write {}: {e}", file(v, "log").display()))?;
                let mut cmd = Command::new(exe);
                cmd.arg("run").arg(&s.scenario).arg("-q").arg("-o").arg(file(v, "mcap")).arg("--threads").arg(s.threads.to_string());
                if s.force {
                    cmd.arg("--force");
                }
                for set in args(v) {
                    cmd.arg("--set").arg(set);
                }
                let child = cmd
                    .stdin(Stdio::null())
                    .stdout(logfile.try_clone().map_err(|e| e.to_string())?)
                    .stderr(logfile)
                    .spawn()
                    .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
                log(&format!("variant {} started: {}", v.index, v.set_args().join(" ")));
                running.push((v, child));
            }
            if running.is_empty() {
                return Ok(());
            }
            let sig = interrupt.load(Ordering::Relaxed);
            if sig != 0 && !signalled {
                signalled = true;
                running.iter_mut().for_each(|(_, c)| stop(c, sig));
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
            let mut k = 0;
            while k < running.len() {
                match running[k].1.try_wait().map_err(|e| e.to_string())? {
                    None => k += 1,
                    Some(status) => {
                        let (v, _) = running.swap_remove(k);
                        if status.success() {
                            crate::files::write_by_rename(&file(v, "done"), marker(v).as_bytes())
                                .map_err(|e| format!("cannot write {}: {e}", file(v, "done").display()))?;
                            log(&format!("variant {} done", v.index));
                        } else if interrupt.load(Ordering::Relaxed) == 0 {
                            let why = format!(
                                "exit {}; see {}",
                                status.code().map_or("by a signal".into(), |c| c.to_string()),
                                file(v, "log").display()
                            );
                            log(&format!("variant {} failed: {why}", v.index));
                            failed.push((v.index, why));
                        }
                    }
                }
            }
        }
    })();
    if let Err(e) = result {
        for (_, c) in &mut running {
            stop(c, 15);
            let _ = c.wait();
        }
        return Err(e);
    }
    let sig = interrupt.load(Ordering::Relaxed);
    if sig != 0 {
        return Err(format!(
            "interrupted by signal {sig}: the finished variants are kept; run the same sweep again to run the rest ({} left)",
            all.iter().filter(|v| !finished(v)).count()
        ));
    }
    let mut table = Table { varied: s.vary.iter().map(|v| v.path.clone()).collect(), rows: Vec::new(), failed };
    for v in all.iter().filter(|v| finished(v)) {
        table.rows.push((v.clone(), means(&file(v, "mcap"), s.window)?));
    }
    for (name, text) in [("sweep.csv", table.csv()), ("sweep.md", table.markdown())] {
        let p = s.out.join(name);
        crate::files::write_by_rename(&p, text.as_bytes()).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_outside_brackets_and_the_product_runs_first_slowest() {
        let a: Vary = "surfaces[0].pose.translation=(0, 0, 1),(0,0,2)".parse().unwrap();
        assert_eq!(a.values, ["(0, 0, 1)", "(0,0,2)"]);
        let b: Vary = "factories[0].rate=Mass(1.0),Mass(2.0),Count(5.0)".parse().unwrap();
        let v = variants(&[a, b]);
        assert_eq!(v.len(), 6);
        assert_eq!(v[1].set_args(), ["surfaces[0].pose.translation=(0, 0, 1)", "factories[0].rate=Mass(2.0)"]);
        assert_eq!(v[5].index, 5);
        assert!("x=".parse::<Vary>().is_err() && "novalue".parse::<Vary>().is_err());
        assert_eq!("2.0..4".parse::<Window>().unwrap(), Window { from: Some(2.0), to: Some(4.0) });
        assert_eq!("..4".parse::<Window>().unwrap(), Window { from: None, to: Some(4.0) });
        assert!("4..2".parse::<Window>().is_err() && "4".parse::<Window>().is_err());
    }
}
