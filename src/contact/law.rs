//! The contact law: fixed slots evaluated in the order normal → damping → clamp →
//! tangential → twisting → rolling → patch shift.

use super::{
    cdt_moment, damping::damping_force, epsd_moment, incremental_force, incremental_twist, mindlin_force, near_means, patch_shift_moment,
    removed_fraction, swept_means, twisting_moment, ContactGeometry, ContactHistory, DampingModel, Geometry, NormalModel, PairProperties,
    RollingModel, TangentialModel, TwistingModel,
};
use crate::lanes::{Lanes, V3};
use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// A contact law composed of slots; every slot always holds a model (possibly `None`).
///
/// The default (`Hertz`, `Calibrated`, `Incremental`, `Spin`, no rolling resistance, patch
/// shift on) is the physically complete law of `docs/physics.md`; LIGGGHTS' `hertz tangential
/// history` is `damping: Unclamped, tangential: Mindlin, twisting: None, patch_shift: false` (§7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// Normal elastic force.
    pub normal: NormalModel,
    /// Normal damping.
    pub damping: DampingModel,
    /// Tangential force with history.
    pub tangential: TangentialModel,
    /// Twisting (spin) moment.
    pub twisting: TwistingModel,
    /// Rolling resistance.
    pub rolling: RollingModel,
    /// Contact-patch shift of the normal force's point of application.
    pub patch_shift: bool,
}

impl Default for ContactLaw {
    fn default() -> Self {
        ContactLaw::COMPLETE
    }
}

impl ContactLaw {
    /// The default: Hertz, calibrated damping, the force-incremental Mindlin–Deresiewicz
    /// spring (passive: `docs/physics.md` §3), spin moment, patch shift.
    pub const COMPLETE: ContactLaw = ContactLaw {
        normal: NormalModel::Hertz,
        damping: DampingModel::Calibrated,
        tangential: TangentialModel::Incremental,
        twisting: TwistingModel::Spin,
        rolling: RollingModel::None,
        patch_shift: true,
    };

    /// LIGGGHTS' `hertz tangential history` (`docs/physics.md` §7).
    pub const LIGGGHTS: ContactLaw = ContactLaw {
        normal: NormalModel::Hertz,
        damping: DampingModel::Unclamped,
        tangential: TangentialModel::Mindlin,
        twisting: TwistingModel::None,
        rolling: RollingModel::None,
        patch_shift: false,
    };

    /// The default with EPSD rolling resistance: what a scenario's `rolling_friction` > 0
    /// gives (three of the five shipped scenarios, the transfer chute among them).
    pub const ROLLING: ContactLaw = ContactLaw { rolling: RollingModel::Epsd, ..ContactLaw::COMPLETE };

    /// The laws the contact stages have compiled kernels for; index + 1 is the `LAW`
    /// parameter of those kernels (0: read each pair's law at run time, one contact at a
    /// time). `ROLLING` is compiled because the shipped chutes use it (`docs/performance.md`,
    /// "compiled laws").
    pub const COMPILED: [ContactLaw; 3] = [ContactLaw::ROLLING, ContactLaw::COMPLETE, ContactLaw::LIGGGHTS];

    /// The law a kernel compiled for `LAW` evaluates: a constant (its unused slots fold
    /// away) or, for `LAW` = 0, the pair's own.
    #[inline(always)]
    pub fn for_kernel<const LAW: usize>(pair_law: ContactLaw) -> ContactLaw {
        if LAW == 0 {
            pair_law
        } else {
            ContactLaw::COMPILED[LAW - 1]
        }
    }
}

/// When the velocities a contact is evaluated with were taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Velocities {
    /// Half a step before the positions (a step under way, after its first half kick): the
    /// normal force carries the approach rate to the step's point by the predicted
    /// acceleration.
    HalfStep,
    /// At the positions' own time (the first evaluation of a run, a state read as it is).
    AtState,
}

/// What a contact exerts: `force` on i (N; j gets −force), `torque_i` and `torque_j`
/// about each body's centre (N·m), and the magnitudes of the normal force P and the
/// tangential force ‖F_t‖ (N) for sensors and statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForces {
    /// Force on i, N.
    pub force: DVec3,
    /// Torque on i about its centre, N·m.
    pub torque_i: DVec3,
    /// Torque on j about its centre (or reference point), N·m.
    pub torque_j: DVec3,
    /// Normal force P, N.
    pub normal: f64,
    /// Tangential force magnitude, N.
    pub tangential: f64,
}

