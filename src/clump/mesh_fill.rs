//! A template from a closed triangle mesh: the mesh filled with N overlapping inscribed
//! spheres, and how well their union matches it.
//!
//! Method (greedy maximum coverage, after the inscribed-sphere fills surveyed by
//! Angelidakis et al. 2021, "CLUMP", Comput. Phys. Commun. 265): the mesh's bounding box
//! is sampled on a cubic lattice of `GRID` points along its longest side; every lattice
//! point inside the mesh is a candidate centre whose sphere touches the surface (radius =
//! its distance to the mesh, so every sphere is inscribed). Spheres are taken one at a
//! time, each the candidate covering the most inside points not yet covered — the lazy
//! greedy of submodular coverage (a stale count is an upper bound, so only the top of the
//! queue is recounted), ties to the lower lattice index, so the fill is deterministic.
//! Spheres smaller than a fraction `smallest` of the largest inscribed one
//! (`SMALLEST_DEFAULT`), or than 1/64 of the longest side (`Template::resolved`), are not
//! taken.
//!
//! The union lies inside the mesh, so its volume falls short of the mesh's (exact, by the
//! divergence theorem); the report gives that error and the Hausdorff distance between the
//! two surfaces, sampled at half the lattice spacing both ways (coarser when that would
//! take more than `MAX_SAMPLES` points): mesh → union (corners the spheres cut off) and
//! union → mesh (grooves between spheres).

use super::{Member, Template};
use crate::math::DVec3;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Lattice points along the mesh's longest side (made odd, so the box centre is one).
const GRID: usize = 48;

/// The smallest sphere taken, as a fraction of the longest side (1/64: the template's mass
/// properties then stay within 0.5 %, `Template::resolved`).
const SMALLEST: f64 = 1.0 / 64.0;

/// The smallest sphere a fill takes by default, as a fraction of the largest inscribed
/// sphere's radius: a clump's whole mass can land on any one of its spheres, and a small
/// one overlaps deep (δ/r ∝ r^(−6/5)); `assets/rock.stl` filled without this bound (down to
/// 0.44) stopped the soft (E 1e7) heap pour on an overlap, at 0.7 it ran (docs/clumps.md).
pub const SMALLEST_DEFAULT: f64 = 0.7;

/// The most surface points each one-way distance is sampled at (a few seconds at most).
const MAX_SAMPLES: f64 = 2.0e6;

/// The most triangles a mesh to fill may have (a particle's shape; decimate a finer scan).
pub const MAX_FILL_TRIANGLES: usize = 200_000;

/// A mesh filled with spheres.
#[derive(Clone, Debug)]
pub struct Fill {
    /// The spheres, in the mesh's frame and units.
    pub members: Vec<Member>,
    /// How well their union matches the mesh.
    pub quality: FillQuality,
}

/// How well a fill's union of spheres matches its mesh (lengths in the mesh's units).
#[derive(Clone, Copy, Debug)]
pub struct FillQuality {
    /// Volume the mesh encloses.
    pub mesh_volume: f64,
    /// Volume of the union of the spheres (`Template`'s integration).
    pub union_volume: f64,
    /// Largest distance from a point of the mesh's surface to the union.
    pub mesh_to_union: f64,
    /// Largest distance from a point of the union's surface to the mesh's surface.
    pub union_to_mesh: f64,
    /// The union's bounding radius about its centre of mass (what a particle's `radius` sets).
    pub bounding_radius: f64,
    /// Spacing of the surface samples the distances are taken at.
    pub spacing: f64,
}

impl FillQuality {
    /// (V_union − V_mesh) / V_mesh.
    pub fn volume_error(&self) -> f64 {
        self.union_volume / self.mesh_volume - 1.0
    }

    /// The Hausdorff distance between the two surfaces (the larger one-way distance).
    pub fn hausdorff(&self) -> f64 {
        self.mesh_to_union.max(self.union_to_mesh)
    }

    /// One line for `check` and `sypka template`.
    pub fn describe(&self, spheres: usize) -> String {
        let h = self.hausdorff();
        format!(
            "{spheres} sphere{}: union volume {:+.1} % of the mesh's; Hausdorff distance {:.3} of the bounding radius (in the mesh's units {h:.4}: mesh → union {:.4}, union → mesh {:.4}, sampled every {:.4})",
            if spheres == 1 { "" } else { "s" },
            100.0 * self.volume_error(),
            h / self.bounding_radius,
            self.mesh_to_union,
            self.union_to_mesh,
            self.spacing
        )
    }
}

