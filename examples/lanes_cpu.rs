//! CPU time (not wall time) per env-step of the lane kernel and of the env batch on one core,
//! read from /proc/thread-self/schedstat, so that the figure holds on a shared machine:
//! `cargo run --release --example lanes_cpu`.
use hsv_env::env::batch::{AutoresetMode, HsvEnvBatch};
use hsv_env::env::EnvConfig;
use hsv_env::lanes::{self, LaneResult};
use hsv_env::num::SimdPath;
use std::hint::black_box;

fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").expect("schedstat");
    s.split_whitespace().next().unwrap().parse().unwrap()
}

fn main() {
    // The batch figure is one core's: keep the batch pool on the calling thread (read once, at
    // the pool's first use).
    std::env::set_var("HSV_ENV_THREADS", "1");
    const N: usize = 64;
    let batch =
        HsvEnvBatch::new(EnvConfig::default(), N, 0, 1000, AutoresetMode::NextStep).unwrap();
    let trim = batch.slots()[0].env.action();
    let a = [trim.x, trim.y, trim.z];
    let jobs: Vec<_> = batch
        .slots()
        .iter()
        .map(|s| s.env.lane_job(&a).unwrap())
        .collect();
    let mut out = vec![LaneResult::default(); N];
    for path in SimdPath::ALL.into_iter().filter(|p| p.available()) {
        let mut med = vec![];
        for _ in 0..5 {
            let t0 = cpu_ns();
            let iters = 2000;
            for _ in 0..iters {
                lanes::step_with(path, black_box(&jobs), &mut out);
            }
            med.push((cpu_ns() - t0) as f64 / (iters * N) as f64);
        }
        med.sort_by(f64::total_cmp);
        println!(
            "lanes::step 64, {:>6}: {:.3} µs CPU per env-step (median of 5)",
            path.name(),
            med[2] / 1e3
        );
    }
    for n in [N, 256] {
        let batch =
            HsvEnvBatch::new(EnvConfig::default(), n, 0, 1000, AutoresetMode::NextStep).unwrap();
        let actions: Vec<f64> = (0..n).flat_map(|_| a).collect();
        let mut med = vec![];
        for _ in 0..5 {
            let mut b = batch.clone();
            let iters = 900 * N / n;
            let t = cpu_ns();
            for _ in 0..iters {
                b.step(black_box(&actions)).unwrap();
            }
            med.push((cpu_ns() - t) as f64 / (iters * n) as f64);
        }
        med.sort_by(f64::total_cmp);
        println!(
            "HsvEnvBatch::step {n}, one core ({}): {:.3} µs CPU per env-step (median of 5)",
            hsv_env::num::simd_path().name(),
            med[2] / 1e3
        );
    }
    let mut env = hsv_env::env::HsvEnv::new(EnvConfig::default(), 0).unwrap();
    let mut med = vec![];
    for _ in 0..5 {
        let t0 = cpu_ns();
        for _ in 0..50_000 {
            env.step(black_box(&a)).unwrap();
            if env.termination().is_some() || env.truncated() {
                env.reset(&Default::default()).unwrap();
            }
        }
        med.push((cpu_ns() - t0) as f64 / 50_000.0);
        env.reset(&Default::default()).unwrap();
    }
    med.sort_by(f64::total_cmp);
    println!(
        "HsvEnv::step single: {:.3} µs CPU (median of 5)",
        med[2] / 1e3
    );
}
