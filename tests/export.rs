//! `sypka export` writes what ParaView and a spreadsheet read (issue: results where
//! engineers look). CI reads the main job's export back with VTK's own readers and compares
//! it with the MCAP (`tools/check_export.py`); these tests check the files against physics
//! and against each other, with a VTP reader of their own.
//!
//! - The rebound sphere falls freely for 95.8 ms: every exported frame before the impact
//!   has it at z = z₀ − g t²/2 and v_z = −g t (within 1e-6 m and 1e-4 m/s: the integrator's
//!   error is below g Δt t ≈ 3e-7 m and g Δt ≈ 3e-5 m/s at Δt ≈ 3 µs), at the `.pvd`'s time.
//! - The VTP's points and velocities equal the CSV's of the same frame; the CSV header
//!   names units; the plate's liner map has its mesh's triangles, each `area_m2` equal to
//!   the area of its corners.
//! - Asked for nothing, for `--frames 0`, or into a file, it exits 2 and says what to do.

use std::path::{Path, PathBuf};

mod common;
use common::{sypka, tmp};

/// The rebound scenario's run (0.12 s, frames every 1 ms), written once under `name`.
fn rebound(name: &str) -> PathBuf {
    let out = tmp(name);
    let scn = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/rebound.ron");
    let o = sypka().args(["run", scn.to_str().unwrap(), "-q", "-o", out.to_str().unwrap(), "--set", "duration=0.12"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

fn export(args: &[&str]) -> (Option<i32>, String) {
    let o = sypka().arg("export").args(args).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr))
}

/// Base64 (RFC 4648) decoded.
fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let mut out = Vec::new();
    for q in s.trim().as_bytes().chunks(4) {
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let n = q.iter().take(4 - pad).enumerate().fold(0u32, |n, (k, &c)| n | (val(c) as u32) << (18 - 6 * k));
        out.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
    }
    out
}

/// The float64 `DataArray` called `name` in a VTK XML file: its values after the UInt64
/// byte count.
fn array(xml: &str, name: &str) -> Vec<f64> {
    let at = xml.find(&format!("Name=\"{name}\"")).unwrap_or_else(|| panic!("no DataArray {name}"));
    let body = &xml[at..];
    let start = body.find('>').unwrap() + 1;
    let end = body.find("</DataArray>").unwrap();
    let bytes = unbase64(&body[start..end]);
    let len = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    assert_eq!(len, bytes.len() - 8, "{name}: the byte count heads its bytes");
    bytes[8..].chunks(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect()
}

/// The number after `key="` in `xml`.
fn attr(xml: &str, key: &str) -> f64 {
    let at = xml.find(&format!("{key}=\"")).unwrap_or_else(|| panic!("no {key}")) + key.len() + 2;
    xml[at..at + xml[at..].find('"').unwrap()].parse().unwrap()
}

#[test]
fn exported_frames_hold_the_free_fall_and_agree_with_each_other() {
    let run = rebound("export_rebound.mcap");
    let (vtk, csv) = (tmp("export_vtk"), tmp("export_csv"));
    let (code, text) = export(&[run.to_str().unwrap(), "--vtk", vtk.to_str().unwrap(), "--csv", csv.to_str().unwrap(), "--frames", "10"]);
    assert_eq!(code, Some(0), "{text}");

    let pvd = std::fs::read_to_string(vtk.join("run.pvd")).unwrap();
    assert!(pvd.contains(r#"part="1" file="surface_plate.vtp""#), "the plate's map in the collection");
    let sets: Vec<(f64, String)> = pvd
        .lines()
        .filter(|l| l.contains("<DataSet") && l.contains(r#"part="0""#))
        .map(|l| (attr(l, "timestep"), l.split("file=\"").nth(1).unwrap().split('"').next().unwrap().to_string()))
        .collect();
    assert!(sets.len() >= 12, "every 10th of 120 frames and the last: {}", sets.len());
    let (g, z0, r): (f64, f64, f64) = (9.81, 0.05, 0.005);
    let impact = (2.0 * (z0 - r) / g).sqrt();
    let mut checked = 0;
    for (t, file) in &sets {
        let xml = std::fs::read_to_string(vtk.join(file)).unwrap();
        assert_eq!(attr(&xml, "NumberOfPoints"), 2.0, "{file}");
        assert_eq!(attr(&xml, "NumberOfVerts"), 2.0, "{file}");
        let (p, v) = (array(&xml, "Points"), array(&xml, "velocity"));
        if *t < impact - 1e-3 {
            assert!((p[2] - (z0 - 0.5 * g * t * t)).abs() < 1e-6, "{file} at {t} s: z = {}, free fall {}", p[2], z0 - 0.5 * g * t * t);
            assert!((v[2] + g * t).abs() < 1e-4, "{file} at {t} s: vz = {}, free fall {}", v[2], -g * t);
            checked += 1;
        }
        // The CSV of the same frame holds the same numbers.
        let table = std::fs::read_to_string(csv.join(file.replace(".vtp", ".csv"))).unwrap();
        let mut lines = table.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        for unit in ["x [m]", "z [m]", "vz [m/s]", "wx [rad/s]", "radius [m]", "id", "material"] {
            assert!(header.contains(&unit), "{file}: header {header:?} lacks '{unit}'");
        }
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        for (k, row) in lines.enumerate() {
            let row: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!([row[col("x [m]")], row[col("y [m]")], row[col("z [m]")]], [p[3 * k], p[3 * k + 1], p[3 * k + 2]], "{file}");
            assert_eq!(row[col("vz [m/s]")], v[3 * k + 2], "{file}");
        }
    }
    assert!(checked >= 9, "frames checked against the free fall: {checked}");

    // The plate mesh's liner map: its triangles, each with the area of its corners.
    let xml = std::fs::read_to_string(vtk.join("surface_plate.vtp")).unwrap();
    let corners = array(&xml, "Points");
    let areas = array(&xml, "area_m2");
    assert!(!areas.is_empty());
    assert_eq!(attr(&xml, "NumberOfPolys") as usize, areas.len());
    for (k, a) in areas.iter().enumerate() {
        let c = |j: usize| sypka::math::DVec3::from_slice(&corners[9 * k + 3 * j..9 * k + 3 * j + 3]);
        let geometric = 0.5 * (c(1) - c(0)).cross(c(2) - c(0)).length();
        assert!((a - geometric).abs() <= 1e-12 * geometric.max(1e-9), "triangle {k}: area_m2 {a}, corners {geometric}");
    }
    assert!(array(&xml, "pressure_Pa").iter().any(|&p| p > 0.0), "the second sphere lands on the plate");
}

#[test]
fn export_refuses_what_it_cannot_do_and_says_what_to() {
    let run = rebound("export_refusals.mcap");
    let run = run.to_str().unwrap();
    let (code, text) = export(&[run]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("--vtk DIR") && text.contains("--csv DIR"), "{text}");
    let (code, text) = export(&[run, "--csv", tmp("export_zero").to_str().unwrap(), "--frames", "0"]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("all, last or a whole number"), "{text}");
    // A file where the folder should be.
    let (code, text) = export(&[run, "--vtk", run]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains(run), "names the path: {text}");
    assert!(std::fs::metadata(run).unwrap().len() > 0);
}
