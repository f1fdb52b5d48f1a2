//! A world cut among ranks (processes under `mpirun`; `docs/cluster.md`). Each rank owns
//! a contiguous block of the global row order (the re-sort's recursive-bisection order,
//! so a block is a compact region of space) and keeps, before its own rows, ghost rows:
//! copies of the lower ranks' particles that its rows may touch before the Verlet list's
//! next rebuild. A row's list entries name lower rows, so an entry between two ranks sits
//! in the higher one's row and is evaluated there, as a thread range evaluates its cross
//! entries. Per step the ghosts' moving state goes up (lower to higher ranks) and the
//! cross entries' reactions come back down, subtracted after the rank's own terms in row
//! order: each particle's force is summed in the order one process sums it in
//! (`pair_stage/sums.rs`), so any rank count gives the same bits. A re-sort gathers the
//! world on rank 0, sorts it there as one process does, and deals it out again, cut by
//! the ranks' measured cost.

use super::chunks::Chunks;
use super::pair_stage::Cross;
use super::surface_stage::SurfaceHistories;
use super::World;
use crate::clump::{Body, Clumps, FREE, GHOST};
use crate::cluster::reach::{self, Aabb};
use crate::cluster::{self, Message, Reduce};
use crate::contact::SurfaceHistory;
use crate::math::DVec3;
use crate::neighbours::{PairEntry, SKIN_GROWTH};
use crate::particles::Particles;
use serde::{Deserialize, Serialize};

/// This rank's share of a world cut among ranks.
#[derive(Clone, Debug, Default)]
pub(super) struct Share {
    /// This rank.
    pub(super) rank: usize,
    /// Each rank's first global row, then the global row count.
    pub(super) cuts: Vec<u32>,
    /// How many ghost rows come before the own ones.
    pub(super) ghosts: usize,
    /// The global row of each ghost row, ascending.
    pub(super) ghost_global: Vec<u32>,
    /// The first ghost row copied from each rank, then the ghost count.
    pub(super) ghost_from: Vec<usize>,
    /// Per rank, the own rows (local) it keeps ghost copies of.
    pub(super) send: Vec<Vec<u32>>,
    /// The body of each ghost row that copies a clump member (by row, its clump's mass,
    /// centre and inverse inertia, sent up with it; empty when no ghost row did at the
    /// last ghost exchange).
    pub(super) ghost_bodies: Vec<Body>,
    /// How many particles (free spheres and clumps) all ranks hold.
    pub(super) bodies: usize,
    /// The largest radius of all ranks' particles at the last ghost exchange, m.
    pub(super) r_max: f64,
    /// The contact statistics this rank holds are the world's, gathered (rank 0 after a
    /// deal, until the next force evaluation): their worst particle is a global row.
    pub(super) stats_gathered: bool,
    /// This rank's busy time in contact passes since it was dealt its block, s.
    pub(super) busy: f64,
}

/// What a rank's per-step exchanges (ghost state up, cross entries down) carried, and
/// the time spent in them (waiting for slower ranks included).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Traffic {
    /// Messages sent to other ranks (non-empty ones).
    pub messages: u64,
    /// Bytes sent to other ranks.
    pub bytes: u64,
    /// Seconds in the exchanges.
    pub seconds: f64,
}

/// What a rank's per-step exchanges carried, per step, the ranks' mean.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ExchangeRates {
    /// Messages sent per step.
    pub messages: f64,
    /// Bytes sent per step.
    pub bytes: f64,
    /// Seconds per step in the exchanges (waiting for slower ranks included), s.
    pub seconds: f64,
}

/// Sends `out` (point to point, to neighbours only) and receives one message from each
/// rank of `from`, in that order, counted in `traffic`.
fn exchange_counted(out: Vec<Message>, from: &[usize], traffic: &mut Traffic) -> Vec<Message> {
    let (messages, doubles) = (out.len() as u64, out.iter().map(|m| m.data.len() as u64).sum::<u64>());
    let clock = std::time::Instant::now();
    let got = cluster::with(|c| c.exchange_with(out, from));
    *traffic = Traffic {
        messages: traffic.messages + messages,
        bytes: traffic.bytes + 8 * doubles,
        seconds: traffic.seconds + clock.elapsed().as_secs_f64(),
    };
    got
}

