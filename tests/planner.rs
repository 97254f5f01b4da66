//! The planner of docs/benchmark.md §4 (`src/planner.rs`): its prediction is the plant's own
//! future bit for bit, it is deterministic and leaves the plant untouched, it plans around a
//! delay and a stuck surface, and its settings are checked. `mpc` (the planner on the nominal
//! plant) flies from the observation alone.

use hsv_env::controllers;
use hsv_env::env::scenario::{FaultOptions, ScenarioOptions, Severity, ShiftOptions};
use hsv_env::env::{EnvConfig, HsvEnv};
use hsv_env::fault::{FaultKind, Surface};
use hsv_env::observation::Observation;
use hsv_env::planner::{fly, Feedback, Planner, PlannerConfig, ReferenceSource};
use nalgebra::{Matrix3, Vector3};

fn env_with(seed: u64, extra: ScenarioOptions) -> HsvEnv {
    let mut env = HsvEnv::new(EnvConfig::default(), seed).unwrap();
    env.reset(&ScenarioOptions {
        severity: Some(Severity::Severe),
        shift: ShiftOptions {
            onset_s: Some(0.05),
            ..extra.shift
        },
        ..extra
    })
    .unwrap();
    env
}

fn no_feedback() -> Feedback {
    Feedback {
        gain: Matrix3::zeros(),
        feedforward: Matrix3::zeros(),
    }
}

/// The rollout of several action sequences, stepped together in the lanes, is each plant's own
/// trajectory: state, time and reference equal `HsvEnv::step`'s bit for bit, with a delay in
/// the line and a fault that starts inside the horizon.
#[test]
fn prediction_equals_the_plant_bit_for_bit() {
    let env = env_with(
        3,
        ScenarioOptions {
            delay_steps: Some(2),
            fault: FaultOptions {
                kind: Some(FaultKind::Effectiveness),
                surface: Some(Surface::LeftElevon),
                onset_s: Some(0.04),
                effectiveness: Some(0.4),
                ..Default::default()
            },
            ..Default::default()
        },
    );
    let seqs: Vec<Vec<Vector3<f64>>> = (0..11)
        .map(|i| {
            (0..12)
                .map(|t| Vector3::new(0.01 * i as f64, 0.02 * (t as f64 * 0.3).sin(), -0.01))
                .collect()
        })
        .collect();
    let mut predicted = vec![Vec::new(); seqs.len()];
    fly(
        &PlannerConfig::default(),
        &env,
        &no_feedback(),
        ReferenceSource::Plant,
        &seqs,
        |i, _t, e, _a, _p, _l, _r| {
            predicted[i].push((*e.simulator().state(), e.time(), e.rate_ref()))
        },
    );
    for (i, seq) in seqs.iter().enumerate() {
        let mut plant = env.clone();
        for (t, a) in seq.iter().enumerate() {
            plant.step(&[a.x, a.y, a.z]).unwrap();
            let (x, time, rref) = &predicted[i][t];
            assert_eq!(plant.simulator().state(), x, "sequence {i} step {t}");
            assert_eq!(plant.time().to_bits(), time.to_bits());
            assert_eq!(plant.rate_ref(), *rref);
        }
    }
}

/// The first step alone: the planner's one-step prediction of its own chosen action is the
/// plant's next state.
#[test]
fn one_step_prediction_of_the_chosen_action() {
    let env = env_with(5, ScenarioOptions::default());
    let mut p = Planner::new(PlannerConfig::default()).unwrap();
    let a = p.act(&env);
    let mut predicted = None;
    let seq = vec![vec![Vector3::from(a)]];
    fly(
        &PlannerConfig::default(),
        &env,
        &no_feedback(),
        ReferenceSource::Plant,
        &seq,
        |_, _, e, _, _, _, _| predicted = Some(*e.simulator().state()),
    );
    let mut plant = env.clone();
    plant.step(&a).unwrap();
    assert_eq!(Some(*plant.simulator().state()), predicted);
}

/// Two planners on one plant choose the same bits; planning changes nothing of the plant.
#[test]
fn deterministic_and_leaves_the_plant_alone() {
    let mut env = env_with(7, ScenarioOptions::default());
    let mut a = Planner::new(PlannerConfig::default()).unwrap();
    let mut b = a.clone();
    for _ in 0..30 {
        let before = env.clone();
        let ua = a.act(&env);
        assert_eq!(
            hsv_env::snapshot::encode(&before),
            hsv_env::snapshot::encode(&env)
        );
        let ub = b.act(&env);
        assert_eq!(ua.map(f64::to_bits), ub.map(f64::to_bits));
        assert!(ua.iter().all(|u| u.is_finite() && u.abs() <= 1.0));
        env.step(&ua).unwrap();
    }
    let s = a.stats();
    assert_eq!(s.steps, 30);
    assert!(s.rollouts >= 30 * 16, "{s:?}");
}

