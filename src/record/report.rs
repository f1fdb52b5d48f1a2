//! `sypka report RUN.mcap`: one self-contained HTML page of a run, to hand to a client — no
//! script, font or image from anywhere else (every picture is inline SVG drawn by
//! `svg.rs`). It holds the scenario's parameters (`/scenario`), the mass balance (`/mass`,
//! `/sinks`), every sensor, region and load over time with its mean and spread over the
//! averaging window (by default the last half of the run), the alarms, each liner's
//! pressure and wear maps seen along the normal at its hot spot, and three snapshots of
//! the flow.

use super::colors::ramp;
use super::inspect::{inspect, unit, with_unit};
use super::particle_frame::ParticleFrame;
use super::svg::{escape, hex, ortho, ramp_legend, time_plot, Curve, Item, View};
use super::topics;
use crate::analysis::liner::{LinerReport, TriangleReport};
use crate::math::DVec3;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// The span the means are taken over, s: `FROM..TO` (either may be left out); `None`
/// parts default to the last half of each run ([`Window::span`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Window {
    /// From, s.
    pub from: Option<f64>,
    /// To, s.
    pub to: Option<f64>,
}

impl Window {
    /// The span (s) over a run from `t0` to `t1`: the parts left out default to the last
    /// half (of `t0`–TO when only TO is given); refused when it is empty.
    pub fn span(&self, t0: f64, t1: f64) -> Result<(f64, f64), String> {
        let to = self.to.unwrap_or(t1);
        let from = self.from.unwrap_or(t0 + 0.5 * (to - t0));
        if from >= to && t1 > t0 {
            return Err(format!("the window {from}..{to} s is empty on a run from {t0} to {t1} s: give --window FROM..TO with FROM < TO"));
        }
        Ok((from, to))
    }
}

impl std::str::FromStr for Window {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--window takes FROM..TO in seconds (2.0..4.0, 2.0.., ..4.0), not '{s}'");
        let (a, b) = s.split_once("..").ok_or_else(bad)?;
        let num = |x: &str| if x.trim().is_empty() { Ok(None) } else { x.trim().parse::<f64>().map(Some).map_err(|_| bad()) };
        let w = Window { from: num(a)?, to: num(b)? };
        match (w.from, w.to) {
            (Some(f), Some(t)) if t <= f => Err(format!("--window {s}: TO must exceed FROM")),
            _ => Ok(w),
        }
    }
}

/// The mean, the standard deviation and the count of `field` over the rows whose `time`
/// lies in `from`–`to` (s, ends included); `None` when no row there has the field.
pub fn window_mean(rows: &[Value], field: &str, from: f64, to: f64) -> Option<(f64, f64, usize)> {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r.get("time").and_then(Value::as_f64).is_some_and(|t| t >= from - 1e-9 && t <= to + 1e-9))
        .filter_map(|r| r.get(field).and_then(Value::as_f64))
        .collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    Some((mean, var.sqrt(), v.len()))
}

/// The fields drawn for a topic (every numeric field is in its table of means).
fn plotted(topic: &str) -> Vec<Vec<&'static str>> {
    let groups: &[&[&str]] = if topic.starts_with("/sensors/") {
        &[&["mass_flow_rate"], &["mean_speed", "belt_speed", "along_speed"], &["centroid_offset"], &["mass_per_metre"], &["slip"]]
    } else if topic.starts_with("/regions/") {
        &[&["mass"], &["inflow_rate", "outflow_rate"]]
    } else if topic.ends_with("/load") {
        &[&["force_x", "force_y", "force_z"], &["moment_x", "moment_y", "moment_z"], &["power"]]
    } else if topic == topics::MASS {
        &[&["inserted", "present", "removed"]]
    } else if topic == topics::SINKS {
        &[&["product_mass", "spill_mass", "domain_mass"]]
    } else if topic == topics::STATS {
        &[&["kinetic_energy", "rotational_energy"], &["particles", "contacts"]]
    } else {
        &[&["mass"]]
    };
    groups.iter().map(|g| g.to_vec()).collect()
}

/// A number to five significant digits.
fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let d = (4 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    if x.abs() >= 1e6 || x.abs() < 1e-4 {
        format!("{x:.4e}")
    } else {
        format!("{x:.d$}")
    }
}

