//! Two-loop attitude controllers of HSVCentroidAttitude-v0 (docs/attitude.md): the classic
//! time-scale separation. An outer loop turns the angle errors into body-rate commands through
//! the inverse of the wind-axis kinematics of docs/model.md §6.3; an inner loop, any rate
//! controller of this crate, flies them.
//!
//! Outer law, per axis x ∈ {α, β, μ} with e_x the measured angle error (rad) and ẋ_ref the
//! reference's rate: the commanded angle rate
//! - proportional (`attitude_p:<inner>`): ẋ_des = ẋ_ref − k_x e_x;
//! - terminal sliding mode (`attitude:<inner>`): on the sliding variable s = e (the outer
//!   dynamics are first order), ẋ_des = ẋ_ref − k_x e_x − k2_x sig^γ(e_x), γ ∈ (0, 1): the
//!   fast terminal attractor ė = −k e − k2 sig^γ(e) reaches e = 0 in finite time.
//!
//! Kinematic inversion (docs/model.md §6.3, with p_s = p cosα + r sinα and
//! r_s = −p sinα + r cosα the stability-axis roll and yaw rates):
//! α̇ = q − tanβ p_s − q_w/cosβ, β̇ = −r_s + r_w,
//! μ̇ = p_s/cosβ + q_w (tanβ + tanγ sinμ) + r_w tanγ cosμ, so
//! p_s = cosβ (μ̇ − q_w (tanβ + tanγ sinμ) − r_w tanγ cosμ), q = α̇ + tanβ p_s + q_w/cosβ,
//! r_s = r_w − β̇, and p = p_s cosα − r_s sinα, r = p_s sinα + r_s cosα ([`invert_kinematics`],
//! in `crate::env::attitude` beside the task).
//! The wind-frame turn rates q_w = −(Z_w/m + g cosγ cosμ)/V and r_w = (Y_w/m + g cosγ sinμ)/V
//! come from the nominal lift and side force (docs/model.md §3, no shift, no model error) at
//! the measured state; γ is not measured and is taken as 0 (a glide's γ stays within a few
//! degrees over an episode; the loop's feedback absorbs the rest).
//!
//! The commanded rates are clamped to ±[`RATE_LIMIT_DEG_S`] per axis (gains) (inside the 30 °/s envelope
//! of docs/model.md §8) and their rate ω̇_cmd is a filtered difference (time constant τ_d); the
//! inner controller sees the observation with ω_cmd, ω̇_cmd and ω_m − ω_cmd in the place of the
//! rate reference entries.

use nalgebra::Vector3;

use super::{sig, Preset, RateController};
use crate::env::attitude::ATTITUDE_OBS_SCALES;
pub use crate::env::attitude::{invert_kinematics, wind_turn_rates};
use crate::error::SimError;
use crate::observation::Observation;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Prefix of the terminal-sliding-mode two-loop names.
pub const TSM_PREFIX: &str = "attitude:";
/// Prefix of the proportional two-loop names.
pub const P_PREFIX: &str = "attitude_p:";
/// The inner-loop rate controllers a two-loop controller wraps.
pub const INNER_NAMES: [&str; 4] = ["tsmc", "tsmc_rbf", "tsmc_smdo", "indi"];
/// The planner without privileges (`mpc`) under the proportional outer loop: it plans on the
/// nominal model for the outer loop's rate command (the oracle's outer law, k = 2, 2, 1.5 1/s,
/// inverted at the nominal forces and γ = 0, without the oracle's angle cost: `crate::planner`).
pub const PLANNER_TWO_LOOP: &str = "attitude_p:mpc";
/// Every two-loop controller: the terminal-sliding-mode law then the proportional law over
/// each of [`INNER_NAMES`], then [`PLANNER_TWO_LOOP`].
pub const TWO_LOOP_NAMES: [&str; 9] = [
    "attitude:tsmc",
    "attitude:tsmc_rbf",
    "attitude:tsmc_smdo",
    "attitude:indi",
    "attitude_p:tsmc",
    "attitude_p:tsmc_rbf",
    "attitude_p:tsmc_smdo",
    "attitude_p:indi",
    PLANNER_TWO_LOOP,
];
/// Default largest commanded |p|, |q|, |r| (deg/s) (gains `outer_p_max`, `outer_q_max`,
/// `outer_r_max`, each at most 25 °/s: inside the 30 °/s envelope).
pub const RATE_LIMIT_DEG_S: [f64; 3] = [20.0, 10.0, 10.0];

