//! Actuator faults and transport delay (docs/model.md §7.1) against independent computations:
//! a stuck surface reaches its frozen command δ_j(t_k*) + Δ with the normal rate limit and lag
//! (the closed-form response of the first-order actuator), λ scales a surface's increments from
//! their undeflected value (version 4; the §3.2 fits assembled here, by hand), ρ scales the rate limit and
//! the time constant, a delayed episode is the undelayed one flown with the shifted actions,
//! and the fault and delay values never touch the env generator.

use hsv_env::aero::{self, AREA_M2, CHORD_M, SPAN_M};
use hsv_env::dynamics::{self, idx};
use hsv_env::env::scenario::{self, FaultOptions, ScenarioDistribution, ScenarioOptions};
use hsv_env::env::{EnvConfig, HsvEnv};
use hsv_env::fault::{FaultKind, FaultSpec, Surface};
use hsv_env::{SimConfig, Simulator};
use nalgebra::{Matrix3, Vector3};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const DEG: f64 = std::f64::consts::PI / 180.0;
/// 100 °/s (docs/model.md §7).
const RATE_DEG_S: f64 = 100.0;
/// τ (s).
const TAU: f64 = 0.02;

fn sim_with(fault: FaultSpec) -> Simulator {
    Simulator::new(SimConfig {
        fault,
        ..SimConfig::default()
    })
    .unwrap()
}

/// The first-order actuator from δ0 towards `target` (deg) with rate limit `rate` (deg/s) and
/// time constant `tau` (s), in closed form: a ramp at the rate limit while the gap exceeds
/// rate·τ, then an exponential.
fn actuator_closed_form(d0: f64, target: f64, rate: f64, tau: f64, t: f64) -> f64 {
    let gap0 = target - d0;
    let knee = rate * tau;
    let t_ramp = ((gap0.abs() - knee) / rate).max(0.0);
    let s = gap0.signum();
    if t <= t_ramp {
        d0 + s * rate * t
    } else {
        let gap1 = s * gap0.abs().min(knee);
        target - gap1 * (-(t - t_ramp) / tau).exp()
    }
}

#[test]
fn stuck_surface_holds_its_frozen_command_reached_with_the_normal_rate_and_lag() {
    let onset = 0.5;
    let offset = 9.0;
    let mut sim = sim_with(FaultSpec {
        kind: FaultKind::Stuck,
        surface: Surface::RightElevon,
        onset_s: onset,
        offset_deg: offset,
        ..FaultSpec::none()
    });
    let trim = sim.trim_elevator_rad();
    // a varying command: the right elevon follows it before the onset and ignores it after
    let cmd = |k: u64| Vector3::new(2.0 * DEG * (0.07 * k as f64).sin(), trim, 0.5 * DEG);
    let mut frozen_from = None;
    for k in 0..150u64 {
        if k == 50 {
            assert!(sim.fault().active(), "active from t_k = t_f");
            frozen_from = Some(sim.state()[idx::DELTA]);
        } else if k < 50 {
            assert!(!sim.fault().active());
        }
        sim.step(&cmd(k)).unwrap();
        let t = (k + 1) as f64 * 0.01;
        if t > onset + 1e-9 {
            let d0 = frozen_from.unwrap() / DEG;
            let want = actuator_closed_form(d0, d0 + offset, RATE_DEG_S, TAU, t - onset);
            let got = sim.state()[idx::DELTA] / DEG;
            assert!((got - want).abs() < 2e-3, "t {t}: δR {got} want {want}");
            // the left elevon still follows its own command (δe − δa)
            let left_cmd = sim.surface_command_rad()[1];
            assert_eq!(left_cmd, cmd(k)[1] - cmd(k)[0]);
        }
    }
    let d0 = frozen_from.unwrap();
    assert_eq!(sim.surface_command_rad()[0], d0 + offset * DEG);
    assert!((sim.state()[idx::DELTA] - (d0 + offset * DEG)).abs() < 1e-9);
    // hard-over beyond the stop: clamped to 20°
    let mut hard = sim_with(FaultSpec {
        kind: FaultKind::Stuck,
        surface: Surface::Rudder,
        onset_s: 0.0,
        offset_deg: 35.0,
        ..FaultSpec::none()
    });
    for _ in 0..100 {
        hard.step(&Vector3::new(0.0, trim, -5.0 * DEG)).unwrap();
    }
    assert_eq!(hard.surface_command_rad()[2], 20.0 * DEG);
    assert!((hard.state()[idx::DELTA + 2] - 20.0 * DEG).abs() < 1e-9);
}

