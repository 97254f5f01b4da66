//! Wall time per env-step of `HsvEnvBatch::step` at several batch sizes, to compare the thread
//! counts of the batch pool (`HSV_ENV_THREADS=1` against the default):
//! `cargo run --release --example pool_scaling`.
use hsv_env::env::batch::{AutoresetMode, HsvEnvBatch};
use hsv_env::env::EnvConfig;
use std::time::Instant;

fn main() {
    println!(
        "pool threads: {}; {} bytes per sub-env (slot) + {} (output)",
        hsv_env::parallel::SpinPool::global().threads(),
        std::mem::size_of::<hsv_env::env::batch::Slot>(),
        std::mem::size_of::<hsv_env::env::batch::StepOutput>()
    );
    for n in [32usize, 64, 128, 256, 1024] {
        let mut batch =
            HsvEnvBatch::new(EnvConfig::default(), n, 0, 1000, AutoresetMode::NextStep).unwrap();
        let trim = batch.slots()[0].env.action();
        let a: Vec<f64> = (0..n).flat_map(|_| [trim.x, trim.y, trim.z]).collect();
        let iters = 200_000 / n;
        let mut med = vec![];
        for _ in 0..5 {
            let t0 = Instant::now();
            for _ in 0..iters {
                batch.step(&a).unwrap();
            }
            med.push(t0.elapsed().as_secs_f64() / (iters * n) as f64);
        }
        med.sort_by(f64::total_cmp);
        println!(
            "n = {n:>5}: {:.3} µs per env-step (median of 5)",
            med[2] * 1e6
        );
    }
}
