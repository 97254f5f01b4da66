//! Data-parallel helpers over the machine's cores. The batch steps (env batch, controller batch)
//! run on [`SpinPool`], a polling fork–join pool; the simulator batch on rayon's global pool.
//! Small batches run inline on the calling thread, where dispatch would cost more than it saves.

use rayon::prelude::*;

/// Below this many items a batch runs on the calling thread.
pub const SERIAL_BELOW: usize = 8;
/// Items per parallel task.
pub const MIN_CHUNK: usize = 4;
/// Smallest batch that [`for_each_chunk2`] splits across threads: 32 env-steps are ≈ 20 µs of
/// work, against well under a microsecond to hand a task to a polling [`SpinPool`] worker (with
/// rayon's sleeping workers the break-even was 256 on the 2-vCPU VMs this project is measured
/// on; README, Speed). `HSV_ENV_THREADS=1` never splits.
pub const CHUNK_PARALLEL_FROM: usize = 32;

/// Applies `f` to each (a_i, b_i) pair, in parallel for large batches.
pub fn for_each_zip<A: Send, B: Sync, F>(a: &mut [A], b: &[B], f: F)
where
    F: Fn(&mut A, &B) + Sync + Send,
{
    if a.len() < SERIAL_BELOW {
        a.iter_mut().zip(b).for_each(|(x, y)| f(x, y));
    } else {
        a.par_iter_mut()
            .zip(b.par_iter())
            .with_min_len(MIN_CHUNK)
            .for_each(|(x, y)| f(x, y));
    }
}

/// Applies `f(i, a_i)` to each item, in parallel for large batches.
pub fn for_each_indexed<A: Send, F>(a: &mut [A], f: F)
where
    F: Fn(usize, &mut A) + Sync + Send,
{
    if a.len() < SERIAL_BELOW {
        a.iter_mut().enumerate().for_each(|(i, x)| f(i, x));
    } else {
        a.par_iter_mut()
            .enumerate()
            .with_min_len(MIN_CHUNK)
            .for_each(|(i, x)| f(i, x));
    }
}

/// Applies `f(a_i, row_i)` where row i is `rows[i*width..(i+1)*width]`, in parallel for large
/// batches; `rows.len()` must be `a.len() * width`.
pub fn for_each_row<A: Send, F>(a: &mut [A], rows: &[f64], width: usize, f: F)
where
    F: Fn(&mut A, &[f64]) + Sync + Send,
{
    debug_assert_eq!(rows.len(), a.len() * width);
    if a.len() < SERIAL_BELOW {
        a.iter_mut()
            .zip(rows.chunks_exact(width))
            .for_each(|(x, y)| f(x, y));
    } else {
        a.par_iter_mut()
            .zip(rows.par_chunks_exact(width))
            .with_min_len(MIN_CHUNK)
            .for_each(|(x, y)| f(x, y));
    }
}

/// Applies `f(a_chunk, b_chunk, rows)` to contiguous chunks of the batch, item i being `a[i]`,
/// `b[i·bw .. (i+1)·bw]` (with `bw = 0`, `b` may be empty) and `rows[i·rw .. (i+1)·rw]`:
/// [`TASKS_PER_THREAD`] chunks per thread of the [`SpinPool`] and at most [`MAX_TASK_ITEMS`]
/// items each (rounded up to `align`), claimed by the calling thread and the workers. Each chunk is a multiple of `align` items (the last one excepted), so that no
/// lane group straddles two threads. Batches below [`CHUNK_PARALLEL_FROM`] run on the calling
/// thread.
pub fn for_each_chunk2<A: Send, B: Send, R: Sync, F>(
    a: &mut [A],
    b: &mut [B],
    bw: usize,
    rows: &[R],
    rw: usize,
    align: usize,
    f: F,
) where
    F: Fn(&mut [A], &mut [B], &[R]) + Sync + Send,
{
    let n = a.len();
    debug_assert_eq!(b.len(), n * bw);
    debug_assert_eq!(rows.len(), n * rw);
    let pool = SpinPool::global();
    let threads = pool.threads();
    if n < CHUNK_PARALLEL_FROM.max(2 * align) || threads == 1 {
        f(a, b, rows);
        return;
    }
    let align = align.max(1);
    let per = n
        .div_ceil(threads * TASKS_PER_THREAD)
        .min(MAX_TASK_ITEMS)
        .div_ceil(align)
        * align;
    let tasks = n.div_ceil(per);
    // Task t owns items [t·per, (t+1)·per): disjoint ranges of `a` and `b`, shared by pointer.
    let (pa, pb) = (SendPtr(a.as_mut_ptr()), SendPtr(b.as_mut_ptr()));
    let task = |t: usize| {
        let lo = t * per;
        let hi = (lo + per).min(n);
        let (pa, pb) = (pa, pb);
        // SAFETY: tasks have disjoint ranges within `a` and `b`, which outlive the call (`run`
        // returns only when every task has finished); nothing else touches them meanwhile.
        let (ca, cb) = unsafe {
            (
                std::slice::from_raw_parts_mut(pa.0.add(lo), hi - lo),
                std::slice::from_raw_parts_mut(pb.0.add(lo * bw), (hi - lo) * bw),
            )
        };
        f(ca, cb, &rows[lo * rw..hi * rw]);
    };
    pool.run(tasks, &task);
}

