//! The scenario's top-level settings: version, gravity, duration, the time-step rule, the
//! output rates and the overlap and speed limits.

use super::problems::Problems;
use crate::scenario::spec::{Scenario, TimeStepSpec};

/// Checks the top-level fields of `s` (those outside materials, surfaces, particles,
/// factories, sinks and sensors).
pub(super) fn check(pr: &mut Problems, s: &Scenario) {
    if s.version != 1 {
        pr.add("version", format!("unsupported version {} (this Sypka reads version 1)", s.version));
    }
    pr.finite("gravity", s.gravity);
    pr.positive("duration", s.duration);
    match s.time_step {
        TimeStepSpec::Auto { fraction } => {
            if !(fraction.is_finite() && fraction > 0.0 && fraction <= 1.0) {
                pr.add("time_step.fraction", format!("must be in (0, 1], got {fraction}"));
            }
        }
        TimeStepSpec::Fixed(dt) => pr.positive("time_step", dt),
    }
    pr.positive("output.frame_rate", s.output.frame_rate);
    pr.positive("output.stats_rate", s.output.stats_rate);
    for (name, rate) in [("output.frame_rate", s.output.frame_rate), ("output.stats_rate", s.output.stats_rate)] {
        if rate * s.duration > 1e9 {
            pr.add(name, format!("{rate} per second over {} s is more than 10⁹ samples", s.duration));
        }
    }
    if let Some(c) = s.output.checkpoint_every {
        if c > 0.0 && s.duration / c > 1e9 {
            pr.add("output.checkpoint_every", format!("{c} s over {} s is more than 10⁹ checkpoints", s.duration));
        }
        pr.positive("output.checkpoint_every", c);
    }
    if s.surfaces.len() > 60_000 {
        pr.add("surfaces", format!("{} surfaces; at most 60,000 (merge them into meshes)", s.surfaces.len()));
    }
    pr.positive("max_overlap_ratio", s.max_overlap_ratio);
    if let Some(v) = s.expected_speed {
        pr.positive("expected_speed", v);
    }
}
