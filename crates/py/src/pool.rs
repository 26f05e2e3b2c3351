//! `Pool`: the persistent worker threads of one `VecEnvCore`.
//!
//! A vector step is short (tens of µs for 64 environments), so handing it to a general pool whose
//! workers sleep between calls costs as much as it saves: waking a parked thread takes a futex
//! round trip while the calling thread only waits. Here the calling thread works too. A call
//! splits its work into a fixed number of blocks, and every thread has a **home range** of them
//! (thread t of T: blocks ⌊tB/T⌋ ..< ⌊(t+1)B/T⌋), claimed from that range's own atomic counter.
//! A thread that has run its home range claims, block by block, from the other ranges' counters
//! until none is left. So on a quiet machine every environment is stepped by the same thread,
//! on the same core, call after call, and its state stays in that core's cache (one shared
//! counter sent about half the environments to the other core on every call: measured, 64
//! environments on 2 cores); and a worker that the OS has descheduled (a loaded machine) delays
//! a call by at most the one block it holds, never by its range. Between calls a worker spins
//! for [`SPIN`] (the time an agent usually needs to choose the next actions), then parks; the
//! pool costs no CPU while the environments are idle.
//!
//! Which thread runs a block depends on timing, but a block is always run exactly once and every
//! environment is stepped by one thread, in its own order, writing only its own results:
//! results are the same bits with any number of threads. A panic in a worker is carried back and
//! resumed on the calling thread.

use std::any::Any;
use std::cell::UnsafeCell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle worker spins for the next call before it parks.
const SPIN: Duration = Duration::from_micros(200);

/// The job of one call: block `b` runs `job(b)`. Erased lifetime: [`Pool::run`] does not return
/// before every block has been run, and a worker reads the job only while holding an unfinished
/// block of its call.
type Job = *const (dyn Fn(usize) + Sync);

/// A claim counter alone on a cache line (two threads claiming from neighbouring counters would
/// otherwise share the line).
#[repr(align(128))]
struct Counter(AtomicUsize);

struct Shared {
    /// Blocks per call.
    blocks: usize,
    /// Incremented once per call (and once at shutdown); wakes the workers.
    epoch: AtomicU64,
    /// The current call's job (written before `next` is reset, read after a block is claimed).
    job: UnsafeCell<Option<Job>>,
    /// Per home range: the next block to claim in the current call (≥ the range's end: none
    /// left), each counter on its own cache line.
    next: Box<[Counter]>,
    /// The home ranges' ends (range r is `ends[r − 1] .. ends[r]`, from 0).
    ends: Box<[usize]>,
    /// Blocks of the current call that have been run.
    finished: AtomicUsize,
    /// Workers parked (or about to park) on `wake`.
    sleepers: AtomicUsize,
    stop: AtomicBool,
    lock: Mutex<()>,
    wake: Condvar,
    /// The first panic of a worker in the current call.
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

// SAFETY: `job` is written only by the calling thread between calls (every block finished, so no
// thread reads it), before the `next` counters are reset with SeqCst; a thread reads it only after
// claiming a block below its range's end from a reset counter, i.e. while the call it belongs to
// is in progress.
// The job itself is `Sync`.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// `threads − 1` persistent workers beside the calling thread, for calls of `blocks` blocks.
pub(crate) struct Pool {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

impl Pool {
    /// A pool of `threads` (≥ 1; 1 runs everything on the calling thread, with no worker) for
    /// calls of `blocks` (≥ 1) blocks each.
    pub(crate) fn new(threads: usize, blocks: usize) -> Self {
        let (threads, blocks) = (threads.max(1), blocks.max(1));
        let ends: Box<[usize]> = (1..=threads).map(|t| t * blocks / threads).collect();
        // Every counter starts at its range's end: nothing to claim before the first call.
        let next = ends.iter().map(|&e| Counter(AtomicUsize::new(e))).collect();
        let shared = Arc::new(Shared {
            blocks,
            epoch: AtomicU64::new(0),
            job: UnsafeCell::new(None),
            next,
            ends,
            finished: AtomicUsize::new(0),
            sleepers: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            lock: Mutex::new(()),
            wake: Condvar::new(),
            panic: Mutex::new(None),
        });
        let workers = (1..threads)
            .map(|w| {
                let s = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("evtraction-env-{w}"))
                    .spawn(move || worker(&s, w))
                    .expect("spawning an environment worker thread")
            })
            .collect();
        Self { shared, workers }
    }

