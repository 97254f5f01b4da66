//! Sliding-mode baselines (`hsv_env::controllers`) in closed loop with the simulator, plus their
//! API contracts. The harness builds the observation from the simulator exactly as the env does
//! (ω, ω_ref, ω̇_ref, e, α, β, μ, V, h, M, q̄, δ, previous action), passes it through the float32
//! encoding and back, and steps the simulator with the action × 20° (virtual deflection).
//!
//! Run with `cargo test --release --test controllers` (the long-episode test flies 3 × 60 000
//! steps).

mod common;

use hsv_env::controllers::{
    self, act_batch, make, Preset, RateController, Tsmc, TsmcRbf, TsmcRbfFixed, TsmcSmdo,
};
use hsv_env::dynamics::{self, idx};
use hsv_env::observation::{Observation, OBS_BOUND, OBS_DIM, OBS_DIM_PRIVILEGED};
use hsv_env::shift::{ShiftProfileKind, ShiftSpec};
use hsv_env::{InitialCondition, SimConfig, SimError, Simulator};
use nalgebra::Vector3;
use rand::Rng;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const DEG: f64 = std::f64::consts::PI / 180.0;
const DT: f64 = hsv_env::simulator::CONTROL_PERIOD_S;

// ---------------------------------------------------------------- harness

/// Reference of docs/benchmark.md §1 (sine, filtered square or zero), per axis.
#[derive(Clone, Copy, Debug)]
enum Reference {
    Zero,
    /// Amplitudes (°/s), frequencies (Hz), phases (rad).
    Sine([f64; 3], [f64; 3], [f64; 3]),
    /// Amplitudes (°/s), frequencies (Hz); filtered by a 0.3 s first-order lag starting at 0.
    Square([f64; 3], [f64; 3]),
}

struct RefState {
    filter: Vector3<f64>,
}

