//! Materials (in name order, looked up by name) and the interactions between them: the
//! pair table with each pair's contact law.

use super::problems::Problems;
use crate::contact::{ContactLaw, PairProperties, PairTable, RollingModel};
use crate::materials::Material;
use crate::scenario::spec::Scenario;
use std::collections::BTreeMap;

/// The scenario's materials, in name order, and the index of each name.
pub(super) struct Materials<'a> {
    /// The materials, in name order.
    pub(super) list: Vec<Material>,
    /// Index in `list` of each material's name.
    pub(super) index: BTreeMap<&'a str, usize>,
}

impl Materials<'_> {
    /// The index of material `name`; an unknown name is reported at `path`, with the names
    /// that are defined.
    pub(super) fn lookup(&self, pr: &mut Problems, path: String, name: &str) -> Option<usize> {
        let i = self.index.get(name).copied();
        if i.is_none() {
            let known: Vec<&str> = self.index.keys().copied().collect();
            pr.add(path, format!("unknown material '{name}' (defined: {})", known.join(", ")));
        }
        i
    }
}

/// Checks the materials of `s` and makes them, in name order.
pub(super) fn materials<'a>(pr: &mut Problems, s: &'a Scenario) -> Materials<'a> {
    let names: Vec<&String> = s.materials.keys().collect();
    let index: BTreeMap<&str, usize> = names.iter().enumerate().map(|(i, n)| (n.as_str(), i)).collect();
    let mut materials = Vec::new();
    for (name, m) in &s.materials {
        let p = |f: &str| format!("materials.{name}.{f}");
        pr.positive(p("density"), m.density);
        pr.positive(p("youngs_modulus"), m.youngs_modulus);
        if let Some(w) = m.wear {
            pr.positive(p("wear.coefficient"), w.coefficient);
            pr.positive(p("wear.hardness"), w.hardness);
        }
        if !(m.poisson_ratio.is_finite() && m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
            pr.add(p("poisson_ratio"), format!("must be in (-1, 0.5), got {}", m.poisson_ratio));
        }
        materials.push(Material {
            name: name.clone(),
            density: m.density,
            youngs_modulus: m.youngs_modulus,
            poisson_ratio: m.poisson_ratio,
            rigid: m.rigid,
        });
    }
    Materials { list: materials, index }
}

/// The interactions given: the pair table and which pairs have one.
pub(super) struct Interactions {
    /// Each pair's properties and contact law (set only while no problem has been found).
    pub(super) pairs: PairTable,
    /// Whether pair (a, b) is given, at a × (material count) + b, both ways round.
    pub(super) given: Vec<bool>,
}

/// Checks the interactions of `s` and makes the pair table.
pub(super) fn interactions(pr: &mut Problems, s: &Scenario, materials: &Materials) -> Interactions {
    let mut pairs = PairTable::new(materials.list.len());
    let mut given = vec![false; materials.list.len() * materials.list.len()];
    for (k, it) in s.interactions.iter().enumerate() {
        let path = |f: &str| format!("interactions[{k}].{f}");
        let a = materials.lookup(pr, path("materials"), &it.materials.0);
        let b = materials.lookup(pr, path("materials"), &it.materials.1);
        if !(it.restitution.is_finite() && (0.0..=1.0).contains(&it.restitution)) {
            pr.add(path("restitution"), format!("must be in [0, 1], got {}", it.restitution));
        }
        if !(it.friction.is_finite() && it.friction >= 0.0) {
            pr.add(path("friction"), format!("must be ≥ 0, got {}", it.friction));
        }
        if !(it.rolling_friction.is_finite() && it.rolling_friction >= 0.0) {
            pr.add(path("rolling_friction"), format!("must be ≥ 0, got {}", it.rolling_friction));
        }
        let (Some(a), Some(b)) = (a, b) else { continue };
        if given[a * materials.list.len() + b] {
            pr.add(path("materials"), format!("the pair ({}, {}) is given twice", it.materials.0, it.materials.1));
        }
        given[a * materials.list.len() + b] = true;
        given[b * materials.list.len() + a] = true;
        if materials.list[a].rigid && materials.list[b].rigid {
            pr.add(path("materials"), "two rigid materials cannot be in contact (E* would be infinite)");
            continue;
        }
        let d = ContactLaw::default();
        let m = it.model;
        let law = ContactLaw {
            normal: m.normal.unwrap_or(d.normal),
            damping: m.damping.unwrap_or(d.damping),
            tangential: m.tangential.unwrap_or(d.tangential),
            twisting: m.twisting.unwrap_or(d.twisting),
            rolling: m.rolling.unwrap_or(if it.rolling_friction > 0.0 { RollingModel::Epsd } else { RollingModel::None }),
            patch_shift: m.patch_shift.unwrap_or(d.patch_shift),
        };
        if pr.list.is_empty() {
            pairs.set(
                a,
                b,
                PairProperties::new(&materials.list[a], &materials.list[b], it.restitution, it.friction, it.rolling_friction, law),
            );
        }
    }
    Interactions { pairs, given }
}