/// The `realistic` preset of the outer loops: the gains that the coordinate descent of
/// `python -m hsv_env.train.gains --controllers <the two-loop names> --per-severity 50` moved
/// from [`OuterGains::default`] on the attitude task's tuning split `attitude_tune` (seeds of
/// at least 810 000, never a shipped suite), with its 1.5× margin rule on the outer gains;
/// the other two-loop controllers keep the defaults (the rule refused every move).
const REALISTIC_OUTER: &[(&str, &[(&str, f64)])] = &[
    (
        "attitude:indi",
        &[
            ("outer_k_alpha", 1.4),
            ("outer_k2_mu", 0.07),
            ("outer_tau_d", 0.14),
        ],
    ),
    (
        "attitude:tsmc_rbf",
        &[
            ("outer_k_alpha", 1.4),
            ("outer_k_mu", 1.05),
            ("outer_k2_alpha", 0.28),
            ("outer_k2_beta", 0.025),
            ("outer_k2_mu", 0.05),
            ("outer_tau_d", 0.035),
        ],
    ),
    (
        "attitude_p:tsmc_smdo",
        &[("outer_k_mu", 0.525), ("outer_tau_d", 0.035)],
    ),
    (
        "attitude_p:indi",
        &[
            ("outer_k_alpha", 2.8),
            ("outer_k_beta", 2.8),
            ("outer_tau_d", 0.14),
        ],
    ),
];

/// The outer law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum OuterLaw {
    Proportional,
    TerminalSlidingMode,
}

/// Gains of the outer loop (keys `outer_*` of `set_gain`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OuterGains {
    /// k_α, k_β, k_μ (1/s).
    pub k: [f64; 3],
    /// k2_α, k2_β, k2_μ (rad^(1−γ)/s) (terminal sliding mode only).
    pub k2: [f64; 3],
    /// γ ∈ (0, 1) of sig^γ.
    pub gamma: f64,
    /// τ_d of the filtered difference ω̇_cmd (s).
    pub tau_d: f64,
    /// Largest commanded |p|, |q|, |r| (deg/s).
    #[serde(default = "default_rate_limit")]
    pub rate_limit_deg_s: [f64; 3],
}

fn default_rate_limit() -> [f64; 3] {
    RATE_LIMIT_DEG_S
}

impl Default for OuterGains {
    fn default() -> Self {
        Self {
            k: [2.0, 2.0, 1.5],
            k2: [0.1, 0.05, 0.1],
            gamma: 0.7,
            tau_d: 0.05,
            rate_limit_deg_s: RATE_LIMIT_DEG_S,
        }
    }
}

/// Keys of the outer gains, in the order of [`RateController::gains`].
const OUTER_KEYS: [&str; 11] = [
    "outer_k_alpha",
    "outer_k_beta",
    "outer_k_mu",
    "outer_k2_alpha",
    "outer_k2_beta",
    "outer_k2_mu",
    "outer_gamma",
    "outer_tau_d",
    "outer_p_max",
    "outer_q_max",
    "outer_r_max",
];

/// The nominal wind-frame force [−D, Y, −L] (N) of docs/model.md §3 at the measured state of
/// `obs` (no shift, no model error).
fn nominal_force_w(obs: &Observation) -> Vector3<f64> {
    let a = &obs.air;
    let inp = crate::physics::aero::AeroInput {
        mach: a.mach.clamp(4.0, 24.0),
        alpha_rad: a.alpha_rad,
        beta_rad: a.beta_rad,
        p: obs.omega_b.x,
        q: obs.omega_b.y,
        r: obs.omega_b.z,
        airspeed: a.airspeed_m_s.max(1.0),
        delta_right: obs.delta.x,
        delta_left: obs.delta.y,
        delta_rudder: obs.delta.z,
    };
    let c = crate::physics::aero::coefficients(&inp);
    let qs = a.qbar_pa * crate::physics::aero::AREA_M2;
    Vector3::new(-qs * c.c_drag, qs * c.c_side, -qs * c.c_lift)
}