/// One topic's section: its plots and its table of means over the window.
fn topic_section(topic: &str, rows: &[Value], window: (f64, f64)) -> String {
    let mut s = format!("<section id=\"{0}\"><h3>{0}</h3>", escape(topic));
    let time = |r: &Value| r.get("time").and_then(Value::as_f64);
    for group in plotted(topic) {
        let curves: Vec<Curve> = group
            .iter()
            .filter(|f| rows.iter().any(|r| r.get(**f).and_then(Value::as_f64).is_some()))
            .map(|f| Curve { label: with_unit(f), points: rows.iter().filter_map(|r| Some((time(r)?, r.get(*f)?.as_f64()?))).collect() })
            .collect();
        if !curves.is_empty() {
            let u = group.iter().find_map(|f| unit(f)).unwrap_or("");
            s += &time_plot(&curves, u, window);
        }
    }
    let mut fields: Vec<&String> = rows.iter().flat_map(|r| r.as_object().into_iter().flat_map(|o| o.keys())).collect();
    fields.sort();
    fields.dedup();
    s += &format!(
        "<table><tr><th>field</th><th>mean over {}–{} s</th><th>spread (std)</th><th>samples</th><th>last</th></tr>",
        sig(window.0),
        sig(window.1)
    );
    for f in fields.into_iter().filter(|f| !matches!(f.as_str(), "time" | "window")) {
        let Some((mean, std, n)) = window_mean(rows, f, window.0, window.1) else { continue };
        let last = rows.last().and_then(|r| r.get(f.as_str())).and_then(Value::as_f64).map_or(String::new(), sig);
        let _ = write!(
            s,
            "<tr><td>{}</td><td class=\"mean\" data-topic=\"{}\" data-field=\"{}\" data-mean=\"{mean:e}\">{}</td><td>{}</td><td>{n}</td><td>{last}</td></tr>",
            escape(&with_unit(f)),
            escape(topic),
            escape(f),
            sig(mean),
            sig(std)
        );
    }
    s + "</table></section>"
}

/// A JSON value written as in a scenario file (RON): `Mass(120.0)`, `Box(center: (0.0,
/// 0.0, 1.0), …)`, `(1.0, 2.0)`; unset (null) fields left out.
fn ron(v: &Value) -> String {
    match v {
        Value::Null => "None".into(),
        Value::String(s) => format!("\"{s}\""),
        Value::Array(a) if a.iter().all(Value::is_number) => format!("({})", a.iter().map(ron).collect::<Vec<_>>().join(", ")),
        Value::Array(a) => format!("[{}]", a.iter().map(ron).collect::<Vec<_>>().join(", ")),
        Value::Object(o) if o.len() == 1 && o.keys().all(|k| k.starts_with(|c: char| c.is_ascii_uppercase())) => {
            let (k, inner) = o.iter().next().expect("one entry");
            match inner {
                Value::Object(_) => format!("{k}{}", ron(inner)),
                Value::Array(_) if !inner.as_array().is_some_and(|a| a.iter().all(Value::is_number)) => format!("{k}({})", ron(inner)),
                Value::Array(_) => format!("{k}{}", ron(inner)),
                _ => format!("{k}({})", ron(inner)),
            }
        }
        Value::Object(o) => {
            let fields: Vec<String> = o.iter().filter(|(_, x)| !x.is_null()).map(|(k, x)| format!("{k}: {}", ron(x))).collect();
            format!("({})", fields.join(", "))
        }
        x => x.to_string(),
    }
}

