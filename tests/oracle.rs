//! The oracle's model is the truth (docs/benchmark.md §4): at the env's current state its
//! f + G u0 equals the physics' ω̇ (docs/model.md §6.2, zero shift rate) to round-off, and its G
//! equals the physics' ∂ω̇/∂u by finite differences; the nominal model does neither. The same
//! holds under an `effectiveness` fault (docs/model.md §7.1, version 4: the increments scaled
//! from their undeflected value, which f carries and G's column λ_j ∂C/∂δ_j).

use hsv_env::actuator;
use hsv_env::controllers::{self, true_rate_model, PlantTruth, TRUTH_DIM};
use hsv_env::dynamics::{self, idx};
use hsv_env::env::scenario::{FaultOptions, ScenarioOptions, Severity, ShiftOptions};
use hsv_env::env::{EnvConfig, HsvEnv};
use hsv_env::fault::{FaultKind, Surface};
use hsv_env::observation::Observation;
use nalgebra::{Matrix3, Vector3};

/// An env of the realistic set (model error, shifted vehicle) after `steps` steps of a small
/// constant action.
fn flown_env(seed: u64, steps: usize) -> HsvEnv {
    flown_env_with(seed, steps, ScenarioOptions::default())
}

/// [`flown_env`] with further reset options `extra` (a fault).
fn flown_env_with(seed: u64, steps: usize, extra: ScenarioOptions) -> HsvEnv {
    let mut env = HsvEnv::new(EnvConfig::default(), seed).unwrap();
    env.reset(&ScenarioOptions {
        severity: Some(Severity::Severe),
        shift: ShiftOptions {
            onset_s: Some(1.0),
            ..extra.shift
        },
        ..extra
    })
    .unwrap();
    let trim = env.action();
    for k in 0..steps {
        let a = [0.01 * (k as f64 * 0.05).sin(), trim.y, -0.005];
        env.step(&a).unwrap();
    }
    env
}

/// The observation of the true state (perfect sensors, f64).
fn true_observation(env: &HsvEnv) -> Observation {
    let sim = env.simulator();
    let (_, _, _, mu, _, _) = dynamics::wind_axis_angles(sim.state());
    Observation::of_state(
        sim.state(),
        &sim.air_data(),
        mu,
        env.rate_ref(),
        Vector3::zeros(),
        env.action(),
        None,
    )
}

fn omega_dot(env: &HsvEnv) -> Vector3<f64> {
    dynamics::block3(&env.simulator().derivative(), idx::OMEGA)
}

#[test]
fn oracle_model_equals_the_true_rate_dynamics() {
    for seed in [3_u64, 17, 404] {
        check_true_rate_model(&flown_env(seed, 250), seed);
    }
}

#[test]
fn oracle_model_equals_the_true_rate_dynamics_under_an_effectiveness_fault() {
    for (seed, surface, lambda) in [
        (3_u64, Surface::Rudder, 0.0),
        (17, Surface::LeftElevon, 0.4),
        (404, Surface::RightElevon, 0.7),
    ] {
        let env = flown_env_with(
            seed,
            250,
            ScenarioOptions {
                fault: FaultOptions {
                    kind: Some(FaultKind::Effectiveness),
                    surface: Some(surface),
                    onset_s: Some(0.5),
                    effectiveness: Some(lambda),
                    ..Default::default()
                },
                ..Default::default()
            },
        );
        assert!(env.simulator().fault().active());
        let truth = env.truth();
        assert_eq!(truth.effectiveness[surface as usize], lambda);
        check_true_rate_model(&env, seed);
    }
}