#[test]
fn rate_factor_scales_the_rate_limit_and_the_time_constant() {
    let rho = 0.25;
    for (surface, j) in [(Surface::Rudder, 2), (Surface::LeftElevon, 1)] {
        let mut sim = sim_with(FaultSpec {
            kind: FaultKind::RateLimit,
            surface,
            onset_s: 0.0,
            rate_factor: rho,
            ..FaultSpec::none()
        });
        let x0 = *sim.state();
        let trim = sim.trim_elevator_rad();
        // a 10° step on the faulty surface (δL = δe − δa, rudder = δr)
        let cmd = match surface {
            Surface::Rudder => Vector3::new(0.0, trim, 10.0 * DEG),
            _ => Vector3::new(-10.0 * DEG, trim, 0.0),
        };
        let d0 = x0[idx::DELTA + j] / DEG;
        let target = match surface {
            Surface::Rudder => 10.0,
            _ => trim / DEG + 10.0,
        };
        for k in 0..60 {
            sim.step(&cmd).unwrap();
            let t = (k + 1) as f64 * 0.01;
            let want = actuator_closed_form(d0, target, rho * RATE_DEG_S, TAU / rho, t);
            let got = sim.state()[idx::DELTA + j] / DEG;
            assert!(
                (got - want).abs() < 2e-3,
                "{surface:?} t {t}: {got} want {want}"
            );
            // the intact right elevon (trim − 10° with the left-elevon step) keeps τ and 100 °/s
            let want_r = match surface {
                Surface::Rudder => trim / DEG,
                _ => actuator_closed_form(trim / DEG, trim / DEG - 10.0, RATE_DEG_S, TAU, t),
            };
            let got_r = sim.state()[idx::DELTA] / DEG;
            assert!(
                (got_r - want_r).abs() < 2e-3,
                "δR t {t}: {got_r} want {want_r}"
            );
        }
    }
}

/// The six coefficients of docs/model.md §3.1 assembled here from the public §3.2 fits, with
/// each surface's increments scaled by λ from their undeflected value (docs/model.md §7.1,
/// version 4: C(0) + λ (C(δ) − C(0)); the left elevon's lateral terms with their minus sign).
fn coefficients_by_hand(
    a: f64,
    m: f64,
    d: [f64; 3],
    beta: f64,
    w: [f64; 3],
    v: f64,
    lam: [f64; 3],
) -> [f64; 6] {
    let (kb, kc) = (SPAN_M / (2.0 * v), CHORD_M / (2.0 * v));
    let [dr, dl, dd] = d;
    let [lr, ll, lrud] = lam;
    // one increment of surface at deflection x and effectiveness l
    let inc = |fit: fn(f64, f64, f64) -> f64, x: f64, l: f64| {
        let c0 = fit(a, m, 0.0);
        c0 + l * (fit(a, m, x) - c0)
    };
    let cl = aero::cl_alpha(a, m) + inc(aero::cl_delta, dr, lr) + inc(aero::cl_delta, dl, ll);
    let cd = aero::cd_alpha(a, m)
        + inc(aero::cd_delta, dr, lr)
        + inc(aero::cd_delta, dl, ll)
        + inc(aero::cd_rudder, dd, lrud);
    let cy = aero::cy_beta(a, m) * beta + inc(aero::cy_delta, dr, lr) - inc(aero::cy_delta, dl, ll)
        + inc(aero::cy_rudder, dd, lrud);
    let croll = aero::croll_beta(a, m) * beta + inc(aero::croll_delta, dr, lr)
        - inc(aero::croll_delta, dl, ll)
        + inc(aero::croll_rudder, dd, lrud)
        + aero::croll_p(a, m) * w[0] * kb
        + aero::croll_r(a, m) * w[2] * kb;
    let cm = aero::cm_alpha(a, m)
        + inc(aero::cm_delta, dr, lr)
        + inc(aero::cm_delta, dl, ll)
        + inc(aero::cm_rudder, dd, lrud)
        + aero::cm_q(a, m) * w[1] * kc;
    let cn = aero::cn_beta(a, m) * beta + inc(aero::cn_delta, dr, lr) - inc(aero::cn_delta, dl, ll)
        + inc(aero::cn_rudder, dd, lrud)
        + aero::cn_p(a, m) * w[0] * kb
        + aero::cn_r(a, m) * w[2] * kb;
    [cl, cd, cy, croll, cm, cn]
}

