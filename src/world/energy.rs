//! The energy a world holds — motion, gravity and every contact spring — for checking that
//! contacts never create it (`docs/physics.md` §3, §8).

use super::surface_stage::continuations;
use super::World;
use crate::contact::{Body, ContactHistory, Geometry, NormalModel, PairProperties, RollingModel, TangentialModel, TwistingModel};
use crate::math::DVec3;
use crate::surfaces::{MeshScratch, SurfaceContact};

/// The energy held by a world, J, each part named for where it is stored.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// Translational Σ ½ m v², J.
    pub kinetic: f64,
    /// Rotational Σ ½ I ω², J.
    pub rotational: f64,
    /// Gravity's potential Σ −m g·x (zero at the origin), J.
    pub gravity: f64,
    /// Hertz elastic energy Σ (8/15) E* √R* δ^2.5 (the work of P = (4/3) E* √R* δ^1.5), J.
    pub normal: f64,
    /// Tangential springs, k_t = 8 G* a: ½ k_t ξ² (`Mindlin`, `MindlinRescaled`), ½ F_s²/k_t
    /// (`Incremental`), J.
    pub tangential: f64,
    /// Twisting springs, k_tw = k_t a²/2: ½ k_tw θ², or ½ T_s²/k_tw (`Incremental`), J.
    pub twisting: f64,
    /// EPSD rolling springs ½ M_k²/k_r, k_r = 2.25 (4/3 E* a) (μ_r R*)², J.
    pub rolling: f64,
}

impl Energy {
    /// The sum of all parts, J.
    pub fn total(&self) -> f64 {
        self.kinetic + self.rotational + self.gravity + self.normal + self.tangential + self.twisting + self.rolling
    }
}

impl World {
    /// Translational kinetic energy of the free spheres and the clumps, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.particles.kinetic_energy() + self.clumps.kinetic_energy()
    }

    /// Rotational kinetic energy of the free spheres and the clumps, J.
    pub fn rotational_energy(&self) -> f64 {
        self.particles.rotational_energy() + self.clumps.rotational_energy()
    }

    /// The energy the world holds now (after [`World::step`] or [`World::sync`]: the
    /// velocities at the positions' time). The normal part from the contacts' geometry now,
    /// the springs from the histories of the last evaluation (made at these positions).
    pub fn energy(&self) -> Energy {
        assert!(!self.kick_pending, "the energy of a world whose final half kick is pending (sync first)");
        let p = &self.particles;
        let c = &self.clumps;
        let mut e = Energy {
            kinetic: self.kinetic_energy(),
            rotational: self.rotational_energy(),
            gravity: p.free().map(|i| -p.mass[i] * self.gravity.dot(p.position[i])).sum::<f64>()
                + c.mass.iter().zip(&c.position).map(|(m, x)| -m * self.gravity.dot(*x)).sum::<f64>(),
            ..Energy::default()
        };
        for ((i, j), h) in self.neighbours.iter().zip(&self.pair_history.state) {
            let (Some(&mj), true) = (p.material.get(j), i < p.len()) else { continue };
            let Some(pair) = self.pairs.get(p.material[i] as usize, mj as usize) else { continue };
            let delta = p.radius[i] + p.radius[j] - p.position[i].distance(p.position[j]);
            let r_star = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
            add_contact(&mut e, pair, r_star, delta, h);
        }
        let (mut mesh, mut found, mut probe) = (MeshScratch::default(), Vec::new(), Vec::new());
        let (mut ranked, mut continues) = (Vec::new(), Vec::new());
        for (i, list) in self.surface_stage.history.to_lists().iter().enumerate() {
            let (c, r) = (p.position[i], p.radius[i]);
            found.clear();
            for s in 0..self.surfaces.len() {
                probe.clear();
                self.surfaces.contacts(s, c, r, &mut mesh, &mut probe);
                found.extend(probe.iter().map(|&k| (s, k)));
            }
            if !found.is_empty() {
                self.merge_seams(&mut found, r, (&mut mesh, &mut probe));
            }
            continuations(&found, list, &mut ranked, &mut continues);
            for (&(s, k), cont) in found.iter().zip(&continues) {
                let Some(pair) = self.pairs.get(p.material[i] as usize, self.surfaces.surfaces[s].material as usize) else { continue };
                let h = cont.map_or(ContactHistory::default(), |m| list[m].state);
                add_contact(&mut e, pair, surface_r_star(r, &k), k.delta, &h);
            }
        }
        e
    }
}

/// R* of a sphere of radius `r` on a surface contact `k`, as the contact stage takes it.
fn surface_r_star(r: f64, k: &SurfaceContact) -> f64 {
    let b =
        Body { velocity: DVec3::ZERO, angular_velocity: DVec3::ZERO, radius: r, curvature: 0.0, mass: 1.0, inertia: 1.0, patch_shift: 0.0 };
    let s = Body { radius: 0.0, curvature: k.curvature, mass: f64::INFINITY, inertia: f64::INFINITY, ..b };
    Geometry::<f64>::with_surface(k.normal.into(), k.delta, &(&b).into(), &(&s).into(), false).r_star
}

/// Adds one contact's elastic energy at overlap `delta` (m, none when ≤ 0) and its springs
/// in `h` (of contact radius `h.contact_radius`, m) to `e`; `r_star` m.
fn add_contact(e: &mut Energy, pair: &PairProperties, r_star: f64, delta: f64, h: &ContactHistory) {
    let law = pair.law;
    if delta > 0.0 && law.normal == NormalModel::Hertz {
        e.normal += 8.0 / 15.0 * pair.e_star * r_star.sqrt() * delta.powf(2.5);
    }
    let a = h.contact_radius;
    if a <= 0.0 {
        return;
    }
    let k_t = 8.0 * pair.g_star * a;
    let k_tw = 0.5 * k_t * a * a;
    let incremental = law.tangential == TangentialModel::Incremental;
    let stored = |x2: f64, k: f64| if incremental { 0.5 * x2 / k } else { 0.5 * k * x2 };
    if law.tangential != TangentialModel::None {
        e.tangential += stored(h.spring().length_squared(), k_t);
    }
    if law.twisting != TwistingModel::None {
        e.twisting += stored(h.twist * h.twist, k_tw);
    }
    if law.rolling == RollingModel::Epsd {
        let mu_r = pair.rolling_friction * r_star;
        let k_r = 2.25 * (4.0 / 3.0 * pair.e_star * a) * mu_r * mu_r;
        if k_r > 0.0 {
            e.rolling += 0.5 * h.rolling().length_squared() / k_r;
        }
    }
}