/// f + G u0 of the oracle's model is the physics' ω̇ at `env`'s state, and G its ∂ω̇/∂u.
fn check_true_rate_model(env: &HsvEnv, seed: u64) {
    let truth = env.truth();
    assert!(
        truth.shift_b.norm() > 1e-3,
        "the test needs a shifted vehicle"
    );
    assert!(truth
        .uncertainty
        .aero_scale
        .iter()
        .any(|k| (k - 1.0).abs() > 1e-3));
    let obs = true_observation(env);
    let (f, g) = true_rate_model(&truth, &obs).unwrap();
    let u0 = actuator::virtual_from_surfaces(&obs.delta);
    let w_dot = omega_dot(env);
    let model = f + g * u0;
    let err = (model - w_dot).norm();
    assert!(
        err <= 1e-12 * w_dot.norm().max(1e-3),
        "seed {seed}: |f + G u0 − ω̇| = {err:e}, ω̇ = {w_dot}"
    );
    // the nominal model misses the shift and the model error by far more than round-off
    let (fn_, gn) = env.simulator().nominal_model();
    let nominal_err = (fn_ + gn * u0 - w_dot).norm();
    assert!(
        nominal_err > 1e6 * err.max(1e-18),
        "seed {seed}: nominal error {nominal_err:e}"
    );

    // G = ∂ω̇/∂u: central differences of the physics in the surface states, through the mixing
    let h = 1e-6;
    let mut d_dsurf = Matrix3::zeros();
    for j in 0..3 {
        let mut col = Vector3::zeros();
        for (sgn, w) in [(1.0, 0.5), (-1.0, -0.5)] {
            let mut sim = env.simulator().clone();
            let mut x = *sim.state();
            x[idx::DELTA + j] += sgn * h;
            sim.set_state(x).unwrap();
            col += w * dynamics::block3(&sim.derivative(), idx::OMEGA) / h;
        }
        d_dsurf.set_column(j, &col);
    }
    let g_fd = d_dsurf * actuator::mixing_matrix();
    let rel = (g - g_fd).norm() / g_fd.norm();
    assert!(
        rel < 1e-6,
        "seed {seed}: G differs from finite differences by {rel:e}"
    );
}

#[test]
fn truth_round_trips_and_is_checked() {
    let env = flown_env(5, 120);
    let t = env.truth();
    let back = PlantTruth::from_slice(&t.to_array()).unwrap();
    assert_eq!(back, t);
    assert!(PlantTruth::from_slice(&[0.0; TRUTH_DIM - 1]).is_err());
    let mut bad = t.to_array();
    bad[0] = f64::NAN;
    assert!(PlantTruth::from_slice(&bad).is_err());
}

#[test]
fn only_the_oracle_takes_the_truth_and_it_acts_on_it() {
    let env = flown_env(11, 300);
    let truth = env.truth();
    let mut tsmc = controllers::make("tsmc").unwrap();
    assert!(tsmc.set_truth(&truth).is_err());
    let mut oracle = controllers::make(controllers::TSMC_ORACLE_NAME).unwrap();
    assert_eq!(oracle.name(), controllers::TSMC_ORACLE_NAME);
    // the same law and gains as TSMC
    assert_eq!(oracle.gains(), tsmc.gains());
    let obs = env.observation();
    // without the truth the oracle does not fly the nominal model: it returns zero
    assert_eq!(oracle.act(&obs), Vector3::zeros());
    oracle.reset();
    oracle.set_truth(&truth).unwrap();
    let a_oracle = oracle.act(&obs);
    let a_tsmc = tsmc.act(&obs);
    assert!(a_oracle.iter().all(|v| v.is_finite()));
    assert!(
        (a_oracle - a_tsmc).norm() > 1e-6,
        "the true model changes the command"
    );
    // with a truth equal to the nominal vehicle (no shift, no model error) it is TSMC exactly
    let nominal = PlantTruth {
        shift_b: Vector3::zeros(),
        inertia_c: hsv_env::vehicle::Vehicle::default().j0,
        uncertainty: Default::default(),
        ..truth
    };
    let (mut o2, mut t2) = (
        controllers::make("tsmc_oracle").unwrap(),
        controllers::make("tsmc").unwrap(),
    );
    o2.set_truth(&nominal).unwrap();
    let (a, b) = (o2.act(&obs), t2.act(&obs));
    assert!((a - b).norm() < 1e-9, "{a} vs {b}");
}
