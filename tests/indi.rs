//! INDI (`src/controllers/indi.rs`): the Tustin filter's discrete transfer, the increment law
//! against an independent computation, G⁻¹ consistency with the nominal model, batch ≡ single,
//! snapshots, and closed-loop flights of realistic tuning episodes (seeds of the tuning range,
//! never a shipped suite).
//!
//! Run with `cargo test --release --test indi`.

mod common;

use hsv_env::actuator;
use hsv_env::controllers::{
    self, act_batch, make, make_preset, regularised_inverse, Indi, Preset, RateController,
    SecondOrderFilter, DT_S,
};
use hsv_env::dynamics::{self, AirState, FlightCondition};
use hsv_env::observation::{Observation, OBS_DIM};
use hsv_env::vehicle::Vehicle;
use nalgebra::{Matrix3, Vector3};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// A hand-made observation near the default flight condition, varied by `k`.
fn obs_at(k: usize) -> Observation {
    let t = k as f64 * DT_S;
    let omega = Vector3::new(0.02 * (3.0 * t).sin(), 0.01 * (2.0 * t).cos(), -0.005 * t);
    let omega_ref = Vector3::new(0.015 * (3.0 * t).sin(), 0.0, 0.001);
    Observation {
        omega_b: omega,
        omega_ref,
        omega_ref_dot: Vector3::new(0.045 * (3.0 * t).cos(), 0.0, 0.0),
        rate_error: omega - omega_ref,
        air: AirState {
            alpha_rad: (2.0 + 0.3 * (t * 1.3).sin()) * DEG,
            beta_rad: 0.1 * (t * 0.7).sin() * DEG,
            mu_rad: 0.0,
            airspeed_m_s: 4590.0,
            altitude_m: 33_000.0,
            mach: 15.0,
            qbar_pa: 50_000.0,
        },
        delta: Vector3::new(
            (-2.5 + 0.5 * (4.0 * t).sin()) * DEG,
            (-2.5 - 0.4 * (4.0 * t).sin()) * DEG,
            0.2 * (5.0 * t).cos() * DEG,
        ),
        previous_action: Vector3::zeros(),
        shift_b: None,
    }
}

/// Direct form I of a biquad with numerator `b` and denominator [1, a1, a2] (independent of the
/// transposed form the controller uses), for the coefficients written out from the Tustin
/// substitution s = c (z − 1)/(z + 1).
struct DirectForm {
    b: [f64; 3],
    a: [f64; 2],
    x: [Vector3<f64>; 2],
    y: [Vector3<f64>; 2],
}

impl DirectForm {
    fn tustin(omega_n: f64, zeta: f64, derivative: bool) -> Self {
        let c = 2.0 / DT_S;
        // denominator (c² + 2ζω c + ω²) z² + (2ω² − 2c²) z + (c² − 2ζω c + ω²)
        let den = [
            c * c + 2.0 * zeta * omega_n * c + omega_n * omega_n,
            2.0 * omega_n * omega_n - 2.0 * c * c,
            c * c - 2.0 * zeta * omega_n * c + omega_n * omega_n,
        ];
        let w2 = omega_n * omega_n;
        let num = if derivative {
            [w2 * c, 0.0, -w2 * c] // ω² c (z² − 1)
        } else {
            [w2, 2.0 * w2, w2] // ω² (z + 1)²
        };
        Self {
            b: num.map(|v| v / den[0]),
            a: [den[1] / den[0], den[2] / den[0]],
            x: [Vector3::zeros(); 2],
            y: [Vector3::zeros(); 2],
        }
    }

