//! The clump stage: rigid multi-sphere bodies in the step. After the contact pass each
//! clump sums its members' forces and moments about its centre of mass (members in
//! template order: the same bits for any number of threads and any row order); the kick
//! pass then moves each clump as a rigid body — its centre by the same kick–drift–kick as a
//! sphere, its orientation by the splitting of [`crate::clump::Rotation`] — and places its
//! members rigidly, x_k = x_c + q·(s m_k), v_k = v_c + ω × (x_k − x_c), ω_k = ω.

use super::flow::Leaver;
use super::World;
use crate::clump::{principal_frame, Placement, Template, FREE};
use crate::math::DVec3;

/// Where the kick pass puts one member sphere.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placed {
    /// Its row.
    pub row: u32,
    /// Position, m.
    pub x: DVec3,
    /// Velocity, m/s.
    pub v: DVec3,
    /// Angular velocity, rad/s.
    pub w: DVec3,
    /// Its velocity after the pass's final half kick (what the guards check, as they check
    /// a sphere's), m/s.
    pub checked: DVec3,
}

impl World {
    /// Adds a clump of template `template` (scaled by `scale`, of material `material`) at
    /// the pose and motion of `p`; returns its index among the clumps. Its members are
    /// appended to the particle store, each with the share m_k = M V_k / Σ V_j of the
    /// clump's mass that the sensors, sinks and regions count (the clump's motion reads its
    /// own mass and inertia).
    pub fn add_clump(&mut self, material: u16, p: Placement) -> usize {
        assert!(!self.kick_pending, "a clump added while the final half kick is pending (sync first)");
        let c = self.place_clump(material, p);
        self.forces_ready = false;
        self.initial.add(self.clumps.mass[c]);
        c
    }

    /// [`World::add_clump`] for a factory's insertion: not counted as placed at t = 0.
    pub(super) fn place_clump(&mut self, material: u16, p: Placement) -> usize {
        let t = &self.templates[p.template as usize];
        let density = self.materials[material as usize].density;
        let c = self.clumps.push(t, &p, density, self.particles.next_id);
        let (q, w, mass) = (self.clumps.rotation[c].q, self.clumps.angular_velocity(c), self.clumps.mass[c]);
        let volumes: f64 = t.members.iter().map(|m| m.radius.powi(3)).sum();
        for (k, m) in t.members.iter().enumerate() {
            let d = q * (m.centre * p.scale);
            let r = m.radius * p.scale;
            let i = self.particles.push(material, r, density, p.position + d, p.velocity + w.cross(d), w);
            let share = mass * m.radius.powi(3) / volumes;
            (self.particles.mass[i], self.particles.inertia[i]) = (share, 0.4 * share * r * r);
            (self.particles.clump[i], self.particles.member[i]) = (c as u32, k as u16);
        }
        c
    }

    /// Adds a template; returns its index (what a [`Placement`] names).
    pub fn add_template(&mut self, t: Template) -> u16 {
        self.templates.push(t);
        (self.templates.len() - 1) as u16
    }

    /// Finds each clump's member rows among the own rows of the particle store: after each
    /// contact pass (the rows are re-sorted, removed and inserted only before it), after a
    /// restore, a deal and a gather, and where the rows are read before the next pass.
    pub(super) fn index_clump_rows(&mut self) {
        let (t, first) = (&self.templates, self.first_own());
        self.clumps.index_rows(first, &self.particles.clump, &self.particles.member, |k| t[k as usize].members.len());
    }

    /// True when each clump's members are consecutive rows in member order and the clumps
    /// come in the order of their rows (what a re-sort leaves, and insertions and removals
    /// keep: a cut between rows then never splits a clump).
    pub(super) fn clumps_whole_in_row_order(&self) -> bool {
        let (p, mut next, mut k) = (&self.particles, 0u32, 0);
        while k < p.len() {
            if p.clump[k] != FREE {
                let c = p.clump[k];
                let members = self.templates[self.clumps.template[c as usize] as usize].members.len();
                let whole =
                    c == next && k + members <= p.len() && (0..members).all(|m| p.clump[k + m] == c && p.member[k + m] as usize == m);
                if !whole {
                    return false;
                }
                (next, k) = (next + 1, k + members);
            } else {
                k += 1;
            }
        }
        next as usize == self.clumps.len()
    }

    /// Each clump's force M g + Σ_k (F_k − m_k g) and moment Σ_k ((x_k − x_c) × (F_k −
    /// m_k g) + T_k) about its centre, from its members' sums of the contact pass (each
    /// member's began at its share m_k g; gravity acts at the clump's centre of mass); every
    /// member takes the clump's contact load Σ_k L_k.
    pub(super) fn sum_clump_forces(&mut self) {
        if self.clumps.is_empty() {
            return;
        }
        self.index_clump_rows();
        let (p, g, c) = (&mut self.particles, self.gravity, &mut self.clumps);
        for k in 0..c.len() {
            let (mut f, mut t, mut load) = (DVec3::ZERO, DVec3::ZERO, 0.0);
            for &r in c.rows_of(k) {
                let r = r as usize;
                let contact = p.force[r] - p.mass[r] * g;
                f += contact;
                t += (p.position[r] - c.position[k]).cross(contact) + p.torque[r];
                load += p.contact_load[r];
            }
            c.force[k] = f + c.mass[k] * g;
            c.torque[k] = t;
            // The members' contacts share one body: each damper takes its share of the
            // clump's load, not of its own sphere's (`Particles::contact_load`).
            for &r in c.rows_of(k) {
                p.contact_load[r as usize] = load;
            }
        }
    }

