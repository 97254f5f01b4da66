//! Property-based tests of the env's validation and stepping, with proptest and a
//! fixed case count and seed: any configuration, reset option or action either is rejected and
//! leaves the env bit for bit unchanged (compared through its exact snapshot), or is accepted and
//! then gives finite observations and rewards within the documented bounds, or a documented
//! termination; no step takes longer than a generous bound (a hang guard).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use hsv_env::env::reference::ReferenceKind;
use hsv_env::env::scenario::{
    InitialOptions, ReferenceOptions, ScenarioOptions, Severity, ShiftOptions, UncertaintyOptions,
};
use hsv_env::env::{EnvConfig, HsvEnv};
use hsv_env::observation::{OBS_BOUND, OBS_DIM_PRIVILEGED};
use hsv_env::shift::ShiftProfileKind;
use hsv_env::snapshot;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const STEP_TIME_BOUND_S: f64 = 1.0;
static ACCEPTED_CONFIGS: AtomicUsize = AtomicUsize::new(0);
static ACCEPTED_OPTIONS: AtomicUsize = AtomicUsize::new(0);

/// Plausible values, edge values and hostile values.
fn real() -> impl Strategy<Value = f64> {
    prop_oneof![
        -2.0f64..2.0,
        0.0f64..0.5,
        Just(0.0),
        Just(1e-310),
        Just(1e308),
        Just(-1e308),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(50.0),
        Just(1e17),
        any::<f64>(),
    ]
}

/// Mostly a value in [lo, hi), sometimes any of [`real`].
fn near(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![6 => lo..hi, 1 => real()]
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    )
}

fn check_obs(env: &mut HsvEnv) -> Result<(), TestCaseError> {
    let mut obs = [0f32; OBS_DIM_PRIVILEGED];
    env.write_observation(&mut obs);
    prop_assert!(obs.iter().all(|x| x.is_finite() && x.abs() <= OBS_BOUND));
    Ok(())
}

/// After a step: a finite observation and a reward in [lo, 1].
fn check_outputs(env: &mut HsvEnv, lo: f64) -> Result<(), TestCaseError> {
    check_obs(env)?;
    let r = env.reward();
    prop_assert!(r.is_finite() && r >= lo - 1e-9 && r <= 1.0, "reward {}", r);
    Ok(())
}

fn fly(env: &mut HsvEnv, actions: &[[f64; 3]], lo: f64) -> Result<(), TestCaseError> {
    for a in actions {
        let t0 = Instant::now();
        let res = env.step(a);
        prop_assert!(t0.elapsed().as_secs_f64() < STEP_TIME_BOUND_S);
        if res.is_err() {
            continue;
        }
        check_outputs(env, lo)?;
        if env.termination().is_some() {
            break;
        }
    }
    Ok(())
}

#[test]
fn configurations_are_rejected_or_fly_within_bounds() {
    let strat = (
        near(0.01, 0.2),
        prop_oneof![6 => 1u32..4, 1 => 0u32..2000],
        near(0.0, 0.5),
        near(0.0, 0.5),
        near(0.0, 2.0),
        near(0.0, 100.0),
        prop::array::uniform3(near(0.0, 3.0)),
        (near(0.05, 0.2), near(0.3, 1.0)).prop_map(|(a, b)| [a, b]),
        prop::option::of(prop::array::uniform4(near(0.0, 1.0))),
        prop::option::of(0u32..3_000_000),
    );
    runner(200)
        .run(
            &strat,
            |(kappa, substeps, noise, aero_u, w_t, w_x, amp, freq, sev_w, max_steps)| {
                let mut c = EnvConfig {
                    kappa,
                    substeps,
                    obs_noise: [noise; OBS_DIM_PRIVILEGED],
                    max_episode_steps: max_steps,
                    ..EnvConfig::default()
                };
                c.distribution.aero_uncertainty = Some(aero_u);
                c.distribution.reference_amplitude_deg_s = amp;
                c.distribution.reference_frequency_hz = freq;
                c.distribution.severity_weights = sev_w;
                c.reward.tracking = w_t;
                c.reward.termination = w_x;
                let Ok(mut env) = HsvEnv::new(c, 3) else {
                    return Ok(());
                };
                prop_assert!(c.validate().is_ok());
                ACCEPTED_CONFIGS.fetch_add(1, Ordering::Relaxed);
                let w = &c.reward;
                let lo = 1.0 - w.tracking - w.effort - w.variation - w.termination;
                check_obs(&mut env)?;
                fly(&mut env, &[[0.3, -0.2, 0.1]; 20], lo)
            },
        )
        .unwrap();
    // the strategy reaches both outcomes
    assert!(ACCEPTED_CONFIGS.load(Ordering::Relaxed) >= 5);
}