impl Share {
    /// This rank's first global row.
    fn lo(&self) -> u32 {
        self.cuts[self.rank]
    }

    /// The global row of local row k.
    pub(super) fn global(&self, k: usize) -> u32 {
        if k < self.ghosts {
            self.ghost_global[k]
        } else {
            self.lo() + (k - self.ghosts) as u32
        }
    }

    /// The global row of each of local rows 0..n.
    fn globals(&self, n: usize) -> Vec<u32> {
        (0..n).map(|k| self.global(k)).collect()
    }

    /// The local row of global row `g`: an own row, a ghost row, or none.
    fn local(&self, g: u32) -> Option<usize> {
        if (self.lo()..self.cuts[self.rank + 1]).contains(&g) {
            return Some(self.ghosts + (g - self.lo()) as usize);
        }
        self.ghost_global.binary_search(&g).ok()
    }

    /// The higher ranks that keep ghosts of this rank's particles (they get the ghosts'
    /// state and send back the cross entries).
    fn above(&self) -> Vec<usize> {
        (self.rank + 1..self.send.len()).filter(|&b| !self.send[b].is_empty()).collect()
    }

    /// The lower ranks whose particles this rank keeps ghosts of.
    fn below(&self) -> Vec<usize> {
        (0..self.rank).filter(|&a| self.ghost_from[a] < self.ghost_from[a + 1]).collect()
    }

    /// `stats` of this rank's `n` rows with their worst particle as a global row.
    pub(super) fn global_stats(&self, mut stats: super::ContactStats, n: usize) -> super::ContactStats {
        if !self.stats_gathered {
            stats.worst_particle = self.global(stats.worst_particle.min(n.saturating_sub(1))) as usize;
        }
        stats
    }

    /// The rank whose particle ghost row k copies.
    fn owner_of_ghost(&self, k: usize) -> usize {
        self.ghost_from.partition_point(|&f| f <= k) - 1
    }
}

/// A rank's block as it is dealt and gathered: its rows in global order, their surface
/// histories and their lasting pair contacts (by global row), and the clock.
#[derive(Default, Serialize, Deserialize)]
struct Block {
    /// The rows, in global order.
    particles: Particles,
    /// Their clumps, in the order of their rows (the rows' `clump` indexes these).
    clumps: Clumps,
    /// How many particles (free spheres and clumps) all ranks hold (dealt blocks only).
    bodies: u64,
    /// Their surface-contact histories.
    surface: Vec<Vec<SurfaceHistory>>,
    /// Their lasting pair contacts, by global row (`i` the row holding the entry).
    pairs: Vec<PairEntry>,
    /// Their surface chunks.
    chunks: Chunks,
    /// Each rank's first global row, then the count (dealt blocks only).
    cuts: Vec<u32>,
    /// The clock: simulated time (s) and steps.
    time: f64,
    step: u64,
    /// The rows' forces are those of the current state.
    forces_ready: bool,
    /// The sender's busy time since it was dealt its block, s.
    busy: f64,
    /// The sender's last contact statistics, their worst particle by global row.
    stats: super::ContactStats,
}

/// Ghost copies as they are sent up at a list rebuild: global rows and particles.
#[derive(Default, Serialize, Deserialize)]
struct GhostRows {
    /// Their global rows, ascending.
    global: Vec<u32>,
    /// The particles.
    particles: Particles,
    /// Each row's body: its clump's, a free sphere's default (empty when no row is a
    /// clump member).
    bodies: Vec<Body>,
}

/// Doubles sent up per ghost each step: x, v, ω (m, m/s, rad/s) and the contact load.
const FORWARD: usize = 10;
/// Doubles sent up after them for a clump member: its clump's centre (m) and inverse
/// inertia (1/(kg·m²)), which the pair kernel's effective mass reads.
const FORWARD_BODY: usize = 9;
/// Doubles sent down per cross entry: the partner's global row, the force on the row's
/// particle (N; its partner takes minus it), the torque on the partner (N·m), the load.
const RETURN: usize = 8;

