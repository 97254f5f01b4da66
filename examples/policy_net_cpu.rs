//! CPU time per call of the learned policies' network (`hsv_env::policy_net`) on every
//! instruction set, for a network of the shipped PPO policy's shape (124 → 128 → 128 → 3, tanh)
//! and batches of 1 and 256 rows, read from /proc/thread-self/schedstat so that the figure holds
//! on a shared machine: `cargo run --release --example policy_net_cpu`. The comparison with
//! torch is `python -m hsv_env.perf --policy`.
use hsv_env::num::SimdPath;
use hsv_env::policy_net::{Activation, Head, LayerWeights, PolicyNet};
use std::hint::black_box;

fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").expect("schedstat");
    s.split_whitespace().next().unwrap().parse().unwrap()
}

fn noise(i: usize) -> f32 {
    ((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f32 / (1u64 << 23) as f32 - 1.0
}

fn main() {
    let dims = [124, 128, 128, 3];
    let layers = dims
        .windows(2)
        .enumerate()
        .map(|(i, w)| LayerWeights {
            n_in: w[0],
            n_out: w[1],
            weight: (0..w[0] * w[1])
                .map(|k| 0.1 * noise(k + 1000 * i))
                .collect(),
            bias: (0..w[1]).map(|k| 0.1 * noise(k + 77 * i)).collect(),
        })
        .collect();
    let net = PolicyNet::new(124, layers, None, Activation::Tanh, Head::Clip).unwrap();
    for n in [1usize, 256] {
        let obs: Vec<f32> = (0..n * 124).map(noise).collect();
        let mut out = vec![0.0f32; n * 3];
        for path in SimdPath::ALL.into_iter().filter(|p| p.available()) {
            let iters = 200_000 / n.max(8);
            let mut med = vec![];
            for _ in 0..5 {
                let t0 = cpu_ns();
                for _ in 0..iters {
                    net.forward_with(path, black_box(&obs), &mut out).unwrap();
                }
                med.push((cpu_ns() - t0) as f64 / iters as f64);
            }
            med.sort_by(f64::total_cmp);
            println!(
                "PolicyNet::forward {n:>3} rows, {:>6}: {:8.2} µs CPU per call (median of 5)",
                path.name(),
                med[2] / 1e3
            );
        }
    }
}