#[test]
fn effectiveness_scales_every_increment_of_its_surface() {
    let lam0 = [
        (Surface::RightElevon, 0),
        (Surface::LeftElevon, 1),
        (Surface::Rudder, 2),
    ];
    for (surface, j) in lam0 {
        for lambda in [0.0, 0.4] {
            let mut sim = sim_with(FaultSpec {
                kind: FaultKind::Effectiveness,
                surface,
                onset_s: 0.0,
                effectiveness: lambda,
                ..FaultSpec::none()
            });
            assert!(sim.fault().active());
            // a state with every surface deflected, sideslip and rates
            let mut x = *sim.state();
            x[idx::DELTA] = 3.0 * DEG;
            x[idx::DELTA + 1] = -4.0 * DEG;
            x[idx::DELTA + 2] = 2.5 * DEG;
            x[idx::OMEGA] = 0.01;
            x[idx::OMEGA + 1] = -0.02;
            x[idx::OMEGA + 2] = 0.015;
            x[idx::VEL + 1] = 20.0;
            sim.set_state(x).unwrap();
            let x = *sim.state();
            let got = sim.derivative();
            // independent: air data, the hand-assembled coefficients, r = 0 so ω̇ = J0⁻¹(M − ω×J0ω)
            let vel = dynamics::block3(&x, idx::VEL);
            let air = dynamics::air_data(-x[idx::POS + 2], &vel, 1.0);
            let a = air.alpha_rad.to_degrees().clamp(-4.0, 12.0);
            let m = air.mach.clamp(4.0, 24.0);
            let d = [
                x[idx::DELTA] / DEG,
                x[idx::DELTA + 1] / DEG,
                x[idx::DELTA + 2] / DEG,
            ];
            let w = dynamics::block3(&x, idx::OMEGA);
            let mut lam = [1.0; 3];
            lam[j] = lambda;
            let c = coefficients_by_hand(a, m, d, air.beta_rad, w.into(), air.airspeed_m_s, lam);
            let qs = air.qbar_pa * AREA_M2;
            let moment = Vector3::new(qs * SPAN_M * c[3], qs * CHORD_M * c[4], qs * SPAN_M * c[5]);
            let j0: Matrix3<f64> = sim.vehicle().j0;
            let want = j0.try_inverse().unwrap() * (moment - w.cross(&(j0 * w)));
            for i in 0..3 {
                let g = got[idx::OMEGA + i];
                assert!(
                    (g - want[i]).abs() <= 1e-10 * want.norm(),
                    "{surface:?} λ {lambda} ω̇[{i}] {g} want {}",
                    want[i]
                );
            }
            // and the intact model differs from it by the surface's increments alone
            let intact = sim_with(FaultSpec::none());
            let mut i2 = intact.clone();
            i2.set_state(x).unwrap();
            let c1 =
                coefficients_by_hand(a, m, d, air.beta_rad, w.into(), air.airspeed_m_s, [1.0; 3]);
            let m1 = Vector3::new(
                qs * SPAN_M * c1[3],
                qs * CHORD_M * c1[4],
                qs * SPAN_M * c1[5],
            );
            let want1 = j0.try_inverse().unwrap() * (m1 - w.cross(&(j0 * w)));
            let g1 = dynamics::block3(&i2.derivative(), idx::OMEGA);
            assert!((g1 - want1).norm() <= 1e-10 * want1.norm());
            assert!(
                (g1 - want).norm() > 1e-6,
                "{surface:?}: the fault changes ω̇"
            );
        }
    }
}

