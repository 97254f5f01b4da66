//! One physics source (docs/model.md §6.2, §7), run as `f64` and in lanes (`hsv_env::lanes`):
//! - one control step of a batch in lanes is, bit for bit, each `Simulator`'s own step and the
//!   `f64` control step of `dynamics::control_step`, air data and bank included;
//! - every SIMD path, every lane and every group size give the same bits;
//! - a lockstep align check (as EnvPool does it), now an equality: the env and a `Simulator`
//!   twin, each flown in closed loop by a smooth nominal-inversion law on a severe scenario with
//!   model errors (ideal sensors), fly bit-identical states at every step of a 10 s episode, and
//!   so do an env and a `Simulator` given the same open-loop commands.

use hsv_env::controllers::{normalise_action, NominalModel};
use hsv_env::dynamics::{self, idx, StateVector, Uncertainty};
use hsv_env::env::conditions::{ConditionSet, ConditionsSpec};
use hsv_env::env::scenario::{ScenarioOptions, Severity};
use hsv_env::env::{EnvConfig, HsvEnv};
use hsv_env::lanes::{self, LaneJob, LaneResult};
use hsv_env::num::SimdPath;
use hsv_env::observation::Observation;
use hsv_env::sensors::Sensors;
use hsv_env::shift::ShiftSpec;
use hsv_env::vehicle::SURFACE_LIMIT_RAD;
use hsv_env::{InitialCondition, SimConfig, Simulator};
use nalgebra::Vector3;
use rand::Rng;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Largest relative difference of two states, block by block: ‖Δ‖/max(‖b‖, range) per block,
/// where the range is the block's scale in the envelope (docs/model.md §8): 1 m, 1 m/s, 1, the
/// 30°/s rate limit and the 20° surface limit (rates and deflections sit near zero, where a
/// relative measure without a scale means nothing).
fn state_rel(a: &StateVector, b: &StateVector) -> f64 {
    let blocks = [
        (idx::POS, 3, 1.0),
        (idx::VEL, 3, 1.0),
        (idx::QUAT, 4, 1.0),
        (idx::OMEGA, 3, hsv_env::envelope::RATE_MAX_RAD_S),
        (idx::DELTA, 3, SURFACE_LIMIT_RAD),
    ];
    blocks
        .iter()
        .map(|&(at, n, floor)| {
            let d = (at..at + n)
                .map(|i| (a[i] - b[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            let s = (at..at + n).map(|i| b[i].powi(2)).sum::<f64>().sqrt();
            d / s.max(floor)
        })
        .fold(0.0, f64::max)
}

/// Simulators at varied conditions, shifts, model errors and commands.
fn varied(n: usize, seed: u64) -> Vec<(Simulator, Vector3<f64>)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let cfg = SimConfig {
                shift: ShiftSpec::step(
                    Vector3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-0.3..0.3),
                        rng.random_range(-0.3..0.3),
                    ),
                    0.0,
                ),
                uncertainty: Uncertainty {
                    aero_scale: std::array::from_fn(|_| rng.random_range(0.8..1.2)),
                    density_scale: rng.random_range(0.8..1.2),
                },
                substeps: if i % 5 == 4 { 3 } else { 2 },
                thrust_n: if i % 3 == 0 { 1.0e5 } else { 0.0 },
                ..SimConfig::default()
            };
            let mut sim = Simulator::new(cfg).unwrap();
            let init = InitialCondition {
                altitude_m: rng.random_range(25_000.0..45_000.0),
                airspeed_m_s: rng.random_range(3000.0..5500.0),
                alpha_rad: rng.random_range(0.0..6.0) * DEG,
                beta_rad: rng.random_range(-2.0..2.0) * DEG,
                mu_rad: rng.random_range(-30.0..30.0) * DEG,
                omega_b: Vector3::new(
                    rng.random_range(-5.0..5.0) * DEG,
                    rng.random_range(-5.0..5.0) * DEG,
                    rng.random_range(-5.0..5.0) * DEG,
                ),
                ..InitialCondition::default()
            };
            sim.reset(&init, true).unwrap();
            let cmd = sim.command_rad()
                + Vector3::new(
                    rng.random_range(-3.0..3.0) * DEG,
                    rng.random_range(-3.0..3.0) * DEG,
                    rng.random_range(-3.0..3.0) * DEG,
                );
            (sim, cmd)
        })
        .collect()
}