/// A message's bytes (bincode: f64 bit patterns kept).
pub(super) fn encode<T: Serialize>(v: &T) -> Vec<u8> {
    bincode::serialize(v).expect("a block encodes")
}

/// A message from another rank; one that does not decode stops every rank.
pub(super) fn decode<T: for<'a> Deserialize<'a>>(b: &[u8]) -> T {
    bincode::deserialize(b).unwrap_or_else(|e| {
        cluster::with(|c| {
            eprintln!("error: rank {}: a message from another rank does not decode ({e})", c.rank());
            c.abort(70)
        })
    })
}

impl World {
    /// The first own row (the rows before it are ghosts; 0 in one process).
    pub(super) fn first_own(&self) -> usize {
        self.share.as_ref().map_or(0, |s| s.ghosts)
    }

    /// `v` reduced over the ranks (itself in one process).
    pub fn across_ranks(&self, v: f64, op: Reduce) -> f64 {
        self.across_ranks_each([v], op)[0]
    }

    /// Each of `v` reduced over the ranks, in one reduction (itself in one process).
    pub fn across_ranks_each<const N: usize>(&self, v: [f64; N], op: Reduce) -> [f64; N] {
        if self.share.is_none() {
            return v;
        }
        cluster::with(|c| c.reduce(&v, op)).try_into().expect("one value each")
    }

    /// What this rank's per-step exchanges carried since the last call (zero in one
    /// process); the count starts again.
    pub fn take_traffic(&mut self) -> Traffic {
        std::mem::take(&mut self.traffic)
    }

    /// What the ranks' per-step exchanges carried since the last [`World::take_traffic`],
    /// per rank and step over `steps` steps, the ranks' mean (collective on several ranks,
    /// cut or gathered; none in one process); the count starts again.
    pub fn exchange_rates(&mut self, steps: u64) -> Option<ExchangeRates> {
        let ranks = cluster::place().ranks;
        let t = self.take_traffic();
        if ranks == 1 {
            return None;
        }
        let sum = cluster::with(|c| c.reduce(&[t.messages as f64, t.bytes as f64, t.seconds], Reduce::Sum));
        let per = |x: f64| x / (ranks as f64 * steps.max(1) as f64);
        Some(ExchangeRates { messages: per(sum[0]), bytes: per(sum[1]), seconds: per(sum[2]) })
    }

    /// How many particles (free spheres and clumps) the world holds over all ranks.
    pub fn bodies_everywhere(&self) -> usize {
        self.share.as_ref().map_or_else(|| self.body_count(), |s| s.bodies)
    }

    /// How many rows (spheres, clump members among them) the world has over all ranks (its
    /// particles' in one process).
    pub fn global_rows(&self) -> usize {
        self.share.as_ref().map_or(self.particles.len(), |s| *s.cuts.last().expect("cuts") as usize)
    }

    /// How many spheres this rank owns (its ghost rows left out).
    pub fn own_sphere_count(&self) -> usize {
        self.particles.len() - self.first_own()
    }

    /// The rows this rank owns (all in one process; the rows before them are ghosts).
    pub fn own_rows(&self) -> std::ops::Range<usize> {
        self.first_own()..self.particles.len()
    }

    /// How many particles (free spheres and clumps) this rank owns.
    pub fn own_body_count(&self) -> usize {
        let first = self.first_own();
        self.particles.clump[first..].iter().filter(|&&c| c == crate::clump::FREE).count() + self.clumps.len()
    }

