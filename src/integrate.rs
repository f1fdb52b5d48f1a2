//! Time-step choice and its guards (`docs/physics.md` §5). The velocity-Verlet step itself is
//! [`crate::world::World::step`].

use crate::contact::{hertz_contact_time, hertz_peak_overlap, DampingModel, PairProperties, PairTable, TangentialModel};
use crate::materials::Material;

/// How the time step is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeStepRule {
    /// Δt = fraction × Δt_Rayleigh of the smallest radius that can occur.
    Auto {
        /// Fraction of the Rayleigh step, −.
        fraction: f64,
    },
    /// A fixed step, s.
    Fixed(f64),
}

/// The derived time-step numbers of a scenario, printed by `sypka check`.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeStepReport {
    /// Rayleigh step of the smallest radius, s (∞ with no particles).
    pub rayleigh: f64,
    /// The chosen step, s.
    pub dt: f64,
    /// Number of steps of the run.
    pub steps: u64,
    /// The speed used for the contact-duration check, m/s.
    pub expected_speed: f64,
    /// Per material pair: names, Hertz contact time (s) and steps per contact.
    pub contacts: Vec<PairTiming>,
    /// The largest step at which every pair's spring and dashpots are stable, s (∞ without
    /// contacts).
    pub largest_stable_step: f64,
}

/// Hertz contact duration of one material pair at the expected speed.
#[derive(Clone, Debug, PartialEq)]
pub struct PairTiming {
    /// Material names (i, j).
    pub materials: (String, String),
    /// Contact duration t_c, s.
    pub contact_time: f64,
    /// t_c / Δt.
    pub steps_per_contact: f64,
    /// Δt over the largest step at which the normal spring and dashpot are stable, −
    /// (≤ 1: stable).
    pub normal_stability: f64,
    /// Δt over the largest step at which the tangential spring and dashpot are stable, −
    /// (≤ 1: stable; 0 without a tangential force).
    pub tangential_stability: f64,
}

/// The largest stable explicit step of a damped spring of stiffness `k` (N/m), mass `m`
/// (kg) and dashpot `c` (N·s/m), s: `(2/ω) (√(1 + ζ²) − ζ)` with ω = √(k/m), ζ = c/(2√(k m))
/// (the velocity-Verlet step of `m ẍ = −k x − c ẋ` with the dashpot on the half-step
/// velocity; ζ = 0 gives the undamped 2/ω).
///
/// # Example
/// ```
/// let dt = sypka::integrate::stable_step(4.0, 1.0, 0.0);
/// assert!((dt - 1.0).abs() < 1e-15);
/// ```
pub fn stable_step(k: f64, m: f64, c: f64) -> f64 {
    let w = (k / m).sqrt();
    let z = c / (2.0 * (k * m).sqrt());
    2.0 / w * ((1.0 + z * z).sqrt() - z)
}

/// The largest stable steps (normal, tangential; s) of a pair's contact at the peak overlap
/// of an impact at `speed` (m/s), effective mass `m_star` (kg) and radius `r_star` (m): the
/// normal spring at its tangent stiffness 2E*a (with LIGGGHTS' explicit dashpot α√(m* k_n);
/// the calibrated one takes at most the approach rate in a step, stable at any step), the
/// tangential spring 8G*a with its dashpot c_t √(m* k_n) on the contact point's tangential
/// mass (2/7) m* (a sphere's rolling included).
fn pair_stable_steps(pair: &PairProperties, m_star: f64, r_star: f64, speed: f64) -> (f64, f64) {
    let a = (r_star * hertz_peak_overlap(m_star, r_star, pair.e_star, speed)).sqrt();
    let k_n = 4.0 / 3.0 * pair.e_star * a;
    let normal_dashpot = if pair.law.damping == DampingModel::Unclamped { pair.alpha * (m_star * k_n).sqrt() } else { 0.0 };
    let normal = stable_step(2.0 * pair.e_star * a, m_star, normal_dashpot);
    let tangential = if pair.law.tangential == TangentialModel::None {
        f64::INFINITY
    } else {
        stable_step(8.0 * pair.g_star * a, 2.0 / 7.0 * m_star, pair.tangential_damping * (m_star * k_n).sqrt())
    };
    (normal, tangential)
}

/// Fewest steps a contact at the expected speed may span before a warning.
pub const MIN_STEPS_PER_CONTACT: f64 = 10.0;

/// A body that can meet a particle: its material, and its smallest radius (m) when it is
/// a particle (`None`: a flat working surface).
#[derive(Clone, Copy, Debug)]
pub struct Partner {
    /// Material index.
    pub material: usize,
    /// Smallest radius, m, for particles.
    pub radius: Option<f64>,
}