fn options() -> impl Strategy<Value = ScenarioOptions> {
    (
        prop::option::of(prop::sample::select(Severity::ALL.to_vec())),
        prop::option::of(prop::sample::select(ShiftProfileKind::ALL.to_vec())),
        prop::option::of(prop::array::uniform3(near(-0.3, 0.3))),
        prop::option::of(near(0.0, 5.0)),
        prop::option::of(near(0.1, 3.0)),
        prop::option::of(near(0.1, 5.0)),
        prop::option::of(prop::sample::select(ReferenceKind::ALL.to_vec())),
        prop::option::of(prop::array::uniform3(near(0.0, 1.0))),
        prop::option::of(prop::array::uniform3(near(0.1, 1.0))),
        prop::option::of(near(-0.5, 0.5)),
        prop::option::of(prop::array::uniform6(near(0.8, 1.2))),
        prop::option::of(near(0.8, 1.2)),
    )
        .prop_map(
            |(sev, prof, vec, onset, ramp, f, rk, amp, rf, alt, aero, rho)| ScenarioOptions {
                severity: sev,
                shift: ShiftOptions {
                    profile: prof,
                    vector_m: vec,
                    onset_s: onset,
                    ramp_time_s: ramp,
                    frequency_hz: f,
                },
                reference: ReferenceOptions {
                    kind: rk,
                    amplitude_deg_s: amp,
                    frequency_hz: rf,
                    ..Default::default()
                },
                initial: InitialOptions {
                    altitude_m: alt.map(|h| 33_000.0 + 1e4 * h),
                    ..Default::default()
                },
                uncertainty: UncertaintyOptions {
                    aero_scale: aero,
                    density_scale: rho,
                },
                ..ScenarioOptions::default()
            },
        )
}

#[test]
fn reset_options_are_rejected_unchanged_or_fly_within_bounds() {
    runner(300)
        .run(&options(), |opts| {
            let mut env = HsvEnv::new(EnvConfig::default(), 1).unwrap();
            env.step(&[0.1, 0.0, 0.0]).unwrap();
            let before = snapshot::encode(&env);
            match env.reset(&opts) {
                Err(_) => prop_assert_eq!(snapshot::encode(&env), before),
                Ok(()) => {
                    ACCEPTED_OPTIONS.fetch_add(1, Ordering::Relaxed);
                    check_obs(&mut env)?;
                    fly(&mut env, &[[0.2, 0.2, -0.2]; 30], -50.25)?;
                }
            }
            Ok(())
        })
        .unwrap();
    assert!(ACCEPTED_OPTIONS.load(Ordering::Relaxed) >= 5);
}

#[test]
fn actions_are_rejected_unchanged_or_step_within_bounds() {
    let strat = prop::collection::vec(prop::array::uniform3(near(-1.5, 1.5)), 1..40);
    runner(100)
        .run(&strat, |actions| {
            let mut env = HsvEnv::new(
                EnvConfig {
                    max_episode_steps: Some(30),
                    ..EnvConfig::default()
                },
                2,
            )
            .unwrap();
            for a in &actions {
                let before = snapshot::encode(&env);
                let t0 = Instant::now();
                let res = env.step(a);
                prop_assert!(t0.elapsed().as_secs_f64() < STEP_TIME_BOUND_S);
                match res {
                    Err(_) => prop_assert_eq!(snapshot::encode(&env), before),
                    Ok(()) => {
                        check_outputs(&mut env, -50.25)?;
                        if env.termination().is_some() || env.truncated() {
                            break;
                        }
                    }
                }
            }
            Ok(())
        })
        .unwrap();
}
