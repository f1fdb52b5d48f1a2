//! The time step: the speed it is chosen for, the choice (refused when unstable), and the
//! limits on the number of steps.

use super::factories::Factories;
use super::problems::Problems;
use super::surfaces::{Surface, Surfaces};
use crate::contact::PairTable;
use crate::error::Error;
use crate::integrate::{choose_time_step, Partner, TimeStepReport, TimeStepRule};
use crate::materials::Material;
use crate::math::{vec3, DVec3};
use crate::scenario::spec::{Scenario, TimeStepSpec};

/// The most steps a run may take (10¹²: years at any speed).
const MAX_STEPS: u64 = 1_000_000_000_000;

/// Expected speed: the scenario's, or the fastest initial speed (placed particles,
/// factories, moving surfaces) plus √(2 g H) over the height everything spans.
pub(super) fn expected_speed(s: &Scenario, factories: &Factories, surfaces: &Surfaces) -> f64 {
    let g = vec3(s.gravity);
    s.expected_speed.unwrap_or_else(|| {
        let up = if g.length() > 0.0 { -g / g.length() } else { DVec3::Z };
        let mut hi = f64::NEG_INFINITY;
        let mut lo = f64::INFINITY;
        let mut vmax: f64 = 0.0;
        for p in &s.particles {
            let h = vec3(p.position).dot(up);
            hi = hi.max(h);
            lo = lo.min(h);
            vmax = vmax.max(vec3(p.velocity).length());
        }
        vmax = vmax.max(factories.speed).max(surfaces.speed);
        for f in &factories.list {
            let (a, b) = f.region.aabb();
            for c in [a, b] {
                hi = hi.max(c.dot(up));
                lo = lo.min(c.dot(up));
            }
        }
        for Surface { shape, pose, .. } in &surfaces.list {
            match shape.local_aabb() {
                None => lo = lo.min(pose.translation.dot(up)),
                Some((a, b)) => {
                    for c in [a, b] {
                        lo = lo.min(pose.transform_point(c).dot(up));
                    }
                }
            }
        }
        let h = if hi > lo { hi - lo } else { 0.0 };
        vmax + (2.0 * g.length() * h).sqrt()
    })
}

/// The time step chosen and the step it is run with.
pub(super) struct TimeStep {
    /// The derived time-step numbers.
    pub(super) report: TimeStepReport,
    /// The step run with: the chosen one, or the duration where none was found.
    pub(super) dt: f64,
}

/// Chooses the time step by the scenario's rule for the materials and pairs, the smallest
/// radius of each material, the pairs that can meet and the expected `speed`; a step that
/// would be unstable is refused on its own (in a list of its own, for the file of `pr`).
pub(super) fn choose(
    pr: &Problems,
    s: &Scenario,
    materials: &[Material],
    pairs: &PairTable,
    smallest: &[Option<f64>],
    partners: &[Partner],
    speed: f64,
) -> Result<TimeStep, Error> {
    let rule = match s.time_step {
        TimeStepSpec::Auto { fraction } => TimeStepRule::Auto { fraction },
        TimeStepSpec::Fixed(dt) => TimeStepRule::Fixed(dt),
    };
    let report = choose_time_step(rule, materials, pairs, smallest, partners, speed, s.duration);
    if let Some(message) = report.instability() {
        let mut pr = Problems { file: pr.file, src: pr.src, list: Vec::new() };
        pr.add("time_step", message);
        return Err(Error::Input(pr.list));
    }
    let dt = if report.dt.is_finite() { report.dt } else { s.duration };
    Ok(TimeStep { report, dt })
}

/// A run that can never end (more than `MAX_STEPS` steps), or that does nothing.
pub(super) fn step_count(pr: &mut Problems, s: &Scenario, step: &TimeStep) {
    let (report, dt) = (&step.report, step.dt);
    if report.steps > MAX_STEPS {
        pr.add(
            "time_step",
            format!(
                "{} steps of {dt:.3e} s for {} s: more than 10¹² can never finish; use a larger time step or a shorter duration",
                report.steps, s.duration
            ),
        );
    } else if report.steps == 0 {
        pr.add("duration", format!("the run takes no step (duration {} s, time step {dt:.3e} s)", s.duration));
    }
}