    /// Cuts the world among the ranks (collective; nothing in one process): rank 0 holds
    /// it whole, the others hold no particles but the same surfaces, materials and
    /// settings. The rows are cut into one block per rank at surface-chunk bounds, by
    /// `cost` (per row, s; equal numbers of rows when none), each rank gets its block and
    /// then its ghost rows. Refuses (on every rank) what cannot be cut yet.
    pub fn deal(&mut self, cost: Option<&[f64]>) -> Result<(), String> {
        let cluster::Place { rank, ranks: size } = cluster::place();
        if size == 1 {
            return Ok(());
        }
        if self.share.is_some() {
            return Err("the world is cut among the ranks already (gather it first)".into());
        }
        let settings = self.settings_digest();
        if cluster::with(|c| c.all_gather(&[settings])).iter().any(|&d| d.to_bits() != settings.to_bits()) {
            return Err("the ranks built different worlds (time step, gravity, materials, pair laws, surfaces or clump templates differ): every rank must build the same one".into());
        }
        // What insertions, removals, re-sorts and restores keep (`ordering.rs`).
        assert!(rank > 0 || self.clumps_whole_in_row_order(), "a clump's members are not consecutive rows");
        let mut out = vec![Vec::new(); size];
        if rank == 0 {
            let n = self.particles.len();
            self.chunks.fit(&self.particles.member);
            let cuts = cut(&self.chunks, size, cost);
            // The clumps before each row (a cut falls between clumps: `chunks.rs`).
            let p = &self.particles;
            let mut clumps_before = vec![0u32];
            for i in 0..n {
                clumps_before.push(clumps_before[i] + (p.clump[i] != FREE && p.member[i] == 0) as u32);
            }
            let bodies = self.body_count() as u64;
            let identity: Vec<u32> = (0..n as u32).collect();
            let mut pairs = self.pair_history.entries_by_id(&self.neighbours, &identity);
            pairs.sort_unstable_by_key(|e| e.i);
            let mut surface = self.surface_stage.history.to_lists();
            surface.resize(n, Vec::new());
            for (r, o) in out.iter_mut().enumerate() {
                let (lo, hi) = (cuts[r], cuts[r + 1]);
                let rows: Vec<u32> = (lo..hi).collect();
                let (a, b) = (pairs.partition_point(|e| e.i < lo), pairs.partition_point(|e| e.i < hi));
                let (c_lo, c_hi) = (clumps_before[lo as usize], clumps_before[hi as usize]);
                let mut particles = self.particles.pick(&rows);
                particles.clump.iter_mut().filter(|c| **c != FREE).for_each(|c| *c -= c_lo);
                *o = encode(&Block {
                    particles,
                    clumps: self.clumps.slice(c_lo as usize..c_hi as usize),
                    bodies,
                    surface: surface[lo as usize..hi as usize].to_vec(),
                    pairs: pairs[a..b].to_vec(),
                    chunks: self.chunks.slice(lo, hi),
                    cuts: cuts.clone(),
                    time: self.time,
                    step: self.step,
                    forces_ready: self.forces_ready,
                    ..Block::default()
                });
            }
        }
        let incoming = cluster::with(|c| c.exchange_bytes(out));
        let block: Block = decode(&incoming[0]);
        self.particles = block.particles;
        self.clumps = block.clumps;
        self.surface_stage.history = SurfaceHistories::from_lists(block.surface);
        self.chunks = block.chunks;
        (self.time, self.step, self.forces_ready) = (block.time, block.step, block.forces_ready);
        if rank > 0 {
            self.stats = super::ContactStats::default();
        }
        let stats_gathered = rank == 0;
        self.share = Some(Share {
            rank,
            cuts: block.cuts,
            ghost_from: vec![0; size + 1],
            send: vec![Vec::new(); size],
            stats_gathered,
            bodies: block.bodies as usize,
            ..Share::default()
        });
        self.exchange_ghosts(block.pairs);
        self.index_clump_rows();
        Ok(())
    }

