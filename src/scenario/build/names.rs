//! Names that key topics and logs (of surfaces, sensors and sinks) are unique.

use super::problems::Problems;
use crate::scenario::spec::Scenario;

/// Refuses a surface, sensor or sink named like one before it of its kind.
pub(super) fn unique(pr: &mut Problems, s: &Scenario) {
    // Names that key topics and logs are unique (two sensors of one name interleaved their
    // series in one topic).
    for (what, names) in [
        ("surfaces", s.surfaces.iter().map(|x| x.name.as_str()).collect::<Vec<_>>()),
        ("sensors", s.sensors.iter().map(|x| x.name.as_str()).collect()),
        ("sinks", s.sinks.iter().map(|x| x.name.as_str()).collect()),
    ] {
        for (k, n) in names.iter().enumerate() {
            if let Some(j) = names[..k].iter().position(|m| m == n) {
                pr.add(format!("{what}[{k}].name"), format!("'{n}' is also {what}[{j}]'s name; give each a name of its own"));
            }
        }
    }
}
