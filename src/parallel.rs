//! Data-parallel helpers over the machine's cores (rayon's global pool). Small batches run inline
//! on the calling thread, where dispatch would cost more than it saves.

use rayon::prelude::*;

/// Below this many items a batch runs on the calling thread.
pub const SERIAL_BELOW: usize = 8;
/// Items per parallel task.
pub const MIN_CHUNK: usize = 4;
/// Smallest batch that [`for_each_chunk`] splits across threads. A batch env-step costs
/// ≈ 1.6 µs per item, while waking a pool thread cost ≈ 60–100 µs on the 2-vCPU VMs this project
/// is measured on (README, Speed): there, 64 and 128 items ran faster on the calling thread alone
/// (622 k and 795 k env-steps/s against 400 k and 644 k on two threads) and 256 items broke even
/// (872 k alone, 893 k on two). Set `RAYON_NUM_THREADS=1` to never split.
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

/// Applies `f(chunk, rows)` to contiguous chunks of `a` with their rows of `rows` (`width` values
/// per item), one chunk per core of the [`SpinPool`]: each chunk is a multiple of `align` items
/// (the last one excepted), so that no lane group straddles two threads. The calling thread works
/// the first chunk. Batches below [`CHUNK_PARALLEL_FROM`] run on the calling thread.
pub fn for_each_chunk<A: Send, R: Sync, F>(
    a: &mut [A],
    rows: &[R],
    width: usize,
    align: usize,
    f: F,
) where
    F: Fn(&mut [A], &[R]) + Sync + Send,
{
    debug_assert_eq!(rows.len(), a.len() * width);
    let mut none: [(); 0] = [];
    for_each_chunk2(a, &mut none, 0, rows, width, align, |x, _, r| f(x, r));
}

/// [`for_each_chunk`] over two mutable slices: item i is `a[i]`, `b[i·bw .. (i+1)·bw]` and
/// `rows[i·rw .. (i+1)·rw]` (with `bw = 0`, `b` may be empty).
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
    let per = n.div_ceil(threads).div_ceil(align.max(1)) * align.max(1);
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

/// A fork–join pool for the batch steps: one worker per extra core, each polling an epoch
/// counter for [`SPIN_WINDOW`] after its last task before it parks.
///
/// Why not rayon's pool for this: on the 2-vCPU VMs this project is measured on, waking a
/// sleeping rayon worker cost ≈ 60–100 µs (the vCPU halts when its thread sleeps), more than a
/// 64-env batch step (≈ 60 µs of work) saves by splitting; two threads were slower than one
/// (README, Speed). A polling worker picks the next batch up in well under a microsecond.
/// `RAYON_NUM_THREADS` (or `HSV_ENV_THREADS`) sets the number of threads, as for rayon.
pub struct SpinPool {
    shared: std::sync::Arc<Shared>,
    workers: Vec<std::thread::Thread>,
    /// One batch at a time; a concurrent or nested call runs on its calling thread.
    busy: std::sync::Mutex<()>,
}

type Task<'a> = dyn Fn(usize) + Sync + 'a;

/// Bits of [`Shared::batch`] that hold the number of workers a batch uses.
const WORKER_BITS: u32 = 16;

struct Shared {
    /// `(counter << WORKER_BITS) | workers`: a new value for every batch, with the number of
    /// workers it uses; worker `w < workers` runs task `w + 1`.
    batch: std::sync::atomic::AtomicU64,
    /// Workers still running the current batch.
    pending: std::sync::atomic::AtomicUsize,
    /// The current batch's task: a pointer to the caller's `&Task`, valid while `pending > 0`.
    job: std::sync::atomic::AtomicPtr<()>,
    /// Set when a task of the current batch panicked on a worker.
    panicked: std::sync::atomic::AtomicBool,
    /// Per worker: whether it is parked (so the caller unparks only sleepers).
    sleeping: Vec<std::sync::atomic::AtomicBool>,
}