    /// Gathers the world whole on rank 0 in global row order (collective; the other ranks
    /// are left with no particles, and no world is cut any more). Returns, on rank 0, each
    /// row's cost: its rank's busy time over its rank's rows.
    pub fn gather(&mut self) -> Vec<f64> {
        let Some(share) = self.share.take() else { return Vec::new() };
        let (n, g) = (self.particles.len(), share.ghosts);
        let global = share.globals(n);
        let own: Vec<u32> = (g as u32..n as u32).collect();
        let mut surface = self.surface_stage.history.to_lists();
        surface.resize(n, Vec::new());
        let pairs = self.pair_history.entries_by_id(&self.neighbours, &global);
        let block = Block {
            particles: self.particles.pick(&own),
            clumps: std::mem::take(&mut self.clumps),
            surface: surface.split_off(g),
            pairs: pairs.into_iter().filter(|e| e.i >= share.lo()).collect(),
            chunks: std::mem::take(&mut self.chunks),
            busy: share.busy,
            stats: share.global_stats(self.stats, n),
            ..Block::default()
        };
        let mut out = vec![Vec::new(); share.cuts.len() - 1];
        out[0] = encode(&block);
        let incoming = cluster::with(|c| c.exchange_bytes(out));
        let (mut particles, mut surface, mut pairs, mut cost) = (Particles::default(), Vec::new(), Vec::new(), Vec::new());
        let (mut chunks, mut clumps) = (Chunks::default(), Clumps::default());
        let mut stats = super::ContactStats::default();
        particles.next_id = self.particles.next_id;
        if share.rank == 0 {
            for b in incoming.iter().map(|b| decode::<Block>(b)) {
                let rows = b.particles.len();
                cost.extend(std::iter::repeat_n(b.busy / rows.max(1) as f64, rows));
                join_bodies((&mut particles, &mut clumps), (b.particles, b.clumps));
                chunks.join(&b.chunks);
                stats.join(b.stats);
                surface.extend(b.surface);
                pairs.extend(b.pairs);
            }
        }
        let n = particles.len();
        self.particles = particles;
        self.clumps = clumps;
        self.chunks = chunks;
        self.stats = stats;
        self.surface_stage.history = SurfaceHistories::from_lists(surface);
        self.pair_history.set_entries(&mut self.neighbours, n, pairs);
        self.neighbours.fastest_of_all = 0.0;
        self.index_clump_rows();
        cost
    }

    /// Before a contact pass of a world cut among ranks (collective): when `regroup`, the
    /// world gathered on rank 0, re-sorted there when `sort`, its chunks regrouped, and
    /// dealt again by the measured cost; else new ghost rows when any rank's Verlet list is
    /// stale, else the ghosts' moving state sent up.
    pub(super) fn ranks_before_pass(&mut self, sort: bool, regroup: bool) {
        if regroup {
            let mut cost = self.gather();
            if sort {
                if let Some(order) = self.sort_particles() {
                    crate::particles::permute_by(&mut cost, &order);
                }
            }
            self.chunks = Chunks::even(&self.particles.member);
            let cost = cost.iter().any(|&c| c > 0.0).then_some(&cost[..]);
            self.deal(cost).expect("a world that was dealt deals again");
            return;
        }
        // Each rank looks at its own rows: every rank grows a particle's skin as its owner
        // does (`VerletList::fastest_of_all`), so the owner's look covers every copy.
        let own = self.own_rows();
        let stale = !own.is_empty() && self.neighbours.stale(&self.particles.position, &[(own.start, own.end)]);
        let n = self.particles.len();
        // Otherwise the ghosts are current: their state went up after the drift (`share_flow`).
        if self.across_ranks(stale as u8 as f64, Reduce::Max) > 0.0 {
            let share = self.share.as_ref().expect("cut");
            let global = share.globals(n);
            let pairs = self.pair_history.entries_by_id(&self.neighbours, &global);
            self.exchange_ghosts(pairs);
        }
    }

