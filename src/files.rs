//! Files without harm: a user's inputs read only when they are regular files of bounded
//! size (a 3 GB sparse STL took 3.15 GB of memory, and `/proc/kmsg` given as a mesh hung),
//! and our outputs put in place by a rename, never written over what they replace.

use std::path::{Path, PathBuf};

/// The largest scenario file read, bytes (64 MiB: far beyond any hand-written scenario).
pub const MAX_SCENARIO_BYTES: u64 = 64 << 20;

/// The largest mesh file read, bytes (2 GiB: 40 million triangles of binary STL; a working
/// surface needs far fewer).
pub const MAX_MESH_BYTES: u64 = 2 << 30;

/// The bytes of the `what` file at `path` (for messages: "scenario", "mesh"), refused with a
/// sentence when it is not a regular file or is larger than `limit` bytes.
pub fn read_input(path: &Path, what: &str, limit: u64) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read the {what} {}: {e}", path.display()))?;
    if !meta.is_file() {
        return Err(format!("{} is not a regular file (a folder, device or pipe): give the {what}'s file", path.display()));
    }
    if meta.len() > limit {
        return Err(format!(
            "{} is {:.1} MB, more than the {:.0} MB a {what} may be: refused before reading it",
            path.display(),
            meta.len() as f64 / 1e6,
            limit as f64 / 1e6
        ));
    }
    std::fs::read(path).map_err(|e| format!("cannot read the {what} {}: {e}", path.display()))
}

/// Whether `a` and `b` name one existing file (the same device and inode: by any path, hard
/// or symbolic link).
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// The temporary name beside `path` that an output is written under before its rename:
/// `.NAME.part-PID` in the same folder (so the rename stays on one file system).
pub fn temporary_beside(path: &Path) -> PathBuf {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    path.with_file_name(format!(".{name}.part-{}", std::process::id()))
}

/// Writes `bytes` to `path` under [`temporary_beside`], renamed over `path` at the end (a
/// link at `path` is replaced, never written through; a failed write leaves `path` as it
/// was and removes the temporary file).
pub fn write_by_rename(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temporary_beside(path);
    // Synced before the rename, and the folder after it: a power cut leaves the old file or
    // the new one, whole.
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        std::io::Write::write_all(&mut f, bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        // A folder that cannot be opened for syncing (some file systems) leaves the rename as is.
        if let Ok(d) = std::fs::File::open(folder) {
            let _ = d.sync_all();
        }
        Ok(())
    };
    write().inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Refuses a run whose outputs — the MCAP `out`, its `.layout.json` and its `.ckpt` — would
/// land on one another or on an input: the scenario, a mesh (a surface's or a template's),
/// the checkpoint being resumed.
pub fn outputs_clear(out: &Path, inputs: &[PathBuf], resume: Option<&Path>) -> Result<(), String> {
    let layout = out.with_extension("layout.json");
    let ckpt = out.with_extension("ckpt");
    for (derived, what) in [(&layout, "Foxglove layout"), (&ckpt, "checkpoint")] {
        if same_path(out, derived) {
            return Err(format!("-o {}: the MCAP would be its own {what} file; give the output the .mcap extension", out.display()));
        }
    }
    let mut sources: Vec<(&Path, &str)> =
        inputs.iter().enumerate().map(|(k, p)| (p.as_path(), if k == 0 { "the scenario" } else { "a mesh" })).collect();
    if let Some(r) = resume {
        sources.push((r, "the checkpoint being resumed"));
    }
    for (o, what) in [(out, "the MCAP"), (layout.as_path(), "its Foxglove layout"), (ckpt.as_path(), "its checkpoint")] {
        for &(i, kind) in &sources {
            if same_path(o, i) {
                return Err(format!("{} ({what}) would overwrite {} ({kind}); choose another output with -o", o.display(), i.display()));
            }
        }
    }
    Ok(())
}

/// Whether `a` and `b` name one file: the same device and inode when both exist, else the
/// same name in the same (canonical) folder.
pub fn same_path(a: &Path, b: &Path) -> bool {
    if a.exists() && b.exists() {
        return same_file(a, b);
    }
    let norm = |p: &Path| {
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::canonicalize(dir).ok().map(|d| d.join(p.file_name().unwrap_or_default()))
    };
    matches!((norm(a), norm(b)), (Some(x), Some(y)) if x == y)
}
