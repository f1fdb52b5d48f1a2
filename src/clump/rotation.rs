//! A rigid body's rotation: orientation `q` (body → world) and angular momentum in the body
//! frame `L`, advanced by the symplectic splitting of Dullweber, Leimkuhler & McLachlan
//! (1997, J. Chem. Phys. 107, 5840): the free rotor's energy Σ Lᵢ²/(2Iᵢ) split into its
//! three terms, each an exact rotation about one principal axis, composed symmetrically
//! (axes 1, 2, 3, 2, 1 with half, half, whole, half, half steps; the whole step about the
//! axis of the largest moment: its energy error is 16× smaller than the reverse order's on
//! the test's body). Each sub-rotation turns the
//! body by φ = h Lᵢ/Iᵢ and its angular momentum the other way, so the world-frame L = q·L is
//! kept to round-off and the energy has no drift (its error stays O((ωh)²) bounded); a torque
//! enters as body-frame kicks of h/2 before and after. Chosen over integrating ω with a
//! quaternion derivative: that drifts in |q| and energy over the 10⁵-step runs clumps make.

use crate::math::{DQuat, DVec3};

/// Orientation and body-frame angular momentum of a rigid body with principal moments
/// `inertia` (kg·m², body axes).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rotation {
    /// Body → world, unit.
    pub q: DQuat,
    /// Angular momentum in the body frame, kg·m²/s.
    pub l: DVec3,
}

impl Rotation {
    /// The body at orientation `q` spinning at world-frame `omega` (rad/s).
    pub fn new(q: DQuat, omega: DVec3, inertia: DVec3) -> Self {
        Rotation { q, l: inertia * (q.inverse() * omega) }
    }

    /// Angular velocity in the world frame, rad/s.
    pub fn omega(&self, inertia: DVec3) -> DVec3 {
        self.q * (self.l / inertia)
    }

    /// Kinetic energy of rotation, J: Σ Lᵢ²/(2Iᵢ).
    pub fn energy(&self, inertia: DVec3) -> f64 {
        0.5 * (self.l * self.l / inertia).element_sum()
    }

    /// Advances by `h` (s) under the world-frame torque `torque` (N·m, held over the step):
    /// a half kick, the free rotor's drift, a half kick.
    pub fn step(&mut self, inertia: DVec3, torque: DVec3, h: f64) {
        self.kick(torque, 0.5 * h);
        self.drift(inertia, h);
        self.kick(torque, 0.5 * h);
    }

    /// The kick L += qᵀ T h of the world-frame torque `torque` (N·m) over `h` (s).
    #[inline]
    pub fn kick(&mut self, torque: DVec3, h: f64) {
        self.l += self.q.inverse() * torque * h;
    }