struct SendPtr<A>(*mut A);
impl<A> Clone for SendPtr<A> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<A> Copy for SendPtr<A> {}
// SAFETY: only used to hand disjoint sub-slices of a `&mut [A]` (A: Send) to the pool's threads.
unsafe impl<A: Send> Send for SendPtr<A> {}
unsafe impl<A: Send> Sync for SendPtr<A> {}

/// How long a worker keeps polling for the next batch before it sleeps. Batch steps issued in a
/// loop (the vector env, sweeps, campaigns) arrive well within it, so the worker is awake when
/// the next one comes; an idle process parks its workers after this long.
pub const SPIN_WINDOW: std::time::Duration = std::time::Duration::from_micros(2_000);

/// Tasks per thread a batch is cut into: the threads claim tasks, so a thread that lost its core
/// (a loaded machine) holds up at most one small task, never half the batch.
pub const TASKS_PER_THREAD: usize = 2;

/// Largest task of [`for_each_chunk2`] (items): 16 env-steps are ≈ 10 µs of work, so a large
/// batch is cut into many tasks and a thread that loses its core while it holds one (a vCPU
/// halted, another process scheduled) holds up the batch by at most that much while the other
/// threads claim the rest; a claim is one compare-and-swap.
pub const MAX_TASK_ITEMS: usize = 16;

/// A fork–join pool for the batch steps: one worker per extra core, each polling for
/// [`SPIN_WINDOW`] after its last task before it parks. The caller and the workers claim the
/// tasks of a batch from one atomic word, so the caller does whatever no worker has started
/// (nothing waits on a thread that is not running) and every task runs exactly once.
///
/// Why not rayon's pool for this: on the 2-vCPU VMs this project is measured on, waking a
/// sleeping rayon worker cost ≈ 60–100 µs (the vCPU halts when its thread sleeps), more than a
/// 64-env batch step (≈ 50 µs of work) saves by splitting; two threads were slower than one
/// (README, Speed). A polling worker picks the next batch up in well under a microsecond.
/// `HSV_ENV_THREADS` (or `RAYON_NUM_THREADS`) sets the number of threads.
pub struct SpinPool {
    shared: std::sync::Arc<Shared>,
    workers: Vec<std::thread::Thread>,
    /// One batch at a time; a concurrent or nested call runs on its calling thread.
    busy: std::sync::Mutex<()>,
}

type Task<'a> = dyn Fn(usize) + Sync + 'a;

/// The claim word: `batch << 32 | tasks << 16 | next`. A thread claims task `next` by one
/// compare-and-swap of the whole word, which fails if a new batch has started.
const TASK_BITS: u32 = 16;

fn word(batch: u64, tasks: usize, next: usize) -> u64 {
    (batch << 32) | ((tasks as u64) << TASK_BITS) | next as u64
}