fn state_bits(x: &StateVector) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn one_step_in_lanes_is_the_f64_step_bit_for_bit() {
    let cases = varied(40, 1);
    let jobs: Vec<LaneJob> = cases.iter().map(|(s, c)| s.lane_job(c).unwrap()).collect();
    let mut out = vec![LaneResult::default(); jobs.len()];
    lanes::step(&jobs, &mut out);
    for (i, ((sim, cmd), lane)) in cases.iter().zip(&out).enumerate() {
        // The Simulator's own step.
        let mut s = sim.clone();
        s.step(cmd).unwrap();
        assert_eq!(state_bits(&lane.x), state_bits(s.state()), "case {i}");
        // The air data and bank of the end state, computed as f64.
        let (air, mu) = s.air_data_and_bank();
        assert_eq!(lane.air, air, "case {i}");
        assert_eq!(lane.mu_rad.to_bits(), mu.to_bits(), "case {i}");
        // The control step written over Real, run as f64 (no lanes, no target features).
        let job = &jobs[i];
        let mut x = dynamics::state_array(&job.x);
        let held = dynamics::Held::<f64>::gather(|_| (&job.held, &job.unc));
        dynamics::control_step(&mut x, &held, job.substeps, &|x, h| {
            dynamics::derivative(x, h)
        });
        let lane_x: Vec<u64> = lane.x.iter().map(|v| v.to_bits()).collect();
        assert_eq!(lane_x, x.map(f64::to_bits).to_vec(), "case {i}");
    }
    // The steps are not trivial: the states moved.
    let moved = cases
        .iter()
        .zip(&out)
        .all(|((sim, _), lane)| state_rel(&lane.x, sim.state()) > 1e-9);
    assert!(moved);
}

#[test]
fn every_path_lane_and_group_gives_the_same_bits() {
    let cases = varied(13, 2);
    let jobs: Vec<LaneJob> = cases.iter().map(|(s, c)| s.lane_job(c).unwrap()).collect();
    let mut reference = vec![LaneResult::default(); jobs.len()];
    lanes::step_with(SimdPath::Scalar, &jobs, &mut reference);
    let bits = |r: &LaneResult| {
        let mut v: Vec<u64> = r.x.iter().map(|x| x.to_bits()).collect();
        v.extend(
            [
                r.air.alpha_rad,
                r.air.beta_rad,
                r.air.mach,
                r.air.qbar_pa,
                r.mu_rad,
            ]
            .map(f64::to_bits),
        );
        v
    };
    let paths: Vec<SimdPath> = SimdPath::ALL
        .into_iter()
        .filter(|p| p.available())
        .collect();
    for path in &paths {
        // The whole set at once (lanes padded at the end), each job alone, and rotated.
        let mut all = vec![LaneResult::default(); jobs.len()];
        lanes::step_with(*path, &jobs, &mut all);
        for (i, job) in jobs.iter().enumerate() {
            let mut one = [LaneResult::default()];
            lanes::step_with(*path, std::slice::from_ref(job), &mut one);
            assert_eq!(
                bits(&one[0]),
                bits(&reference[i]),
                "{path:?} alone, job {i}"
            );
            assert_eq!(
                bits(&all[i]),
                bits(&reference[i]),
                "{path:?} in a batch, job {i}"
            );
        }
        let mut rotated = jobs.clone();
        rotated.rotate_left(3);
        let mut rot = vec![LaneResult::default(); jobs.len()];
        lanes::step_with(*path, &rotated, &mut rot);
        for i in 0..jobs.len() {
            assert_eq!(
                bits(&rot[i]),
                bits(&reference[(i + 3) % jobs.len()]),
                "{path:?} rotated"
            );
        }
    }
    assert!(paths.contains(&hsv_env::num::simd_path()));
}