impl Reference {
    /// (ω_ref, ω̇_ref) at t = k Δt, then advances the square-wave filter to t + Δt.
    fn eval(&self, st: &mut RefState, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let tp = std::f64::consts::TAU;
        match *self {
            Reference::Zero => (Vector3::zeros(), Vector3::zeros()),
            Reference::Sine(a, f, ph) => (
                Vector3::from_fn(|i, _| a[i] * DEG * (tp * f[i] * t + ph[i]).sin()),
                Vector3::from_fn(|i, _| a[i] * DEG * tp * f[i] * (tp * f[i] * t + ph[i]).cos()),
            ),
            Reference::Square(a, f) => {
                let target = Vector3::from_fn(|i, _| {
                    let x = (tp * f[i] * t).sin();
                    a[i] * DEG
                        * if x > 0.0 {
                            1.0
                        } else if x < 0.0 {
                            -1.0
                        } else {
                            0.0
                        }
                });
                let y = st.filter;
                let ydot = (target - y) / 0.3;
                st.filter = target + (y - target) * (-DT / 0.3f64).exp();
                (y, ydot)
            }
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Episode {
    shift: ShiftSpec,
    reference: Reference,
    seed: u64,
    steps: usize,
}

#[derive(Clone, Debug, Default)]
struct Metrics {
    success: bool,
    steps: usize,
    /// RMS rate error per axis (°/s).
    rms: [f64; 3],
    /// RMS of |e| (°/s).
    rms_combined: f64,
    /// Mean over steps of Σ|u_k − u_{k−1}| (deg).
    control_variation: f64,
}

/// The observation the env would emit for the simulator's current state.
fn observe(
    sim: &Simulator,
    w_ref: &Vector3<f64>,
    w_ref_dot: &Vector3<f64>,
    prev: &Vector3<f64>,
) -> Observation {
    let x = sim.state();
    let (_, _, _, mu, _, _) = dynamics::wind_axis_angles(x);
    Observation::of_state(
        x,
        &sim.air_data(),
        mu,
        *w_ref,
        *w_ref_dot,
        *prev,
        Some(sim.shift_b()),
    )
}

/// Flies one episode; `each_step` sees the controller after every action.
fn run_with(
    ctrl: &mut dyn RateController,
    ep: &Episode,
    mut each_step: impl FnMut(usize, &dyn RateController, &Simulator),
) -> Metrics {
    let cfg = SimConfig {
        shift: ep.shift,
        seed: ep.seed,
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(cfg).expect("valid config");
    sim.reset(&InitialCondition::default(), true)
        .expect("reset");
    ctrl.reset();
    let mut rs = RefState {
        filter: Vector3::zeros(),
    };
    let mut prev = Vector3::new(0.0, sim.trim_elevator_rad() / (20.0 * DEG), 0.0);
    let mut buf = [0f32; OBS_DIM_PRIVILEGED];
    let (mut se, mut cv) = ([0.0f64; 3], 0.0);
    let mut m = Metrics {
        success: true,
        ..Default::default()
    };
    for k in 0..ep.steps {
        let t = sim.time();
        let (wr, wrd) = ep.reference.eval(&mut rs, t);
        let obs = observe(&sim, &wr, &wrd, &prev);
        obs.encode(&mut buf);
        let decoded = Observation::decode(&buf);
        let e = (dynamics::block3(sim.state(), idx::OMEGA) - wr) / DEG;
        for i in 0..3 {
            se[i] += e[i] * e[i];
        }
        m.steps += 1;
        let a = ctrl.act(&decoded);
        assert!(
            a.iter().all(|v| v.is_finite() && v.abs() <= 1.0),
            "action {a:?} out of [-1, 1] at step {k}"
        );
        if k > 0 {
            cv += (a - prev).abs().sum() * 20.0;
        }
        prev = a;
        sim.step(&(a * 20.0 * DEG)).expect("finite command");
        each_step(k, ctrl, &sim);
        if sim.envelope_violation().is_some() {
            m.success = false;
            break;
        }
    }
    let n = m.steps as f64;
    m.rms = se.map(|s| (s / n).sqrt());
    m.rms_combined = ((se[0] + se[1] + se[2]) / n).sqrt();
    m.control_variation = cv / (n - 1.0).max(1.0);
    m
}

fn run(ctrl: &mut dyn RateController, ep: &Episode) -> Metrics {
    run_with(ctrl, ep, |_, _, _| {})
}

fn spec(kind: ShiftProfileKind, r: [f64; 3], onset: f64) -> ShiftSpec {
    ShiftSpec {
        kind,
        vector_m: Vector3::from(r),
        onset_s: onset,
        ..ShiftSpec::none()
    }
}

/// The fixed regression episodes (10 s each). References respect the excursion caps of
/// docs/benchmark.md §1 (A/(π f) ≤ 10°, 3°, 2°; A/(2 f) for the square wave).
fn regression_episodes() -> Vec<(&'static str, Episode)> {
    let sine = Reference::Sine([3.0, 2.5, 1.2], [0.3, 0.35, 0.25], [0.0, 0.0, 0.0]);
    vec![
        (
            "nominal sine (phase ≠ 0: initial step of the reference)",
            Episode {
                shift: ShiftSpec::none(),
                reference: Reference::Sine([3.0, 2.5, 1.2], [0.3, 0.35, 0.25], [0.7, 2.0, -1.0]),
                seed: 1,
                steps: 1000,
            },
        ),
        (
            "moderate step dx = 0.6 m at 2 s, sine",
            Episode {
                shift: spec(ShiftProfileKind::Step, [0.6, 0.0, 0.0], 2.0),
                reference: sine,
                seed: 2,
                steps: 1000,
            },
        ),
        (
            "moderate ramp [-0.6, 0.15, -0.15] from 1.5 s over 2 s, square",
            Episode {
                shift: ShiftSpec {
                    ramp_time_s: 2.0,
                    ..spec(ShiftProfileKind::Ramp, [-0.6, 0.15, -0.15], 1.5)
                },
                reference: Reference::Square([2.0, 1.0, 0.6], [0.3, 0.4, 0.3]),
                seed: 3,
                steps: 1000,
            },
        ),
        (
            "severe sine [1.0, -0.3, 0.3] at 0.8 Hz from 2 s, zero reference",
            Episode {
                shift: ShiftSpec {
                    frequency_hz: 0.8,
                    ..spec(ShiftProfileKind::Sine, [1.0, -0.3, 0.3], 2.0)
                },
                reference: Reference::Zero,
                seed: 4,
                steps: 1000,
            },
        ),
        (
            "moderate random [0.6, 0.15, 0.15] at 1 Hz from 1 s, sine",
            Episode {
                shift: ShiftSpec {
                    frequency_hz: 1.0,
                    ..spec(ShiftProfileKind::Random, [0.6, 0.15, 0.15], 1.0)
                },
                reference: sine,
                seed: 7,
                steps: 1000,
            },
        ),
    ]
}

// ---------------------------------------------------------------- 1. closed-loop regression

/// Upper bounds per (controller, episode): combined RMS (°/s), worst-axis RMS (°/s), control
/// variation (deg/step): the values measured with the default gains (quoted per row; the test
/// prints them) plus a 30 % margin. Any regression of the laws or their tuning beyond that fails.
fn bounds(name: &str) -> [(f64, f64, f64); 5] {
    match name {
        // measured 0.2921/0.2350/0.108, 0.0459/0.0396/0.084, 0.0403/0.0302/0.138,
        //          0.1422/0.1156/0.091, 0.1695/0.1493/0.179
        "tsmc" => [
            (0.38, 0.31, 0.15),
            (0.060, 0.052, 0.11),
            (0.053, 0.040, 0.18),
            (0.185, 0.150, 0.12),
            (0.22, 0.195, 0.235),
        ],
        // measured 0.2510/0.2011/0.113, 0.0217/0.0205/0.093, 0.0338/0.0226/0.136,
        //          0.0376/0.0346/0.084, 0.1432/0.1111/0.246
        "tsmc_rbf" => [
            (0.326, 0.261, 0.147),
            (0.028, 0.027, 0.121),
            (0.044, 0.029, 0.177),
            (0.049, 0.045, 0.109),
            (0.186, 0.144, 0.32),
        ],
        "tsmc_rbf_fixed" => [
            (0.38, 0.31, 0.15),
            (0.049, 0.045, 0.11),
            (0.051, 0.040, 0.18),
            (0.17, 0.136, 0.12),
            (0.21, 0.18, 0.24),
        ],
        // measured 0.2511/0.2013/0.113, 0.0166/0.0146/0.093, 0.0332/0.0230/0.139,
        //          0.0136/0.0128/0.082, 0.1313/0.0953/0.254
        "tsmc_smdo" => [
            (0.33, 0.26, 0.15),
            (0.022, 0.019, 0.12),
            (0.043, 0.030, 0.18),
            (0.018, 0.017, 0.11),
            (0.171, 0.124, 0.33),
        ],
        // measured 0.2502/0.1959/0.140, 0.0168/0.0130/0.105, 0.0275/0.0217/0.181,
        //          0.0235/0.0196/0.082, 0.1444/0.1167/0.383
        "indi" => [
            (0.35, 0.25, 0.21),
            (0.022, 0.017, 0.14),
            (0.036, 0.028, 0.24),
            (0.031, 0.026, 0.11),
            (0.188, 0.152, 0.5),
        ],
        // the planner on the nominal plant (mpc.rs); measured 0.2422/0.1745/0.209,
        //          0.0119/0.0106/0.112, 0.0142/0.0097/0.229, 0.0239/0.0210/0.082,
        //          0.1057/0.0785/0.504
        "mpc" => [
            (0.32, 0.23, 0.28),
            (0.016, 0.014, 0.15),
            (0.019, 0.013, 0.30),
            (0.032, 0.028, 0.11),
            (0.14, 0.105, 0.66),
        ],
        _ => panic!("no regression bounds for {name}"),
    }
}

#[test]
fn closed_loop_regression() {
    let episodes = regression_episodes();
    let mut failures = Vec::new();
    let mut table = Vec::new();
    for name in controllers::CONTROLLER_NAMES {
        for (ei, (label, ep)) in episodes.iter().enumerate() {
            // the regression bounds are those of the ideal (version-1) gains and harness
            let mut c = controllers::make_preset(name, Preset::Ideal).unwrap();
            let m = run(c.as_mut(), ep);
            let (b_comb, b_axis, b_cv) = bounds(name)[ei];
            let worst = m.rms.iter().cloned().fold(0.0, f64::max);
            table.push(format!(
                "{name:10} | {label:64} | ok {} | rms {:.4} [{:.4} {:.4} {:.4}] | cv {:.3}",
                m.success, m.rms_combined, m.rms[0], m.rms[1], m.rms[2], m.control_variation
            ));
            if !m.success {
                failures.push(format!(
                    "{name} / {label}: left the envelope at step {}",
                    m.steps
                ));
            }
            if m.rms_combined > b_comb || worst > b_axis || m.control_variation > b_cv {
                failures.push(format!(
                    "{name} / {label}: rms {:.4} (≤ {b_comb}), worst axis {worst:.4} (≤ {b_axis}), \
                     cv {:.3} (≤ {b_cv})",
                    m.rms_combined, m.control_variation
                ));
            }
        }
    }
    println!("{}", table.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The disturbance compensation must pay where the disturbance dominates: on the moderate step
/// (sine reference) and the zero-reference severe-sine episodes. Measured: step tsmc 0.0459,
/// rbf 0.0217, rbf_fixed 0.0372, smdo 0.0166; sine tsmc 0.1422, rbf 0.0376, rbf_fixed 0.1304,
/// smdo 0.0136 °/s.
#[test]
fn compensation_beats_plain_tsmc_on_disturbance_dominated_episodes() {
    let episodes = regression_episodes();
    for ei in [1usize, 3] {
        let (label, ep) = &episodes[ei];
        let base = run(&mut Tsmc::new(), ep).rms_combined;
        let rbf = run(&mut TsmcRbf::new(), ep).rms_combined;
        let fixed = run(&mut TsmcRbfFixed::new(), ep).rms_combined;
        let smdo = run(&mut TsmcSmdo::new(), ep).rms_combined;
        println!(
            "{label}: tsmc {base:.4}, tsmc_rbf {rbf:.4}, tsmc_rbf_fixed {fixed:.4}, \
             tsmc_smdo {smdo:.4}"
        );
        assert!(smdo < 0.5 * base, "{label}: smdo {smdo} vs tsmc {base}");
        assert!(rbf < 0.7 * base, "{label}: rbf {rbf} vs tsmc {base}");
        assert!(
            fixed < 0.95 * base,
            "{label}: rbf_fixed {fixed} vs tsmc {base}"
        );
    }
}

/// Multiplies every loop gain of the margin test by `factor`: the TSMC gains k1, λ, INDI's K, and the
/// adaptation/observer rates of the compensations (Γ of both RBF laws, β of `tsmc_rbf`'s
/// composite learning signal and its observer gains κ, L of the SMDO).
fn scale_gains(c: &mut dyn RateController, factor: f64) {
    for (k, v) in c.gains() {
        let scaled = k.starts_with("k1_")
            || k.starts_with("k_")
            || k.starts_with("lambda_")
            || k.starts_with("gamma_w_")
            || k.starts_with("kappa_")
            || k.starts_with("l_")
            || k == "beta";
        if scaled {
            c.set_gain(k, v * factor).unwrap();
        }
    }
}

/// Worst-case references: initial reference steps of 3, 3, 1.5 °/s (phase π/2, the largest the
/// excursion caps of docs/benchmark.md §1 allow at these frequencies), with and without a
/// moderate step shift.
fn worst_case_episodes() -> Vec<(&'static str, Episode)> {
    let r = Reference::Sine(
        [3.0, 3.0, 1.5],
        [0.2, 0.35, 0.3],
        [std::f64::consts::FRAC_PI_2; 3],
    );
    vec![
        (
            "worst-case reference, no shift",
            Episode {
                shift: ShiftSpec::none(),
                reference: r,
                seed: 11,
                steps: 600,
            },
        ),
        (
            "worst-case reference, step [0.6, 0.15, -0.15] at 1 s",
            Episode {
                shift: spec(ShiftProfileKind::Step, [0.6, 0.15, -0.15], 1.0),
                reference: r,
                seed: 12,
                steps: 600,
            },
        ),
    ]
}

/// The 1.5 × gain margin (tsmc.rs): with every loop gain × 1.5, on worst-case references each
/// controller still succeeds, stays within 1.3 × plain TSMC's RMS error and 1.5 × its control
/// variation under the same scaling (the rate-limit cliff is where these loops fail first: an
/// oscillation of the elevons shows as both). Measured (rms °/s, cv °/step): printed.
#[test]
fn gain_margin_on_worst_case_references() {
    let mut failures = Vec::new();
    for (label, ep) in worst_case_episodes() {
        let mut base = make("tsmc").unwrap();
        scale_gains(base.as_mut(), 1.5);
        let mb = run(base.as_mut(), &ep);
        assert!(mb.success, "tsmc × 1.5 / {label}: left the envelope");
        // mpc has no loop gain to scale (its weights are the objective's, its margin the
        // re-planning): it must fly the worst case as well as TSMC × 1.5, its variation aside
        let mut mpc = make(controllers::MPC_NAME).unwrap();
        let m = run(mpc.as_mut(), &ep);
        if !m.success || m.rms_combined > 1.3 * mb.rms_combined {
            failures.push(format!(
                "mpc / {label}: ok {} rms {:.4}",
                m.success, m.rms_combined
            ));
        }
        for name in controllers::CONTROLLER_NAMES
            .into_iter()
            .filter(|n| *n != controllers::MPC_NAME)
        {
            let mut c = make(name).unwrap();
            let nominal = run(c.as_mut(), &ep);
            scale_gains(c.as_mut(), 1.5);
            let m = run(c.as_mut(), &ep);
            println!(
                "{label:52} | {name:14} | × 1: rms {:.4} cv {:.3} | × 1.5: ok {} rms {:.4} cv {:.3} \
                 (tsmc × 1.5: {:.4}, {:.3})",
                nominal.rms_combined,
                nominal.control_variation,
                m.success,
                m.rms_combined,
                m.control_variation,
                mb.rms_combined,
                mb.control_variation
            );
            if !m.success
                || m.rms_combined > 1.3 * mb.rms_combined
                || m.control_variation > 1.5 * mb.control_variation
            {
                failures.push(format!(
                    "{name} × 1.5 / {label}: ok {} rms {:.4} cv {:.3} against tsmc × 1.5 {:.4} {:.3}",
                    m.success, m.rms_combined, m.control_variation, mb.rms_combined,
                    mb.control_variation
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// ---------------------------------------------------------------- 2. random observations

fn random_obs_vector(rng: &mut Xoshiro256PlusPlus, dim: usize, mode: u32) -> Vec<f32> {
    (0..dim)
        .map(|_| match mode {
            // plausible: inside the envelope's range of scaled values
            0 => rng.random_range(-1.0f32..1.0),
            // anywhere in the observation space
            1 => rng.random_range(-OBS_BOUND..OBS_BOUND),
            // corners of the space
            2 => {
                if rng.random::<bool>() {
                    OBS_BOUND
                } else {
                    -OBS_BOUND
                }
            }
            // zeros and tiny values (V = 0, q̄ = 0, …)
            3 => {
                if rng.random::<bool>() {
                    0.0
                } else {
                    rng.random_range(-1e-30f32..1e-30)
                }
            }
            // non-finite entries mixed in (a batched caller may hand anything over)
            _ => match rng.random_range(0..6) {
                0 => f32::NAN,
                1 => f32::INFINITY,
                2 => f32::NEG_INFINITY,
                _ => rng.random_range(-OBS_BOUND..OBS_BOUND),
            },
        })
        .collect()
}

#[test]
fn outputs_finite_and_bounded_for_random_observations() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(99);
    for name in controllers::CONTROLLER_NAMES {
        let mut c = make(name).unwrap();
        for k in 0..20_000u32 {
            let dim = if k % 2 == 0 {
                OBS_DIM
            } else {
                OBS_DIM_PRIVILEGED
            };
            let mode = (k / 500) % 5;
            let v = random_obs_vector(&mut rng, dim, mode);
            let a = c.act(&Observation::decode(&v));
            assert!(
                a.iter().all(|x| x.is_finite() && (-1.0..=1.0).contains(x)),
                "{name}: action {a:?} for obs {v:?}"
            );
            for (key, val) in c.diagnostics() {
                assert!(val.is_finite(), "{name}: diagnostic {key} = {val}");
            }
            if k % 3000 == 2999 {
                c.reset();
            }
        }
    }
}

// ---------------------------------------------------------------- 3. long episode, bounded states

/// Bounds on the diagnostics that every law guarantees by construction.
fn check_bounded(
    name: &str,
    gains: &[(&'static str, f64)],
    diag: &[(&'static str, f64)],
) -> Result<(), String> {
    let gain = |key: &str| gains.iter().find(|(g, _)| *g == key).unwrap().1;
    let (b_lo, b_hi) = (controllers::WIDTH_RANGE[0], controllers::WIDTH_RANGE[1]);
    for (k, v) in diag {
        if k.starts_with("width_") && !(b_lo..=b_hi).contains(v) {
            return Err(format!("{name}: {k} = {v} outside [{b_lo}, {b_hi}]"));
        }
        if k.starts_with("eps_hat") && *v < 0.0 {
            return Err(format!("{name}: {k} = {v} < 0"));
        }
        let bound = if k.starts_with("integral_term") {
            controllers::INTEGRAL_TERM_MAX
        } else if k.starts_with("w_norm") {
            gain("w_max")
        } else if k.starts_with("eps_hat") {
            gain("eps_max")
        } else if k.starts_with("centre_drift") {
            // the centres start on the grid inside the box and are projected onto it
            2.0 * controllers::CENTRE_BOX[0].hypot(controllers::CENTRE_BOX[1])
        } else if k.starts_with("width_") {
            b_hi
        } else if name == "tsmc_rbf" && (k.starts_with("d_hat") || k.starts_with("rbf_out")) {
            controllers::RBF_D_HAT_MAX
        } else if k.starts_with("d_hat") || k.starts_with("nu_") {
            controllers::D_HAT_MAX
        } else {
            f64::INFINITY
        };
        if !(v.is_finite() && v.abs() <= bound * (1.0 + 1e-12)) {
            return Err(format!("{name}: {k} = {v} (bound {bound})"));
        }
    }
    Ok(())
}

#[test]
fn internal_states_bounded_over_ten_minutes() {
    // A moderate random shift jumping every 2 s on average for 600 s, with a slow small sine
    // reference (excursions ≤ 3°, 1.4°, 1.1°) so that the glide stays inside its altitude band.
    let ep = Episode {
        shift: ShiftSpec {
            frequency_hz: 0.5,
            ..spec(ShiftProfileKind::Random, [0.6, 0.15, 0.15], 1.0)
        },
        reference: Reference::Sine([0.5, 0.3, 0.1], [0.05, 0.07, 0.03], [0.0; 3]),
        seed: 3,
        steps: 60_000,
    };
    for name in controllers::CONTROLLER_NAMES {
        let mut c = make(name).unwrap();
        let gains = c.gains();
        let mut peak: Vec<(&'static str, f64)> = Vec::new();
        let mut err = None;
        let m = run_with(c.as_mut(), &ep, |k, c, _| {
            let d = c.diagnostics();
            if err.is_none() {
                if let Err(e) = check_bounded(name, &gains, &d) {
                    err = Some(format!("step {k}: {e}"));
                }
            }
            for (key, v) in d {
                match peak.iter_mut().find(|(p, _)| *p == key) {
                    Some(p) => p.1 = p.1.max(v.abs()),
                    None => peak.push((key, v.abs())),
                }
            }
        });
        println!(
            "{name}: {} steps, success {}, rms {:.4} °/s, peak |diagnostics| {:?}",
            m.steps, m.success, m.rms_combined, peak
        );
        assert!(err.is_none(), "{}", err.unwrap());
        assert!(m.success, "{name}: left the envelope at step {}", m.steps);
        assert_eq!(m.steps, 60_000);
        // The estimates settle to the size of the shift disturbance, far below their clamps.
        for (key, v) in &peak {
            if key.starts_with("w_norm") || key.starts_with("d_hat") {
                assert!(*v < 2.0, "{name}: peak {key} = {v}");
            }
        }
    }
}

/// `tsmc_rbf` over 10 minutes of severe random shifts (a jump of up to [1.0, 0.3, 0.3] m every
/// 2 s on average): ‖Ŵ‖, the centre drift, the widths and ε̂ stay inside their projection sets
/// (checked every step by `check_bounded`) and do not drift: each one's peak over the second
/// five minutes is at most 1.5 × its peak over the first five plus 0.1, ‖Ŵ‖ stays below half of
/// W_max, the centres move by less than half a grid spacing and the widths stay in [0.5, 2]
/// (measured: ‖Ŵ‖ ≤ 0.27, drift ≤ 0.17, widths 0.84–1.11, ε̂ ≤ 0.1 = ε_max; the printout gives
/// them).
#[test]
fn rbf_adaptation_bounded_over_ten_minutes_of_severe_shifts() {
    let ep = Episode {
        shift: ShiftSpec {
            frequency_hz: 0.5,
            ..spec(ShiftProfileKind::Random, [1.0, 0.3, 0.3], 1.0)
        },
        reference: Reference::Sine([0.5, 0.3, 0.1], [0.05, 0.07, 0.03], [0.0; 3]),
        seed: 21,
        steps: 60_000,
    };
    let mut c = TsmcRbf::new();
    let gains = c.gains();
    let keys = ["w_norm", "centre_drift", "eps_hat", "width_max", "d_hat"];
    let mut peak = [[0.0f64; 5]; 2];
    let mut width_min = f64::INFINITY;
    let mut err = None;
    let m = run_with(&mut c, &ep, |k, c, _| {
        let d = c.diagnostics();
        if err.is_none() {
            if let Err(e) = check_bounded("tsmc_rbf", &gains, &d) {
                err = Some(format!("step {k}: {e}"));
            }
        }
        let half = usize::from(k >= 30_000);
        for (key, v) in d {
            if let Some(j) = keys.iter().position(|p| key.starts_with(p)) {
                peak[half][j] = peak[half][j].max(v.abs());
            }
            if key.starts_with("width_min") {
                width_min = width_min.min(v);
            }
        }
    });
    println!(
        "tsmc_rbf, 10 min severe random: success {} ({} steps), rms {:.4} °/s; peaks {keys:?} \
         first 5 min {:?}, last 5 min {:?}; smallest width {width_min:.3}",
        m.success, m.steps, m.rms_combined, peak[0], peak[1]
    );
    assert!(err.is_none(), "{}", err.unwrap());
    assert!(
        m.success && m.steps == 60_000,
        "left the envelope at step {}",
        m.steps
    );
    let w_max = gains.iter().find(|(k, _)| *k == "w_max").unwrap().1;
    assert!(
        peak[0][0].max(peak[1][0]) < 0.5 * w_max,
        "‖Ŵ‖ near its bound: {peak:?}"
    );
    assert!(peak[0][1].max(peak[1][1]) < 0.5, "centres drift: {peak:?}");
    assert!(
        peak[0][3].max(peak[1][3]) <= 2.0 && width_min >= 0.5,
        "widths: {peak:?} {width_min}"
    );
    for j in 0..keys.len() {
        assert!(
            peak[1][j] <= 1.5 * peak[0][j] + 0.1,
            "{} drifts: first half {}, second half {}",
            keys[j],
            peak[0][j],
            peak[1][j]
        );
    }
}

// ---------------------------------------------------------------- 4. blind to the true shift

#[test]
fn actions_ignore_the_true_shift() {
    // An observation sequence from a shifted closed-loop flight.
    let ep = Episode {
        shift: spec(ShiftProfileKind::Step, [0.8, -0.2, 0.25], 1.0),
        reference: Reference::Sine([2.0, 1.5, 0.8], [0.3, 0.4, 0.25], [0.3, 0.0, 1.0]),
        seed: 5,
        steps: 400,
    };
    let mut sequence: Vec<Observation> = Vec::new();
    {
        let cfg = SimConfig {
            shift: ep.shift,
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(cfg).unwrap();
        let mut c = Tsmc::new();
        let mut rs = RefState {
            filter: Vector3::zeros(),
        };
        let mut prev = Vector3::zeros();
        let mut buf = [0f32; OBS_DIM_PRIVILEGED];
        for _ in 0..ep.steps {
            let (wr, wrd) = ep.reference.eval(&mut rs, sim.time());
            let o = observe(&sim, &wr, &wrd, &prev);
            o.encode(&mut buf);
            let o = Observation::decode(&buf);
            prev = c.act(&o);
            sequence.push(o);
            sim.step(&(prev * 20.0 * DEG)).unwrap();
        }
    }
    assert!(sequence.iter().any(|o| o.shift_b.unwrap().norm() > 0.5));
    for (name, preset) in controllers::CONTROLLER_NAMES
        .iter()
        .flat_map(|n| Preset::ALL.map(|p| (*n, p)))
    {
        let make = |name: &str| controllers::make_preset(name, preset);
        let mut blind = make(name).unwrap();
        let mut a = make(name).unwrap();
        let mut b = make(name).unwrap();
        for (k, o) in sequence.iter().enumerate() {
            let o_none = Observation {
                shift_b: None,
                ..*o
            };
            let o_a = Observation {
                shift_b: Some(Vector3::new(1.9, -0.45, 0.3)),
                ..*o
            };
            let o_b = Observation {
                shift_b: Some(Vector3::new(-0.7 * k as f64 / 400.0, 0.1, -0.5)),
                ..*o
            };
            let (u0, ua, ub) = (blind.act(&o_none), a.act(&o_a), b.act(&o_b));
            for i in 0..3 {
                assert_eq!(u0[i].to_bits(), ua[i].to_bits(), "{name} step {k}");
                assert_eq!(u0[i].to_bits(), ub[i].to_bits(), "{name} step {k}");
            }
            // Nor do the learned states (weights, centres, widths, ε̂, observer estimates).
            let (d0, da, db) = (blind.diagnostics(), a.diagnostics(), b.diagnostics());
            for ((x, y), z) in d0.iter().zip(&da).zip(&db) {
                assert_eq!(x.1.to_bits(), y.1.to_bits(), "{name} step {k}: {}", x.0);
                assert_eq!(x.1.to_bits(), z.1.to_bits(), "{name} step {k}: {}", x.0);
            }
        }
        // The same through the batched call: rows of dim 28 with different shifts vs dim 25.
        let mut ctrls28: Vec<Box<dyn RateController>> =
            (0..3).map(|_| make(name).unwrap()).collect();
        let mut ctrls25: Vec<Box<dyn RateController>> =
            (0..3).map(|_| make(name).unwrap()).collect();
        let mut rows28 = vec![0f32; 3 * OBS_DIM_PRIVILEGED];
        let mut rows25 = vec![0f32; 3 * OBS_DIM];
        let (mut out28, mut out25) = (vec![0f64; 9], vec![0f64; 9]);
        for o in &sequence {
            for j in 0..3 {
                let oj = Observation {
                    shift_b: Some(Vector3::new(0.5 * j as f64, -0.2, 0.1 * j as f64)),
                    ..*o
                };
                oj.encode(&mut rows28[j * OBS_DIM_PRIVILEGED..(j + 1) * OBS_DIM_PRIVILEGED]);
                Observation {
                    shift_b: None,
                    ..*o
                }
                .encode(&mut rows25[j * OBS_DIM..(j + 1) * OBS_DIM]);
            }
            act_batch(&mut ctrls28, &rows28, OBS_DIM_PRIVILEGED, &mut out28).unwrap();
            act_batch(&mut ctrls25, &rows25, OBS_DIM, &mut out25).unwrap();
            for k in 0..9 {
                assert_eq!(out28[k].to_bits(), out25[k].to_bits(), "{name} batched");
            }
        }
    }
}

// ---------------------------------------------------------------- 5. gains and names

#[test]
fn set_gain_validates_and_make_rejects_unknown_names() {
    for name in controllers::CONTROLLER_NAMES {
        let mut c = make(name).unwrap();
        assert_eq!(c.name(), name);
        let before = c.gains();
        assert!(!before.is_empty());
        // Every listed gain accepts its own value back.
        for (k, v) in &before {
            c.set_gain(k, *v)
                .unwrap_or_else(|e| panic!("{name}.{k}: {e}"));
        }
        assert_eq!(c.gains(), before);
        let bad: [(&str, f64); 12] = [
            ("no_such_gain", 1.0),
            ("", 1.0),
            ("k1_x", 1.0),
            ("k1_p", f64::NAN),
            ("k1_p", f64::INFINITY),
            ("k1_p", -1.0),
            ("lambda_q", 0.0),
            ("gamma", 1.0),
            ("gamma", 0.0),
            ("rho", 1.5),
            ("phi", 0.0),
            ("k2_r", -0.1),
        ];
        for (k, v) in bad {
            match c.set_gain(k, v) {
                Err(SimError::InvalidInput { .. }) => {}
                other => panic!("{name}: set_gain({k:?}, {v}) gave {other:?}"),
            }
            assert_eq!(
                c.gains(),
                before,
                "{name}: a rejected set_gain changed the gains"
            );
        }
        let specific: &[(&str, f64)] = match name {
            "tsmc_rbf" => &[
                ("gamma_w_p", -1.0),
                ("sigma", f64::NAN),
                ("w_max", 0.0),
                ("input", 2.0),
                ("input", 0.5),
                ("kappa_q", -1.0),
                ("gamma_c", f64::NAN),
                ("gamma_b", -1.0),
                ("eps_max", 10.0),
                ("phi_eps", 0.0),
                ("tau_f", -0.1),
                ("l_p", 1.0),
            ],
            "tsmc_rbf_fixed" => &[
                ("gamma_w_p", -1.0),
                ("sigma", f64::NAN),
                ("w_max", 0.0),
                ("kappa_p", 1.0),
                ("input", 0.0),
            ],
            "tsmc_smdo" => &[("l_q", -2.0), ("l_r", f64::INFINITY), ("eps0", -1e-3)],
            "indi" => &[
                ("k_p", 0.0),
                ("k_q", 201.0),
                ("omega_n", f64::NAN),
                ("zeta", -0.5),
                ("l_p", 1.0),
            ],
            _ => &[("gamma_w_p", 1.0), ("l_p", 1.0)],
        };
        for (k, v) in specific {
            assert!(c.set_gain(k, *v).is_err(), "{name}: {k} = {v} accepted");
            assert_eq!(c.gains(), before);
        }
        // A valid change is applied and reported.
        let key = match name {
            "indi" => "k_q",
            "mpc" => "effort_weight",
            _ => "k1_q",
        };
        c.set_gain(key, 3.25).unwrap();
        assert_eq!(c.gains().iter().find(|(k, _)| *k == key).unwrap().1, 3.25);
    }
    for bad in ["", "TSMC", "tsmc ", "pid", "tsmc_rbf2"] {
        match make(bad) {
            Err(SimError::InvalidInput { .. }) => {}
            Err(e) => panic!("make({bad:?}) gave {e:?}"),
            Ok(_) => panic!("make({bad:?}) accepted"),
        }
    }
}

#[test]
fn rejected_set_gain_leaves_behaviour_unchanged() {
    let ep = regression_episodes()[1].1;
    for name in controllers::CONTROLLER_NAMES {
        let mut a = make(name).unwrap();
        let mut b = make(name).unwrap();
        assert!(b.set_gain("lambda_p", -3.0).is_err());
        assert!(b.set_gain("bogus", 3.0).is_err());
        let (ma, mb) = (run(a.as_mut(), &ep), run(b.as_mut(), &ep));
        assert_eq!(
            ma.rms_combined.to_bits(),
            mb.rms_combined.to_bits(),
            "{name}"
        );
        // reset() really clears the state: a second identical run is bitwise identical.
        let mc = run(a.as_mut(), &ep);
        assert_eq!(
            ma.rms_combined.to_bits(),
            mc.rms_combined.to_bits(),
            "{name}"
        );
    }
}

#[test]
fn act_batch_checks_sizes_and_matches_single_calls() {
    let mut ctrls: Vec<Box<dyn RateController>> = controllers::CONTROLLER_NAMES
        .iter()
        .cycle()
        .take(10)
        .map(|n| make(n).unwrap())
        .collect();
    let mut single: Vec<Box<dyn RateController>> = controllers::CONTROLLER_NAMES
        .iter()
        .cycle()
        .take(10)
        .map(|n| make(n).unwrap())
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut out = vec![0f64; 30];
    assert!(act_batch(&mut ctrls, &vec![0f32; 10 * 24], 24, &mut out).is_err());
    assert!(act_batch(&mut ctrls, &vec![0f32; 9 * OBS_DIM], OBS_DIM, &mut out).is_err());
    assert!(act_batch(
        &mut ctrls,
        &vec![0f32; 10 * OBS_DIM],
        OBS_DIM,
        &mut out[..29]
    )
    .is_err());
    for _ in 0..50 {
        let obs = random_obs_vector(&mut rng, 10 * OBS_DIM, 0);
        act_batch(&mut ctrls, &obs, OBS_DIM, &mut out).unwrap();
        for (i, c) in single.iter_mut().enumerate() {
            let a = c.act(&Observation::decode(&obs[i * OBS_DIM..(i + 1) * OBS_DIM]));
            for k in 0..3 {
                assert_eq!(out[3 * i + k].to_bits(), a[k].to_bits());
            }
        }
    }
}

// ---------------------------------------------------------------- 6. realistic conditions

/// The realistic preset in closed loop with the env under realistic conditions (corridor, aero
/// and density error, sensor noise and bias): every controller flies every drawn episode, and
/// TSMC + SMDO and TSMC + RBFNN beat plain TSMC on the severe shifts (mean RMS after the onset,
/// true rates).
#[test]
fn realistic_preset_flies_the_realistic_corridor() {
    use hsv_env::env::scenario::Severity;
    use hsv_env::env::EnvConfig;
    let cfg = EnvConfig::default(); // realistic conditions
    let mut mean_severe = Vec::new();
    for name in controllers::CONTROLLER_NAMES {
        let mut severe = Vec::new();
        for sev in Severity::ALL {
            // every severity is flown for success; the severe mean is compared over more episodes
            let seeds = if sev == Severity::Severe { 24 } else { 6 };
            for seed in 0..seeds {
                let flight = common::fly(cfg, 100 + seed, sev, name);
                // only the nominal severity draws no shift
                let shifted = flight.shift_vector_m.iter().any(|v| *v != 0.0);
                assert_eq!(shifted, sev != Severity::Nominal, "{name} seed {seed}");
                if sev == Severity::Severe {
                    severe.push(flight.rms_after_onset_deg_s);
                }
            }
        }
        mean_severe.push(severe.iter().sum::<f64>() / severe.len() as f64);
    }
    let of = |name: &str| {
        let i = controllers::CONTROLLER_NAMES
            .iter()
            .position(|n| *n == name)
            .unwrap();
        mean_severe[i]
    };
    println!(
        "mean severe rms_after_onset ({}): {mean_severe:?}",
        controllers::CONTROLLER_NAMES.join(", ")
    );
    assert!(of("tsmc_smdo") < 0.9 * of("tsmc"), "{mean_severe:?}");
    assert!(of("tsmc_rbf") < 0.95 * of("tsmc"), "{mean_severe:?}");
}