    /// The clumps' share of a kick pass ([`World::kick`]): with `FINAL` the half kick that
    /// ends a step, with `FIRST` the one that starts the next and the drift (centre x +=
    /// v Δt, orientation by the free rotor over Δt); then where each member goes, by row.
    /// Returns the fastest a member can move in the drift, |v_c| + Σ|Lᵢ/Iᵢ| |x_k − x_c|
    /// (m/s), which bounds its chord for the neighbour list.
    pub(super) fn move_clumps<const FINAL: bool, const FIRST: bool>(&mut self, h: f64) -> f64 {
        let (dt, c, t) = (self.dt, &mut self.clumps, &self.templates);
        let placed = &mut self.clump_placed;
        placed.clear();
        let mut fastest = 0.0f64;
        for k in 0..c.len() {
            let (m, inertia, f, torque) = (c.mass[k], c.inertia[k], c.force[k], c.torque[k]);
            let (v, rot) = (&mut c.velocity[k], &mut c.rotation[k]);
            if FINAL {
                *v += f * (h / m);
                rot.kick(torque, h);
            }
            // At the state the final kick ends in (before the next first kick and drift).
            let (q_final, w_final, v_final) = (rot.q, rot.omega(inertia), *v);
            if FIRST {
                *v += f * (h / m);
                rot.kick(torque, h);
                rot.drift(inertia, dt);
                c.position[k] += *v * dt;
                c.inverse_inertia[k] = crate::clump::InverseInertia::of(rot.q, inertia);
            }
            let (q, w, v, x, s) = (rot.q, rot.omega(inertia), *v, c.position[k], c.scale[k]);
            let members = &t[c.template[k] as usize].members;
            // The splitting's turn over Δt is at most Σ|Lᵢ/Iᵢ| Δt (its five sub-turns), ≥ |ω| Δt.
            let turn = (rot.l / inertia).abs().element_sum();
            for (&row, m) in c.rows_of(k).iter().zip(members) {
                let d = q * (m.centre * s);
                let checked = v_final + w_final.cross(q_final * (m.centre * s));
                placed.push(Placed { row, x: x + d, v: v + w.cross(d), w, checked });
                fastest = fastest.max(v.length() + turn * d.length());
            }
        }
        placed.sort_unstable_by_key(|p| p.row);
        fastest
    }

    /// The rows the last drift takes out ([`FlowScratch::leaving`](super::flow::FlowScratch),
    /// this rank's), each with the mass its sink or the domain counts: a free sphere's own;
    /// a clump goes whole, counted once, with its whole mass, by its first member found,
    /// its other members (also those still inside) following it with mass 0. Ascending.
    pub(super) fn leavers(&mut self) -> Vec<Leaver> {
        let leaving = std::mem::take(&mut self.flow.leaving);
        let p = &self.particles;
        let one = |(i, sink): (u32, u16), mass: f64| Leaver { row: i, sink, mass };
        if self.clumps.is_empty() {
            return leaving.into_iter().map(|l| one(l, p.mass[l.0 as usize])).collect();
        }
        // The row index is current: the rows do not change between a pass and the drift.
        let (p, c) = (&self.particles, &self.clumps);
        let mut gone = vec![false; c.len()];
        let mut out = Vec::with_capacity(leaving.len());
        for (i, sink) in leaving {
            match p.clump[i as usize] {
                FREE => out.push(one((i, sink), p.mass[i as usize])),
                k if !gone[k as usize] => {
                    gone[k as usize] = true;
                    out.extend(c.rows_of(k as usize).iter().map(|&r| one((r, sink), if r == i { c.mass[k as usize] } else { 0.0 })));
                }
                _ => {}
            }
        }
        out.sort_unstable_by_key(|l| l.row);
        out
    }

    /// Drops the clumps whose members' rows go (`keep[row]` false; a clump's go together)
    /// and renumbers the members of the rest.
    pub(super) fn drop_clumps(&mut self, keep: &[bool]) {
        if self.clumps.is_empty() {
            return;
        }
        let first = self.first_own();
        let p = &mut self.particles;
        let mut kept = vec![true; self.clumps.len()];
        for i in first..p.len() {
            if !keep[i] && p.clump[i] != FREE {
                kept[p.clump[i] as usize] = false;
            }
        }
        let renumber = crate::particles::kept_indices(&kept);
        for c in p.clump[first..].iter_mut().filter(|c| **c != FREE) {
            *c = renumber[*c as usize];
        }
        self.clumps.retain(&kept);
    }
}

/// The member spheres (centre m, radius m) of a clump of template `t` placed at `p`, in
/// member order: where [`World::place_clump`] puts them.
pub(super) fn member_spheres<'a>(t: &'a Template, p: &'a Placement) -> impl Iterator<Item = (DVec3, f64)> + 'a {
    let q = principal_frame(t, p.orientation);
    t.members.iter().map(move |m| (p.position + q * (m.centre * p.scale), m.radius * p.scale))
}