struct Shared {
    claim: std::sync::atomic::AtomicU64,
    /// Tasks of the current batch finished.
    done: std::sync::atomic::AtomicUsize,
    /// The current batch's task: a pointer to the caller's `&Task`, valid until `done` reaches
    /// the batch's task count.
    job: std::sync::atomic::AtomicPtr<()>,
    /// Set when a task of the current batch panicked on a worker.
    panicked: std::sync::atomic::AtomicBool,
    /// Per worker: whether it is parked (so the caller unparks only sleepers).
    sleeping: Vec<std::sync::atomic::AtomicBool>,
}

impl Shared {
    /// Claims the next task of batch `batch`, if any is left.
    fn claim(&self, batch: u64) -> Option<usize> {
        use std::sync::atomic::Ordering::{Acquire, Relaxed};
        let mut w = self.claim.load(Acquire);
        loop {
            let (b, tasks, next) = (w >> 32, (w >> TASK_BITS) & 0xFFFF, w & 0xFFFF);
            if b != batch || next >= tasks {
                return None;
            }
            match self.claim.compare_exchange_weak(w, w + 1, Acquire, Relaxed) {
                Ok(_) => return Some(next as usize),
                Err(v) => w = v,
            }
        }
    }
}

impl SpinPool {
    /// The process-wide pool, started on first use.
    pub fn global() -> &'static SpinPool {
        static POOL: std::sync::OnceLock<SpinPool> = std::sync::OnceLock::new();
        POOL.get_or_init(|| SpinPool::new(Self::configured_threads()))
    }

    /// The threads [`SpinPool::global`] has (or will have): `HSV_ENV_THREADS`, else
    /// `RAYON_NUM_THREADS`, else the available parallelism; never more than the available
    /// parallelism (the workers spin: more threads than CPUs only take turns) nor 256.
    pub fn configured_threads() -> usize {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let from_env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<usize>().ok());
        from_env("HSV_ENV_THREADS")
            .or_else(|| from_env("RAYON_NUM_THREADS"))
            .filter(|&t| t > 0)
            .unwrap_or(cpus)
            .min(cpus)
            .min(256)
    }

    /// A pool of `threads` threads (at most 256): the caller and `threads − 1` workers.
    pub fn new(threads: usize) -> SpinPool {
        use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize};
        let extra = threads.clamp(1, 256) - 1;
        let shared = std::sync::Arc::new(Shared {
            claim: AtomicU64::new(0),
            done: AtomicUsize::new(0),
            job: AtomicPtr::new(std::ptr::null_mut()),
            panicked: AtomicBool::new(false),
            sleeping: (0..extra).map(|_| AtomicBool::new(false)).collect(),
        });
        let workers = (0..extra)
            .map(|w| {
                let sh = shared.clone();
                std::thread::Builder::new()
                    .name(format!("hsv-env-{}", w + 1))
                    .spawn(move || worker(&sh, w))
                    .expect("spawning a pool thread")
                    .thread()
                    .clone()
            })
            .collect();
        SpinPool {
            shared,
            workers,
            busy: std::sync::Mutex::new(()),
        }
    }

    /// Threads that work a batch (the caller included).
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Runs `task(0)`, …, `task(tasks − 1)` (at most 65 535) on the calling thread and the
    /// workers, each exactly once, and returns when all have finished. A panic in any task is
    /// re-raised here.
    pub fn run(&self, tasks: usize, task: &Task<'_>) {
        use std::sync::atomic::Ordering::{Acquire, Relaxed, SeqCst};
        let guard = match self.busy.try_lock() {
            Ok(g) if tasks > 1 && !self.workers.is_empty() && tasks < 1 << TASK_BITS => g,
            _ => {
                (0..tasks).for_each(task);
                return;
            }
        };
        let sh = &*self.shared;
        // Workers read the task through this pointer only for a task they claimed in this
        // batch, and this function does not return (so `task` outlives every use) before every
        // task is done.
        let handle: &&Task<'_> = &task;
        sh.job.store(handle as *const &Task<'_> as *mut (), Relaxed);
        sh.done.store(0, Relaxed);
        sh.panicked.store(false, Relaxed);
        let batch = (sh.claim.load(Relaxed) >> 32).wrapping_add(1) & 0xFFFF_FFFF;
        sh.claim.store(word(batch, tasks, 0), SeqCst);
        for (w, t) in self.workers.iter().enumerate().take(tasks - 1) {
            if sh.sleeping[w].load(SeqCst) {
                t.unpark();
            }
        }
        let mut mine = Ok(());
        let mut ran = 0;
        while let Some(t) = sh.claim(batch) {
            ran += 1;
            if mine.is_ok() {
                mine = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| task(t)));
            }
        }
        let target = tasks - ran;
        let mut spins = 0u32;
        while sh.done.load(Acquire) < target {
            // A worker that lost its core mid-task gets it back sooner if we yield.
            spins += 1;
            if spins < 4096 {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        let worker_panicked = sh.panicked.load(Relaxed);
        drop(guard);
        if let Err(p) = mine {
            std::panic::resume_unwind(p);
        }
        assert!(!worker_panicked, "a batch task panicked on a pool thread");
    }
}