/// [`ContactForces`] as lanes.
#[derive(Clone, Copy, Debug)]
pub struct ForcesLanes<T> {
    /// Force on i, N.
    pub force: V3<T>,
    /// Torque on i, N·m.
    pub torque_i: V3<T>,
    /// Torque on j, N·m.
    pub torque_j: V3<T>,
    /// Normal force P, N.
    pub normal: T,
    /// Tangential force magnitude, N.
    pub tangential: T,
}

/// [`ContactHistory`] as lanes (same fields, same units).
#[derive(Clone, Copy, Debug)]
pub struct HistoryLanes<T> {
    /// Tangential spring ξ, m.
    pub spring: V3<T>,
    /// Twist angle θ_tw, rad.
    pub twist: T,
    /// Rolling spring moment M_k, N·m.
    pub rolling: V3<T>,
    /// Contact radius a of the last step, m.
    pub contact_radius: T,
    /// Approach rate of the last step without this contact's normal force, m/s.
    pub unforced_rate: T,
}

/// The run-time parameters of [`PairProperties`] the law reads, as lanes.
#[derive(Clone, Copy, Debug)]
pub struct PairLanes<T> {
    /// μ, −.
    pub friction: T,
    /// μ_r, −.
    pub rolling_friction: T,
    /// E*, Pa.
    pub e_star: T,
    /// G*, Pa.
    pub g_star: T,
    /// α, −.
    pub alpha: T,
    /// c_t, −.
    pub tangential_damping: T,
    /// η_r, −.
    pub rolling_damping: T,
}

impl<T: Lanes> PairLanes<T> {
    /// Lane l from `pair(l)`.
    #[inline(always)]
    pub fn gather<'p>(pair: impl Fn(usize) -> &'p PairProperties) -> Self {
        PairLanes {
            friction: T::gather(|l| pair(l).friction),
            rolling_friction: T::gather(|l| pair(l).rolling_friction),
            e_star: T::gather(|l| pair(l).e_star),
            g_star: T::gather(|l| pair(l).g_star),
            alpha: T::gather(|l| pair(l).alpha),
            tangential_damping: T::gather(|l| pair(l).tangential_damping),
            rolling_damping: T::gather(|l| pair(l).rolling_damping),
        }
    }
}

impl ContactLaw {
    /// Evaluates one contact for one time step `dt` (s) with `velocities` taken as said;
    /// only `history` is mutated.
    ///
    /// # Example
    /// ```
    /// use sypka::{contact::*, materials::Material, math::DVec3};
    /// let m = Material::new("m", 2500.0, 1e7, 0.3);
    /// let pair = PairProperties::new(&m, &m, 1.0, 0.5, 0.0, ContactLaw::default());
    /// let b = Body { velocity: DVec3::ZERO, angular_velocity: DVec3::ZERO, radius: 0.005, curvature: 200.0,
    ///     mass: 1e-3, inertia: 1e-8, patch_shift: m.patch_shift_factor() };
    /// let g = ContactGeometry::new(DVec3::X, 1e-5, &b, &b);
    /// let f = pair.law.evaluate(&g, &pair, &mut ContactHistory::default(), 1e-6, Velocities::AtState);
    /// assert!(f.force.x < 0.0 && (f.normal - hertz_force(pair.e_star, 0.0025, 1e-5)).abs() < 1e-12);
    /// ```
    #[inline(always)]
    pub fn evaluate(
        &self,
        g: &ContactGeometry,
        pair: &PairProperties,
        h: &mut ContactHistory,
        dt: f64,
        velocities: Velocities,
    ) -> ContactForces {
        let mut hl = HistoryLanes {
            spring: h.spring.into(),
            twist: h.twist,
            rolling: h.rolling.into(),
            contact_radius: h.contact_radius,
            unforced_rate: h.unforced_rate,
        };
        let f = self.evaluate_lanes(g, &PairLanes::gather(|_| pair), &mut hl, dt, velocities);
        *h = ContactHistory {
            spring: hl.spring.to_array(),
            twist: hl.twist,
            rolling: hl.rolling.to_array(),
            contact_radius: hl.contact_radius,
            unforced_rate: hl.unforced_rate,
        };
        ContactForces {
            force: f.force.into(),
            torque_i: f.torque_i.into(),
            torque_j: f.torque_j.into(),
            normal: f.normal,
            tangential: f.tangential,
        }
    }

