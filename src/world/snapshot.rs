//! A world cut among ranks seen whole on rank 0 for writing frames and statistics,
//! without cutting it again (`docs/cluster.md`): every rank sends rank 0 its own rows,
//! its clumps and its contact statistics, rank 0 writes from them in global row order as
//! one process would, and every rank then takes back its block, ghosts and lists as they
//! were. A checkpoint, which needs the histories too, gathers the world itself
//! ([`World::gather`]).

use super::ranks::{decode, encode, join_bodies};
use super::{ContactStats, World};
use crate::clump::Clumps;
use crate::cluster;
use crate::particles::Particles;
use serde::{Deserialize, Serialize};

/// What a rank sends rank 0 for a snapshot.
#[derive(Default, Serialize, Deserialize)]
struct Rows {
    /// Its own rows, in global order.
    particles: Particles,
    /// Its clumps, in the order of their rows.
    clumps: Clumps,
    /// Its last contact statistics, their worst particle by global row.
    stats: ContactStats,
}

impl World {
    /// Runs `f` on the world as one process holds it: on a world cut among ranks
    /// (collective), rank 0's `f` sees every rank's particles and clumps in global row
    /// order and the world's contact statistics, the other ranks' `f` sees none; after
    /// it each rank holds its block again, untouched. `f` must not step the world, read
    /// its neighbour lists or histories (those stay the block's) or reduce across ranks
    /// (the world looks uncut to it).
    pub fn with_rows_on_rank0<R>(&mut self, f: impl FnOnce(&mut World) -> R) -> R {
        let Some(share) = self.share.take() else { return f(self) };
        let n = self.particles.len();
        let own: Vec<u32> = (share.ghosts as u32..n as u32).collect();
        let mine = Rows { particles: self.particles.pick(&own), clumps: self.clumps.clone(), stats: share.global_stats(self.stats, n) };
        let mut out = vec![Vec::new(); share.cuts.len() - 1];
        out[0] = encode(&mine);
        let incoming = cluster::with(|c| c.exchange_bytes(out));
        let mut all = Rows::default();
        all.particles.next_id = self.particles.next_id;
        if share.rank == 0 {
            for b in incoming.into_iter().map(|b| decode::<Rows>(&b)) {
                join_bodies((&mut all.particles, &mut all.clumps), (b.particles, b.clumps));
                all.stats.join(b.stats);
            }
        }
        let block = (
            std::mem::replace(&mut self.particles, all.particles),
            std::mem::replace(&mut self.clumps, all.clumps),
            std::mem::replace(&mut self.stats, all.stats),
        );
        self.index_clump_rows();
        let r = f(self);
        (self.particles, self.clumps, self.stats) = block;
        self.share = Some(share);
        self.index_clump_rows();
        r
    }
}