fn rms_after(
    env: &mut HsvEnv,
    mut act: impl FnMut(&HsvEnv) -> [f64; 3],
    steps: usize,
) -> (f64, bool) {
    let mut sum = 0.0;
    for _ in 0..steps {
        let a = act(env);
        env.step(&a).unwrap();
        sum += (env.rate_error() * 180.0 / std::f64::consts::PI).norm_squared();
        if env.termination().is_some() {
            return ((sum / steps as f64).sqrt(), false);
        }
    }
    ((sum / steps as f64).sqrt(), true)
}

/// The floor flies a severe shift with a 40 ms delay and beats TSMC + SMDO there.
#[test]
fn floor_beats_the_best_baseline_with_a_delay() {
    let opts = ScenarioOptions {
        delay_steps: Some(4),
        ..Default::default()
    };
    let mut p = Planner::new(PlannerConfig::default()).unwrap();
    let (oracle, ok) = rms_after(&mut env_with(11, opts), |e| p.act(e), 300);
    let mut c = controllers::make("tsmc_smdo").unwrap();
    let (smdo, _) = rms_after(
        &mut env_with(11, opts),
        |e| {
            let o = e.observation();
            let mut buf = [0f32; hsv_env::observation::OBS_DIM_PRIVILEGED];
            o.encode(&mut buf);
            c.act(&Observation::decode(&buf[..o.dim()])).into()
        },
        300,
    );
    assert!(ok);
    assert!(oracle < smdo, "oracle {oracle} vs tsmc_smdo {smdo}");
}