    /// Starts at rest with input x0 (output x0 · DC gain).
    fn at_rest(mut self, x0: Vector3<f64>) -> Self {
        let dc = (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1]);
        self.x = [x0; 2];
        self.y = [x0 * dc; 2];
        self
    }

    fn step(&mut self, x: Vector3<f64>) -> Vector3<f64> {
        let y = x * self.b[0] + self.x[0] * self.b[1] + self.x[1] * self.b[2]
            - self.y[0] * self.a[0]
            - self.y[1] * self.a[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

#[test]
fn filter_dc_gain_ramp_slope_and_frequency_response() {
    for (wn, zeta) in [(25.0, 0.7), (40.0, 0.7), (15.0, 1.0)] {
        let f = SecondOrderFilter::tustin(wn, zeta, DT_S);
        // DC gain of the low-pass is 1, of the differentiator 0.
        let lp_dc: f64 = f.b_low_pass.iter().sum::<f64>() / (1.0 + f.a[0] + f.a[1]);
        let d_dc: f64 = f.b_derivative.iter().sum::<f64>();
        assert!((lp_dc - 1.0).abs() < 1e-14, "{lp_dc}");
        assert!(d_dc.abs() < 1e-9, "{d_dc}");
        // A step of 1 settles to 1 through the low-pass; a ramp of slope 0.3/s gives 0.3 through
        // the differentiator after the transient (exactly, to round-off).
        let zero = Vector3::zeros();
        let (mut lp, mut d) = (f.low_pass_at_rest(&zero), f.derivative_at_rest(&zero));
        let (mut y_lp, mut y_d) = (zero, zero);
        for k in 1..=400 {
            let t = k as f64 * DT_S;
            y_lp = f.low_pass(&mut lp, &Vector3::new(1.0, -2.0, 0.5));
            y_d = f.derivative(&mut d, &Vector3::new(0.3 * t, -0.3 * t, 0.0));
        }
        assert!(
            (y_lp - Vector3::new(1.0, -2.0, 0.5)).norm() < 1e-10,
            "{y_lp}"
        );
        assert!((y_d - Vector3::new(0.3, -0.3, 0.0)).norm() < 1e-10, "{y_d}");
        // Sinusoidal steady state: gain of the differentiator = |H_d(jω')| of the continuous
        // filter at the Tustin-warped frequency ω' = (2/Δt) tan(ωΔt/2).
        for w in [2.0, 10.0, 30.0] {
            let mut d = f.derivative_at_rest(&zero);
            let mut peak: f64 = 0.0;
            for k in 0..4000 {
                let y = f.derivative(&mut d, &Vector3::new((w * k as f64 * DT_S).sin(), 0.0, 0.0));
                if k >= 3000 {
                    peak = peak.max(y.x.abs());
                }
            }
            let ww = 2.0 / DT_S * (w * DT_S / 2.0).tan();
            let gain = ww * wn * wn
                / ((wn * wn - ww * ww).powi(2) + (2.0 * zeta * wn * ww).powi(2)).sqrt();
            // the sampled peak of a sinusoid underestimates its amplitude by at most 1 − cos(ωΔt/2)
            assert!(
                peak <= gain * (1.0 + 1e-9) && peak >= gain * (w * DT_S / 2.0).cos() - 1e-9,
                "ω_n {wn} ω {w}: peak {peak} vs {gain}"
            );
        }
    }
}

#[test]
fn increment_law_matches_an_independent_computation() {
    let vehicle = Vehicle::default();
    let j0_inv = vehicle.j0.try_inverse().unwrap();
    for preset in Preset::ALL {
        let mut c = Indi::new();
        for (k, v) in preset.gains("indi") {
            c.set_gain(k, *v).unwrap();
        }
        let g = c.indi_gains();
        let (kk, wn, zeta, du_max) = (g.k, g.omega_n, g.zeta, g.du_max);
        let first = obs_at(0);
        let mut fw = DirectForm::tustin(wn, zeta, true).at_rest(first.omega_b);
        let mut fu = DirectForm::tustin(wn, zeta, false)
            .at_rest(actuator::virtual_from_surfaces(&first.delta));
        for k in 0..300 {
            let o = obs_at(k);
            let w_dot_f = fw.step(o.omega_b);
            let u_f = fu.step(actuator::virtual_from_surfaces(&o.delta));
            let cond = FlightCondition {
                altitude_m: o.air.altitude_m,
                airspeed_m_s: o.air.airspeed_m_s,
                alpha_rad: o.air.alpha_rad,
                beta_rad: o.air.beta_rad,
                omega_b: o.omega_b,
                delta: o.delta,
            };
            let (_, gm) = dynamics::nominal_rate_model(&vehicle, &j0_inv, &cond);
            let gi = gm.try_inverse().unwrap();
            let raw = gi * Vector3::from_fn(|i, _| -kk[i] * o.rate_error[i]);
            let corr = Vector3::from_fn(|i, _| raw[i].clamp(-du_max[i], du_max[i]));
            let u = u_f + gi * (o.omega_ref_dot - w_dot_f) + corr;
            let want = u.map(|x| (x / (20.0 * DEG)).clamp(-1.0, 1.0));
            let st = c.evaluate(&o).unwrap();
            assert!((st.g - gm).norm() <= 1e-12 * gm.norm(), "G differs");
            assert!((st.omega_dot_f - w_dot_f).norm() < 1e-9, "{k}: ω̇_f");
            assert!((st.u_f - u_f).norm() < 1e-12, "{k}: u_f");
            let got = c.act(&o);
            assert!(
                (got - want).norm() < 1e-9,
                "{} step {k}: {got} vs {want}",
                preset.name()
            );
            assert!(
                want.iter().all(|v| v.abs() < 1.0),
                "unsaturated by construction"
            );
        }
    }
}

#[test]
fn commanded_increment_gives_nu_on_the_nominal_model() {
    // Applying u − u_f to the nominal model's linearisation reproduces ν − ω̇_f to round-off.
    let mut c = make("indi").unwrap();
    let probe = Indi::new();
    let mut n_checked = 0;
    for k in 0..200 {
        let o = obs_at(k);
        let st = probe.evaluate(&o).unwrap();
        let lhs = st.g * st.delta_u;
        let rhs = st.nu - st.omega_dot_f;
        assert!(
            (lhs - rhs).norm() <= 1e-12 * rhs.norm().max(1e-3),
            "step {k}: G Δu = {lhs} vs ν − ω̇_f = {rhs}"
        );
        assert!(st.u.iter().all(|v| v.abs() < 20.0 * DEG));
        n_checked += 1;
        c.act(&o);
    }
    assert_eq!(n_checked, 200);
    // An ill-conditioned G gives a bounded, finite increment (never NaN).
    let g = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1e-14);
    let gi = regularised_inverse(&g);
    assert!(gi.iter().all(|v| v.is_finite()) && gi.norm() < 1e4);
}

#[test]
fn batch_equals_single_and_snapshots_round_trip() {
    let mut singles: Vec<Box<dyn RateController>> = (0..4).map(|_| make("indi").unwrap()).collect();
    let mut batch: Vec<Box<dyn RateController>> = (0..4).map(|_| make("indi").unwrap()).collect();
    let mut rows = vec![0f32; 4 * OBS_DIM];
    let mut out = vec![0f64; 12];
    let mut saved: Option<(Vec<u8>, Box<dyn RateController>)> = None;
    let mut after_save: Vec<Vector3<f64>> = Vec::new();
    for k in 0..150 {
        for j in 0..4 {
            obs_at(k + 7 * j).encode(&mut rows[j * OBS_DIM..(j + 1) * OBS_DIM]);
        }
        act_batch(&mut batch, &rows, OBS_DIM, &mut out).unwrap();
        for (j, s) in singles.iter_mut().enumerate() {
            let a = s.act(&Observation::decode(&rows[j * OBS_DIM..(j + 1) * OBS_DIM]));
            for i in 0..3 {
                assert_eq!(out[3 * j + i].to_bits(), a[i].to_bits(), "row {j} step {k}");
            }
        }
        if k == 60 {
            saved = Some((singles[0].save(), singles[0].box_clone()));
        }
        if k > 60 {
            after_save.push(Vector3::new(out[0], out[1], out[2]));
        }
    }
    // A restored snapshot (and a clone) replays the rest bit for bit.
    let (bytes, mut clone) = saved.unwrap();
    let mut restored = make("indi").unwrap();
    restored.load(&bytes).unwrap();
    assert!(make("tsmc").unwrap().load(&bytes).is_err());
    for (n, k) in (61..150).enumerate() {
        let o = Observation::decode(&{
            let mut r = vec![0f32; OBS_DIM];
            obs_at(k).encode(&mut r);
            r
        });
        let (a, b) = (restored.act(&o), clone.act(&o));
        for i in 0..3 {
            assert_eq!(
                a[i].to_bits(),
                after_save[n][i].to_bits(),
                "restored step {k}"
            );
            assert_eq!(b[i].to_bits(), after_save[n][i].to_bits(), "clone step {k}");
        }
    }
    assert_eq!(restored.gains(), make("indi").unwrap().gains());
}

#[test]
fn presets_and_gains() {
    let real = make("indi").unwrap();
    let ideal = make_preset("indi", Preset::Ideal).unwrap();
    let get = |c: &dyn RateController, k: &str| c.gains().iter().find(|(g, _)| *g == k).unwrap().1;
    assert_eq!(get(ideal.as_ref(), "omega_n"), 150.0);
    assert_eq!(get(real.as_ref(), "omega_n"), 40.0);
    assert_eq!(get(real.as_ref(), "k_p"), 70.0);
    let mut c = make("indi").unwrap();
    let before = c.gains();
    for (k, v) in [
        ("k_p", 0.0),
        ("k_x", 1.0),
        ("omega_n", 301.0),
        ("omega_n", f64::NAN),
        ("zeta", 0.0),
        ("k1_p", 1.0),
    ] {
        assert!(c.set_gain(k, v).is_err(), "{k} = {v} accepted");
        assert_eq!(c.gains(), before);
    }
    c.set_gain("omega_n", 30.0).unwrap();
    let f = SecondOrderFilter::tustin(30.0, 0.7, DT_S);
    assert_eq!(get(c.as_ref(), "omega_n"), 30.0);
    // the filter follows the gain: a fresh controller at 30 rad/s acts identically
    let mut d = make("indi").unwrap();
    d.set_gain("omega_n", 30.0).unwrap();
    for k in 0..50 {
        assert_eq!(c.act(&obs_at(k)), d.act(&obs_at(k)));
    }
    let mut e = Indi::new();
    e.set_gain("omega_n", 30.0).unwrap();
    assert_eq!(*e.filter(), f);
}

/// Closed loop under realistic conditions (corridor, aero and density error, sensor noise and
/// bias) on tuning episodes (seeds 800 000 + k, the tuning range of docs/controllers.md; never a
/// shipped suite): every drawn episode with a shift is flown to the end, and the mean RMS error
/// after the onset stays below 0.2 °/s.
#[test]
fn realistic_preset_flies_tuning_episodes_with_shifts() {
    use hsv_env::env::scenario::Severity;
    use hsv_env::env::EnvConfig;
    let cfg = EnvConfig::default();
    let mut rms = Vec::new();
    for sev in [Severity::Mild, Severity::Moderate, Severity::Severe] {
        for k in 0..4u64 {
            let seed = 800_000 + 10 * (sev as u64) + k;
            let flight = common::fly(cfg, seed, sev, "indi");
            assert!(flight.shift_vector_m.iter().any(|v| *v != 0.0));
            rms.push(flight.rms_after_onset_deg_s);
        }
    }
    let mean = rms.iter().sum::<f64>() / rms.len() as f64;
    println!("indi realistic tuning episodes: rms_after_onset {rms:?}, mean {mean:.4}");
    assert!(mean < 0.2, "{rms:?}");
    assert!(controllers::CONTROLLER_NAMES.contains(&"indi"));
}
