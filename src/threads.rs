//! Work split into contiguous particle ranges, one per pool thread: range r always runs on
//! thread r, so that it finds its particles in the cache of the core that touched them
//! last, and so that a range that waits for another never has that one queued behind it.

use std::sync::Mutex;

/// Runs `task(r, part)` for each part r on pool thread r and returns the results in part
/// order (thread t runs parts t, t + T, … when there are more parts than the T threads).
/// One part runs on the calling thread, without waking the pool.
///
/// A part may wait for lower parts (see [`wait_for`]): each runs on a thread of its own
/// and never inside another part's wait, so the lowest unfinished one always progresses.
/// (With `par_iter` a waiting part could run a higher one nested in its wait, through
/// `rayon::yield_now`, which then waited on it for ever.)
pub fn on_threads<P: Send, R: Send>(parts: Vec<P>, task: impl Fn(usize, P) -> R + Sync) -> Vec<R> {
    if parts.len() <= 1 {
        return parts
            .into_iter()
            .enumerate()
            .map(|(r, p)| task(r, p))
            .collect();
    }
    let n = parts.len();
    let slots: Vec<Mutex<Option<P>>> = parts.into_iter().map(|p| Mutex::new(Some(p))).collect();
    let mut done: Vec<(usize, R)> = rayon::broadcast(|ctx| {
        let (t, threads) = (ctx.index(), ctx.num_threads());
        (t..n)
            .step_by(threads)
            .map(|r| {
                let part = slots[r]
                    .lock()
                    .ok()
                    .and_then(|mut s| s.take())
                    .expect("each part runs once");
                (r, task(r, part))
            })
            .collect::<Vec<_>>()
    })
    .into_iter()
    .flatten()
    .collect();
    done.sort_unstable_by_key(|d| d.0);
    done.into_iter().map(|d| d.1).collect()
}

/// Spins (yielding the core to the system, not to other pool work) until `ready()`.
pub fn wait_for(ready: impl Fn() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        spins += 1;
        if spins < 64 {
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Each part runs once, on thread (part mod threads), and the results come in part order.
    #[test]
    fn parts_run_once_in_order_on_their_thread() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let out = pool.install(|| {
            on_threads((0..7).collect(), |r, p: usize| {
                (r, p, rayon::current_thread_index())
            })
        });
        assert_eq!(out.len(), 7);
        for (k, (r, p, t)) in out.into_iter().enumerate() {
            assert_eq!((r, p, t), (k, k, Some(k % 3)));
        }
    }

    /// Parts that each wait for all lower ones finish, with more threads than cores, many
    /// times over (a part run nested in another's wait would hang this test).
    #[test]
    fn parts_waiting_for_lower_ones_finish() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(8)
            .build()
            .unwrap();
        for _ in 0..200 {
            let finished = AtomicUsize::new(0);
            let order = pool.install(|| {
                on_threads((0..8).collect(), |r, _: usize| {
                    wait_for(|| finished.load(Ordering::Acquire) == r);
                    finished.fetch_add(1, Ordering::Release)
                })
            });
            assert_eq!(order, (0..8).collect::<Vec<_>>());
        }
    }
}