/// An outer attitude loop over an inner rate controller.
pub struct TwoLoop {
    name: &'static str,
    law: OuterLaw,
    gains: OuterGains,
    inner: Box<dyn RateController>,
    /// The last command ω_cmd (rad/s) and its filtered rate (rad/s²); `None` before the first
    /// step of an episode.
    last_cmd: Option<Vector3<f64>>,
    cmd_rate: Vector3<f64>,
}

impl Clone for TwoLoop {
    fn clone(&self) -> Self {
        Self {
            name: self.name,
            law: self.law,
            gains: self.gains,
            inner: self.inner.box_clone(),
            last_cmd: self.last_cmd,
            cmd_rate: self.cmd_rate,
        }
    }
}

/// What [`TwoLoop::save`] writes: the outer state and the inner controller's bytes.
#[derive(serde::Serialize, serde::Deserialize)]
struct Saved {
    name: String,
    gains: OuterGains,
    last_cmd: Option<[f64; 3]>,
    cmd_rate: [f64; 3],
    inner: Vec<u8>,
}

impl TwoLoop {
    /// The two-loop controller `name` (one of [`TWO_LOOP_NAMES`]) with the inner controller's
    /// gains of `preset`.
    pub fn new(name: &str, preset: Preset) -> Result<Self, SimError> {
        let Some(full) = TWO_LOOP_NAMES.iter().find(|n| **n == name) else {
            return Err(SimError::invalid(
                "controller",
                format!(
                    "unknown two-loop controller {name:?}; valid: {}",
                    TWO_LOOP_NAMES.join(", ")
                ),
            ));
        };
        let (law, inner) = if let Some(i) = name.strip_prefix(TSM_PREFIX) {
            (OuterLaw::TerminalSlidingMode, i)
        } else {
            (OuterLaw::Proportional, &name[P_PREFIX.len()..])
        };
        let mut c = Self {
            name: full,
            law,
            gains: OuterGains::default(),
            inner: super::make_preset(inner, preset)?,
            last_cmd: None,
            cmd_rate: Vector3::zeros(),
        };
        if preset == Preset::Realistic {
            let moved = REALISTIC_OUTER.iter().find(|(n, _)| *n == name);
            for (k, v) in moved.map_or(&[][..], |(_, g)| *g) {
                c.set_gain(k, *v)?;
            }
        }
        Ok(c)
    }

    /// The outer law.
    pub fn law(&self) -> OuterLaw {
        self.law
    }

    /// The commanded angle rates [α̇, β̇, μ̇]_des (rad/s) for angle errors `e` (rad) and
    /// reference rates `ref_rate` (rad/s).
    pub fn angle_rate_command(&self, e: &Vector3<f64>, ref_rate: &Vector3<f64>) -> Vector3<f64> {
        let g = &self.gains;
        Vector3::from_fn(|i, _| {
            let tsm = match self.law {
                OuterLaw::Proportional => 0.0,
                OuterLaw::TerminalSlidingMode => g.k2[i] * sig(e[i], g.gamma),
            };
            ref_rate[i] - g.k[i] * e[i] - tsm
        })
    }

    /// ω_cmd (rad/s) at the decoded attitude observation `obs`, clamped to the rate limits.
    pub fn rate_command(&self, obs: &Observation) -> Vector3<f64> {
        let des = self.angle_rate_command(&obs.rate_error, &obs.omega_ref_dot);
        let a = &obs.air;
        let mass = crate::physics::vehicle::Vehicle::default().mass_kg;
        let g = crate::physics::atmosphere::gravity(a.altitude_m.max(0.0));
        let (q_w, r_w) = wind_turn_rates(
            mass,
            g,
            a.airspeed_m_s.max(1.0),
            a.mu_rad,
            0.0,
            &nominal_force_w(obs),
        );
        let w = invert_kinematics(a.alpha_rad, a.beta_rad, a.mu_rad, 0.0, q_w, r_w, &des);
        Vector3::from_fn(|i, _| {
            let l = self.gains.rate_limit_deg_s[i] * DEG;
            w[i].clamp(-l, l)
        })
    }
}