/// A table of a list (or map) of JSON objects: one row each, a column per key.
fn object_table(v: &Value) -> String {
    let rows: Vec<(Option<&String>, &serde_json::Map<String, Value>)> = match v {
        Value::Array(a) => a.iter().filter_map(|x| x.as_object().map(|o| (None, o))).collect(),
        Value::Object(m) => m.iter().filter_map(|(k, x)| x.as_object().map(|o| (Some(k), o))).collect(),
        _ => return String::new(),
    };
    if rows.is_empty() {
        return "<p class=\"empty\">none</p>".into();
    }
    let mut keys: Vec<&String> = Vec::new();
    for (_, o) in &rows {
        for k in o.keys() {
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
    }
    let named = rows.iter().any(|r| r.0.is_some());
    let mut s = String::from("<table><tr>");
    if named {
        s += "<th>name</th>";
    }
    keys.iter().for_each(|k| s += &format!("<th>{}</th>", escape(k)));
    s += "</tr>";
    for (name, o) in rows {
        s += "<tr>";
        if named {
            s += &format!("<td>{}</td>", escape(name.map_or("", |n| n.as_str())));
        }
        for k in &keys {
            let cell = match o.get(*k) {
                None | Some(Value::Null) => String::new(),
                Some(Value::String(x)) => x.clone(),
                Some(x) => ron(x),
            };
            s += &format!("<td>{}</td>", escape(&cell));
        }
        s += "</tr>";
    }
    s + "</table>"
}

/// The scenario section from the `/scenario` message.
fn scenario_section(info: Option<&Value>) -> String {
    let Some(info) = info else {
        return "<p class=\"empty\">The file has no /scenario message (written before Sypka recorded it).</p>".into();
    };
    let sc = &info["scenario"];
    let mut s = format!(
        "<table><tr><th>file</th><td>{}</td></tr><tr><th>--set</th><td>{}</td></tr><tr><th>duration</th><td>{} s</td></tr><tr><th>time step</th><td>{} s ({} steps; Rayleigh step {} s)</td></tr><tr><th>gravity</th><td>{} m/s²</td></tr></table>",
        escape(info["file"].as_str().unwrap_or("")),
        escape(&info["sets"].as_array().map_or(String::new(), |a| a.iter().filter_map(Value::as_str).collect::<Vec<_>>().join(" "))),
        sc["duration"],
        sig(info["time_step"].as_f64().unwrap_or(f64::NAN)),
        info["steps"],
        sig(info["rayleigh_step"].as_f64().unwrap_or(f64::NAN)),
        escape(&ron(&sc["gravity"]))
    );
    for (key, title) in [
        ("materials", "Materials (density kg/m³, Young's modulus Pa)"),
        ("interactions", "Interactions"),
        ("factories", "Factories (rate kg/s or 1/s, radii m, velocities m/s)"),
        ("surfaces", "Working surfaces"),
        ("sensors", "Sensors"),
        ("sinks", "Sinks"),
    ] {
        s += &format!("<h3>{title}</h3>{}", object_table(&sc[key]));
    }
    s += &format!("<h3>Contact durations</h3>{}", object_table(&info["contacts"]));
    s
}

/// The mass balance paragraph from the last `/mass` and `/sinks` messages.
fn mass_section(series: &std::collections::BTreeMap<String, Vec<Value>>) -> String {
    let last = |t: &str| series.get(t).and_then(|r| r.last());
    let Some(m) = last(topics::MASS) else { return "<p class=\"empty\">no /mass messages</p>".into() };
    let f = |v: &Value, k: &str| v.get(k).and_then(Value::as_f64).unwrap_or(0.0);
    let (inserted, present, removed) = (f(m, "inserted"), f(m, "present"), f(m, "removed"));
    let mut s = format!(
        "<p class=\"balance\">At t = {} s: inserted <b>{} kg</b> ({} particles) = in the domain {} kg ({}) + removed {} kg ({}); difference {:.3e} kg.</p>",
        sig(f(m, "time")),
        sig(inserted),
        m["inserted_count"],
        sig(present),
        m["present_count"],
        sig(removed),
        m["removed_count"],
        inserted - present - removed
    );
    if let Some(k) = last(topics::SINKS) {
        let spill = f(k, "spill_mass");
        let share = if inserted > 0.0 { 100.0 * spill / inserted } else { 0.0 };
        s += &format!(
            "<p>Removed as product {} kg, spilt {} kg ({:.3} % of the mass inserted), left the domain {} kg.</p>",
            sig(f(k, "product_mass")),
            sig(spill),
            share,
            sig(f(k, "domain_mass"))
        );
    }
    s
}

/// Grey for a value of zero, else the ramp at `v / max`.
fn shade(v: f64, max: f64) -> String {
    if v > 0.0 && max > 0.0 {
        hex(ramp((v / max).sqrt()))
    } else {
        "#d4d8dc".into()
    }
}

/// A liner's maps: pressure and wear rate (or shear work), seen along the normal at the hot
/// spot; `None` when it took no load.
fn liner_section(liner: &LinerReport) -> Option<String> {
    let tris = &liner.triangles;
    let hot = liner.peak(|t| t.pressure).filter(|t| t.pressure > 0.0)?;
    // Seen from the side the hot spot bulges to from the liner's centre (the carrying side
    // of a belt loop, not its return strand).
    let centre = tris.iter().map(|t| t.corners().iter().sum::<DVec3>()).sum::<DVec3>() / (3 * tris.len()) as f64;
    let hot_c = hot.corners();
    let mut normal = (hot_c[1] - hot_c[0]).cross(hot_c[2] - hot_c[0]);
    if (hot_c[0] - centre).dot(normal) < 0.0 {
        normal = -normal;
    }
    let view = View::along(-normal);
    type Field = fn(&TriangleReport) -> f64;
    let pressure: (&str, Field, &str, f64) = ("pressure", |t| t.pressure, "kPa", 1e-3);
    let maps = if tris.iter().any(|t| t.wear_rate_mm_per_mt > 0.0) {
        [pressure, ("wear_rate_mm_per_mt", |t| t.wear_rate_mm_per_mt, "mm/Mt", 1.0)]
    } else {
        [pressure, ("shear_work_density", |t| t.shear_work_density, "J/m²", 1.0)]
    };
    let mut s = format!("<section id=\"liner-{0}\"><h3>{0}</h3><div class=\"maps\">", escape(&liner.surface));
    for (name, field, u, scale) in maps {
        let peak = liner.peak(field)?;
        let max = field(peak).max(0.0);
        let items: Vec<Item> = tris.iter().map(|t| Item::Triangle(t.corners(), shade(field(t), max), 1.0)).collect();
        s += &format!(
            "<figure>{}{}<figcaption>{name}: up to {} {u} at ({:.2}, {:.2}, {:.2}) m</figcaption></figure>",
            ortho(&items, view, 420.0),
            ramp_legend(max * scale, u),
            sig(max * scale),
            peak.x,
            peak.y,
            peak.z
        );
    }
    Some(s + "</div></section>")
}

/// Three snapshots of the flow (particles coloured by speed over the liners, greyed).
fn snapshots(frames: &[ParticleFrame], liners: &[LinerReport]) -> String {
    let view = View::along(DVec3::new(1.0, 1.2, -1.0));
    let background: Vec<Item> =
        liners.iter().flat_map(|l| &l.triangles).map(|t| Item::Triangle(t.corners(), "#9aa4ae".into(), 0.35)).collect();
    let speed = |f: &ParticleFrame, k: usize| {
        let g = |n: &str| f.float(n).map_or(0.0, |v| v[k]);
        (g("vx").powi(2) + g("vy").powi(2) + g("vz").powi(2)).sqrt()
    };
    let vmax = frames.iter().flat_map(|f| (0..f.len()).map(move |k| speed(f, k))).fold(0.0, f64::max);
    let mut s = String::from("<div class=\"maps\">");
    for f in frames {
        let (x, y, z, r) = (f.float("x"), f.float("y"), f.float("z"), f.float("radius"));
        let mut items = background.clone();
        if let (Some(x), Some(y), Some(z), Some(r)) = (x, y, z, r) {
            for k in 0..f.len() {
                items.push(Item::Disc(DVec3::new(x[k], y[k], z[k]), r[k], hex(ramp(speed(f, k) / vmax.max(1e-12)))));
            }
        }
        s += &format!(
            "<figure>{}<figcaption>t = {} s: {} particles</figcaption></figure>",
            ortho(&items, view, 560.0),
            sig(f.time),
            f.len()
        );
    }
    s + &format!("</div><p>Particles coloured by speed: {}</p>", ramp_legend(vmax, "m/s"))
}

const STYLE: &str = "body{font:14px/1.45 system-ui,sans-serif;margin:24px auto;max-width:1320px;color:#222}\
h1{font-size:24px}h2{border-bottom:2px solid #2a5d8f;padding-bottom:4px;margin-top:36px}h3{margin:18px 0 6px}\
table{border-collapse:collapse;margin:6px 0 12px}td,th{border:1px solid #ccd;padding:2px 8px;text-align:left;font-size:13px}\
th{background:#eef2f6}.empty{color:#888}.maps{display:flex;flex-wrap:wrap;gap:16px}figure{margin:0}\
figcaption{font-size:12px;color:#444}.tick{font-size:11px;fill:#555}.legend{font-size:12px;fill:#222}\
section{margin-bottom:18px}nav a{margin-right:12px}";

/// The HTML report of the run at `mcap`, means over `window` ([`Window::span`]).
pub fn report(mcap: &Path, window: Window) -> Result<String, String> {
    let ins = inspect(mcap, |_| {})?;
    let (t0, t1) = ins.span;
    let window = window.span(t0, t1)?;
    // The particle frames nearest a third, two thirds and all of the way through.
    let targets = [t0 + (t1 - t0) / 3.0, t0 + 2.0 * (t1 - t0) / 3.0, t1];
    let mut nearest: [Option<(f64, f64, Vec<u8>)>; 3] = [None, None, None];
    inspect(mcap, |m| {
        if m.channel.topic == topics::PARTICLE_STATE {
            let t = m.log_time as f64 * 1e-9;
            for (k, target) in targets.iter().enumerate() {
                if nearest[k].as_ref().is_none_or(|n| (t - target).abs() < n.0) {
                    nearest[k] = Some(((t - target).abs(), t, m.data.to_vec()));
                }
            }
        }
    })?;
    let mut chosen: Vec<&(f64, f64, Vec<u8>)> = nearest.iter().flatten().collect();
    chosen.dedup_by(|a, b| a.1 == b.1);
    let frames: Vec<ParticleFrame> = chosen.iter().map(|(_, t, d)| ParticleFrame::decode(*t, d)).collect::<Result<_, _>>()?;
    let info = ins.series.get(topics::SCENARIO).and_then(|r| r.first());
    let title = info.and_then(|i| i["scenario"]["name"].as_str()).unwrap_or("run");
    let liners = ins.liners();
    let measured: Vec<(&String, &Vec<Value>)> =
        ins.series.iter().filter(|(t, _)| !t.ends_with("/liner") && ![topics::SCENARIO, topics::EVENTS].contains(&t.as_str())).collect();

    let mut h = format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>Sypka report: {0}</title><style>{STYLE}</style></head><body>\
         <h1>Sypka report: {0}</h1><p>{1}, simulated {2}–{3} s. Means and spreads are over {4}–{5} s (shaded in the plots). Written by sypka {6}.</p>\
         <nav><a href=\"#scenario\">Scenario</a><a href=\"#mass\">Mass balance</a><a href=\"#measures\">Sensors and loads</a><a href=\"#alarms\">Alarms</a><a href=\"#liners\">Liners</a><a href=\"#flow\">Flow</a></nav>",
        escape(title),
        escape(&mcap.display().to_string()),
        sig(t0),
        sig(t1),
        sig(window.0),
        sig(window.1),
        env!("CARGO_PKG_VERSION")
    );
    h += &format!("<h2 id=\"scenario\">Scenario</h2>{}", scenario_section(info));
    h += &format!("<h2 id=\"mass\">Mass balance</h2>{}", mass_section(&ins.series));
    h += "<h2 id=\"measures\">Sensors, regions and loads</h2>";
    for (topic, rows) in &measured {
        h += &topic_section(topic, rows, window);
    }
    h += "<h2 id=\"alarms\">Alarms</h2>";
    match ins.series.get(topics::EVENTS) {
        Some(ev) if !ev.is_empty() => {
            h += "<ul>";
            ev.iter().for_each(|e| h += &format!("<li>{}</li>", escape(e["message"].as_str().unwrap_or(""))));
            h += "</ul>";
        }
        _ => h += "<p>No alarm was raised.</p>",
    }
    h += "<h2 id=\"liners\">Liners</h2><p>Time-averaged normal pressure and wear rate (per million tonnes of the throughput sensor's flow) on each liner triangle, seen along the normal at the pressure's hot spot; grey: never touched.</p>";
    let mut untouched = Vec::new();
    for l in &liners {
        match liner_section(l) {
            Some(s) => h += &s,
            None => untouched.push(l.surface.as_str()),
        }
    }
    if !untouched.is_empty() {
        h += &format!("<p>Not touched: {}.</p>", escape(&untouched.join(", ")));
    }
    h += &format!("<h2 id=\"flow\">Flow</h2>{}", snapshots(&frames, &liners));
    h += "</body></html>\n";
    Ok(h)
}