    /// New ghost rows (collective): each rank sends every higher rank its particles within
    /// the list's longest reach (2 r_max + the largest skin) of that rank's own particles:
    /// of the boxes around runs of its rows ([`crate::cluster::reach`]), which each rank
    /// sends the lower ranks whose box is within reach of its own. The ghosts go before
    /// the own rows, by rank and so by global row; `pairs` (by global row) become the
    /// lasting contacts of the new rows, and the list is left to be rebuilt.
    fn exchange_ghosts(&mut self, pairs: Vec<PairEntry>) {
        let share = self.share.as_mut().expect("a world cut among ranks");
        let (rank, size) = (share.rank, share.cuts.len() - 1);
        let (g0, n) = (share.ghosts, self.particles.len());
        let p = &self.particles;
        // The last rank takes the factories' new particles: it keeps ghosts near their regions too.
        let inlets: Vec<Aabb> = if rank + 1 == size { self.factories.iter().map(|f| inlet_box(f, 0.0)).collect() } else { Vec::new() };
        let own_box = Aabb::around(&p.position[g0..]);
        let mine = inlets.iter().fold(own_box, |b, &i| b.union(i));
        let r_max = p.radius[g0..].iter().copied().chain(self.factories.iter().map(|f| f.radius.max())).fold(0.0f64, f64::max);
        let r_min = p.radius[g0..].iter().fold(f64::INFINITY, |a, &b| a.min(b));
        let fastest = p.velocity[g0..].iter().fold(0.0f64, |a, v| a.max(v.length()));
        let radii = cluster::with(|c| c.reduce(&[r_max, -r_min, fastest, self.neighbours.skin], Reduce::Max));
        // The list's rebuild follows in this step's pass, with these velocities.
        self.neighbours.fastest_of_all = radii[2];
        share.r_max = radii[0];
        // One base skin on every rank (a ghost's skin is its owner's): the one set, else the
        // default one process takes (`PairHistories::refresh`) from all ranks' radii.
        if radii[3] > 0.0 {
            self.neighbours.skin = radii[3];
        } else if radii[1].is_finite() {
            self.neighbours.skin = 0.4 * -radii[1];
        }
        let reach = (2.0 * radii[0] + SKIN_GROWTH * self.neighbours.skin) * (1.0 + 1e-9);
        let boxes = cluster::with(|c| c.all_gather(&mine.to_array()));
        let block = |r: usize| Aabb::from_slice(&boxes[6 * r..]);
        // This rank's run boxes to the lower ranks within reach (empty blocks have none).
        let mut runs = reach::run_boxes(&p.position[g0..]);
        inlets.iter().for_each(|b| runs.extend(b.to_array()));
        let within = |a: usize| (g0 < n || !inlets.is_empty()) && block(a).gap2(mine) <= reach * reach;
        let to_lower = (0..size).map(|a| if a < rank && within(a) { runs.clone() } else { Vec::new() }).collect();
        let runs_above = cluster::with(|c| c.exchange(to_lower));
        let mut send = vec![Vec::new(); size];
        let mut out = vec![Vec::new(); size];
        for b in rank + 1..size {
            if runs_above[b].is_empty() {
                continue;
            }
            let (near, theirs) = (reach::Near::new(&runs_above[b], reach), block(b));
            let close = |x: DVec3| theirs.gap2(Aabb { lo: x, hi: x }) <= reach * reach && near.holds(x);
            let rows: Vec<u32> = (g0..n).filter(|&k| close(p.position[k])).map(|k| k as u32).collect();
            if !rows.is_empty() {
                let members = rows.iter().any(|&k| p.clump[k as usize] != FREE);
                let body = |k: u32| match p.clump[k as usize] {
                    FREE => Body::default(),
                    c => self.clumps.body(c as usize),
                };
                out[b] = encode(&GhostRows {
                    global: rows.iter().map(|&k| share.global(k as usize)).collect(),
                    particles: p.pick(&rows),
                    bodies: if members { rows.iter().map(|&k| body(k)).collect() } else { Vec::new() },
                });
            }
            send[b] = rows;
        }
        let incoming = cluster::with(|c| c.exchange_bytes(out));
        let mut rows = Particles::default();
        let (mut ghost_global, mut ghost_from, mut bodies) = (Vec::new(), vec![0], Vec::new());
        for (a, bytes) in incoming.iter().enumerate() {
            if a < rank && !bytes.is_empty() {
                let got: GhostRows = decode(bytes);
                ghost_global.extend(got.global);
                bodies.resize(rows.len(), Body::default());
                bodies.extend(got.bodies);
                rows.append(got.particles);
            }
            ghost_from.push(ghost_global.len());
        }
        let g = rows.len();
        // A ghost member's clump is another rank's: its body came with it.
        rows.clump.iter_mut().filter(|c| **c != FREE).for_each(|c| *c = GHOST);
        if !bodies.is_empty() {
            bodies.resize(g, Body::default());
        }
        let own: Vec<u32> = (g0 as u32..n as u32).collect();
        let own = self.particles.pick(&own);
        rows.next_id = own.next_id;
        rows.append(own);
        self.particles = rows;
        self.surface_stage.history.replace_leading(g0, g);
        // Own rows move from g0.. to g..: their partners' ghost rows and own rows alike.
        for list in &mut send {
            for k in list.iter_mut() {
                *k = (*k as usize - g0 + g) as u32;
            }
        }
        (share.ghosts, share.ghost_global, share.ghost_from, share.send, share.ghost_bodies) = (g, ghost_global, ghost_from, send, bodies);
        let local = |r: u32| share.local(r).map_or(u32::MAX, |k| k as u32);
        let pairs = pairs.into_iter().map(|e| PairEntry { i: local(e.i), j: local(e.j), history: e.history }).collect();
        // Owners check their own rows' drift (`ranks_before_pass`); a ghost's skin is its owner's.
        let n = self.particles.len();
        self.pair_history.set_entries(&mut self.neighbours, n, pairs);
    }

