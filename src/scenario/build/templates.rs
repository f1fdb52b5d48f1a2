//! Clump templates: their checks, and their mass properties (the union of the member
//! spheres, `clump::Template`), in name order.

use super::problems::Problems;
use crate::clump::{Member, Template};
use crate::math::vec3;
use crate::scenario::spec::{Scenario, TemplateSpec};
use std::collections::BTreeMap;

/// The most spheres a template may have (its mass properties take about 0.3 s at this).
const MAX_SPHERES: usize = 1000;

/// The templates of a scenario, in name order, and their indices by name.
pub(super) struct Templates {
    /// Templates by index.
    pub(super) list: Vec<Template>,
    /// Index by name.
    pub(super) index: BTreeMap<String, usize>,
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
    let spec = |m: Vec<Member>| TemplateSpec { spheres: m.iter().map(|m| ((m.centre.x, m.centre.y, m.centre.z), m.radius)).collect() };
    crate::clump::shipped().into_iter().map(|(name, m)| (name, spec(m))).collect()
}

/// Checks the templates of `s` and makes them: its own, and the shipped ones its
/// particles and factories name that it does not define.
pub(super) fn templates(pr: &mut Problems, s: &Scenario) -> Templates {
    let (mut list, mut index) = (Vec::new(), BTreeMap::new());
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
    for (name, t) in &all {
        let path = |f: &str| format!("templates.{name}.{f}");
        if t.spheres.is_empty() {
            pr.add(path("spheres"), "a template needs at least one sphere: [((x, y, z), radius), …]");
        }
        for (k, (c, r)) in t.spheres.iter().enumerate() {
            pr.finite(path(&format!("spheres[{k}]")), *c);
            pr.positive(path(&format!("spheres[{k}]")), *r);
        }
        if t.spheres.len() > MAX_SPHERES {
            pr.add(path("spheres"), format!("{} spheres: at most {MAX_SPHERES} per template", t.spheres.len()));
            continue;
        }
        let members: Vec<Member> = t.spheres.iter().map(|&(c, r)| Member { centre: vec3(c), radius: r }).collect();
        let valid = members.iter().all(|m| m.centre.is_finite() && m.radius.is_finite() && m.radius > 0.0);
        if valid && !members.is_empty() && !Template::resolved(&members) {
            pr.add(
                path("spheres"),
                "a sphere is too small next to the whole template for its mass properties to be within 0.5 % (each radius at least 1/64 of the template's width): drop it or enlarge it",
            );
            continue;
        }
        if let Some(template) = Template::new(&members) {
            index.insert(name.clone(), list.len());
            list.push(template);
        }
    }
    if list.len() > u16::MAX as usize {
        pr.add("templates", format!("{} templates: at most {}", list.len(), u16::MAX));
    }
    Templates { list, index }
}