impl Fill {
    /// The fill as a scenario's `templates:` entry, coordinates to 1e-6 of the largest
    /// extent of the spheres (what `sypka template` prints).
    pub fn written(&self, name: &str) -> String {
        let extent = self.members.iter().map(|m| m.centre.abs().max_element() + m.radius).fold(0.0, f64::max);
        let decimals = (6.0 - extent.log10().ceil()).max(0.0) as usize;
        let f = |x: f64| format!("{:.*}", decimals, x + 0.0);
        let spheres: Vec<String> =
            self.members.iter().map(|m| format!("(({}, {}, {}), {})", f(m.centre.x), f(m.centre.y), f(m.centre.z), f(m.radius))).collect();
        format!("{name:?}: (spheres: [{}]),", spheres.join(", "))
    }
}

/// Loads the mesh at `path` (STL or OBJ, any units) and fills it ([`fill`]); errors name
/// the file.
pub fn fill_file(path: &std::path::Path, spheres: usize, smallest: f64) -> Result<Fill, String> {
    let mesh = crate::surfaces::mesh_io::load_mesh(path, 1.0)?;
    fill(&mesh.vertices, &mesh.triangles, spheres, smallest).map_err(|e| {
        let dropped = if mesh.dropped > 0 && e.contains("not closed") {
            format!(" ({} zero-area triangles were dropped on loading: their edges may be the holes)", mesh.dropped)
        } else {
            String::new()
        };
        format!("mesh {} {e}{dropped}", path.display())
    })
}

/// Fills the closed mesh (`vertices`, `triangles` in any units) with up to `spheres`
/// spheres, none smaller than `smallest` times the largest inscribed sphere (fewer when
/// no such sphere adds volume). Errors say what is wrong with the mesh.
pub fn fill(vertices: &[DVec3], triangles: &[[u32; 3]], spheres: usize, smallest: f64) -> Result<Fill, String> {
    if triangles.len() > MAX_FILL_TRIANGLES {
        return Err(format!("has {} triangles: a template's mesh may have at most {MAX_FILL_TRIANGLES}; decimate it", triangles.len()));
    }
    let (vertices, mut triangles) = weld(vertices, triangles);
    closed(&triangles)?;
    let volume = solid_volume(&vertices, &triangles)?;
    // Outward winding (positive volume), which the inside test of the pseudo-normals needs.
    if volume < 0.0 {
        for t in &mut triangles {
            t.swap(1, 2);
        }
    }
    let mesh = TriMesh::with_flags(vertices.clone(), triangles.clone(), TriMeshFlags::ORIENTED)
        .map_err(|e| format!("is not a valid solid ({e:?})"))?;
    let lattice = Lattice::new(&mesh, &vertices);
    let members = lattice.greedy(spheres, smallest);
    let template = Template::new(&members).ok_or("is too thin for any sphere of 1/64 of its longest side")?;
    let spacing = sample_spacing(0.5 * lattice.h, &vertices, &triangles, &members);
    let quality = FillQuality {
        mesh_volume: volume.abs(),
        union_volume: template.volume,
        mesh_to_union: mesh_to_union(&vertices, &triangles, &members, spacing),
        union_to_mesh: union_to_mesh(&mesh, &members, spacing),
        bounding_radius: template.bounding_radius,
        spacing,
    };
    Ok(Fill { members, quality })
}

/// Merges vertices at equal coordinates (an STL repeats each one per triangle) and drops
/// triangles that then repeat a vertex.
fn weld(vertices: &[DVec3], triangles: &[[u32; 3]]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let key = |v: DVec3| [(v.x + 0.0).to_bits(), (v.y + 0.0).to_bits(), (v.z + 0.0).to_bits()];
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    let mut welded = Vec::new();
    let mut map = Vec::with_capacity(vertices.len());
    for &v in vertices {
        let i = *index.entry(key(v)).or_insert_with(|| {
            welded.push(v);
            welded.len() as u32 - 1
        });
        map.push(i);
    }
    let tris = triangles
        .iter()
        .map(|t| [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]])
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    (welded, tris)
}

