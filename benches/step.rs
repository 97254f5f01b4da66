//! Raw Rust speed (docs/benchmark.md §5): one RHS evaluation, one control step (2 RK4 sub-steps =
//! 8 RHS evaluations), the aerodynamic coefficients, the atmosphere, a 64-wide batch step, and the
//! lane kernel of `hsv_env::lanes` (64 vehicles, one core) with the env batch on one core.
//!
//! `cargo bench --bench step`. The simulator benches start every iteration from the same cloned
//! simulator (`iter_batched`, clone excluded from the timing) so that the open-loop, unstable
//! airframe never drifts away from the typical flight condition.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use hsv_env::dynamics::{self, idx, HeldInputs, Uncertainty};
use hsv_env::shift::ShiftSpec;
use hsv_env::{aero, atmosphere, SimConfig, Simulator, SimulatorBatch};
use nalgebra::Vector3;

/// The docs/model.md §9 configuration: default state, trimmed, r = [0.3, 0.1, 0.05] from t = 0.
fn typical_config() -> SimConfig {
    SimConfig {
        shift: ShiftSpec::step(Vector3::new(0.3, 0.1, 0.05), 0.0),
        ..SimConfig::default()
    }
}

/// A typical command: trim plus small lateral deflections (so no term is trivially zero).
fn typical_command(sim: &Simulator) -> Vector3<f64> {
    sim.command_rad()
        + Vector3::new(
            0.3_f64.to_radians(),
            0.2_f64.to_radians(),
            -0.1_f64.to_radians(),
        )
}

fn benches(c: &mut Criterion) {
    let sim = Simulator::new(typical_config()).expect("valid config");
    let cmd = typical_command(&sim);
    let veh = *sim.vehicle();
    let unc = Uncertainty::default();
    // A typical state: a few control steps into the run, with non-zero rates and sideslip.
    let mut warm = sim.clone();
    for _ in 0..20 {
        warm.step(&cmd).expect("finite command");
    }
    let x = *warm.state();
    let held = HeldInputs::new(
        &veh,
        warm.shift_b(),
        warm.config().kappa,
        hsv_env::actuator::surface_commands(&cmd),
    );

    c.bench_function("rhs/dynamics::derivative", |b| {
        b.iter(|| dynamics::state_derivative(black_box(&x), &unc, black_box(&held)))
    });

    let air = warm.air_data();
    let inp = dynamics::aero_input(
        &air,
        &dynamics::block3(&x, idx::OMEGA),
        &dynamics::block3(&x, idx::DELTA),
    );
    c.bench_function("aero::coefficients", |b| {
        b.iter(|| aero::coefficients(black_box(&inp)))
    });

    c.bench_function("atmosphere::ussa76", |b| {
        b.iter(|| atmosphere::ussa76(black_box(33_000.0)))
    });

    // Recomputed once per control step by the simulator (r(t_k), I_C, I_C⁻¹, surface commands).
    let r = warm.shift_b();
    let kappa = warm.config().kappa;
    c.bench_function("held/HeldInputs::new", |b| {
        b.iter(|| HeldInputs::new(&veh, black_box(r), kappa, black_box(cmd)))
    });

    c.bench_function("simulator/step (2 substeps)", |b| {
        b.iter_batched(
            || warm.clone(),
            |mut s| {
                s.step(black_box(&cmd)).expect("finite command");
                s
            },
            BatchSize::SmallInput,
        )
    });

    const N: usize = 64;
    let batch = SimulatorBatch::new(typical_config(), N).expect("valid config");
    let cmds = vec![cmd; N];
    let mut group = c.benchmark_group("batch");
    group.throughput(Throughput::Elements(N as u64));
    group.bench_function("SimulatorBatch::step (64)", |b| {
        b.iter_batched(
            || batch.clone(),
            |mut bt| {
                bt.step(black_box(&cmds)).expect("finite commands");
                bt
            },
            BatchSize::LargeInput,
        )
    });
    // The env layer on top: reference, envelope, observation, reward, record (what the native
    // vector env runs per sub-env), with the trim command so episodes stay long.
    let env_batch = hsv_env::env::batch::HsvEnvBatch::new(
        hsv_env::env::EnvConfig::default(),
        N,
        0,
        1000,
        hsv_env::env::batch::AutoresetMode::NextStep,
    )
    .expect("valid config");
    let trim = env_batch.slots()[0].env.action();
    let actions: Vec<f64> = (0..N).flat_map(|_| trim.iter().copied()).collect();
    group.bench_function("HsvEnvBatch::step (64)", |b| {
        b.iter_batched(
            || env_batch.clone(),
            |mut bt| {
                bt.step(black_box(&actions)).expect("finite actions");
                bt
            },
            BatchSize::LargeInput,
        )
    });
    // One core: the lane kernel alone (64 vehicles in lanes of the dispatched width) and the
    // whole env batch step, on a one-thread pool.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let jobs: Vec<hsv_env::lanes::LaneJob> = env_batch
        .slots()
        .iter()
        .map(|s| s.env.lane_job(&[trim.x, trim.y, trim.z]).expect("finite"))
        .collect();
    let mut out = vec![hsv_env::lanes::LaneResult::default(); N];
    group.bench_function(
        format!(
            "lanes::step (64, one core, {})",
            hsv_env::num::simd_path().name()
        ),
        |b| b.iter(|| hsv_env::lanes::step(black_box(&jobs), &mut out)),
    );
    group.bench_function("HsvEnvBatch::step (64, one core)", |b| {
        b.iter_batched(
            || env_batch.clone(),
            |mut bt| {
                one.install(|| bt.step(black_box(&actions)).expect("finite actions"));
                bt
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
    let mut env = hsv_env::env::HsvEnv::new(hsv_env::env::EnvConfig::default(), 0).expect("env");
    let a = [trim.x, trim.y, trim.z];
    let mut obs = [0f32; 28];
    c.bench_function("env/HsvEnv::step + observation + record", |b| {
        b.iter(|| {
            if env.elapsed_steps() >= 900 {
                env.reset(&Default::default()).expect("reset");
            }
            env.step(black_box(&a)).expect("finite");
            env.write_observation(&mut obs);
            black_box(env.record())
        })
    });
}

criterion_group! {
    name = step;
    config = Criterion::default()
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(30);
    targets = benches
}
criterion_main!(step);
