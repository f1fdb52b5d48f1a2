//! Work split into contiguous particle ranges, one per thread of a team that stays awake
//! between the passes of a step: range r always runs on team thread r, so that it finds
//! its particles in the cache of the core that touched them last, a range that waits for
//! another never has that one queued behind it, and a pass starts without a thread pool's
//! job queue or wake-up. The helpers spin for `SPIN` after each pass (OpenMP's active
//! wait, bounded), then park. Faster than handing each pass to rayon's `broadcast`
//! (`docs/performance.md`, "thread team").

use std::cell::{Cell, RefCell, UnsafeCell};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{JoinHandle, Thread};
use std::time::{Duration, Instant};

/// How long an idle team thread spins for the next pass before it parks.
const SPIN: Duration = Duration::from_micros(500);

/// Runs `task(r, part)` for each part r on team thread r mod T and returns the results in
/// part order; T is the thread count in effect (rayon's, as set by the CLI's `--threads`).
/// Team thread 0 is the caller; one part runs there without waking anyone. Tasks must
/// not call into rayon (the helpers are not its workers).
///
/// A part may wait for lower parts (see [`wait_for`]): each runs after the lower parts of
/// its thread and never inside another part's wait, so the lowest unfinished one always
/// progresses. It may wait for higher parts only when there are no more parts than
/// threads (each part on a thread of its own), as the contact pass's ranges are
/// ([`crate::parallel::ranges::threads_for`]).
pub fn on_threads<P: Send, R: Send>(parts: Vec<P>, task: impl Fn(usize, P) -> R + Sync) -> Vec<R> {
    let n = parts.len();
    let threads = rayon::current_num_threads().min(n);
    if threads <= 1 {
        return parts.into_iter().enumerate().map(|(r, p)| task(r, p)).collect();
    }
    let slots: Vec<Mutex<(Option<P>, Option<R>)>> = parts.into_iter().map(|p| Mutex::new((Some(p), None))).collect();
    let job = |member: usize| {
        for r in (member..n).step_by(threads) {
            let part = slots[r].lock().ok().and_then(|mut s| s.0.take()).expect("each part runs once");
            let out = task(r, part);
            if let Ok(mut s) = slots[r].lock() {
                s.1 = Some(out);
            }
        }
    };
    TEAM.with(|team| {
        let mut team = team.borrow_mut();
        if team.as_ref().is_none_or(|t| t.helpers.len() + 1 != threads) {
            *team = None;
            *team = Some(Team::new(threads - 1));
        }
        team.as_ref().expect("just made").run(&job);
    });
    slots.into_iter().map(|s| s.into_inner().ok().and_then(|s| s.1).expect("each part ran")).collect()
}

/// Spins (yielding the core to the system after a while) until `ready()`.
pub fn wait_for(ready: impl Fn() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        spins += 1;
        if spins < 4096 {
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

thread_local! {
    /// The calling thread's team (made on first use, ended with the thread).
    static TEAM: RefCell<Option<Team>> = const { RefCell::new(None) };
    /// This thread's index in the team it serves (0: a caller).
    static MEMBER: Cell<usize> = const { Cell::new(0) };
}

/// This thread's index in its team: 0 for a caller, r for helper r.
pub fn member() -> usize {
    MEMBER.with(Cell::get)
}

/// A job as the helpers see it: a pointer to the caller's closure, valid while the
/// caller waits in [`Team::run`].
type Job = *const (dyn Fn(usize) + Sync);

/// What the caller and its helpers share.
struct Shared {
    /// Bumped by the caller to start a job.
    epoch: AtomicU64,
    /// The current job (written by the caller before the bump, read by helpers after).
    job: UnsafeCell<Option<Job>>,
    /// Helpers done with the current job.
    done: AtomicUsize,
    /// A helper's part panicked.
    panicked: AtomicBool,
    /// The team is ending.
    quit: AtomicBool,
}

// SAFETY: `job` is written only by the caller while no helper reads it (between a job's
// completion, all helpers counted in `done`, and the next bump of `epoch`, which orders
// the write before the helpers' reads).
unsafe impl Sync for Shared {}
// SAFETY: as for `Sync`: the only non-`Send` part is the `UnsafeCell` of `job`, whose
// accesses the epoch orders.
unsafe impl Send for Shared {}

/// Helper threads 1..=k of a caller, spinning between jobs.
struct Team {
    shared: Arc<Shared>,
    helpers: Vec<(Thread, JoinHandle<()>)>,
}

impl Team {
    fn new(k: usize) -> Self {
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            job: UnsafeCell::new(None),
            done: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            quit: AtomicBool::new(false),
        });
        let helpers = (1..=k)
            .map(|member| {
                let s = Arc::clone(&shared);
                let h = std::thread::Builder::new()
                    .name(format!("sypka-{member}"))
                    .spawn(move || helper(member, &s))
                    .expect("cannot start a worker thread");
                (h.thread().clone(), h)
            })
            .collect();
        Team { shared, helpers }
    }

    /// Runs `job(0)` here and `job(m)` on helper m, and returns when all are done
    /// (re-raising a helper's panic).
    fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        let s = &*self.shared;
        // SAFETY: the helpers are idle (the last job completed), so none reads `job`; the
        // pointer outlives its use, as this function waits for every helper below, also
        // when job(0) panics (the guard).
        unsafe {
            *s.job.get() = Some(std::mem::transmute::<&(dyn Fn(usize) + Sync), &'static (dyn Fn(usize) + Sync)>(job) as Job);
        }
        s.done.store(0, Ordering::Relaxed);
        s.epoch.fetch_add(1, Ordering::Release);
        for (t, _) in &self.helpers {
            t.unpark();
        }
        struct WaitAll<'a>(&'a Shared, usize);
        impl Drop for WaitAll<'_> {
            fn drop(&mut self) {
                wait_for(|| self.0.done.load(Ordering::Acquire) == self.1);
            }
        }
        let guard = WaitAll(s, self.helpers.len());
        job(0);
        drop(guard);
        if s.panicked.swap(false, Ordering::Relaxed) {
            resume_unwind(Box::new("a worker thread panicked"));
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.quit.store(true, Ordering::Release);
        for (t, _) in &self.helpers {
            t.unpark();
        }
        for (_, h) in self.helpers.drain(..) {
            let _ = h.join();
        }
    }
}

