//! ParaView files (`sypka export RUN.mcap --vtk DIR`, `export.rs`): a frame's particles as
//! VTK XML polydata (`.vtp`: one vertex per particle, every field of `/particles/state` as
//! point data), a liner map as polydata of triangles (the liner fields as cell data), and
//! the `.pvd` collection that gives ParaView the frames' times. Data arrays are base64
//! "binary" behind UInt64 byte counts (VTK User's Guide, "VTK XML File Formats").

use super::particle_frame::ParticleFrame;
use crate::analysis::liner::{LinerReport, TriangleReport};
use base64::Engine as _;
use std::fmt::Write as _;

/// A `DataArray` element: `values` (little-endian bytes of `count` × `components`
/// numbers of VTK type `ty`) as base64 behind a UInt64 byte count.
fn data_array(out: &mut String, name: &str, ty: &str, components: usize, values: &[u8]) {
    let mut block = (values.len() as u64).to_le_bytes().to_vec();
    block.extend_from_slice(values);
    let _ = writeln!(
        out,
        r#"<DataArray type="{ty}" Name="{name}" NumberOfComponents="{components}" format="binary">{}</DataArray>"#,
        base64::engine::general_purpose::STANDARD.encode(&block)
    );
}

fn f64_bytes(v: impl IntoIterator<Item = f64>) -> Vec<u8> {
    v.into_iter().flat_map(f64::to_le_bytes).collect()
}

fn i64_bytes(v: impl IntoIterator<Item = i64>) -> Vec<u8> {
    v.into_iter().flat_map(i64::to_le_bytes).collect()
}

/// Which cells a polydata piece holds: one vertex per point, or triangles of three
/// consecutive points.
#[derive(Clone, Copy, PartialEq)]
enum Cells {
    Verts,
    Triangles,
}

/// Polydata of `points` with the cells `cells`, point data and cell data arrays (name,
/// components, float64 values).
fn poly_data(points: &[[f64; 3]], cells: Cells, point_data: &[(&str, usize, Vec<f64>)], cell_data: &[(&str, usize, Vec<f64>)]) -> String {
    let (per_cell, element) = match cells {
        Cells::Verts => (1, "Verts"),
        Cells::Triangles => (3, "Polys"),
    };
    let n_cells = points.len() / per_cell;
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(r#"<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#);
    let _ = write!(s, "\n<PolyData>\n<Piece NumberOfPoints=\"{}\" NumberOf{element}=\"{n_cells}\">\n", points.len());
    s.push_str("<Points>\n");
    data_array(&mut s, "Points", "Float64", 3, &f64_bytes(points.iter().flatten().copied()));
    let _ = writeln!(s, "</Points>\n<{element}>");
    data_array(&mut s, "connectivity", "Int64", 1, &i64_bytes(0..(n_cells * per_cell) as i64));
    data_array(&mut s, "offsets", "Int64", 1, &i64_bytes((1..=n_cells).map(|k| (k * per_cell) as i64)));
    let _ = writeln!(s, "</{element}>\n<PointData>");
    for (name, c, v) in point_data {
        data_array(&mut s, name, "Float64", *c, &f64_bytes(v.iter().copied()));
    }
    s.push_str("</PointData>\n<CellData>\n");
    for (name, c, v) in cell_data {
        data_array(&mut s, name, "Float64", *c, &f64_bytes(v.iter().copied()));
    }
    s.push_str("</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    s
}

/// The particles of `f` as polydata: points at (x, y, z), one vertex each; point data
/// `velocity` (m/s) and `angular_velocity` (rad/s) as vectors, every other field as a
/// scalar (`radius` m, `id`, `material`).
pub fn particles_vtp(f: &ParticleFrame) -> String {
    let n = f.len();
    let get = |name: &str| f.float(name).map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
    let (x, y, z) = (get("x"), get("y"), get("z"));
    let points: Vec<[f64; 3]> = (0..n).map(|k| [x[k], y[k], z[k]]).collect();
    let vector = |a: &str, b: &str, c: &str| {
        let (a, b, c) = (get(a), get(b), get(c));
        (0..n).flat_map(|k| [a[k], b[k], c[k]]).collect::<Vec<f64>>()
    };
    let mut point_data = vec![("velocity", 3, vector("vx", "vy", "vz")), ("angular_velocity", 3, vector("wx", "wy", "wz"))];
    let grouped = ["x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"];
    for (name, v) in f.floats.iter().filter(|(name, _)| !grouped.contains(&name.as_str())) {
        point_data.push((name.as_str(), 1, v.clone()));
    }
    for (name, v) in &f.ints {
        point_data.push((name.as_str(), 1, v.iter().map(|&i| i as f64).collect()));
    }
    poly_data(&points, Cells::Verts, &point_data, &[])
}

/// A cell-data array of a liner map: its name (with its unit) and its value per triangle.
type LinerField = (&'static str, fn(&TriangleReport) -> f64);

/// The liner fields as cell data, named with their units.
const LINER_FIELDS: [LinerField; 6] = [
    ("area_m2", |t| t.area),
    ("pressure_Pa", |t| t.pressure),
    ("impact_energy_density_J_per_m2", |t| t.impact_energy_density),
    ("shear_work_density_J_per_m2", |t| t.shear_work_density),
    ("wear_depth_mm", |t| t.wear_depth_mm),
    ("wear_rate_mm_per_Mt", |t| t.wear_rate_mm_per_mt),
];

/// A liner map as polydata of its triangles, the liner fields as cell data named with
/// their units; `None` when it has no triangle.
pub fn liner_vtp(liner: &LinerReport) -> Option<String> {
    if liner.triangles.is_empty() {
        return None;
    }
    let points: Vec<[f64; 3]> = liner.triangles.iter().flat_map(|t| [t.a, t.b, t.c]).collect();
    let cell_data: Vec<(&str, usize, Vec<f64>)> =
        LINER_FIELDS.iter().map(|(name, value)| (*name, 1, liner.triangles.iter().map(value).collect())).collect();
    Some(poly_data(&points, Cells::Triangles, &[], &cell_data))
}

/// A ParaView collection of `(time s, part, file)` datasets: the parts of one time form one
/// multiblock dataset.
pub fn pvd(datasets: &[(f64, usize, String)]) -> String {
    let mut s =
        String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n<Collection>\n");
    for (t, part, file) in datasets {
        let _ = writeln!(s, r#"<DataSet timestep="{t:e}" group="" part="{part}" file="{file}"/>"#);
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}