/// The observation a controller sees of the scalar twin (f64, no encoding), built as the env
/// builds it: through the episode's (here perfect) sensors.
fn twin_observation(
    sim: &Simulator,
    sensors: &Sensors,
    env_obs: &Observation,
    prev: Vector3<f64>,
) -> Observation {
    let (air, mu) = sim.air_data_and_bank();
    let omega = dynamics::block3(sim.state(), idx::OMEGA);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let measured = sensors.measure(&omega, &air, mu, &mut rng);
    Observation::from_measured(
        &measured,
        dynamics::block3(sim.state(), idx::DELTA),
        env_obs.omega_ref,
        env_obs.omega_ref_dot,
        prev,
        None,
    )
}

/// An env of seed `seed` reset to a drawn severe episode under ideal conditions.
fn ideal_severe_env(seed: u64) -> HsvEnv {
    let mut env = HsvEnv::new(EnvConfig::default(), seed).unwrap();
    env.reset(&ScenarioOptions {
        severity: Some(Severity::Severe),
        conditions: Some(ConditionsSpec::Named(ConditionSet::Ideal)),
        ..ScenarioOptions::default()
    })
    .unwrap();
    env
}

#[test]
fn lockstep_episode_against_the_scalar_reference() {
    // Ideal conditions (perfect sensors), so that both controllers see the true state; the model
    // errors are set explicitly below.
    let mut env = ideal_severe_env(7);
    let mut scenario = *env.scenario();
    scenario.uncertainty = Uncertainty {
        aero_scale: [1.05, 0.95, 1.1, 0.9, 1.08, 0.93],
        density_scale: 1.07,
    };
    env.start(scenario).unwrap();
    let mut twin = Simulator::new(SimConfig {
        kappa: env.config().kappa,
        substeps: env.config().substeps,
        shift: scenario.shift,
        uncertainty: scenario.uncertainty,
        seed: scenario.episode_seed,
        ..SimConfig::default()
    })
    .unwrap();
    twin.reset(&scenario.initial, true).unwrap();
    assert_eq!(twin.state(), env.simulator().state());
    // A smooth law flies both: nominal-model inversion u = G⁻¹(ω̇_ref − λ e − f) (docs/model.md
    // §6.4), Lipschitz in the observation, so that the check measures the physics. (The terminal
    // sliding-mode laws are not Lipschitz at zero error: |s|^γ with γ < 1 turns a 1e-16
    // difference near s = 0 into a much larger one.)
    let model = NominalModel::new();
    let lambda = 5.0;
    let law = |o: &Observation| {
        let m = model.eval(o).expect("finite model");
        let u = m.g_inv * (o.omega_ref_dot - o.rate_error * lambda - m.f);
        normalise_action(&u).map(|x| x.clamp(-1.0, 1.0))
    };
    let mut prev = env.action();
    let start = *twin.state();
    for k in 0..1000 {
        let obs = env.observation();
        let twin_obs = twin_observation(&twin, &scenario.sensors, &obs, prev);
        assert_eq!(obs, twin_obs, "observation at step {k}");
        let a_env = law(&obs);
        let a_twin = law(&twin_obs);
        env.step(&a_env.into()).unwrap();
        twin.step(&(a_twin * SURFACE_LIMIT_RAD)).unwrap();
        prev = a_twin;
        assert!(env.termination().is_none(), "left the envelope at step {k}");
        assert_eq!(
            state_bits(env.simulator().state()),
            state_bits(twin.state()),
            "state at step {k}"
        );
    }
    // The episode flew somewhere: the check compares real trajectories.
    assert!(state_rel(twin.state(), &start) > 1e-3);
}

/// A `Simulator` and an `HSVCentroid-v0` env under ideal conditions, from the same trimmed start
/// with the same shift and surface commands, fly bit-identical states at every step (and the
/// env's observation is the simulator's state).
#[test]
fn a_simulator_and_an_env_fly_bit_identical_trajectories() {
    let mut env = ideal_severe_env(3);
    let scenario = *env.scenario();
    let mut sim = Simulator::new(SimConfig {
        kappa: env.config().kappa,
        substeps: env.config().substeps,
        shift: scenario.shift,
        uncertainty: scenario.uncertainty,
        seed: scenario.episode_seed,
        ..SimConfig::default()
    })
    .unwrap();
    sim.reset(&scenario.initial, true).unwrap();
    assert_eq!(state_bits(sim.state()), state_bits(env.simulator().state()));
    let trim = env.action();
    for k in 0..600 {
        let t = k as f64 * 0.01;
        let a = trim
            + Vector3::new(
                0.02 * (2.1 * t).sin(),
                0.03 * (1.3 * t).cos() - 0.03,
                -0.01 * (0.7 * t).sin(),
            );
        env.step(&a.into()).unwrap();
        sim.step(&(a * SURFACE_LIMIT_RAD)).unwrap();
        assert_eq!(
            state_bits(env.simulator().state()),
            state_bits(sim.state()),
            "step {k}"
        );
        let (air, mu) = sim.air_data_and_bank();
        let obs = env.observation();
        assert_eq!(
            obs.air,
            hsv_env::dynamics::AirState::new(&air, mu),
            "step {k}"
        );
        if env.termination().is_some() {
            assert!(k > 100, "left the envelope early, at step {k}");
            break;
        }
    }
    assert_eq!(sim.shift_b(), env.simulator().shift_b());
}