    /// Threads in all, the calling one included.
    pub(crate) fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Blocks per call.
    pub(crate) fn blocks(&self) -> usize {
        self.shared.blocks
    }

    /// Runs `job(b)` once for every block `b` in `0..blocks()`, on the calling thread and the
    /// workers; returns when all have been run. The first panic of a block is resumed here.
    pub(crate) fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        let s = &*self.shared;
        if self.workers.is_empty() {
            (0..s.blocks).for_each(job);
            return;
        }
        // SAFETY: only the lifetime is erased; `run` waits below until every block has been run,
        // after which no thread reads the pointer (see `Shared`), before `job` goes out of scope.
        let erased: Job = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), Job>(job) };
        // SAFETY: every block of the previous call has finished, so no thread reads `job` now.
        unsafe { *s.job.get() = Some(erased) };
        s.finished.store(0, Ordering::SeqCst);
        for (r, c) in s.next.iter().enumerate() {
            c.0.store(range_start(s, r), Ordering::SeqCst);
        }
        s.epoch.fetch_add(1, Ordering::SeqCst);
        if s.sleepers.load(Ordering::SeqCst) > 0 {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        claim_blocks(s, 0, job);
        let mut spins = 0u32;
        while s.finished.load(Ordering::Acquire) < s.blocks {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(1024) {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        let theirs = s.panic.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(p) = theirs {
            resume_unwind(p);
        }
    }
}

impl Pool {
    /// Runs `f(part)` once for every element of `parts` (at most [`Pool::blocks`] of them: part
    /// `b` is block `b`) and returns the first error in part order.
    pub(crate) fn run_parts<P: Send, E: Send>(
        &self,
        parts: Vec<P>,
        f: impl Fn(&mut P) -> Result<(), E> + Sync,
    ) -> Result<(), E> {
        debug_assert!(parts.len() <= self.blocks());
        let parts: Vec<Mutex<(P, Result<(), E>)>> =
            parts.into_iter().map(|p| Mutex::new((p, Ok(())))).collect();
        self.run(&|b| {
            if let Some(m) = parts.get(b) {
                let mut g = m.lock().unwrap_or_else(|e| e.into_inner());
                let (part, res) = &mut *g;
                *res = f(part);
            }
        });
        parts.into_iter().try_for_each(|m| m.into_inner().unwrap_or_else(|e| e.into_inner()).1)
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        let s = &*self.shared;
        s.stop.store(true, Ordering::SeqCst);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

/// The first block of home range `r`.
fn range_start(s: &Shared, r: usize) -> usize {
    if r == 0 { 0 } else { s.ends[r - 1] }
}

/// Claims and runs blocks of the current call until none is left, home range `home` first, then
/// the others in turn: `run(b)` for each claimed block `b`. A block's panic is recorded (the first
/// one) and the block still counts as run, so the call ends.
fn claim_blocks(s: &Shared, home: usize, run: impl Fn(usize)) {
    let ranges = s.ends.len();
    for r in (0..ranges).map(|i| (home + i) % ranges) {
        loop {
            let b = s.next[r].0.fetch_add(1, Ordering::SeqCst);
            if b >= s.ends[r] {
                break;
            }
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| run(b))) {
                s.panic.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(p);
            }
            s.finished.fetch_add(1, Ordering::Release);
        }
    }
}

/// Worker `home` (1 ..< threads): waits for each new epoch (spinning, then parked) and claims
/// blocks of the call, its home range first.
fn worker(s: &Shared, home: usize) {
    let mut seen = 0;
    loop {
        seen = wait_for_epoch(s, seen);
        if s.stop.load(Ordering::SeqCst) {
            return;
        }
        claim_blocks(s, home, |b| {
            // SAFETY: block `b` of the call in progress is held and not yet finished, so the
            // calling thread is still inside `run` and the job it wrote before resetting `next`
            // is alive; the pointer is read only now, after the claim.
            let job = unsafe { (*s.job.get()).expect("a job is set before its blocks") };
            // SAFETY: see above.
            unsafe { (*job)(b) }
        });
    }
}

/// Spins up to [`SPIN`] for `epoch` to move on from `seen`, then parks; returns the new epoch.
fn wait_for_epoch(s: &Shared, seen: u64) -> u64 {
    let start = Instant::now();
    let mut i = 0u32;
    loop {
        let e = s.epoch.load(Ordering::Acquire);
        if e != seen {
            return e;
        }
        i = i.wrapping_add(1);
        if i.is_multiple_of(256) && start.elapsed() > SPIN {
            break;
        }
        std::hint::spin_loop();
    }
    let mut g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
    s.sleepers.fetch_add(1, Ordering::SeqCst);
    let e = loop {
        let e = s.epoch.load(Ordering::SeqCst);
        if e != seen {
            break e;
        }
        g = s.wake.wait(g).unwrap_or_else(|e| e.into_inner());
    };
    s.sleepers.fetch_sub(1, Ordering::SeqCst);
    drop(g);
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU32;

    #[test]
    fn every_block_runs_once_per_call() {
        // Home ranges of 7 blocks over 1..4 threads, and more threads than blocks (empty ranges).
        for (threads, blocks) in [(1, 7), (2, 7), (3, 7), (4, 7), (3, 1), (4, 2)] {
            let pool = Pool::new(threads, blocks);
            let hits: Vec<AtomicU32> = (0..blocks).map(|_| AtomicU32::new(0)).collect();
            for call in 0..2_000u32 {
                if call == 1_000 {
                    // Long enough for the workers to park: the next call must wake them.
                    std::thread::sleep(Duration::from_millis(5));
                }
                pool.run(&|b| {
                    hits[b].fetch_add(1, Ordering::Relaxed);
                });
            }
            assert!(
                hits.iter().all(|h| h.load(Ordering::Relaxed) == 2_000),
                "threads = {threads}, blocks = {blocks}"
            );
        }
    }

    #[test]
    fn home_ranges_split_the_blocks_in_order() {
        let pool = Pool::new(3, 8);
        assert_eq!(&*pool.shared.ends, &[2, 5, 8]);
        assert_eq!((0..3).map(|r| range_start(&pool.shared, r)).collect::<Vec<_>>(), [0, 2, 5]);
    }

    #[test]
    fn a_stalled_thread_holds_up_only_its_block() {
        // The first block of the worker's home range (3..6) that any thread reaches waits until
        // the five others have run: whichever thread holds it, the other one must take the rest
        // of that range (stealing, when the worker holds it) for the call to end.
        let pool = Pool::new(2, 6);
        let done = AtomicU32::new(0);
        let stalled = AtomicU32::new(u32::MAX);
        pool.run(&|b| {
            if b >= 3
                && stalled.compare_exchange(u32::MAX, b as u32, Ordering::SeqCst, Ordering::SeqCst).is_ok()
            {
                while done.load(Ordering::SeqCst) < 5 {
                    std::hint::spin_loop();
                }
            }
            done.fetch_add(1, Ordering::SeqCst);
        });
        assert_eq!(done.load(Ordering::SeqCst), 6);
    }

    #[test]
    fn a_call_made_before_the_workers_first_run_is_not_lost() {
        for _ in 0..200 {
            let pool = Pool::new(3, 5);
            let n = AtomicU32::new(0);
            pool.run(&|_| {
                n.fetch_add(1, Ordering::Relaxed);
            });
            assert_eq!(n.load(Ordering::Relaxed), 5);
        }
    }

    #[test]
    fn a_panic_on_the_caller_or_a_worker_reaches_the_caller_and_the_pool_goes_on() {
        let pool = Pool::new(2, 4);
        // Block 1 lies in the calling thread's home range.
        let r = catch_unwind(AssertUnwindSafe(|| pool.run(&|b| assert!(b != 1, "block 1 fails"))));
        assert!(r.is_err());
        // A block run on the worker (its home range is 2..4). The caller's blocks sleep, which
        // leaves the worker time (and, on one core, the CPU) to claim its own; still, call until
        // one has run there.
        let on_worker = || std::thread::current().name().is_some_and(|n| n.starts_with("evtraction-env-"));
        let from_worker = (0..200).find_map(|_| {
            catch_unwind(AssertUnwindSafe(|| {
                pool.run(&|_| {
                    if on_worker() {
                        panic!("a worker's block fails");
                    }
                    std::thread::sleep(Duration::from_millis(1));
                })
            }))
            .err()
        });
        let p = from_worker.expect("no block ran on the worker in 200 calls");
        assert_eq!(p.downcast_ref::<&str>(), Some(&"a worker's block fails"));
        let n = AtomicU32::new(0);
        pool.run(&|_| {
            n.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(n.load(Ordering::Relaxed), 4);
    }
}