#[test]
fn delayed_episode_is_the_undelayed_one_with_shifted_actions() {
    for fault in [
        FaultSpec::none(),
        FaultSpec {
            kind: FaultKind::Stuck,
            surface: Surface::LeftElevon,
            onset_s: 0.03,
            offset_deg: -1.0,
            ..FaultSpec::none()
        },
    ] {
        let d = 4usize;
        let mut base = HsvEnv::new(EnvConfig::default(), 7).unwrap();
        base.reset(&ScenarioOptions::default()).unwrap();
        let mut sc = *base.scenario();
        sc.fault = fault;
        sc.delay_steps = d as u32;
        let mut delayed = base.clone();
        delayed.start(sc).unwrap();
        sc.delay_steps = 0;
        let mut undelayed = base.clone();
        undelayed.start(sc).unwrap();
        let trim: [f64; 3] = delayed.action().into();
        let actions: Vec<[f64; 3]> = (0..120)
            .map(|k| {
                // a step input at k = 20 on every axis
                let s = if k >= 20 { 0.1 } else { 0.0 };
                [s, trim[1] + 0.5 * s, -s]
            })
            .collect();
        for k in 0..120 {
            let shifted = if k < d { trim } else { actions[k - d] };
            delayed.step(&actions[k]).unwrap();
            undelayed.step(&shifted).unwrap();
            assert_eq!(
                delayed.simulator().state(),
                undelayed.simulator().state(),
                "step {k}"
            );
            if k == 20 + d - 1 {
                // the step input has not reached the surfaces yet
                assert_eq!(
                    delayed.simulator().command_rad(),
                    nalgebra::Vector3::from(actions[19]) * hsv_env::vehicle::SURFACE_LIMIT_RAD
                );
            }
        }
        assert_eq!(
            delayed.simulator().fault().active(),
            fault.kind != FaultKind::None
        );
    }
}

#[test]
fn faults_replay_bit_for_bit_from_the_resolved_scenario() {
    let config = EnvConfig {
        distribution: ScenarioDistribution::faults_benchmark(),
        ..EnvConfig::default()
    };
    let mut kinds = std::collections::HashSet::new();
    for seed in 0..12 {
        let mut a = HsvEnv::new(config, seed).unwrap();
        a.reset(&ScenarioOptions::default()).unwrap();
        let sc = *a.scenario();
        kinds.insert(sc.fault.kind);
        let mut b = HsvEnv::new(EnvConfig::default(), 99).unwrap();
        b.reset(&sc.to_options()).unwrap();
        assert_eq!(a.scenario(), b.scenario());
        for k in 0..300 {
            let u = [0.02 * (k as f64 * 0.05).sin(), 0.0, 0.01];
            a.step(&u).unwrap();
            b.step(&u).unwrap();
            assert_eq!(a.record(), b.record());
        }
    }
    assert!(kinds.len() >= 3, "{kinds:?}");
}

#[test]
fn default_distribution_draws_nothing_from_the_env_generator() {
    // The fault and delay come from a generator of their own: the env generator's stream, and
    // every other value of the scenario, are the same whatever the fault distribution.
    let faults = ScenarioDistribution {
        fault_weights: [0.1, 0.3, 0.3, 0.3],
        delay_steps: [0, 4],
        ..ScenarioDistribution::default()
    };
    for seed in 0..20 {
        let mut r0 = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut r1 = r0.clone();
        let s0 = scenario::resolve(
            &ScenarioOptions::default(),
            &ScenarioDistribution::default(),
            &mut r0,
        )
        .unwrap();
        let s1 = scenario::resolve(&ScenarioOptions::default(), &faults, &mut r1).unwrap();
        assert_eq!(r0, r1, "the env generator is at the same position");
        assert_eq!(s0.fault, FaultSpec::none());
        assert_eq!(s0.delay_steps, 0);
        let strip = |mut s: scenario::Scenario| {
            s.fault = FaultSpec::none();
            s.delay_steps = 0;
            s
        };
        assert_eq!(strip(s0), strip(s1));
    }
}

#[test]
fn a_parameter_that_does_not_apply_is_accepted_at_its_default_only() {
    let mut env = HsvEnv::new(EnvConfig::default(), 1).unwrap();
    let ok = ScenarioOptions {
        fault: FaultOptions {
            kind: Some(FaultKind::Stuck),
            effectiveness: Some(1.0),
            rate_factor: Some(1.0),
            offset_deg: Some(2.0),
            ..Default::default()
        },
        ..ScenarioOptions::default()
    };
    env.reset(&ok).unwrap();
    assert_eq!(env.scenario().fault.offset_deg, 2.0);
    let before = *env.scenario();
    let bad = ScenarioOptions {
        fault: FaultOptions {
            rate_factor: Some(0.5),
            ..ok.fault
        },
        ..ok
    };
    let e = env.reset(&bad).unwrap_err().to_string();
    assert!(e.starts_with("invalid fault.rate_factor:"), "{e}");
    assert_eq!(*env.scenario(), before, "an error changes nothing");
    let e = env
        .reset(&ScenarioOptions {
            delay_steps: Some(11),
            ..ScenarioOptions::default()
        })
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("invalid delay:"), "{e}");
}