    /// Sends the ghosts' moving state up (collective): x, v, ω and contact load of every
    /// own row a higher rank keeps a copy of (a clump member's also its clump's centre and
    /// inverse inertia), written into its ghost rows.
    pub(super) fn forward_ghosts(&mut self) {
        let share = self.share.as_ref().expect("a world cut among ranks");
        let p = &self.particles;
        let out = share
            .above()
            .into_iter()
            .map(|b| {
                let mut data = Vec::with_capacity(FORWARD * share.send[b].len());
                for &k in &share.send[b] {
                    let k = k as usize;
                    data.extend(
                        p.position[k].to_array().into_iter().chain(p.velocity[k].to_array()).chain(p.angular_velocity[k].to_array()),
                    );
                    data.push(p.contact_load[k]);
                    if p.clump[k] != FREE {
                        let c = p.clump[k] as usize;
                        data.extend(self.clumps.position[c].to_array().into_iter().chain(self.clumps.inverse_inertia[c].0));
                    }
                }
                Message { rank: b, data }
            })
            .collect();
        let share = self.share.as_mut().expect("a world cut among ranks");
        let incoming = exchange_counted(out, &share.below(), &mut self.traffic);
        let p = &mut self.particles;
        for got in incoming {
            let (a, mut d) = (got.rank, &got.data[..]);
            for k in share.ghost_from[a]..share.ghost_from[a + 1] {
                p.position[k] = DVec3::new(d[0], d[1], d[2]);
                p.velocity[k] = DVec3::new(d[3], d[4], d[5]);
                p.angular_velocity[k] = DVec3::new(d[6], d[7], d[8]);
                p.contact_load[k] = d[9];
                d = &d[FORWARD..];
                if p.clump[k] == GHOST {
                    let b = &mut share.ghost_bodies[k];
                    b.position = DVec3::new(d[0], d[1], d[2]);
                    b.inverse_inertia.0.copy_from_slice(&d[3..9]);
                    d = &d[FORWARD_BODY..];
                }
            }
        }
    }

    /// Sends this rank's non-empty surface chunks (`mine`, as doubles) to rank 0
    /// (collective, point to point); returns, on rank 0, those of the other ranks,
    /// ascending (nothing elsewhere).
    pub(super) fn chunks_to_rank0(&mut self, mine: Vec<f64>) -> Vec<Vec<f64>> {
        let share = self.share.as_ref().expect("a world cut among ranks");
        let (out, from): (Vec<Message>, Vec<usize>) = if share.rank == 0 {
            (Vec::new(), (1..share.cuts.len() - 1).collect())
        } else {
            (vec![Message { rank: 0, data: mine }], Vec::new())
        };
        exchange_counted(out, &from, &mut self.traffic).into_iter().map(|m| m.data).collect()
    }

