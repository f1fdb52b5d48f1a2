//! The shipped templates (`assets/templates.ron`, compiled in): what a scenario's `shape:`
//! or `sypka bench --shape` may name without defining it.

use super::Member;
use crate::math::DVec3;
use std::collections::BTreeMap;

/// One template as the asset writes it: ((x, y, z) centre, radius) per sphere.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Written {
    spheres: Vec<((f64, f64, f64), f64)>,
}

/// The shipped templates' member spheres, by name.
pub fn shipped() -> BTreeMap<String, Vec<Member>> {
    let written: BTreeMap<String, Written> =
        ron::from_str(include_str!("../../assets/templates.ron")).expect("assets/templates.ron parses");
    written
        .into_iter()
        .map(|(name, t)| (name, t.spheres.into_iter().map(|((x, y, z), radius)| Member { centre: DVec3::new(x, y, z), radius }).collect()))
        .collect()
}

#[cfg(test)]
mod tests {
    /// Every shipped template makes a template (its union has a volume and a principal frame).
    #[test]
    fn every_shipped_template_is_one() {
        let all = super::shipped();
        assert!(["grain2", "grain4", "lump8", "rock8"].iter().all(|n| all.contains_key(*n)));
        for (name, members) in all {
            let t = super::super::Template::new(&members).unwrap_or_else(|| panic!("{name}"));
            assert!(t.volume > 0.0 && t.inertia.min_element() > 0.0, "{name}");
        }
    }
}