#[test]
fn the_faults_benchmark_draws_the_version_4_distribution() {
    // docs/benchmark.md §3.2 (version 4): kind 25 % each; surface uniform over the three for
    // effectiveness and rate_limit, over the elevons for stuck; t_f U[1, 6] s, λ U[0.3, 0.8],
    // Δ U[−3, 3]°, ρ U[0.2, 0.5]; delay uniform over 0…4 for every kind; severity mild,
    // moderate or severe equally likely.
    let dist = ScenarioDistribution::faults_benchmark();
    let n = 8000;
    let mut kinds = [0usize; 4];
    let mut surfaces = [[0usize; 3]; 4];
    let mut delays = [[0usize; 5]; 4];
    let mut severities = [0usize; 4];
    let range = |x: f64, lo: f64, hi: f64, what: &str| {
        assert!((lo..=hi).contains(&x), "{what} {x} outside [{lo}, {hi}]");
    };
    for seed in 0..n {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let sc = scenario::resolve(&ScenarioOptions::default(), &dist, &mut rng).unwrap();
        let f = sc.fault;
        let k = f.kind as usize;
        kinds[k] += 1;
        surfaces[k][f.surface as usize] += 1;
        delays[k][sc.delay_steps as usize] += 1;
        severities[sc.severity as usize] += 1;
        match f.kind {
            FaultKind::None => assert_eq!(f, FaultSpec::none()),
            FaultKind::Effectiveness => {
                range(f.onset_s, 1.0, 6.0, "onset");
                range(f.effectiveness, 0.3, 0.8, "λ");
                assert_eq!((f.offset_deg, f.rate_factor), (0.0, 1.0));
            }
            FaultKind::Stuck => {
                range(f.onset_s, 1.0, 6.0, "onset");
                range(f.offset_deg, -3.0, 3.0, "Δ");
                assert_ne!(
                    f.surface,
                    Surface::Rudder,
                    "a stuck rudder is out of the draw"
                );
                assert_eq!((f.effectiveness, f.rate_factor), (1.0, 1.0));
            }
            FaultKind::RateLimit => {
                range(f.onset_s, 1.0, 6.0, "onset");
                range(f.rate_factor, 0.2, 0.5, "ρ");
                assert_eq!((f.effectiveness, f.offset_deg), (1.0, 0.0));
            }
        }
    }
    // frequencies within 4.5 binomial standard deviations
    let close = |count: usize, total: usize, p: f64, what: &str| {
        let sd = (p * (1.0 - p) / total as f64).sqrt();
        let f = count as f64 / total as f64;
        assert!((f - p).abs() < 4.5 * sd, "{what}: {f} vs {p} (n {total})");
    };
    for (k, &c) in kinds.iter().enumerate() {
        close(c, n as usize, 0.25, &format!("kind {k}"));
        for (d, &cd) in delays[k].iter().enumerate() {
            close(cd, c, 0.2, &format!("kind {k} delay {d}"));
        }
    }
    for k in [FaultKind::Effectiveness, FaultKind::RateLimit] {
        let k = k as usize;
        for (s, &cs) in surfaces[k].iter().enumerate() {
            close(cs, kinds[k], 1.0 / 3.0, &format!("kind {k} surface {s}"));
        }
    }
    let stuck = FaultKind::Stuck as usize;
    assert_eq!(surfaces[stuck][Surface::Rudder as usize], 0);
    close(surfaces[stuck][0], kinds[stuck], 0.5, "stuck right elevon");
    assert_eq!(severities[0], 0, "no nominal episode");
    for &c in &severities[1..] {
        close(c, n as usize, 1.0 / 3.0, "severity");
    }
    // a stuck rudder stays available through the options
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let opts = ScenarioOptions {
        fault: FaultOptions {
            kind: Some(FaultKind::Stuck),
            surface: Some(Surface::Rudder),
            ..Default::default()
        },
        ..ScenarioOptions::default()
    };
    let sc = scenario::resolve(&opts, &dist, &mut rng).unwrap();
    assert_eq!(
        (sc.fault.kind, sc.fault.surface),
        (FaultKind::Stuck, Surface::Rudder)
    );
}