    /// After a contact pass's pair stage (collective): the cross entries that name ghost
    /// rows go down to their particles' ranks, and those from the higher ranks are taken
    /// off this rank's particles, ranks ascending, each rank's in its row order (after
    /// this rank's own terms: the order one process sums in). `published` holds each
    /// thread range's cross entries, in row order.
    pub(super) fn return_cross(&mut self, published: &[Vec<Cross>]) {
        let Some(share) = &self.share else { return };
        let g = share.ghosts;
        // One message to each rank this one keeps ghosts of, empty ones too (it waits for it).
        let below = share.below();
        let mut out: Vec<Message> = below.iter().map(|&rank| Message { rank, data: Vec::new() }).collect();
        for c in published.iter().flatten().filter(|c| (c.j as usize) < g) {
            let to = below.binary_search(&share.owner_of_ghost(c.j as usize)).expect("a ghost's owner is a lower rank");
            let v = &mut out[to].data;
            v.push(share.global(c.j as usize) as f64);
            v.extend(c.c[0].to_array().into_iter().chain(c.c[2].to_array()));
            v.push(c.l[1]);
        }
        // From the higher ranks, ascending (`above`'s order).
        let incoming = exchange_counted(out, &share.above(), &mut self.traffic);
        let p = &mut self.particles;
        for got in incoming {
            for d in got.data.chunks_exact(RETURN) {
                let k = g + (d[0] as u32 - share.lo()) as usize;
                p.force[k] -= DVec3::new(d[1], d[2], d[3]);
                p.torque[k] += DVec3::new(d[4], d[5], d[6]);
                p.contact_load[k] += d[7];
            }
        }
    }
}

impl World {
    /// A digest of what every rank must have built alike: the time step, gravity, the
    /// re-sort interval, the materials, the pair laws, the surfaces (names and poses now)
    /// and the clump templates, as a double (for an all-gather).
    fn settings_digest(&self) -> f64 {
        let mut h = crate::digest::Fnv1a::default();
        let mut eat = |b: &[u8]| h.write(b);
        eat(&self.dt.to_le_bytes());
        self.gravity.to_array().iter().for_each(|g| eat(&g.to_le_bytes()));
        eat(&self.sort_interval.to_le_bytes());
        for m in &self.materials {
            eat(m.name.as_bytes());
            [m.density, m.youngs_modulus, m.poisson_ratio].iter().for_each(|x| eat(&x.to_le_bytes()));
        }
        eat(format!("{:?}", self.pairs).as_bytes());
        for s in &self.surfaces.surfaces {
            eat(s.name.as_bytes());
            eat(format!("{:?}", s.pose).as_bytes());
        }
        eat(format!("{:?}", self.templates).as_bytes());
        // The top 12 bits cleared: a finite double whatever the hash.
        f64::from_bits(h.finish() >> 12)
    }
}

/// `from`'s rows and clumps after `to`'s (a later block of the global row order), its
/// members' clump indices shifted past the clumps already there.
pub(super) fn join_bodies(to: (&mut Particles, &mut Clumps), from: (Particles, Clumps)) {
    let (mut particles, clumps) = from;
    let before = to.1.len() as u32;
    particles.clump.iter_mut().filter(|c| **c != FREE).for_each(|c| *c += before);
    to.1.append(clumps);
    to.0.append(particles);
}

/// Block boundaries of the rows of `chunks` among `ranks`: equal shares of the cost (per
/// row; equal numbers of rows without it), each boundary a chunk bound (a chunk then lies
/// in one rank), ascending, first 0, last n.
fn cut(chunks: &Chunks, ranks: usize, cost: Option<&[f64]>) -> Vec<u32> {
    let (n, bounds) = (chunks.rows(), chunks.bounds_from(0));
    let mut cuts = vec![0u32];
    let mut rows_before = Vec::with_capacity(n + 1);
    let mut s = 0.0;
    rows_before.push(0.0);
    for k in 0..n {
        s += cost.map_or(1.0, |c| c[k]);
        rows_before.push(s);
    }
    for t in 1..ranks {
        let target = s * t as f64 / ranks as f64;
        let row = rows_before.partition_point(|&c| c < target).min(n);
        let aligned = crate::parallel::ranges::round_chunk(row, &bounds) as u32;
        cuts.push(aligned.max(*cuts.last().expect("one")));
    }
    cuts.push(n as u32);
    cuts
}

/// The box a factory places particles in, grown by its largest radius and `margin` (m).
pub(super) fn inlet_box(f: &crate::insertion::Factory, margin: f64) -> Aabb {
    let (lo, hi) = f.region.aabb();
    let r = DVec3::splat(f.radius.max() + margin);
    Aabb { lo: lo - r, hi: hi + r }
}