/// A closed, consistently wound surface has each edge once in each direction.
fn closed(triangles: &[[u32; 3]]) -> Result<(), String> {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let twice = edges.values().filter(|&&n| n > 1).count();
    if twice > 0 {
        return Err(format!(
            "has {twice} edges that two triangles run along the same way (triangles wound against their neighbours, or an edge shared by more than two): a fill needs a consistently wound closed surface"
        ));
    }
    let open = edges.keys().filter(|&&(a, b)| !edges.contains_key(&(b, a))).count();
    if open > 0 {
        return Err(format!(
            "is not closed: {open} edges belong to one triangle only (holes in the surface); a fill needs a watertight solid"
        ));
    }
    Ok(())
}

/// The signed volume the triangles enclose (divergence theorem), the same sign in each
/// connected part: a part wound the other way is inside out, or a cavity, and a grain has
/// none.
fn solid_volume(vertices: &[DVec3], triangles: &[[u32; 3]]) -> Result<f64, String> {
    // Parts by union–find over the triangles' vertices.
    let mut root: Vec<u32> = (0..vertices.len() as u32).collect();
    fn find(root: &mut [u32], mut a: u32) -> u32 {
        while root[a as usize] != a {
            root[a as usize] = root[root[a as usize] as usize];
            a = root[a as usize];
        }
        a
    }
    for t in triangles {
        for k in 1..3 {
            let (a, b) = (find(&mut root, t[0]), find(&mut root, t[k]));
            root[a.max(b) as usize] = a.min(b);
        }
    }
    let mut parts: std::collections::BTreeMap<u32, f64> = std::collections::BTreeMap::new();
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        *parts.entry(find(&mut root, t[0])).or_default() += a.dot(b.cross(c)) / 6.0;
    }
    let total: f64 = parts.values().sum();
    let largest = parts.values().fold(0.0, |a: f64, &v| if v.abs() > a.abs() { v } else { a });
    let against = parts.values().filter(|v| v.signum() != largest.signum()).count();
    if !(largest.abs() > 0.0 && total.is_finite()) {
        return Err("encloses no volume".into());
    }
    if against > 0 {
        return Err(format!(
            "has {against} of its {} closed parts wound the other way (inside out, or a cavity): a fill takes solids whose triangles all face out (or all in)",
            parts.len()
        ));
    }
    Ok(total)
}

/// The spacing the surfaces are sampled at: `finest`, or coarser so that neither one-way
/// distance takes more than `MAX_SAMPLES` points (a triangle takes its edges at the
/// spacing and its area over the spacing squared; a sphere its area over it).
fn sample_spacing(finest: f64, vertices: &[DVec3], triangles: &[[u32; 3]], members: &[Member]) -> f64 {
    let (mut edges, mut area) = (0.0, 0.0);
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        edges += (b - a).length() + (c - b).length() + (a - c).length();
        area += 0.5 * (b - a).cross(c - a).length();
    }
    let spheres: f64 = members.iter().map(|m| 4.0 * std::f64::consts::PI * m.radius * m.radius).sum();
    let count = |h: f64| (edges / h + 2.0 * area.max(spheres) / (h * h)).max(spheres / (h * h));
    let mut h = finest;
    while count(h) > MAX_SAMPLES {
        h *= 1.25;
    }
    h
}

/// The lattice of inside points: each one's position and its distance to the surface.
struct Lattice {
    /// Lattice points per axis.
    n: [usize; 3],
    /// The first lattice point.
    origin: DVec3,
    /// Lattice spacing.
    h: f64,
    /// The longest side of the mesh's bounding box.
    longest: f64,
    /// Per lattice point: its index among the inside points, or `u32::MAX` outside.
    inside: Vec<u32>,
    /// Inside points.
    points: Vec<DVec3>,
    /// Their distance to the surface.
    depth: Vec<f64>,
}

