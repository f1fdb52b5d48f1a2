//! Liner maps with numbers: per triangle of a surface (a mesh's own, a box's or cylinder's
//! liner grid, `surfaces::BoxGrid`, `surfaces::CylinderGrid`), what it has taken since t = 0
//! turned into what a liner designer reads — the time-averaged normal pressure, the impact
//! energy and shear work per area, and with an Archard wear law (k, H) the wear depth
//! k W_shear / (H A) and the wear rate per million tonnes of throughput.

use crate::math::DVec3;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// One triangle's numbers (units in the field names' docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TriangleReport {
    /// The triangle's index in the mesh.
    pub triangle: u32,
    /// Its centroid, x, m.
    pub x: f64,
    /// Its centroid, y, m.
    pub y: f64,
    /// Its centroid, z, m.
    pub z: f64,
    /// Its corners, m.
    pub a: [f64; 3],
    /// Its corners, m.
    pub b: [f64; 3],
    /// Its corners, m.
    pub c: [f64; 3],
    /// Its area, m².
    pub area: f64,
    /// Time-averaged normal pressure Σ P Δt / (A t), Pa.
    pub pressure: f64,
    /// Impact energy per area since t = 0, J/m².
    pub impact_energy_density: f64,
    /// Shear work per area since t = 0, J/m².
    pub shear_work_density: f64,
    /// Archard wear depth k W_shear / (H A), mm (0 without a wear law).
    pub wear_depth_mm: f64,
    /// Wear depth per million tonnes of throughput, mm/Mt (0 without a wear law or a
    /// throughput).
    pub wear_rate_mm_per_mt: f64,
}

/// A mesh surface's liner map at time `time` (the `/surfaces/<name>/liner` message, and
/// read back from it by `record::inspect::Inspection::liners`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinerReport {
    /// The surface's name.
    pub surface: String,
    /// Simulated time, s.
    pub time: f64,
    /// The throughput the wear rate is taken per, kg (0: none named).
    pub throughput_mass: f64,
    /// Every triangle.
    pub triangles: Vec<TriangleReport>,
}

impl TriangleReport {
    /// Its corners, m.
    pub fn corners(&self) -> [DVec3; 3] {
        [DVec3::from_array(self.a), DVec3::from_array(self.b), DVec3::from_array(self.c)]
    }
}

impl LinerReport {
    /// The map of surface `index` of `world` (`None` for a plane), with the wear law
    /// (k −, H Pa) if its material has one and `throughput` kg through the named sensor.
    pub fn of(world: &World, index: usize, law: Option<(f64, f64)>, throughput: f64) -> Option<Self> {
        let s = world.surfaces.surfaces.get(index)?;
        let (local, triangles) = s.shape.liner()?;
        let vertices: Vec<DVec3> = local.iter().map(|v| s.pose.transform_point(*v)).collect();
        let name = &s.name;
        let wear = world.surface_wear.get(index)?;
        let t = world.time;
        let rows = triangles
            .iter()
            .zip(wear)
            .enumerate()
            .map(|(k, (tri, w))| {
                let [a, b, c] = tri.map(|i| vertices[i as usize]);
                let area = 0.5 * (b - a).cross(c - a).length();
                let centroid: DVec3 = (a + b + c) / 3.0;
                let per_area = |x: f64| if area > 0.0 { x / area } else { 0.0 };
                let depth_mm = law.map_or(0.0, |(k, h)| 1e3 * k * per_area(w.shear_work) / h);
                TriangleReport {
                    triangle: k as u32,
                    x: centroid.x,
                    y: centroid.y,
                    z: centroid.z,
                    a: a.to_array(),
                    b: b.to_array(),
                    c: c.to_array(),
                    area,
                    pressure: if t > 0.0 { per_area(w.normal_impulse) / t } else { 0.0 },
                    impact_energy_density: per_area(w.impact_energy),
                    shear_work_density: per_area(w.shear_work),
                    wear_depth_mm: depth_mm,
                    wear_rate_mm_per_mt: if throughput > 0.0 { depth_mm / (throughput / 1e9) } else { 0.0 },
                }
            })
            .collect();
        Some(LinerReport { surface: name.clone(), time: t, throughput_mass: throughput, triangles: rows })
    }

    /// The triangle where `value` is largest.
    pub fn peak(&self, value: impl Fn(&TriangleReport) -> f64) -> Option<&TriangleReport> {
        self.triangles.iter().max_by(|a, b| value(a).total_cmp(&value(b)))
    }

    /// Σ mean pressure × area over the triangles: the time-averaged normal force, N.
    pub fn mean_normal_force(&self) -> f64 {
        self.triangles.iter().map(|t| t.pressure * t.area).sum()
    }
}
