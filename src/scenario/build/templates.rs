//! Clump templates: their checks, and their mass properties (the union of the member
//! spheres, `clump::Template`), in name order.

use super::problems::Problems;
use crate::clump::{Member, Template};
use crate::math::vec3;
use crate::scenario::spec::Scenario;
use std::collections::BTreeMap;

/// The templates of a scenario, in name order, and their indices by name.
pub(super) struct Templates<'a> {
    /// Templates by index.
    pub(super) list: Vec<Template>,
    /// Index by name.
    pub(super) index: BTreeMap<&'a str, usize>,
}

impl Templates<'_> {
    /// The index of template `name`, or a problem at `path` listing the defined ones.
    pub(super) fn lookup(&self, pr: &mut Problems, path: String, name: &str) -> Option<usize> {
        let i = self.index.get(name).copied();
        if i.is_none() {
            let known: Vec<&str> = self.index.keys().copied().collect();
            let known = if known.is_empty() { "none; add a `templates:` section".to_string() } else { known.join(", ") };
            pr.add(path, format!("unknown shape '{name}' (templates defined: {known})"));
        }
        i
    }
}

/// Checks the templates of `s` and makes them.
pub(super) fn templates<'a>(pr: &mut Problems, s: &'a Scenario) -> Templates<'a> {
    let (mut list, mut index) = (Vec::new(), BTreeMap::new());
    for (name, t) in &s.templates {
        let path = |f: &str| format!("templates.{name}.{f}");
        if t.spheres.is_empty() {
            pr.add(path("spheres"), "a template needs at least one sphere: [((x, y, z), radius), …]");
        }
        for (k, (c, r)) in t.spheres.iter().enumerate() {
            pr.finite(path(&format!("spheres[{k}]")), *c);
            pr.positive(path(&format!("spheres[{k}]")), *r);
        }
        if t.spheres.len() > u16::MAX as usize {
            pr.add(path("spheres"), format!("{} spheres: at most {} per template", t.spheres.len(), u16::MAX));
            continue;
        }
        let members: Vec<Member> = t.spheres.iter().map(|&(c, r)| Member { centre: vec3(c), radius: r }).collect();
        if let Some(template) = Template::new(&members) {
            index.insert(name.as_str(), list.len());
            list.push(template);
        }
    }
    if list.len() > u16::MAX as usize {
        pr.add("templates", format!("{} templates: at most {}", list.len(), u16::MAX));
    }
    Templates { list, index }
}