impl Lattice {
    fn new(mesh: &TriMesh, vertices: &[DVec3]) -> Self {
        let lo = vertices.iter().fold(DVec3::splat(f64::INFINITY), |a, &v| a.min(v));
        let hi = vertices.iter().fold(DVec3::splat(f64::NEG_INFINITY), |a, &v| a.max(v));
        let longest = (hi - lo).max_element();
        let h = longest / GRID as f64;
        let count = |e: f64| ((e / h).ceil() as usize).max(1) | 1;
        let n = [count(hi.x - lo.x), count(hi.y - lo.y), count(hi.z - lo.z)];
        let origin = 0.5 * (lo + hi) - 0.5 * h * DVec3::new(n[0] as f64 - 1.0, n[1] as f64 - 1.0, n[2] as f64 - 1.0);
        let mut l = Lattice { n, origin, h, longest, inside: vec![u32::MAX; n[0] * n[1] * n[2]], points: Vec::new(), depth: Vec::new() };
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let p = l.point(i, j, k);
                    let proj = mesh.project_local_point(p, false);
                    if proj.is_inside {
                        l.inside[(k * n[1] + j) * n[0] + i] = l.points.len() as u32;
                        l.points.push(p);
                        l.depth.push((proj.point - p).length());
                    }
                }
            }
        }
        l
    }

    fn point(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + self.h * DVec3::new(i as f64, j as f64, k as f64)
    }

    /// Calls `f` with the index of each inside point strictly inside the ball (c, r), by a
    /// margin of 1e-9 h² on the squared distance (a point on the sphere, as often on a
    /// lattice, is then out whatever the rounding).
    fn each_in_ball(&self, c: DVec3, r: f64, mut f: impl FnMut(usize)) {
        let within = r * r - 1e-9 * self.h * self.h;
        let range = |a: usize| {
            let lo = ((c[a] - r - self.origin[a]) / self.h).ceil().max(0.0) as usize;
            let hi = (((c[a] + r - self.origin[a]) / self.h).floor().max(-1.0) + 1.0) as usize;
            lo..hi.min(self.n[a])
        };
        for k in range(2) {
            for j in range(1) {
                for i in range(0) {
                    let q = self.inside[(k * self.n[1] + j) * self.n[0] + i];
                    if q != u32::MAX && (self.points[q as usize] - c).length_squared() < within {
                        f(q as usize);
                    }
                }
            }
        }
    }

    /// The lazy greedy fill (module doc): up to `spheres` spheres, none under `smallest`
    /// of the largest inscribed one.
    fn greedy(&self, spheres: usize, smallest: f64) -> Vec<Member> {
        let smallest = (SMALLEST * self.longest).max(smallest * self.depth.iter().fold(0.0, |a: f64, &d| a.max(d)));
        let mut covered = vec![false; self.points.len()];
        // (points it would cover — exact when its round is the current one, else an upper
        // bound —, lower index first, the round it was counted in).
        let mut queue: BinaryHeap<(u64, Reverse<u32>, u32)> = BinaryHeap::new();
        for (q, &d) in self.depth.iter().enumerate() {
            if d >= smallest {
                // Each lattice point in the ball owns a cube of side h inside the ball of
                // radius d + h√3/2: a bound on their number.
                let bound = 4.0 / 3.0 * std::f64::consts::PI * (d / self.h + 0.75f64.sqrt()).powi(3);
                queue.push((bound.ceil() as u64, Reverse(q as u32), u32::MAX));
            }
        }
        let mut members = Vec::new();
        let mut round = 0u32;
        while members.len() < spheres {
            let Some((gain, Reverse(q), counted)) = queue.pop() else { break };
            let (c, r) = (self.points[q as usize], self.depth[q as usize]);
            if counted != round {
                let mut fresh = 0u64;
                self.each_in_ball(c, r, |p| fresh += u64::from(!covered[p]));
                queue.push((fresh, Reverse(q), round));
                continue;
            }
            if gain == 0 {
                break;
            }
            self.each_in_ball(c, r, |p| covered[p] = true);
            members.push(Member { centre: c, radius: r });
            round += 1;
        }
        members
    }
}

/// The largest distance from the mesh's surface to the union of `members`: each triangle
/// sampled along its edges at `spacing` (corners included) and inside on a barycentric
/// lattice of about its area over `spacing`² points.
fn mesh_to_union(vertices: &[DVec3], triangles: &[[u32; 3]], members: &[Member], spacing: f64) -> f64 {
    let outside = |p: DVec3| members.iter().map(|m| (p - m.centre).length() - m.radius).fold(f64::INFINITY, f64::min).max(0.0);
    let mut worst: f64 = 0.0;
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        for (p, q) in [(a, b), (b, c), (c, a)] {
            let n = ((p - q).length() / spacing).ceil().max(1.0) as usize;
            for k in 0..n {
                worst = worst.max(outside(p + (q - p) * (k as f64 / n as f64)));
            }
        }
        let n = ((b - a).cross(c - a).length() / (spacing * spacing)).sqrt().ceil() as usize;
        for i in 1..n {
            for j in 1..n - i {
                worst = worst.max(outside(a + (b - a) * (i as f64 / n as f64) + (c - a) * (j as f64 / n as f64)));
            }
        }
    }
    worst
}

