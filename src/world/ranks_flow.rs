//! Particles in and out of a world cut among ranks (`docs/cluster.md`). After each drift
//! every rank tells every other what its own rows did: the rows that crossed a flow
//! sensor, the rows leaving through a sink or the domain bounds, and, while a factory is
//! behind its rate, the rows near the factories' regions. With that every rank keeps the
//! same sensors, sink tallies and factories as one process would (each sum in global row
//! order, the factories drawing the same random numbers against the same neighbours); it
//! drops the leaving rows from its own rows and its ghost rows and renumbers the rest,
//! and the rank holding the global end (the last) takes the new particles.

use super::clump_stage::member_spheres;
use super::flow::Leaver;
use super::ranks::{decode, encode, inlet_box};
use super::World;
use crate::cluster;
use crate::math::{in_box, DVec3};
use crate::particles::Particles;
use serde::{Deserialize, Serialize};

/// What one rank's drift found, sent to every rank; gathered, the same for all ranks.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct DriftNews {
    /// The rows that crossed a flow sensor, in row order.
    pub crossing: Particles,
    /// The crossings: (row in `crossing`, sensor, ±1), rows ascending for each sensor.
    pub crossed: Vec<(u32, u16, i8)>,
    /// The rows leaving, global rows ascending.
    pub leaving: Vec<Leaver>,
    /// Positions (m) and radii (m) of the staying rows near a factory's region.
    pub near_x: Vec<DVec3>,
    pub near_r: Vec<f64>,
    /// The largest radius of the staying rows, m.
    pub largest: f64,
}

impl DriftNews {
    /// `other`'s news after these (its rows after these rows).
    fn join(&mut self, other: DriftNews) {
        let o = self.crossing.len() as u32;
        self.crossed.extend(other.crossed.into_iter().map(|(i, s, c)| (i + o, s, c)));
        self.crossing.append(other.crossing);
        self.leaving.extend(other.leaving);
        self.near_x.extend(other.near_x);
        self.near_r.extend(other.near_r);
        self.largest = self.largest.max(other.largest);
    }
}

impl World {
    /// On a world cut among ranks (collective; nothing in one process), after the drift:
    /// the ghosts' moving state sent up, then, when any rank's drift found crossings or
    /// leaving rows (`news`) or a factory is behind its rate, every rank's news gathered
    /// for the flow stages that follow.
    pub(super) fn share_flow(&mut self, news: bool) {
        if self.share.is_none() {
            return;
        }
        self.forward_ghosts();
        let behind = self.factories.iter().any(|f| f.behind(self.time));
        if !news && !behind {
            return;
        }
        let mut mine = DriftNews { leaving: self.leavers(), ..DriftNews::default() };
        let share = self.share.as_ref().expect("cut");
        let p = &self.particles;
        let mut rows: Vec<u32> = self.flow.crossed.iter().map(|e| e.0).collect();
        rows.sort_unstable();
        rows.dedup();
        mine.crossed = self.flow.crossed.iter().map(|&(i, s, c)| (rows.binary_search(&i).expect("a crossing row") as u32, s, c)).collect();
        mine.crossing = p.pick(&rows);
        let mut staying = vec![true; p.len()];
        for l in &mut mine.leaving {
            staying[l.row as usize] = false;
            l.row = share.global(l.row as usize);
        }
        let own = self.own_rows();
        mine.largest = own.clone().filter(|&k| staying[k]).map(|k| p.radius[k]).fold(0.0, f64::max);
        if behind {
            // Every sphere within any factory's reach, whatever the largest radius now is.
            let largest = self.factories.iter().map(|f| f.radius.max()).fold(share.r_max, f64::max);
            let boxes: Vec<_> = self.factories.iter().map(|f| inlet_box(f, largest)).collect();
            for k in own.filter(|&k| staying[k]) {
                if boxes.iter().any(|b| in_box(p.position[k], b.lo, b.hi)) {
                    mine.near_x.push(p.position[k]);
                    mine.near_r.push(p.radius[k]);
                }
            }
        }
        let bytes = encode(&mine);
        let size = share.cuts.len() - 1;
        let incoming = cluster::with(|c| c.exchange_bytes(vec![bytes; size]));
        let mut all = DriftNews::default();
        for b in &incoming {
            all.join(decode(b));
        }
        self.flow.gathered = Some(all);
    }

