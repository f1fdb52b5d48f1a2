//! Pair properties: what two materials do when they meet (explicit per pair, never
//! combined silently).

use super::{alpha_for_restitution, unclamped_alpha, ContactLaw, DampingModel};
use crate::materials::Material;

/// The run-constant parameters of one material pair.
///
/// `restitution` e (−), `friction` μ (−), `rolling_friction` μ_r (−); derived: `e_star`
/// E* (Pa), `g_star` G* (Pa), `alpha` the normal damping factor α (−), `tangential_damping`
/// c_t (−) of the tangential and twisting dampers, with γ_t = 2√(5/6) β √(k_t m*) =
/// c_t √(k_n m*) for β = α/√5 (k_t/k_n = 6G*/E*, so c_t = 2α√(G*/E*)),
/// `rolling_damping` η_r (−, 0.3 as in Ai et al. 2011). β is capped where the tangential
/// dashpot would pass critical damping: the contact point's tangential effective mass
/// with the rolling of both spheres is (2/7) m*, so γ_t ≤ 2 √(k_t (2/7) m*), i.e.
/// c_t ≤ 2 √(12 G*/(7 E*)) (α ≤ √(12/7), e ≳ 0.27 for the calibrated α): an over-critical
/// dashpot stops a contact point from ever sticking.
#[derive(Clone, Debug, PartialEq)]
pub struct PairProperties {
    /// Coefficient of restitution, −.
    pub restitution: f64,
    /// Sliding friction coefficient μ, −.
    pub friction: f64,
    /// Rolling friction coefficient μ_r, −.
    pub rolling_friction: f64,
    /// The composed contact law.
    pub law: ContactLaw,
    /// Effective modulus E*, Pa.
    pub e_star: f64,
    /// Effective shear modulus G*, Pa.
    pub g_star: f64,
    /// Normal damping factor α, −.
    pub alpha: f64,
    /// c_t = 2α√(G*/E*): the tangential damping coefficient γ_t = c_t √(k_n m*), −.
    pub tangential_damping: f64,
    /// EPSD viscous rolling damping ratio η_r, −.
    pub rolling_damping: f64,
}

impl PairProperties {
    /// Derives E*, G* and α for materials `a`, `b` (`docs/physics.md` §1–2).
    ///
    /// # Example
    /// ```
    /// use sypka::{materials::Material, contact::{PairProperties, ContactLaw}};
    /// let g = Material::new("glass", 2800.0, 4.8e10, 0.2);
    /// let p = PairProperties::new(&g, &g, 1.0, 0.0, 0.0, ContactLaw::default());
    /// assert!((p.e_star - 2.5e10).abs() < 1.0 && p.alpha == 0.0);
    /// ```
    pub fn new(a: &Material, b: &Material, restitution: f64, friction: f64, rolling_friction: f64, law: ContactLaw) -> Self {
        let e_star = 1.0 / (a.normal_compliance() + b.normal_compliance());
        let g_star = 1.0 / (a.shear_compliance() + b.shear_compliance());
        let alpha = match law.damping {
            DampingModel::Calibrated => alpha_for_restitution(restitution),
            DampingModel::Unclamped => unclamped_alpha(restitution),
            DampingModel::None => 0.0,
        };
        PairProperties {
            restitution,
            friction,
            rolling_friction,
            law,
            e_star,
            g_star,
            alpha,
            tangential_damping: 2.0 * alpha.min(CRITICAL_TANGENTIAL_ALPHA) * (g_star / e_star).sqrt(),
            rolling_damping: 0.3,
        }
    }
}

/// The α at which the tangential dashpot c_t = 2α√(G*/E*) is critical for a sphere's
/// contact point: √(12/7).
pub const CRITICAL_TANGENTIAL_ALPHA: f64 = 1.309_307_341_415_954_3;

/// The symmetric table of pair properties over `n` materials.
#[derive(Clone, Debug, Default)]
pub struct PairTable {
    n: usize,
    pairs: Vec<Option<PairProperties>>,
}

impl PairTable {
    /// An empty table for `n` materials.
    pub fn new(n: usize) -> Self {
        PairTable { n, pairs: vec![None; n * n] }
    }

    /// Sets the properties of the pair (a, b) and (b, a).
    pub fn set(&mut self, a: usize, b: usize, p: PairProperties) {
        self.pairs[a * self.n + b] = Some(p.clone());
        self.pairs[b * self.n + a] = Some(p);
    }

    /// The properties of the pair (a, b), if given.
    #[inline]
    pub fn get(&self, a: usize, b: usize) -> Option<&PairProperties> {
        self.pairs[a * self.n + b].as_ref()
    }

    /// True when some pair's normal force is the step mean (every damping model but
    /// LIGGGHTS' `Unclamped`, which is evaluated at the step's point): only then do contacts
    /// about to start within the step need evaluating.
    pub fn has_step_means(&self) -> bool {
        self.pairs.iter().flatten().any(|p| p.law.damping != DampingModel::Unclamped)
    }

    /// The first pair given, if any.
    pub fn first(&self) -> Option<&PairProperties> {
        self.pairs.iter().flatten().next()
    }

    /// The `LAW` parameter of the kernels for this table: k + 1 when every given pair uses
    /// `ContactLaw::COMPILED[k]`, else 0 (each pair's law read at run time).
    pub fn kernel_law(&self) -> usize {
        let mut laws = self.pairs.iter().flatten().map(|p| p.law);
        let Some(first) = laws.next() else { return 0 };
        if !laws.all(|l| l == first) {
            return 0;
        }
        ContactLaw::COMPILED.iter().position(|&l| l == first).map_or(0, |k| k + 1)
    }
}
