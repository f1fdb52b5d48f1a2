//! The few collective operations the world's stages need, each called by every rank in
//! the same order.

/// A reduction over the ranks, element by element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reduce {
    /// The largest value.
    Max,
    /// The sum (of integers carried exactly in f64, below 2⁵³; never of physics: a
    /// sum's order would depend on the rank count).
    Sum,
}

/// Doubles for one rank, or from one.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Message {
    /// The rank it goes to, or came from.
    pub rank: usize,
    /// Its doubles.
    pub data: Vec<f64>,
}

/// The ranks' communicator.
pub trait Comm {
    /// This process's rank, 0..size.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn size(&self) -> usize;
    /// Every rank's `v` reduced element by element; the result on every rank.
    fn reduce(&self, v: &[f64], op: Reduce) -> Vec<f64>;
    /// Every rank's `v` (the same length on all), concatenated in rank order.
    fn all_gather(&self, v: &[f64]) -> Vec<f64>;
    /// Sends `out[r]` to rank r (one vector per rank, empty for none) and returns what each
    /// rank sent this one, by rank.
    fn exchange(&self, out: Vec<Vec<f64>>) -> Vec<Vec<f64>>;
    /// Sends each of `out` to its rank and receives one message from each rank of `from`,
    /// in that order: point to point between neighbours, no rank count involved (both
    /// sides must agree who sends to whom).
    fn exchange_with(&self, out: Vec<Message>, from: &[usize]) -> Vec<Message>;
    /// [`Comm::exchange`] of bytes.
    fn exchange_bytes(&self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>>;
    /// Stops every rank at once (MPI_Abort) after a failure this rank cannot share.
    fn abort(&self, code: i32) -> !;
}

/// One process alone: rank 0 of 1.
pub struct Solo;

impl Comm for Solo {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn reduce(&self, v: &[f64], _: Reduce) -> Vec<f64> {
        v.to_vec()
    }
    fn all_gather(&self, v: &[f64]) -> Vec<f64> {
        v.to_vec()
    }
    fn exchange(&self, out: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        out
    }
    fn exchange_bytes(&self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        out
    }
    fn exchange_with(&self, out: Vec<Message>, from: &[usize]) -> Vec<Message> {
        assert!(out.iter().all(|m| m.rank == 0) && from.iter().all(|&r| r == 0), "one process has no other rank");
        out
    }
    fn abort(&self, code: i32) -> ! {
        std::process::exit(code)
    }
}