fn worker(sh: &Shared, w: usize) {
    use std::sync::atomic::Ordering::{Acquire, Relaxed, Release, SeqCst};
    let mut seen = 0u64;
    loop {
        // Poll for the next batch for SPIN_WINDOW, then park until unparked.
        let mut since = std::time::Instant::now();
        let mut polls = 0u32;
        let batch = loop {
            let b = sh.claim.load(Acquire) >> 32;
            if b != seen {
                break b;
            }
            if since.elapsed() < SPIN_WINDOW {
                for _ in 0..16 {
                    std::hint::spin_loop();
                }
                // Let a runnable thread of another process have this core now and then (a
                // loaded machine); when nothing else runs this returns at once.
                polls += 1;
                if polls % 8 == 0 {
                    std::thread::yield_now();
                }
                continue;
            }
            sh.sleeping[w].store(true, SeqCst);
            if sh.claim.load(SeqCst) >> 32 == seen {
                std::thread::park_timeout(std::time::Duration::from_millis(100));
            }
            sh.sleeping[w].store(false, SeqCst);
            since = std::time::Instant::now();
        };
        seen = batch;
        while let Some(t) = sh.claim(batch) {
            let job = sh.job.load(Relaxed) as *const &Task<'_>;
            // SAFETY: `run` stored a pointer to its live `&Task` for this batch (the claim
            // succeeded, so the batch is still running) and waits for `done` before returning.
            let task: &Task<'_> = unsafe { *job };
            if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| task(t))).is_err() {
                sh.panicked.store(true, Relaxed);
            }
            sh.done.fetch_add(1, Release);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn every_task_runs_exactly_once_per_batch() {
        let pool = SpinPool::new(3);
        for tasks in [1, 2, 3, 5, 8] {
            let hits: Vec<AtomicUsize> = (0..tasks).map(|_| AtomicUsize::new(0)).collect();
            for _ in 0..200 {
                pool.run(tasks, &|t| {
                    hits[t].fetch_add(1, Ordering::Relaxed);
                });
            }
            assert!(
                hits.iter().all(|h| h.load(Ordering::Relaxed) == 200),
                "{tasks} tasks"
            );
        }
    }

    #[test]
    fn a_worker_panic_reaches_the_caller_and_the_pool_survives() {
        let pool = SpinPool::new(2);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pool.run(2, &|t| assert!(t == 0, "task {t} fails"))
        }));
        assert!(r.is_err());
        let n = AtomicUsize::new(0);
        pool.run(2, &|_| {
            n.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(n.load(Ordering::Relaxed), 2);
    }

    #[test]
    fn chunks_cover_the_batch_in_order() {
        let mut a: Vec<usize> = vec![0; 1000];
        let rows: Vec<f64> = (0..2000).map(|i| i as f64).collect();
        let mut none: [(); 0] = [];
        for_each_chunk2(&mut a, &mut none, 0, &rows, 2, 8, |chunk, _, r| {
            for (x, row) in chunk.iter_mut().zip(r.chunks(2)) {
                *x = row[0] as usize / 2 + 1;
            }
        });
        assert!(a.iter().enumerate().all(|(i, &x)| x == i + 1));
    }
}
