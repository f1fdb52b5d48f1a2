//! Time-step choice and its guards (`PHYSICS.md` §5). The velocity-Verlet step itself is
//! [`crate::world::World::step`].

use crate::contact::{hertz_contact_time, PairTable};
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
    let rayleigh = smallest
        .iter()
        .enumerate()
        .filter_map(|(m, r)| r.map(|r| materials[m].rayleigh_time_step(r)))
        .fold(f64::INFINITY, f64::min);
    let dt = match rule {
        TimeStepRule::Auto { fraction } => fraction * rayleigh,
        TimeStepRule::Fixed(dt) => dt,
    };
    let mut contacts = Vec::new();
    if speed > 0.0 && dt.is_finite() {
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
                contacts.push(PairTiming {
                    materials: (name(a), format!("{}{surface}", name(b.material))),
                    contact_time: tc,
                    steps_per_contact: tc / dt,
                });
            }
        }
    }
    let steps = if dt > 0.0 && dt.is_finite() { (duration / dt - 1e-9).ceil().max(0.0) as u64 } else { 0 };
    TimeStepReport { rayleigh, dt, steps, expected_speed: speed, contacts }
}

impl TimeStepReport {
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