    /// Evaluates one contact per lane (the physics of [`ContactLaw::evaluate`], written once).
    #[inline(always)]
    pub fn evaluate_lanes<T: Lanes>(
        &self,
        g: &Geometry<T>,
        pair: &PairLanes<T>,
        h: &mut HistoryLanes<T>,
        dt: f64,
        velocities: Velocities,
    ) -> ForcesLanes<T> {
        let (zero, half, dt) = (T::splat(0.0), T::splat(0.5 * dt), T::splat(dt));
        // δ < 0: a contact about to start within the coming half step (or just ended).
        let touching = g.delta.gt(zero);
        // Hertz: P = (4/3) E* √R* δ^1.5 = k_n δ with the secant stiffness k_n = (4/3) E* a.
        let k_n = T::splat(4.0 / 3.0) * pair.e_star * g.a;
        let hertz = self.normal == NormalModel::Hertz;
        // √(m* k_n) scales the tangential damper (and LIGGGHTS' normal one).
        let root_mk = (g.m_star * k_n).sqrt();
        // The contact radius the tangential slots use: the point value, or where the contact
        // has not started at the step's point, the step mean √R* ⟨δ^½⟩.
        let mut a_t = g.a;
        let p = if self.damping == DampingModel::Unclamped {
            // LIGGGHTS' form, at the step's point with the half-step velocity.
            let p_el = if hertz { k_n * g.delta.max(zero) } else { zero };
            p_el + damping_force(pair.alpha, root_mk, g.v_n)
        } else {
            // The force averaged over the kick interval along the overlap's predicted path
            // δ + u τ, u the approach rate at t predicted from the half-step one (−v_n), this
            // contact's own elastic force and what the rest did last step.
            let u = -g.v_n;
            let z = h.unforced_rate;
            let fresh = z.eq(zero);
            let others = if T::any(fresh) { T::select(fresh, zero, u - z) } else { u - z };
            let inv_m = T::splat(1.0) / g.m_star;
            let p_point = if hertz { k_n * g.delta.max(zero) } else { zero };
            // The kick interval: [t − Δt/2, t + Δt/2] within a run; at its start (the state's
            // own velocities) the first half kick's [t, t + Δt/2] alone, of length `dt_k`
            // (taken as a whole step, an e = 0 sphere starting 1e-9 m off a plane at
            // 3.9 m/s came back at 0.13 of its speed).
            let (u_hat, dt_k, centre, sweep) = match velocities {
                Velocities::HalfStep => {
                    let u_hat = u + T::splat(0.5) * others - half * p_point * inv_m;
                    (u_hat, dt, g.delta, half * u_hat.abs())
                }
                Velocities::AtState => {
                    let quarter = T::splat(0.5) * half;
                    (u, half, g.delta + quarter * u, quarter * u.abs())
                }
            };
            // k_H ⟨δ^1.5⟩ and √(k_H/m*) ⟨δ^¼⟩ (the dashpot's rate over m*): for a contact
            // well inside its overlap (sweep ≤ 0.3 δ: all but a collision's first and last
            // steps, and a resting bed) from the point values by [`near_means`], else the
            // closed forms, chosen per lane (a lane's bits never depend on its neighbour's).
            let r = sweep / g.delta;
            let (f_32, f_14) = near_means(r * r);
            let mut p_el = p_point * f_32;
            let mut rate = root_mk * inv_m * f_14;
            let swept = match velocities {
                Velocities::HalfStep => !(sweep.lt(T::splat(0.3) * g.delta)),
                Velocities::AtState => zero.eq(zero),
            };
            if T::any(swept) {
                let (mean_32, mean_14, mean_12) = swept_means(centre - sweep, centre + sweep);
                let root_r = g.r_star.sqrt();
                a_t = T::select(touching, g.a, root_r * mean_12);
                let k_h = T::splat(4.0 / 3.0) * pair.e_star * root_r;
                p_el = T::select(swept, k_h * mean_32, p_el);
                rate = T::select(swept, (k_h * inv_m).sqrt() * mean_14, rate);
            }
            let p_el = if hertz { p_el } else { zero };
            let p = match self.damping {
                DampingModel::Calibrated => {
                    let phi = removed_fraction(pair.alpha * dt_k * rate).min(g.damping_share);
                    (p_el + g.m_star / dt_k * phi * u_hat).max(zero)
                }
                _ => p_el,
            };
            h.unforced_rate = match velocities {
                Velocities::HalfStep => u - dt * p * inv_m,
                // At a run's start, over its first half kick and with the rest taken to hold
                // the contact's elastic force for the other half (exact for a bed placed at
                // rest: the rest's share is read from the difference next step).
                Velocities::AtState => u - dt_k * (p + p_el) * inv_m,
            };
            p
        };
        let f_cap = pair.friction * p.max(zero);
        // Before the contact starts at the step's point, its friction acts over the part of
        // the step it touches: the spring and dashpot of the mean contact radius (in a slide
        // that gives μ P of the step mean; without it an e = 0.1 impact that started late in
        // a step got 0.955 of the Coulomb impulse).
        let root_mk_t = if T::any(!touching) {
            T::select(touching, root_mk, (g.m_star * (T::splat(4.0 / 3.0) * pair.e_star * a_t)).sqrt())
        } else {
            root_mk
        };
        let k_t = T::splat(8.0) * pair.g_star * a_t;
        let gamma_t = pair.tangential_damping * root_mk_t;

        let incremental = self.tangential == TangentialModel::Incremental;
        // The incremental springs' a_new/a_old where the contact shrinks, else 1.
        let shrink = if incremental { T::select(g.a.lt(h.contact_radius), a_t / h.contact_radius, T::splat(1.0)) } else { zero };
        let f_t = match self.tangential {
            TangentialModel::None => V3::zero(),
            TangentialModel::Incremental => {
                let mut f_s = h.spring;
                let f = incremental_force(&mut f_s, g.n, g.v_t, dt, k_t, gamma_t, f_cap, shrink);
                h.spring = f_s;
                f
            }
            model => {
                let mut xi = h.spring;
                if model == TangentialModel::MindlinRescaled {
                    xi = V3::select(g.a.lt(h.contact_radius), xi * (g.a / h.contact_radius), xi);
                }
                let f = mindlin_force(&mut xi, g.n, g.v_t, dt, k_t, gamma_t, f_cap);
                h.spring = xi;
                f
            }
        };
        h.contact_radius = g.a;
        let f_t_len = f_t.length();
        // r_i × F_t and r_j × (−F_t), with r_i = l_i n and r_j = −l_j n.
        let n_x_ft = g.n.cross(f_t);
        let mut torque_i = n_x_ft * g.l_i;
        let mut torque_j = n_x_ft * g.l_j;

        if self.twisting != TwistingModel::None {
            let w_tw = -g.w_rel.dot(g.n);
            let a2 = T::splat(0.5) * g.a * g.a;
            let cap = T::splat(self.twisting.cap_factor()) * f_cap * g.a;
            let t = if incremental {
                incremental_twist(&mut h.twist, w_tw, dt, k_t * a2, gamma_t * a2, cap, shrink * shrink * shrink)
            } else {
                twisting_moment(&mut h.twist, w_tw, dt, k_t * a2, gamma_t * a2, cap)
            };
            torque_i += g.n * t;
            torque_j -= g.n * t;
        }

        let w_r = g.w_rel.tangential(g.n);
        let m_roll = match self.rolling {
            RollingModel::None => None,
            RollingModel::Cdt => Some(cdt_moment(pair.rolling_friction, g.r_star, p.max(zero), w_r)),
            RollingModel::Epsd => {
                let mu_r = pair.rolling_friction * g.r_star;
                let k_r = T::splat(2.25) * k_n * (mu_r * mu_r);
                let c_r = pair.rolling_damping * T::splat(2.0) * (g.rolling_inertia * k_r).sqrt();
                Some(epsd_moment(&mut h.rolling, g.n, w_r, dt, k_r, c_r, mu_r * p.max(zero)))
            }
        };
        if let Some(m) = m_roll {
            torque_i += m;
            torque_j -= m;
        }

        if self.patch_shift {
            // One shift per contact patch, so that the pair's moments cancel and the power
            // −c ‖ω_r‖ is never positive: i's own ν/G against a surface (rigid, ν/G = 0) or
            // a rigid particle, the mean of both bodies' for two deformable particles.
            let (pi, pj) = (g.patch_i, g.patch_j);
            let factor = T::select(pj.gt(zero), T::splat(0.5) * (pi + pj), pi);
            let m = V3::select(f_t_len.gt(zero), patch_shift_moment(factor, f_t_len, p.max(zero), a_t, w_r), V3::zero());
            torque_i += m;
            torque_j -= m;
        }

        // Nothing is stored before the contact starts (rare in a lane: a branch).
        if T::any(!touching) {
            h.spring = V3::select(touching, h.spring, V3::zero());
            h.twist = T::select(touching, h.twist, zero);
            h.rolling = V3::select(touching, h.rolling, V3::zero());
        }
        ForcesLanes { force: -g.n * p + f_t, torque_i, torque_j, normal: p, tangential: f_t_len }
    }
}