    /// The free rotor's flow over `h` (s): the splitting of the module doc.
    #[inline]
    pub fn drift(&mut self, inertia: DVec3, h: f64) {
        for (axis, fraction) in [(0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
            self.turn(axis, inertia, fraction * h);
        }
        self.q = self.q.normalize();
    }

    /// The exact flow of the energy term of principal axis `axis` for `h`: the body turns by
    /// φ = h Lₐ/Iₐ about it, its body-frame angular momentum by −φ.
    fn turn(&mut self, axis: usize, inertia: DVec3, h: f64) {
        let e = [DVec3::X, DVec3::Y, DVec3::Z][axis];
        let phi = h * self.l[axis] / inertia[axis];
        self.q *= DQuat::from_axis_angle(e, phi);
        self.l = DQuat::from_axis_angle(e, -phi) * self.l;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// K(k), the complete elliptic integral of the first kind, by the arithmetic–geometric
    /// mean: π / (2 AGM(1, √(1 − k²))).
    fn elliptic_k(k2: f64) -> f64 {
        let (mut a, mut b) = (1.0f64, (1.0 - k2).sqrt());
        for _ in 0..40 {
            (a, b) = (0.5 * (a + b), (a * b).sqrt());
        }
        std::f64::consts::PI / (2.0 * a)
    }

    /// Torque-free asymmetric body (I = 1, 2, 3 kg·m²) at ω·h = 0.01 for 10⁵ steps: the
    /// world-frame L holds to 1e-9 (it is kept to round-off by construction) and the energy
    /// to 1e-6 relative (bounded, no drift).
    #[test]
    fn a_free_asymmetric_body_keeps_its_angular_momentum_and_energy() {
        let inertia = DVec3::new(1.0, 2.0, 3.0);
        let omega = DVec3::new(0.3, 1.0, 0.2);
        let h = 0.01 / omega.length();
        let mut r = Rotation::new(DQuat::from_rotation_x(0.4), omega, inertia);
        let (l0, e0) = (r.q * r.l, r.energy(inertia));
        let (mut worst_l, mut worst_e) = (0.0f64, 0.0f64);
        for _ in 0..100_000 {
            r.step(inertia, DVec3::ZERO, h);
            worst_l = worst_l.max(((r.q * r.l) - l0).length() / l0.length());
            worst_e = worst_e.max((r.energy(inertia) / e0 - 1.0).abs());
        }
        println!("free rotor, 1e5 steps at ω h = 0.01: |ΔL|/|L| ≤ {worst_l:.2e}, |ΔE|/E ≤ {worst_e:.2e}");
        assert!(worst_l < 1e-9 && worst_e < 1e-6, "{worst_l:e} {worst_e:e}");
    }

    /// Spun nearly about its intermediate axis, the body flips (Dzhanibekov): ω₂ = B sn(λt, k)
    /// with λ = √((I₃ − I₂)(L² − 2EI₁)/(I₁I₂I₃)), k² = (I₂ − I₁)(2EI₃ − L²)/((I₃ − I₂)(L² −
    /// 2EI₁)) for L² > 2EI₂ (Landau & Lifshitz, Mechanics §37): its sign changes every half
    /// period 2K(k)/λ. Measured over the run within 1 %.
    #[test]
    fn the_intermediate_axis_flips_at_the_elliptic_period() {
        let inertia = DVec3::new(1.0, 2.0, 3.0);
        let omega0 = DVec3::new(0.01, 1.0, 0.02);
        let mut r = Rotation::new(DQuat::IDENTITY, omega0, inertia);
        let (l2, e) = ((r.l * r.l).element_sum(), r.energy(inertia));
        let (i1, i2, i3) = (inertia.x, inertia.y, inertia.z);
        assert!(l2 > 2.0 * e * i2);
        let lambda = ((i3 - i2) * (l2 - 2.0 * e * i1) / (i1 * i2 * i3)).sqrt();
        let k2 = (i2 - i1) * (2.0 * e * i3 - l2) / ((i3 - i2) * (l2 - 2.0 * e * i1));
        let half_period = 2.0 * elliptic_k(k2) / lambda;
        let h = 0.01 / omega0.length();
        let (mut t, mut crossings, mut last) = (0.0, Vec::new(), r.l.y);
        while crossings.len() < 7 {
            r.step(inertia, DVec3::ZERO, h);
            t += h;
            if r.l.y.signum() != last.signum() {
                crossings.push(t - h * r.l.y.abs() / (r.l.y - last).abs());
            }
            last = r.l.y;
        }
        let measured = (crossings[6] - crossings[0]) / 6.0;
        println!("flip half-period {measured:.4} s against the elliptic {half_period:.4} s");
        assert!((measured / half_period - 1.0).abs() < 0.01, "{measured} vs {half_period}");
    }

    /// A constant torque about a principal axis of a body at rest spins it up as τ t / I.
    #[test]
    fn a_torque_spins_the_body_up() {
        let inertia = DVec3::new(1.0, 2.0, 3.0);
        let mut r = Rotation::new(DQuat::IDENTITY, DVec3::ZERO, inertia);
        for _ in 0..1000 {
            r.step(inertia, DVec3::new(0.0, 0.0, 0.6), 1e-3);
        }
        assert!((r.omega(inertia) - DVec3::new(0.0, 0.0, 0.2)).length() < 1e-12, "{:?}", r.omega(inertia));
    }
}
