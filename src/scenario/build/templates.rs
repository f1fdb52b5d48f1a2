//! Clump templates: their checks, the fill of a `FromMesh` template's mesh
//! (`clump::fill`), and their mass properties (the union of the member spheres,
//! `clump::Template`), in name order.

use super::problems::Problems;
use crate::clump::{Member, Template, MAX_SPHERES};
use crate::math::vec3;
use crate::scenario::spec::{Scenario, TemplateSpec, TemplateSpheres};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The templates of a scenario, in name order, and their indices by name.
pub(super) struct Templates {
    /// Templates by index.
    pub(super) list: Vec<Template>,
    /// Index by name.
    pub(super) index: BTreeMap<String, usize>,
    /// The meshes `FromMesh` templates filled.
    pub(super) inputs: Vec<PathBuf>,
    /// How each filled template matches its mesh, a line each for `check`.
    pub(super) notes: Vec<String>,
    /// Fills that came back with fewer spheres than asked.
    pub(super) warnings: Vec<String>,
}

impl Templates {
    /// The index of template `name`, or a problem at `path` listing the defined ones.
    pub(super) fn lookup(&self, pr: &mut Problems, path: String, name: &str) -> Option<usize> {
        let i = self.index.get(name).copied();
        if i.is_none() {
            let known: Vec<&str> = self.index.keys().map(String::as_str).collect();
            let shipped: Vec<String> = shipped().into_keys().collect();
            pr.add(
                path,
                format!(
                    "unknown shape '{name}' (the scenario's templates: {}; shipped: {})",
                    if known.is_empty() { "none".into() } else { known.join(", ") },
                    shipped.join(", ")
                ),
            );
        }
        i
    }
}

/// The shipped templates as a scenario would write them.
fn shipped() -> BTreeMap<String, TemplateSpec> {
    let spec = |m: Vec<Member>| TemplateSpec {
        file: None,
        smallest: None,
        spheres: TemplateSpheres::Given(m.iter().map(|m| ((m.centre.x, m.centre.y, m.centre.z), m.radius)).collect()),
    };
    crate::clump::shipped().into_iter().map(|(name, m)| (name, spec(m))).collect()
}

/// Checks the templates of `s` (read from `file`: meshes are found beside it) and makes
/// them: its own, and the shipped ones its particles and factories name that it does not
/// define.
pub(super) fn templates(pr: &mut Problems, s: &Scenario, file: &Path) -> Templates {
    let mut t = Templates { list: Vec::new(), index: BTreeMap::new(), inputs: Vec::new(), notes: Vec::new(), warnings: Vec::new() };
    let named = s.particles.iter().filter_map(|p| p.shape.as_deref());
    let named =
        named.chain(s.factories.iter().flat_map(|f| f.shape.iter().map(String::as_str).chain(f.shapes.iter().map(|x| x.0.as_str()))));
    let shipped = shipped();
    let mut all = s.templates.clone();
    for name in named {
        if let (false, Some(t)) = (all.contains_key(name), shipped.get(name)) {
            all.insert(name.to_string(), t.clone());
        }
    }
    for (name, spec) in &all {
        let Some(members) = members(pr, name, spec, file, &mut t) else { continue };
        let valid = members.iter().all(|m| m.centre.is_finite() && m.radius.is_finite() && m.radius > 0.0);
        if valid && !members.is_empty() && !Template::resolved(&members) {
            pr.add(
                format!("templates.{name}.spheres"),
                "a sphere is too small next to the whole template for its mass properties to be within 0.5 % (each radius at least 1/64 of the template's width): drop it or enlarge it",
            );
            continue;
        }
        if let Some(template) = Template::new(&members) {
            t.index.insert(name.clone(), t.list.len());
            t.list.push(template);
        }
    }
    if t.list.len() > u16::MAX as usize {
        pr.add("templates", format!("{} templates: at most {}", t.list.len(), u16::MAX));
    }
    t
}

/// The member spheres of template `name`: as given, or filled into its mesh (whose path
/// and quality go into `t`); `None` after a problem.
fn members(pr: &mut Problems, name: &str, spec: &TemplateSpec, file: &Path, t: &mut Templates) -> Option<Vec<Member>> {
    let path = |f: &str| format!("templates.{name}.{f}");
    match (spec.smallest, &spec.file) {
        (Some(x), Some(_)) if !(0.0..=1.0).contains(&x) => {
            pr.add(path("smallest"), format!("{x}: give the smallest sphere as a fraction of the largest one's radius, 0 to 1"));
            return None;
        }
        (Some(_), None) => {
            pr.add(path("smallest"), "`smallest` sets how a mesh is filled: it goes with `file:`");
            return None;
        }
        _ => {}
    }
    match (&spec.file, &spec.spheres) {
        (None, TemplateSpheres::Given(list)) => {
            if list.is_empty() {
                pr.add(path("spheres"), "a template needs at least one sphere: [((x, y, z), radius), …]");
            }
            for (k, (c, r)) in list.iter().enumerate() {
                pr.finite(path(&format!("spheres[{k}]")), *c);
                pr.positive(path(&format!("spheres[{k}]")), *r);
            }
            if list.len() > MAX_SPHERES {
                pr.add(path("spheres"), format!("{} spheres: at most {MAX_SPHERES} per template", list.len()));
                return None;
            }
            Some(list.iter().map(|&(c, r)| Member { centre: vec3(c), radius: r }).collect())
        }
        (Some(f), TemplateSpheres::Count(n)) => {
            if !(1..=MAX_SPHERES as u64).contains(n) {
                pr.add(path("spheres"), format!("{n} spheres: give 1 to {MAX_SPHERES} to fill the mesh with"));
                return None;
            }
            let full = file.parent().unwrap_or(Path::new(".")).join(f);
            t.inputs.push(full.clone());
            if !full.is_file() {
                pr.add(path("file"), format!("mesh file not found: {}", full.display()));
                return None;
            }
            let filled = crate::clump::fill_file(&full, *n as usize, spec.smallest.unwrap_or(crate::clump::SMALLEST_DEFAULT));
            match filled {
                Ok(fill) => {
                    t.notes.push(format!("template {name} from {}: {}", full.display(), fill.quality.describe(fill.members.len())));
                    if fill.members.len() < *n as usize {
                        t.warnings.push(format!(
                            "{}: {} spheres fill {} where {n} were asked: no place left for a sphere of at least `smallest` of the largest (lower it for more)",
                            path("spheres"),
                            fill.members.len(),
                            full.display()
                        ));
                    }
                    Some(fill.members)
                }
                Err(e) => {
                    pr.add(path("file"), e);
                    None
                }
            }
        }
        (None, TemplateSpheres::Count(_)) => {
            pr.add(
                path("spheres"),
                "a number of spheres fills a mesh: name it, FromMesh(file: \"rock.stl\", spheres: 8), or list the spheres",
            );
            None
        }
        (Some(_), TemplateSpheres::Given(_)) => {
            pr.add(path("spheres"), "with `file:` give how many spheres to fill the mesh with (spheres: 8), not a list");
            None
        }
    }
}
