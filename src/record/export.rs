//! Exports of a run for other tools (`sypka export RUN.mcap`): the particles of every frame
//! (or of the chosen ones) decoded from `/particles/state`, as VTK files for ParaView
//! (`vtk.rs`: `particles_<k>.vtp` listed with their times in `run.pvd`, and each
//! surface's liner map at the end as `surface_<name>.vtp`) or as CSV files
//! (`particles_<k>.csv`, units in the header).

use super::inspect::with_unit;
use super::particle_frame::ParticleFrame;
use super::vtk;
use std::path::{Path, PathBuf};

/// The particles of `f` as CSV: one row per particle, every field, units in the header.
pub fn particles_csv(f: &ParticleFrame) -> String {
    let mut s = String::new();
    let names: Vec<String> = f.floats.iter().map(|(n, _)| n).chain(f.ints.iter().map(|(n, _)| n)).map(|n| with_unit(n)).collect();
    s.push_str(&names.join(","));
    s.push('\n');
    for k in 0..f.len() {
        let row: Vec<String> =
            f.floats.iter().map(|(_, v)| format!("{}", v[k])).chain(f.ints.iter().map(|(_, v)| v[k].to_string())).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Which files `export` writes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Format {
    /// VTK XML files for ParaView.
    Vtk,
    /// CSV files.
    Csv,
}

/// Which frames `export` writes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Frames {
    /// Every frame.
    All,
    /// The last frame.
    Last,
    /// Every n-th frame (the first among them), and the last.
    Every(usize),
}

impl Frames {
    fn keep(&self, k: usize, total: usize) -> bool {
        match *self {
            Frames::All => true,
            Frames::Last => k + 1 == total,
            Frames::Every(n) => k.is_multiple_of(n.max(1)) || k + 1 == total,
        }
    }
}

impl std::str::FromStr for Frames {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "all" => Ok(Frames::All),
            "last" => Ok(Frames::Last),
            n => n
                .parse::<usize>()
                .ok()
                .filter(|&n| n > 0)
                .map(Frames::Every)
                .ok_or_else(|| format!("--frames takes all, last or a whole number N > 0 (every N-th frame), not '{s}'")),
        }
    }
}

/// Writes the chosen frames of the run at `mcap` into `dir` as `format` (with VTK, the
/// `.pvd` collection and the liner maps too) and returns the files written, each written
/// under a temporary name and renamed.
pub fn export(mcap: &Path, dir: &Path, format: Format, frames: Frames) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    // Two passes: the frames counted, then only the chosen ones kept.
    let ins = super::inspect::inspect(mcap, |_| {})?;
    let total = ins.topics.get(super::topics::PARTICLE_STATE).map_or(0, |t| t.1 as usize);
    let mut states: Vec<(usize, f64, Vec<u8>)> = Vec::new();
    let mut k = 0;
    super::inspect::inspect(mcap, |m| {
        if m.channel.topic == super::topics::PARTICLE_STATE {
            if frames.keep(k, total) {
                states.push((k, m.log_time as f64 * 1e-9, m.data.to_vec()));
            }
            k += 1;
        }
    })?;
    let mut written = Vec::new();
    let mut write = |name: String, text: String| {
        let p = dir.join(name);
        if crate::files::same_file(&p, mcap) {
            return Err(format!("{} is the run being exported: export into another folder", p.display()));
        }
        crate::files::write_by_rename(&p, text.as_bytes()).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        written.push(p);
        Ok::<(), String>(())
    };
    let mut datasets = Vec::new();
    for (k, t, data) in &states {
        let f = ParticleFrame::decode(*t, data)?;
        match format {
            Format::Vtk => {
                let name = format!("particles_{k:05}.vtp");
                write(name.clone(), vtk::particles_vtp(&f))?;
                datasets.push((*t, name));
            }
            Format::Csv => write(format!("particles_{k:05}.csv"), particles_csv(&f))?,
        }
    }
    if format == Format::Vtk {
        let mut surfaces = Vec::new();
        for liner in ins.liners() {
            if let Some(text) = vtk::liner_vtp(&liner) {
                // A surface's name as a file name: letters, digits, '-' and '_' only.
                let safe: String =
                    liner.surface.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
                let file = format!("surface_{safe}.vtp");
                write(file.clone(), text)?;
                surfaces.push(file);
            }
        }
        // One collection for the whole run: at each frame's time the particles (part 0) and
        // every liner map (parts 1…, the same file at every time).
        let parts: Vec<(f64, usize, String)> = datasets
            .iter()
            .flat_map(|(t, p)| std::iter::once((*t, 0, p.clone())).chain(surfaces.iter().enumerate().map(|(k, s)| (*t, k + 1, s.clone()))))
            .collect();
        if !parts.is_empty() {
            write("run.pvd".into(), vtk::pvd(&parts))?;
        }
    }
    Ok(written)
}