/// A helper's life: wait for a new epoch (spinning for [`SPIN`], then parked), run its
/// share of the job, count itself done.
fn helper(member: usize, s: &Shared) {
    MEMBER.with(|m| m.set(member));
    let mut seen = 0;
    loop {
        let idle = Instant::now();
        let mut spins = 0u32;
        loop {
            let e = s.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            if s.quit.load(Ordering::Acquire) {
                return;
            }
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(256) || idle.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::park();
            }
        }
        // SAFETY: the caller wrote the job before bumping the epoch (Acquire above) and
        // keeps it alive until this helper is counted done.
        let job = unsafe { (*s.job.get()).expect("a job comes with its epoch") };
        // SAFETY: `job` points at the caller's closure, alive until every helper is counted
        // done (the caller waits on `done` before returning).
        if catch_unwind(AssertUnwindSafe(|| unsafe { (*job)(member) })).is_err() {
            s.panicked.store(true, Ordering::Relaxed);
        }
        s.done.fetch_add(1, Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each part runs once, on team thread (part mod threads), and the results come in
    /// part order.
    #[test]
    fn parts_run_once_in_order_on_their_thread() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        for _ in 0..3 {
            let out = pool.install(|| on_threads((0..7).collect(), |r, p: usize| (r, p, member(), std::thread::current().id())));
            assert_eq!(out.len(), 7);
            for (k, &(r, p, m, id)) in out.iter().enumerate() {
                assert_eq!((r, p, m), (k, k, k % 3));
                assert_eq!(id, out[k % 3].3, "part {k} ran on another thread than part {}", k % 3);
            }
        }
    }

    /// Parts that each wait for all lower ones finish, with more threads than cores, many
    /// times over (a part run nested in another's wait would hang this test).
    #[test]
    fn parts_waiting_for_lower_ones_finish() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(8).build().unwrap();
        for round in 0..200 {
            let finished = AtomicUsize::new(0);
            let order = pool.install(|| {
                on_threads((0..8).collect(), |r, _: usize| {
                    wait_for(|| finished.load(Ordering::Acquire) == r);
                    finished.fetch_add(1, Ordering::Release)
                })
            });
            assert_eq!(order, (0..8).collect::<Vec<_>>());
            if round % 50 == 0 {
                // Past the spin time: the helpers park, and must wake for the next round.
                std::thread::sleep(SPIN * 3);
            }
        }
    }

    /// A part's panic reaches the caller, and the team still works afterwards.
    #[test]
    fn a_panicking_part_panics_the_caller() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        pool.install(|| {
            let r = catch_unwind(|| on_threads(vec![0, 1], |r, _: usize| assert_ne!(r, 1, "part 1 fails")));
            assert!(r.is_err());
            assert_eq!(on_threads(vec![5, 6], |_, p: usize| p * 2), vec![10, 12]);
        });
    }
}
