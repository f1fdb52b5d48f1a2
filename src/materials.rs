//! Bulk materials: density, elasticity and the derived moduli of `docs/physics.md` §1.

/// A material of particles or working surfaces.
///
/// Fields in SI units: `density` kg/m³, `youngs_modulus` Pa, `poisson_ratio` (−).
/// A `rigid` material contributes no compliance to a contact (1/E = 0, 1/G = 0): the
/// Chung & Ooi benchmarks against "rigid planes" use it.
///
/// # Example
/// ```
/// let steel = sypka::materials::Material::new("steel", 7800.0, 2.1e11, 0.29);
/// assert!((steel.shear_modulus() - 2.1e11 / 2.58).abs() < 1.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The name the scenario gives it.
    pub name: String,
    /// Density ρ, kg/m³.
    pub density: f64,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio ν, dimensionless, in (−1, 0.5).
    pub poisson_ratio: f64,
    /// A rigid material has no compliance in contact (E, G taken as infinite).
    pub rigid: bool,
}

impl Material {
    /// A compliant material.
    pub fn new(name: &str, density: f64, youngs_modulus: f64, poisson_ratio: f64) -> Self {
        Material { name: name.into(), density, youngs_modulus, poisson_ratio, rigid: false }
    }

    /// Shear modulus G = E / (2 (1 + ν)), Pa.
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// This material's share of 1/E*: (1 − ν²)/E, 1/Pa; 0 when rigid.
    pub fn normal_compliance(&self) -> f64 {
        if self.rigid {
            0.0
        } else {
            (1.0 - self.poisson_ratio * self.poisson_ratio) / self.youngs_modulus
        }
    }

    /// This material's share of 1/G*: (2 − ν)/G, 1/Pa; 0 when rigid.
    pub fn shear_compliance(&self) -> f64 {
        if self.rigid {
            0.0
        } else {
            (2.0 - self.poisson_ratio) / self.shear_modulus()
        }
    }

    /// The contact-patch shift factor ν/G, 1/Pa (`docs/physics.md` §4); 0 when rigid.
    pub fn patch_shift_factor(&self) -> f64 {
        if self.rigid {
            0.0
        } else {
            self.poisson_ratio / self.shear_modulus()
        }
    }

    /// Rayleigh time step of a sphere of radius `r` (m) of this material, s:
    /// Δt_R = π R √(ρ/G) / (0.1631 ν + 0.8766) (`docs/physics.md` §5).
    ///
    /// # Example
    /// ```
    /// let glass = sypka::materials::Material::new("glass", 2500.0, 4.8e10, 0.2);
    /// let dt = glass.rayleigh_time_step(0.005);
    /// assert!(dt > 6.0e-6 && dt < 6.2e-6);
    /// ```
    pub fn rayleigh_time_step(&self, r: f64) -> f64 {
        let nu = self.poisson_ratio;
        std::f64::consts::PI * r * (self.density / self.shear_modulus()).sqrt() / (0.1631 * nu + 0.8766)
    }
}