    /// Removes the rows that any rank's drift took out (gathered in `news`): the sinks and
    /// the domain bounds count them in global row order, each rank drops them from its own
    /// rows and its ghost rows, and the global rows, the cuts, the ghosts' owners and the
    /// rows each rank sends are renumbered.
    pub(super) fn remove_across_ranks(&mut self, news: &DriftNews) {
        for l in &news.leaving {
            self.count_leaving(l);
        }
        if news.leaving.is_empty() {
            return;
        }
        let gone: Vec<u32> = news.leaving.iter().map(|l| l.row).collect();
        let below = |g: u32| gone.partition_point(|&x| x < g) as u32;
        let n = self.particles.len();
        let share = self.share.as_ref().expect("cut");
        let keep: Vec<bool> = (0..n).map(|k| gone.binary_search(&share.global(k)).is_err()).collect();
        // Before the ghost count changes (the own rows start after the ghosts).
        self.drop_clumps(&keep);
        let share = self.share.as_mut().expect("cut");
        let new_index = crate::particles::kept_indices(&keep);
        let mut ghost_from = vec![0usize];
        for a in 0..share.cuts.len() - 1 {
            let kept = (share.ghost_from[a]..share.ghost_from[a + 1]).filter(|&k| keep[k]).count();
            ghost_from.push(ghost_from[a] + kept);
        }
        let ghost_global = share.ghost_global.iter().filter(|&&g| gone.binary_search(&g).is_err()).map(|&g| g - below(g)).collect();
        for list in &mut share.send {
            list.retain(|&k| keep[k as usize]);
            list.iter_mut().for_each(|k| *k = new_index[*k as usize]);
        }
        share.cuts.iter_mut().for_each(|c| *c -= below(*c));
        share.bodies -= news.leaving.iter().filter(|l| l.mass != 0.0).count();
        let g0 = share.ghosts;
        if !share.ghost_bodies.is_empty() {
            crate::particles::retain_by_mask(&mut share.ghost_bodies, &keep[..g0]);
        }
        (share.ghosts, share.ghost_global, share.ghost_from) = (ghost_from.last().copied().unwrap_or(0), ghost_global, ghost_from);
        self.chunks.retain(&keep[g0..]);
        self.drop_rows(&keep);
    }

    /// The factories' turn on a world cut among ranks: each factory inserts on every rank
    /// alike, against the gathered spheres near the factories (`news`), and only the last
    /// rank, which holds the global end, keeps the new particles (the others count their ids).
    /// Returns the rows appended on this rank.
    pub(super) fn insert_across_ranks(&mut self, news: DriftNews) -> usize {
        let (mut x, mut r, mut largest) = (news.near_x, news.near_r, news.largest);
        let placed_before = x.len();
        let last = self.share.as_ref().is_some_and(|s| s.rank + 1 == s.cuts.len() - 1);
        let before = self.particles.len();
        let (mut factories, mut new, mut bodies) = (std::mem::take(&mut self.factories), Vec::new(), 0);
        for f in &mut factories {
            new.clear();
            let crowded = f.insert(self.time, &x, &r, largest, &mut new);
            for q in &new {
                let rows_before = x.len();
                match self.clump_placement(q) {
                    None => {
                        if last {
                            self.particles.push(f.material, q.radius, f.density, q.position, q.velocity, q.angular_velocity);
                        }
                        x.push(q.position);
                        r.push(q.radius);
                    }
                    Some(p) => {
                        for (c, radius) in member_spheres(&self.templates[p.template as usize], &p) {
                            x.push(c);
                            r.push(radius);
                        }
                        if last {
                            self.place_clump(f.material, p);
                        }
                    }
                }
                if !last {
                    self.particles.next_id += (x.len() - rows_before) as u32;
                }
                largest = r[rows_before..].iter().fold(largest, |a, &b| a.max(b));
            }
            bodies += new.len();
            self.note_crowded(f, crowded);
        }
        self.factories = factories;
        let share = self.share.as_mut().expect("cut");
        share.bodies += bodies;
        // Every rank counts the new rows alike: the factories moved the same everywhere.
        *share.cuts.last_mut().expect("cuts") += (x.len() - placed_before) as u32;
        self.particles.len() - before
    }
}