/// A stuck elevon switches the planner to its long horizon, and it keeps the vehicle inside
/// the envelope.
#[test]
fn flies_a_stuck_elevon() {
    let opts = ScenarioOptions {
        delay_steps: Some(1),
        fault: FaultOptions {
            kind: Some(FaultKind::Stuck),
            surface: Some(Surface::RightElevon),
            onset_s: Some(0.1),
            offset_deg: Some(2.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut env = env_with(13, opts);
    let mut p = Planner::new(PlannerConfig::default()).unwrap();
    let (_, ok) = rms_after(&mut env, |e| p.act(e), 200);
    assert!(ok, "left the envelope: {:?}", env.termination());
    let long: usize = PlannerConfig::default().stuck_blocks.iter().sum();
    assert_eq!(p.plan().len(), long);
}

/// An elevon weakened below `weak_effectiveness` gets the long horizon from the fault's onset
/// on; one above it, or before the onset, keeps the short one.
#[test]
fn a_weak_surface_gets_the_long_horizon_from_its_onset() {
    let config = PlannerConfig {
        weak_effectiveness: 0.5,
        ..Default::default()
    };
    let short: usize = config.blocks.iter().sum();
    let long: usize = config.stuck_blocks.iter().sum();
    for (lambda, want) in [(0.4, long), (0.6, short)] {
        let opts = ScenarioOptions {
            fault: FaultOptions {
                kind: Some(FaultKind::Effectiveness),
                surface: Some(Surface::LeftElevon),
                onset_s: Some(0.05),
                effectiveness: Some(lambda),
                ..Default::default()
            },
            ..Default::default()
        };
        let mut env = env_with(21, opts);
        let mut p = Planner::new(config.clone()).unwrap();
        let a = p.act(&env);
        assert_eq!(p.plan().len(), short, "before the onset (λ = {lambda})");
        env.step(&a).unwrap();
        for _ in 0..10 {
            let a = p.act(&env);
            env.step(&a).unwrap();
        }
        assert_eq!(p.plan().len(), want, "after the onset (λ = {lambda})");
    }
}

#[test]
fn settings_are_checked() {
    let bad = [
        PlannerConfig {
            blocks: vec![],
            ..Default::default()
        },
        PlannerConfig {
            blocks: vec![0, 3],
            ..Default::default()
        },
        PlannerConfig {
            stuck_blocks: vec![150, 100],
            ..Default::default()
        },
        PlannerConfig {
            weak_effectiveness: 1.5,
            ..Default::default()
        },
        PlannerConfig {
            weak_effectiveness: f64::NAN,
            ..Default::default()
        },
        PlannerConfig {
            fd_step: f64::NAN,
            ..Default::default()
        },
        PlannerConfig {
            iterations: 0,
            ..Default::default()
        },
        PlannerConfig {
            envelope_weight: -1.0,
            ..Default::default()
        },
    ];
    for c in bad {
        assert!(Planner::new(c.clone()).is_err(), "{c:?}");
    }
}

/// `mpc` sees only the observation: two plants that differ in what is not measured (the shift)
/// but share their observation get the same action.
#[test]
fn mpc_acts_on_the_observation_alone() {
    let env = env_with(17, ScenarioOptions::default());
    let o = env.observation();
    let mut a = controllers::make("mpc").unwrap();
    let mut b = controllers::make("mpc").unwrap();
    let ua = a.act(&o);
    let mut o2 = o;
    o2.shift_b = Some(Vector3::new(1.0, 2.0, 3.0));
    let ub = b.act(&o2);
    assert_eq!(ua, ub);
    assert!(ua.iter().all(|u| u.is_finite() && u.abs() <= 1.0));
    let mut bad = o;
    bad.air.airspeed_m_s = f64::NAN;
    assert_eq!(a.act(&bad), Vector3::zeros());
}

fn attitude_env(seed: u64, severity: Severity) -> HsvEnv {
    let mut config = EnvConfig::default();
    config.distribution.task = hsv_env::env::attitude::Task::Attitude;
    let mut env = HsvEnv::new(config, seed).unwrap();
    env.reset(&ScenarioOptions {
        severity: Some(severity),
        shift: ShiftOptions {
            onset_s: Some(0.05),
            ..Default::default()
        },
        ..Default::default()
    })
    .unwrap();
    // off the trim: rates, sideslip and bank moving
    for k in 0..60 {
        let s = (k as f64 * 0.2).sin();
        env.step(&[0.03 * s, -0.02 + 0.02 * s, -0.02 * s]).unwrap();
    }
    env
}

/// The attitude oracle's rollouts track the exact inversion of docs/model.md §6.3 at the
/// plant's TRUE flight-path angle and wind-frame turn rates (`HsvEnv::turn_rates`, privileged):
/// its rate command is `invert_kinematics` of ẋ_ref − k e at them, and flying that command
/// gives the plant the commanded α̇ and β̇ (its own ẋ, through the chain rule of the §6.3
/// angles), where the inversion at q_w = r_w = γ = 0 of the old objective misses them.
#[test]
fn attitude_objective_inverts_the_kinematics_at_the_true_turn_rates() {
    use hsv_env::controllers::invert_kinematics;
    use hsv_env::physics::dynamics::{self, idx};
    use hsv_env::planner::AngleLoop;
    let config = PlannerConfig::default();
    assert!(config.turn_rates);
    for (seed, severity) in [
        (1, Severity::Nominal),
        (2, Severity::Moderate),
        (3, Severity::Severe),
    ] {
        let env = attitude_env(seed, severity);
        let outer = AngleLoop::new(&config, &env);
        let t = env.turn_rates();
        assert_eq!(outer.turn, t);
        assert!(t.q_w.abs() > 1e-4 || t.r_w.abs() > 1e-4, "{t:?}");
        let (ang, e, rr) = (env.angles(), env.angle_error(), env.angle_reference().1);
        let des = Vector3::from_fn(|i, _| rr[i] - config.outer_gains[i] * e[i]);
        let exact = invert_kinematics(ang.x, ang.y, ang.z, t.gamma, t.q_w, t.r_w, &des);
        let cmd = outer.rate_command(&env);
        for i in 0..3 {
            let l = config.outer_rate_limit_deg_s[i].to_radians();
            assert_eq!(
                cmd[i].to_bits(),
                exact[i].clamp(-l, l).to_bits(),
                "axis {i}"
            );
        }
        // the plant with ω = the command: its α̇ and β̇ are the commanded ones
        let miss = |w: &Vector3<f64>| {
            let mut probe = env.clone();
            let mut x = *probe.simulator().state();
            x.fixed_rows_mut::<3>(idx::OMEGA).copy_from(w);
            probe.set_plant_state(x, env.action()).unwrap();
            let dx = probe.simulator().derivative();
            let r = dynamics::wind_axis_rates_chain_rule(probe.simulator().state(), &dx);
            (r.alpha_dot - des.x).abs().max((r.beta_dot - des.y).abs())
        };
        let zero = invert_kinematics(ang.x, ang.y, ang.z, 0.0, 0.0, 0.0, &des);
        let (m_true, m_zero) = (miss(&exact), miss(&zero));
        println!("seed {seed}: miss true {m_true:.3e}, zero {m_zero:.3e}, {t:?}");
        assert!(
            m_true < 2e-5 && m_true < 0.05 * m_zero,
            "{m_true} vs {m_zero}"
        );
    }
}

/// The attitude task's settings change nothing on the rate task: a planner with every one of
/// them moved chooses the default planner's bits there.
#[test]
fn attitude_settings_leave_the_rate_task_alone() {
    let mut env = env_with(9, ScenarioOptions::default());
    let mut a = Planner::new(PlannerConfig::default()).unwrap();
    let mut b = Planner::new(PlannerConfig {
        outer_gains: [5.0, 1.0, 3.0],
        outer_rate_limit_deg_s: [5.0, 5.0, 5.0],
        turn_rates: false,
        angle_weight: 100.0,
        angle_blocks: vec![4, 4],
        angle_feedback_gain: 0.0,
        ..PlannerConfig::default()
    })
    .unwrap();
    for _ in 0..25 {
        let ua = a.act(&env);
        assert_eq!(ua.map(f64::to_bits), b.act(&env).map(f64::to_bits));
        env.step(&ua).unwrap();
    }
    assert_eq!(a.stats(), b.stats());
}