/// The largest distance from the union's surface (Fibonacci points on each member, about
/// its area over `spacing`², those inside another member left out) to the mesh's surface.
fn union_to_mesh(mesh: &TriMesh, members: &[Member], spacing: f64) -> f64 {
    let golden = std::f64::consts::PI * (3.0 - 5.0f64.sqrt());
    let mut worst: f64 = 0.0;
    for (k, m) in members.iter().enumerate() {
        let samples = ((4.0 * std::f64::consts::PI * m.radius * m.radius / (spacing * spacing)).ceil() as usize).max(64);
        for s in 0..samples {
            let z = 1.0 - (2 * s + 1) as f64 / samples as f64;
            let (ring, phi) = ((1.0 - z * z).sqrt(), s as f64 * golden);
            let q = m.centre + m.radius * DVec3::new(ring * phi.cos(), ring * phi.sin(), z);
            if members.iter().enumerate().any(|(j, o)| j != k && (q - o.centre).length() < o.radius) {
                continue;
            }
            worst = worst.max((mesh.project_local_point(q, false).point - q).length());
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A box of half-extents `e` about the origin, 12 triangles wound outwards.
    fn cuboid(e: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let v: Vec<DVec3> = (0..8)
            .map(|i| {
                DVec3::new(if i & 1 == 0 { -e.x } else { e.x }, if i & 2 == 0 { -e.y } else { e.y }, if i & 4 == 0 { -e.z } else { e.z })
            })
            .collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let t = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        (v, t)
    }

    /// A 2 × 1 × 1 box with two spheres: the best pair is the two unit-diameter balls at
    /// x = ±0.5 (each takes the most volume; they touch). Then the union holds π/3 against the box's
    /// volume 2, the corners lie √0.75 − 0.5 from the union, and the waist between the
    /// balls is up to 0.5 from the box. Coverage is counted on the lattice, so a second ball
    /// up to one spacing h closer covers as many points: its centre, the corner distance
    /// (within h) and the volume (their lens: under 1e-3 of the box at a distance 1 − h)
    /// are only as fine as the lattice.
    #[test]
    fn two_balls_fill_a_double_cube() {
        let (v, t) = cuboid(DVec3::new(1.0, 0.5, 0.5));
        let f = fill(&v, &t, 2, 0.0).unwrap();
        let h = 2.0 / GRID as f64;
        assert_eq!(f.members.len(), 2);
        let mut x: Vec<f64> = f.members.iter().map(|m| m.centre.x).collect();
        x.sort_by(f64::total_cmp);
        for m in &f.members {
            assert!((m.radius - 0.5).abs() < 1e-12 && m.centre.y.abs() < 1e-12 && m.centre.z.abs() < 1e-12, "{m:?}");
        }
        assert!((x[0] + 0.5).abs() <= h + 1e-12 && (x[1] - 0.5).abs() <= h + 1e-12, "{x:?}");
        let q = f.quality;
        println!("double cube: {} (centres at x = {x:?})", q.describe(2));
        assert!((q.mesh_volume - 2.0).abs() < 1e-12);
        assert!((q.volume_error() - (std::f64::consts::PI / 6.0 - 1.0)).abs() < 1e-3, "{}", q.volume_error());
        assert!((q.mesh_to_union - (0.75f64.sqrt() - 0.5)).abs() < h, "{}", q.mesh_to_union);
        // The waist, where the balls' spheres cross on a circle of radius ρ = √(0.25 − (d/2)²)
        // (d their distance): its points on the diagonals lie 0.5 − ρ/√2 from the box, the
        // farthest of the union's surface; sampled about h/2 apart, within h of it.
        let rho = (0.25 - (0.5 * (x[1] - x[0])).powi(2)).max(0.0).sqrt();
        let waist = 0.5 - rho / 2.0f64.sqrt();
        assert!(q.union_to_mesh <= waist + 1e-9 && q.union_to_mesh > waist - h, "{} vs {waist}", q.union_to_mesh);
    }

    /// One sphere in a regular icosahedron (circumradius 1) is its insphere: radius
    /// r = (√3/12)(3 + √5)a with edge a = 4/√(10 + 2√5), the union (4/3)πr³ against the
    /// icosahedron's (5/12)(3 + √5)a³, the vertices 1 − r from it. The winding does not matter.
    #[test]
    fn one_ball_is_the_insphere_of_an_icosahedron() {
        let g = (1.0 + 5.0f64.sqrt()) / 2.0;
        let mut v = Vec::new();
        for (a, b) in [(1.0, g), (-1.0, g), (1.0, -g), (-1.0, -g)] {
            v.extend([DVec3::new(0.0, a, b), DVec3::new(a, b, 0.0), DVec3::new(b, 0.0, a)]);
        }
        let v: Vec<DVec3> = v.into_iter().map(|p| p.normalize()).collect();
        let edge = v.iter().flat_map(|a| v.iter().map(move |b| (*a - *b).length())).filter(|&d| d > 1e-9).fold(f64::INFINITY, f64::min);
        let mut t = Vec::new();
        for i in 0..12u32 {
            for j in i + 1..12 {
                for k in j + 1..12 {
                    let [a, b, c] = [i, j, k].map(|x| v[x as usize]);
                    let close = |p: DVec3, q: DVec3| ((p - q).length() - edge).abs() < 1e-9;
                    if close(a, b) && close(b, c) && close(a, c) {
                        // Wound inwards on purpose: the fill turns it.
                        t.push(if (b - a).cross(c - a).dot(a) > 0.0 { [i, k, j] } else { [i, j, k] });
                    }
                }
            }
        }
        assert_eq!(t.len(), 20);
        let f = fill(&v, &t, 1, 0.0).unwrap();
        let a = 4.0 / (10.0 + 2.0 * 5.0f64.sqrt()).sqrt();
        let r = 3.0f64.sqrt() / 12.0 * (3.0 + 5.0f64.sqrt()) * a;
        let (m, q) = (f.members[0], f.quality);
        assert!(m.centre.length() < 1e-12 && (m.radius - r).abs() < 1e-12, "{m:?} vs {r}");
        let volume = 5.0 / 12.0 * (3.0 + 5.0f64.sqrt()) * a.powi(3);
        assert!((q.mesh_volume / volume - 1.0).abs() < 1e-12);
        let want = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) / volume - 1.0;
        println!("icosahedron: {} (insphere: {want:+.4})", q.describe(1));
        assert!((q.volume_error() - want).abs() < 1e-4 && (q.mesh_to_union - (1.0 - r)).abs() < 1e-9, "{q:?}");
    }

    #[test]
    fn open_or_misfolded_meshes_are_refused() {
        let (v, mut t) = cuboid(DVec3::ONE);
        t.pop();
        assert!(fill(&v, &t, 4, 0.0).unwrap_err().contains("not closed: 3 edges"));
        let (v, mut t) = cuboid(DVec3::ONE);
        t[0].swap(1, 2);
        assert!(fill(&v, &t, 4, 0.0).unwrap_err().contains("wound against"));
        // Two cubes apart, the second inside out: refused (its outside would read as inside);
        // both wound outwards, or both inwards, they fill.
        let (v, t) = cuboid(DVec3::ONE);
        let mut two = v.clone();
        two.extend(v.iter().map(|p| *p + DVec3::new(5.0, 0.0, 0.0)));
        let shifted = |flip: bool| t.iter().map(move |x| if flip { [x[0] + 8, x[2] + 8, x[1] + 8] } else { x.map(|i| i + 8) });
        let against: Vec<[u32; 3]> = t.iter().copied().chain(shifted(true)).collect();
        assert!(fill(&two, &against, 4, 0.0).unwrap_err().contains("1 of its 2 closed parts wound the other way"));
        let alike: Vec<[u32; 3]> = t.iter().copied().chain(shifted(false)).collect();
        let inward: Vec<[u32; 3]> = alike.iter().map(|x| [x[0], x[2], x[1]]).collect();
        for tris in [alike, inward] {
            assert!((fill(&two, &tris, 2, 0.0).unwrap().quality.mesh_volume - 16.0).abs() < 1e-12);
        }
        assert!(fill(&v, &vec![[0, 1, 2]; MAX_FILL_TRIANGLES + 1], 4, 0.0).unwrap_err().contains("decimate it"));
    }
}