#[test]
fn sensor_normals_give_the_same_bits_on_every_path() {
    use hsv_env::num::{normals8_with, SimdPath};
    let mut u1 = [0.0; 8];
    let mut u2 = [0.0; 8];
    for trial in 0..2000 {
        for k in 0..8 {
            let a = ((trial * 8 + k) as f64 * 0.754_877_666_2).fract();
            u1[k] = 1.0 - a;
            u2[k] = (a * 7.0 + 0.123).fract();
        }
        let reference = normals8_with(SimdPath::Scalar, u1, u2);
        for path in SimdPath::ALL.into_iter().filter(|p| p.available()) {
            let got = normals8_with(path, u1, u2);
            for k in 0..8 {
                assert_eq!(
                    got[k].to_bits(),
                    reference[k].to_bits(),
                    "{path:?} lane {k}"
                );
                let want = (-2.0 * u1[k].ln()).sqrt() * (std::f64::consts::TAU * u2[k]).cos();
                assert!((got[k] - want).abs() <= 16.0 * f64::EPSILON * want.abs().max(1.0));
            }
        }
    }
}

/// A batch big enough to be split across the pool's threads (and its tasks claimed in any
/// order) flies bit for bit what the same sub-envs fly alone, autoresets included.
#[test]
fn a_split_batch_flies_the_single_envs_bit_for_bit() {
    use hsv_env::env::batch::{AutoresetMode, HsvEnvBatch};
    use hsv_env::env::scenario::ScenarioOptions;
    use hsv_env::env::{EnvConfig, HsvEnv};
    use hsv_env::simulator::batch_seed;
    const N: usize = 72; // above CHUNK_PARALLEL_FROM, not a multiple of the lane group
    let steps = 60;
    let cfg = EnvConfig {
        max_episode_steps: Some(25),
        ..EnvConfig::default()
    };
    const { assert!(N >= hsv_env::parallel::CHUNK_PARALLEL_FROM) };
    let mut batch = HsvEnvBatch::new(cfg, N, 11, 25, AutoresetMode::NextStep).unwrap();
    let mut singles: Vec<HsvEnv> = (0..N)
        .map(|i| HsvEnv::new(cfg, batch_seed(11, i)).unwrap())
        .collect();
    let mut needs_reset = [false; N];
    let mut obs = [0f32; 32];
    for k in 0..steps {
        let actions: Vec<f64> = (0..3 * N)
            .map(|j| 0.05 * ((j * 7 + k * 13) % 17) as f64 / 17.0 - 0.025)
            .collect();
        batch.step(&actions).unwrap();
        for (i, e) in singles.iter_mut().enumerate() {
            if needs_reset[i] {
                e.reset(&ScenarioOptions::default()).unwrap();
                needs_reset[i] = false;
            } else {
                e.step(&[actions[3 * i], actions[3 * i + 1], actions[3 * i + 2]])
                    .unwrap();
                needs_reset[i] = e.termination().is_some() || e.truncated();
            }
            let d = cfg.obs_dim();
            e.write_observation(&mut obs[..d]);
            let out = &batch.outputs()[i];
            for (j, (a, b)) in out.obs[..d].iter().zip(&obs[..d]).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "step {k} env {i} obs {j}");
            }
            if !out.was_reset {
                assert_eq!(
                    out.reward.to_bits(),
                    e.reward().to_bits(),
                    "step {k} env {i}"
                );
            }
        }
    }
}