impl SpinPool {
    /// The process-wide pool, started on first use.
    pub fn global() -> &'static SpinPool {
        static POOL: std::sync::OnceLock<SpinPool> = std::sync::OnceLock::new();
        POOL.get_or_init(|| {
            let from_env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<usize>().ok());
            let threads = from_env("HSV_ENV_THREADS")
                .or_else(|| from_env("RAYON_NUM_THREADS"))
                .filter(|&t| t > 0)
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            SpinPool::new(threads.min(256))
        })
    }

    /// A pool of `threads` threads: the caller and `threads − 1` workers.
    pub fn new(threads: usize) -> SpinPool {
        use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize};
        let extra = threads.clamp(1, 256) - 1;
        let shared = std::sync::Arc::new(Shared {
            batch: AtomicU64::new(0),
            pending: AtomicUsize::new(0),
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

    /// Runs `task(0)`, …, `task(tasks − 1)` and returns when all have finished: task 0 (and any
    /// task beyond one per thread) on the calling thread, task `w + 1` on worker `w`. A panic in
    /// any task is re-raised here.
    pub fn run(&self, tasks: usize, task: &Task<'_>) {
        use std::sync::atomic::Ordering::{Acquire, Relaxed, SeqCst};
        let remote = tasks.saturating_sub(1).min(self.workers.len());
        let guard = match self.busy.try_lock() {
            Ok(g) if remote > 0 => g,
            _ => {
                (0..tasks).for_each(task);
                return;
            }
        };
        let sh = &*self.shared;
        // Workers read the task through this pointer only while `pending > 0`, and this function
        // does not return (so `task` outlives every use) before `pending` is back to 0.
        let handle: &&Task<'_> = &task;
        sh.job.store(handle as *const &Task<'_> as *mut (), Relaxed);
        sh.pending.store(remote, Relaxed);
        sh.panicked.store(false, Relaxed);
        let counter = (sh.batch.load(Relaxed) >> WORKER_BITS) + 1;
        sh.batch
            .store((counter << WORKER_BITS) | remote as u64, SeqCst);
        for (w, t) in self.workers.iter().enumerate().take(remote) {
            if sh.sleeping[w].load(SeqCst) {
                t.unpark();
            }
        }
        let mine = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            task(0);
            (remote + 1..tasks).for_each(task);
        }));
        let mut spins = 0u32;
        while sh.pending.load(Acquire) > 0 {
            // A worker that lost its core (a loaded machine) gets it back sooner if we yield.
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
        let batch = loop {
            let b = sh.batch.load(Acquire);
            if b != seen {
                break b;
            }
            if since.elapsed() < SPIN_WINDOW {
                for _ in 0..64 {
                    std::hint::spin_loop();
                }
                continue;
            }
            sh.sleeping[w].store(true, SeqCst);
            if sh.batch.load(SeqCst) == seen {
                std::thread::park_timeout(std::time::Duration::from_millis(100));
            }
            sh.sleeping[w].store(false, SeqCst);
            since = std::time::Instant::now();
        };
        seen = batch;
        if (w as u64) < (batch & ((1 << WORKER_BITS) - 1)) {
            let job = sh.job.load(Relaxed) as *const &Task<'_>;
            // SAFETY: `run` stored a pointer to its live `&Task` for this batch and waits for
            // this worker's decrement of `pending` before returning.
            let task: &Task<'_> = unsafe { *job };
            if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| task(w + 1))).is_err() {
                sh.panicked.store(true, Relaxed);
            }
            sh.pending.fetch_sub(1, Release);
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
        for_each_chunk(&mut a, &rows, 2, 8, |chunk, r| {
            for (x, row) in chunk.iter_mut().zip(r.chunks(2)) {
                *x = row[0] as usize / 2 + 1;
            }
        });
        assert!(a.iter().enumerate().all(|(i, &x)| x == i + 1));
    }
}