/// Chooses Δt and reports contact durations.
///
/// `smallest` holds the smallest radius (m) per particle material (`None` if no particle
/// of it can occur); `partners` the bodies particles can meet; `speed` the expected
/// highest impact speed (m/s).
pub fn choose_time_step(
    rule: TimeStepRule,
    materials: &[Material],
    pairs: &PairTable,
    smallest: &[Option<f64>],
    partners: &[Partner],
    speed: f64,
    duration: f64,
) -> TimeStepReport {
    let rayleigh =
        smallest.iter().enumerate().filter_map(|(m, r)| r.map(|r| materials[m].rayleigh_time_step(r))).fold(f64::INFINITY, f64::min);
    let mut contacts = Vec::new();
    let mut largest_stable_step = f64::INFINITY;
    if speed > 0.0 && rayleigh.is_finite() {
        for (a, ra) in smallest.iter().enumerate() {
            let Some(ra) = *ra else { continue };
            for b in partners {
                if b.radius.is_some() && b.material < a {
                    continue;
                }
                let Some(pair) = pairs.get(a, b.material) else { continue };
                let ma = materials[a].density * 4.0 / 3.0 * std::f64::consts::PI * ra.powi(3);
                let (m_star, r_star) = match b.radius {
                    Some(rb) => {
                        let mb = materials[b.material].density * 4.0 / 3.0 * std::f64::consts::PI * rb.powi(3);
                        (ma * mb / (ma + mb), ra * rb / (ra + rb))
                    }
                    None => (ma, ra),
                };
                let tc = hertz_contact_time(m_star, r_star, pair.e_star, speed);
                let name = |m: usize| materials[m].name.clone();
                let surface = if b.radius.is_none() { " (surface)" } else { "" };
                let (normal, tangential) = pair_stable_steps(pair, m_star, r_star, speed);
                largest_stable_step = largest_stable_step.min(normal).min(tangential);
                contacts.push(PairTiming {
                    materials: (name(a), format!("{}{surface}", name(b.material))),
                    contact_time: tc,
                    steps_per_contact: tc,
                    normal_stability: normal,
                    tangential_stability: tangential,
                });
            }
        }
    }
    let dt = match rule {
        // Never past 0.8 of the largest stable step.
        TimeStepRule::Auto { fraction } => (fraction * rayleigh).min(0.8 * largest_stable_step),
        TimeStepRule::Fixed(dt) => dt,
    };
    for c in &mut contacts {
        c.steps_per_contact /= dt;
        c.normal_stability = dt / c.normal_stability;
        c.tangential_stability = dt / c.tangential_stability;
    }
    let steps = if dt > 0.0 && dt.is_finite() { (duration / dt - 1e-9).ceil().max(0.0) as u64 } else { 0 };
    TimeStepReport { rayleigh, dt, steps, expected_speed: speed, contacts, largest_stable_step }
}

impl TimeStepReport {
    /// The error for a step that makes some pair's spring or dashpot unstable (stability
    /// number above 1), with the largest stable step and the `Auto` fraction that gives 0.8
    /// of it; `None` when every pair is stable.
    pub fn instability(&self) -> Option<String> {
        let worst = self.contacts.iter().map(|c| (c, c.normal_stability.max(c.tangential_stability))).max_by(|a, b| a.1.total_cmp(&b.1))?;
        if worst.1 <= 1.0 {
            return None;
        }
        let (c, _) = worst;
        let which = if c.normal_stability >= c.tangential_stability { "normal" } else { "tangential" };
        let stable = self.largest_stable_step;
        Some(format!(
            "the time step {:.3e} s makes the {}–{} {which} spring and dashpot unstable (stability number {:.2}, must be ≤ 1 at {:.3} m/s): \
             the largest stable step is {:.3e} s; use Fixed({:.2e}) or Auto(fraction: {:.3})",
            self.dt,
            c.materials.0,
            c.materials.1,
            c.normal_stability.max(c.tangential_stability),
            self.expected_speed,
            stable,
            0.8 * stable,
            (0.8 * stable / self.rayleigh).min(1.0),
        ))
    }

    /// Warnings for contacts resolved by fewer than [`MIN_STEPS_PER_CONTACT`] steps.
    pub fn warnings(&self) -> Vec<String> {
        self.contacts
            .iter()
            .filter(|c| c.steps_per_contact < MIN_STEPS_PER_CONTACT)
            .map(|c| {
                format!(
                    "a {}–{} contact at {:.3} m/s lasts {:.3e} s = {:.1} steps (< {}); use a smaller time step (≤ {:.3e} s)",
                    c.materials.0,
                    c.materials.1,
                    self.expected_speed,
                    c.contact_time,
                    c.steps_per_contact,
                    MIN_STEPS_PER_CONTACT,
                    c.contact_time / MIN_STEPS_PER_CONTACT
                )
            })
            .collect()
    }
}