impl RateController for TwoLoop {
    fn name(&self) -> &'static str {
        self.name
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.last_cmd = None;
        self.cmd_rate = Vector3::zeros();
    }

    fn decode(&self, o: &[f32]) -> Observation {
        Observation::decode_by(o, &ATTITUDE_OBS_SCALES)
    }

    fn act(&mut self, obs: &Observation) -> Vector3<f64> {
        let cmd = self.rate_command(obs);
        if !cmd.iter().all(|x| x.is_finite()) {
            return Vector3::zeros();
        }
        let dt = super::DT_S;
        if let Some(last) = self.last_cmd {
            let diff = (cmd - last) / dt;
            let k = dt / (self.gains.tau_d + dt);
            self.cmd_rate += (diff - self.cmd_rate) * k;
        }
        self.last_cmd = Some(cmd);
        let mut inner = *obs;
        inner.omega_ref = cmd;
        inner.omega_ref_dot = self.cmd_rate;
        inner.rate_error = obs.omega_b - cmd;
        self.inner.act(&inner)
    }

    fn set_gain(&mut self, key: &str, value: f64) -> Result<(), SimError> {
        let Some(i) = OUTER_KEYS.iter().position(|k| *k == key) else {
            return self.inner.set_gain(key, value);
        };
        let (ok, range) = match i {
            0..=2 => ((0.0..=50.0).contains(&value), "[0, 50]"),
            3..=5 => ((0.0..=10.0).contains(&value), "[0, 10]"),
            6 => (value > 0.0 && value < 1.0, "(0, 1)"),
            7 => ((0.0..=1.0).contains(&value), "[0, 1]"),
            _ => (value > 0.0 && value <= 25.0, "(0, 25] deg/s"),
        };
        if !ok {
            return Err(SimError::invalid(
                key,
                format!("must be in {range}, got {value}"),
            ));
        }
        let g = &mut self.gains;
        match i {
            0..=2 => g.k[i] = value,
            3..=5 => g.k2[i - 3] = value,
            6 => g.gamma = value,
            7 => g.tau_d = value,
            _ => g.rate_limit_deg_s[i - 8] = value,
        }
        Ok(())
    }

    fn gains(&self) -> Vec<(&'static str, f64)> {
        let g = &self.gains;
        let mut out: Vec<(&'static str, f64)> = OUTER_KEYS
            .iter()
            .copied()
            .zip(
                g.k.iter()
                    .chain(&g.k2)
                    .chain([&g.gamma, &g.tau_d])
                    .chain(&g.rate_limit_deg_s)
                    .copied(),
            )
            .collect();
        out.extend(self.inner.gains());
        out
    }

    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        let c = self.last_cmd.unwrap_or_default();
        let mut out = vec![("p_cmd", c.x), ("q_cmd", c.y), ("r_cmd", c.z)];
        out.extend(self.inner.diagnostics());
        out
    }

    fn box_clone(&self) -> Box<dyn RateController> {
        Box::new(self.clone())
    }

    fn save(&self) -> Vec<u8> {
        crate::snapshot::encode(&Saved {
            name: self.name.to_string(),
            gains: self.gains,
            last_cmd: self.last_cmd.map(Into::into),
            cmd_rate: self.cmd_rate.into(),
            inner: self.inner.save(),
        })
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), SimError> {
        let s: Saved = crate::snapshot::decode(bytes)?;
        if s.name != self.name {
            return Err(SimError::invalid(
                "state",
                format!("a {} snapshot, not {}", s.name, self.name),
            ));
        }
        let mut inner = self.inner.box_clone();
        inner.load(&s.inner)?;
        self.gains = s.gains;
        self.last_cmd = s.last_cmd.map(Vector3::from);
        self.cmd_rate = Vector3::from(s.cmd_rate);
        self.inner = inner;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::dynamics::wind_axis_rates;

    /// The inversion against docs/model.md §6.3: at random states, forces and desired angle
    /// rates, the body rates it returns give those angle rates through
    /// [`crate::physics::dynamics::wind_axis_rates`] (the §6.3 equations as the model implements them).
    #[test]
    fn kinematic_inversion_satisfies_the_wind_axis_equations() {
        use rand::Rng;
        use rand_xoshiro::rand_core::SeedableRng;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
        for _ in 0..1000 {
            let (alpha, beta, mu, gamma) = (
                u(-4.0, 12.0) * DEG,
                u(-5.0, 5.0) * DEG,
                u(-80.0, 80.0) * DEG,
                u(-20.0, 20.0) * DEG,
            );
            let (m, g, v) = (63_500.0, u(9.5, 9.8), u(3000.0, 6000.0));
            let f = Vector3::new(u(-1e5, 0.0), u(-5e4, 5e4), u(-2e6, 0.0));
            let want = Vector3::new(u(-0.2, 0.2), u(-0.05, 0.05), u(-0.5, 0.5));
            let (q_w, r_w) = wind_turn_rates(m, g, v, mu, gamma, &f);
            let w = invert_kinematics(alpha, beta, mu, gamma, q_w, r_w, &want);
            let r = wind_axis_rates(m, g, v, alpha, beta, mu, gamma, &w, &f);
            let got = Vector3::new(r.alpha_dot, r.beta_dot, r.mu_dot);
            assert!((got - want).norm() < 1e-12, "{got} vs {want}");
        }
    }

    #[test]
    fn laws_names_gains_and_snapshots() {
        let mut c = TwoLoop::new("attitude:tsmc_smdo", Preset::Realistic).unwrap();
        assert_eq!(c.law(), OuterLaw::TerminalSlidingMode);
        assert_eq!(c.name(), "attitude:tsmc_smdo");
        let p = TwoLoop::new("attitude_p:indi", Preset::Ideal).unwrap();
        assert_eq!(p.law(), OuterLaw::Proportional);
        // the realistic preset moves the tuned outer gains, the ideal one keeps the defaults
        let tuned = TwoLoop::new("attitude_p:indi", Preset::Realistic).unwrap();
        assert_eq!(tuned.gains()[0], ("outer_k_alpha", 2.8));
        assert_eq!(p.gains()[0], ("outer_k_alpha", OuterGains::default().k[0]));
        assert!(TwoLoop::new("attitude:mpc", Preset::Realistic).is_err());
        // the proportional law is the linear part of the TSM law
        let e = Vector3::new(0.01, -0.002, 0.1);
        let rr = Vector3::new(0.001, 0.0, -0.01);
        let lin = p.angle_rate_command(&e, &rr);
        let g = OuterGains::default();
        for i in 0..3 {
            assert!((lin[i] - (rr[i] - g.k[i] * e[i])).abs() < 1e-15);
            let tsm = c.angle_rate_command(&e, &rr)[i];
            assert!((tsm - (lin[i] - g.k2[i] * sig(e[i], g.gamma))).abs() < 1e-15);
        }
        // outer keys here, the others to the inner controller; bad values change nothing
        c.set_gain("outer_k_alpha", 3.0).unwrap();
        assert!(c.set_gain("outer_gamma", 1.5).is_err());
        assert!(c.set_gain("nope", 1.0).is_err());
        assert_eq!(c.gains()[0], ("outer_k_alpha", 3.0));
        super::super::check_consistent(&c).unwrap();
        let bytes = c.save();
        let mut d = TwoLoop::new("attitude:tsmc_smdo", Preset::Realistic).unwrap();
        d.load(&bytes).unwrap();
        assert_eq!(d.save(), bytes);
        let mut other = TwoLoop::new("attitude:tsmc", Preset::Realistic).unwrap();
        assert!(other.load(&bytes).is_err());
    }
}
