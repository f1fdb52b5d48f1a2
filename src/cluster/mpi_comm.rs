//! The communicator over MPI (the `mpi` crate on the system's OpenMPI), used from the
//! thread that started it (funnelled threading).

use super::comm::{Comm, Message, Reduce};
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::traits::*;

/// MPI's world communicator, and the environment it lives in (finalized on drop).
pub struct MpiComm {
    world: mpi::topology::SimpleCommunicator,
    _universe: mpi::environment::Universe,
}

impl MpiComm {
    /// Initializes MPI with funnelled threading (None when it was initialized already).
    pub fn start() -> Option<Self> {
        let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Funneled)?;
        Some(MpiComm { world: universe.world(), _universe: universe })
    }

    /// Sends `out[r]` to rank r, with the counts exchanged first.
    fn all_to_all<T: Equivalence + Default + Clone>(&self, out: Vec<Vec<T>>) -> Vec<Vec<T>> {
        let n = self.size();
        assert_eq!(out.len(), n, "one vector per rank");
        let counts: Vec<i32> = out.iter().map(|v| i32::try_from(v.len()).expect("a message under 2^31 elements")).collect();
        let mut incoming = vec![0i32; n];
        self.world.all_to_all_into(&counts[..], &mut incoming[..]);
        let offsets = |c: &[i32]| c.iter().scan(0i32, |s, &k| Some(std::mem::replace(s, *s + k))).collect::<Vec<i32>>();
        let (sd, rd) = (offsets(&counts), offsets(&incoming));
        let flat: Vec<T> = out.into_iter().flatten().collect();
        let mut recv = vec![T::default(); incoming.iter().map(|&c| c as usize).sum()];
        {
            let send = Partition::new(&flat[..], &counts[..], &sd[..]);
            let mut into = PartitionMut::new(&mut recv[..], &incoming[..], &rd[..]);
            self.world.all_to_all_varcount_into(&send, &mut into);
        }
        let mut rest = &recv[..];
        incoming
            .iter()
            .map(|&c| {
                let (a, b) = rest.split_at(c as usize);
                rest = b;
                a.to_vec()
            })
            .collect()
    }
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }
    fn size(&self) -> usize {
        self.world.size() as usize
    }
    fn reduce(&self, v: &[f64], op: Reduce) -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        let op = match op {
            Reduce::Max => SystemOperation::max(),
            Reduce::Sum => SystemOperation::sum(),
        };
        self.world.all_reduce_into(v, &mut out[..], op);
        out
    }
    fn all_gather(&self, v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; v.len() * self.size()];
        self.world.all_gather_into(v, &mut out[..]);
        out
    }
    fn exchange(&self, out: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        self.all_to_all(out)
    }
    fn exchange_with(&self, out: Vec<Message>, from: &[usize]) -> Vec<Message> {
        mpi::request::scope(|scope| {
            // Sends posted first, so that two ranks sending each other do not wait on each other.
            let _sent: Vec<_> = out
                .iter()
                .map(|m| mpi::request::WaitGuard::from(self.world.process_at_rank(m.rank as i32).immediate_send(scope, &m.data[..])))
                .collect();
            from.iter().map(|&r| Message { rank: r, data: self.world.process_at_rank(r as i32).receive_vec::<f64>().0 }).collect()
        })
    }
    fn exchange_bytes(&self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        // As 64-bit words, the length first: byte messages (MPI_UINT8_T) came truncated
        // from OpenMPI 4.1's Alltoallv with the `mpi` crate 0.8, words do not.
        let words = out
            .into_iter()
            .map(|b| {
                let mut w = Vec::with_capacity(1 + b.len().div_ceil(8));
                w.push(b.len() as u64);
                w.extend(b.chunks(8).map(|c| {
                    let mut a = [0u8; 8];
                    a[..c.len()].copy_from_slice(c);
                    u64::from_le_bytes(a)
                }));
                w
            })
            .collect();
        self.all_to_all::<u64>(words)
            .into_iter()
            .map(|w| match w.split_first() {
                Some((&len, rest)) => rest.iter().flat_map(|x| x.to_le_bytes()).take(len as usize).collect(),
                None => Vec::new(),
            })
            .collect()
    }
    fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }
}
