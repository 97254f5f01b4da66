//! Integral terminal sliding-mode control (TSMC) of the body rates, per channel i ∈ {p, q, r}:
//!
//! ```text
//! e = ω − ω_ref,   s = e + λ I,   İ = sig^γ(e)            (sig^γ(x) = |x|^γ sign x, 0 < γ < 1)
//! v = ω̇_ref − f − λ sig^γ(e) − k1 s − k2 |s|^ρ sat(s/φ) − ĉ
//! u = G⁻¹ v   (rad, virtual δa, δe, δr),   a = clip(u / 20°, −1, 1)
//! ```
//! with (f, G) the nominal model of docs/model.md §6.4 at the observation and ĉ a disturbance
//! compensation (0 for plain TSMC, Ŵᵀh for `rbf_fixed.rs`, d̂ for `smdo.rs` and `rbf.rs`). The
//! integral starts at I(0) = −e(0)/λ (s(0) = 0), is frozen while channel i saturates and the update
//! would grow |s_i| (anti-windup), and λ_i |I_i| is clamped to [`INTEGRAL_TERM_MAX`]. The derivation
//! of the law, of the gains of [`TsmcGains::default`] from the actuator's bandwidth and rate limit,
//! and of the realistic preset is in docs/controllers.md, section "TSMC"
//! (`docs/controllers.md#tsmc-tsmc-srccontrollerstsmcrs`).

use nalgebra::Vector3;

use super::oracle::{PlantTruth, RateModel, TSMC_ORACLE_NAME};
use super::{
    axis_key, check_range, normalise_action, saturation_flags, sig, unknown_gain, ModelPoint,
    NominalModel, RateController, DT_S, RATE_AXES,
};
use crate::error::SimError;
use crate::observation::Observation;

/// Bound of each integral term λ_i |I_i| (rad/s) (far beyond what the surfaces can counter).
pub const INTEGRAL_TERM_MAX: f64 = 0.5;

/// Gains of the TSMC law (per channel [p, q, r] where an array).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TsmcGains {
    /// λ (1/s)-ish weight of the integral terminal term.
    pub lambda: [f64; 3],
    /// Exponent γ ∈ (0, 1) of sig^γ(e).
    pub gamma: f64,
    /// Linear reaching gain k1 (1/s).
    pub k1: [f64; 3],
    /// Switching gain k2 of k2 |s|^ρ sat(s/φ).
    pub k2: [f64; 3],
    /// Exponent ρ ∈ (0, 1) of the switching term.
    pub rho: f64,
    /// Boundary-layer width φ (rad/s).
    pub phi: f64,
}

impl Default for TsmcGains {
    /// The tuned gains of plain TSMC (also used by TSMC + RBF); see the module doc.
    fn default() -> Self {
        Self {
            lambda: [4.3, 2.3, 5.2],
            gamma: 0.8,
            k1: [35.0, 5.6, 0.5],
            k2: [1.4, 1.1, 0.16],
            rho: 0.5,
            phi: 0.0018,
        }
    }
}

impl TsmcGains {
    /// The TSMC gains of TSMC + SMDO (see `smdo.rs`): with the lumped disturbance compensated
    /// by d̂, the terminal term carries the loop (large λ_p) and the reaching gains k1 shrink to
    /// what keeps s, and with it the integral, meaningful.
    pub fn smdo() -> Self {
        Self {
            lambda: [20.0, 4.0, 4.0],
            gamma: 0.8,
            k1: [2.0, 1.0, 0.5],
            k2: [0.006, 0.5, 0.13],
            rho: 0.5,
            phi: 0.0005,
        }
    }
}

impl TsmcGains {
    /// (key, value) of every gain, in a fixed order.
    pub fn list(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("lambda_p", self.lambda[0]),
            ("lambda_q", self.lambda[1]),
            ("lambda_r", self.lambda[2]),
            ("gamma", self.gamma),
            ("k1_p", self.k1[0]),
            ("k1_q", self.k1[1]),
            ("k1_r", self.k1[2]),
            ("k2_p", self.k2[0]),
            ("k2_q", self.k2[1]),
            ("k2_r", self.k2[2]),
            ("rho", self.rho),
            ("phi", self.phi),
        ]
    }

    /// Sets one gain; `Ok(false)` when the key is not a TSMC gain (nothing changed).
    pub fn set(&mut self, key: &str, value: f64) -> Result<bool, SimError> {
        let axis = |prefix: &str| axis_key(key, prefix, RATE_AXES);
        if let Some(i) = axis("lambda_") {
            check_range(key, value, 0.0, 100.0, true, false)?;
            self.lambda[i] = value;
        } else if let Some(i) = axis("k1_") {
            check_range(key, value, 0.0, 200.0, false, false)?;
            self.k1[i] = value;
        } else if let Some(i) = axis("k2_") {
            check_range(key, value, 0.0, 100.0, false, false)?;
            self.k2[i] = value;
        } else if key == "gamma" {
            check_range(key, value, 0.0, 1.0, true, true)?;
            self.gamma = value;
        } else if key == "rho" {
            check_range(key, value, 0.0, 1.0, true, true)?;
            self.rho = value;
        } else if key == "phi" {
            check_range(key, value, 0.0, 1.0, true, false)?;
            self.phi = value;
        } else {
            return Ok(false);
        }
        Ok(true)
    }
}

/// The TSMC law and its integral state, shared by the three controllers.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TsmcCore {
    /// The gains.
    pub gains: TsmcGains,
    /// I = ∫ sig^γ(e) dt per channel.
    integral: Vector3<f64>,
    /// Surface s of the last step.
    last_s: Vector3<f64>,
    /// Steps in which at least one channel was saturated (diagnostic).
    saturated_steps: u64,
    /// Whether the integral has been initialised since the last reset.
    started: bool,
}

/// What the disturbance observers of `smdo.rs` and `rbf.rs` read at a step, all finite.
#[derive(Clone, Copy, Debug)]
pub struct ObserverStep {
    /// The nominal model at the observation.
    pub model: ModelPoint,
    /// The law's e, sig^γ(e) and s.
    pub law: TsmcStep,
    /// Nominal ω̇ = f + G u0 at the observed state (rad/s²).
    pub omega_dot_nominal: Vector3<f64>,
    /// Observed body rates ω (rad/s), clamped as [`NominalModel::condition`] does.
    pub omega_b: Vector3<f64>,
}

/// One evaluated step of the law, before the states advance.
#[derive(Clone, Copy, Debug)]
pub struct TsmcStep {
    /// Rate error e (rad/s).
    pub e: Vector3<f64>,
    /// sig^γ(e).
    pub sig_e: Vector3<f64>,
    /// Sliding surface s (rad/s).
    pub s: Vector3<f64>,
}

impl Default for TsmcCore {
    fn default() -> Self {
        Self::new(TsmcGains::default())
    }
}

impl TsmcCore {
    /// A core with `gains` and zero state.
    pub fn new(gains: TsmcGains) -> Self {
        Self {
            gains,
            integral: Vector3::zeros(),
            last_s: Vector3::zeros(),
            saturated_steps: 0,
            started: false,
        }
    }

    /// Zeroes the states.
    pub fn reset(&mut self) {
        self.integral = Vector3::zeros();
        self.last_s = Vector3::zeros();
        self.saturated_steps = 0;
        self.started = false;
    }

    /// e, sig^γ(e) and s for an observation. The first call after a reset returns the
    /// surface with the integral initialised to I(0) = −e(0)/λ (so s(0) = 0, no reaching phase);
    /// that initial value is committed by [`TsmcCore::advance`].
    #[inline]
    pub fn surface(&self, obs: &Observation) -> TsmcStep {
        let g = &self.gains;
        let e = obs.rate_error;
        let sig_e = e.map(|x| sig(x, g.gamma));
        let integral = self.integral_now(&e);
        let s = Vector3::from_fn(|i, _| e[i] + g.lambda[i] * integral[i]);
        TsmcStep { e, sig_e, s }
    }

    /// The nominal model, the law's surface, the nominal ω̇ and the observed rates at `obs`, or
    /// `None` when any of them is not finite (the observer then returns a zero action and keeps
    /// its state, as every controller does).
    #[inline]
    pub fn observer_step(&self, model: &NominalModel, obs: &Observation) -> Option<ObserverStep> {
        let mp = model.eval(obs)?;
        let st = self.surface(obs);
        let a_now = mp.omega_dot_nominal();
        let omega = NominalModel::condition(obs).omega_b;
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        (finite(&st.s) && finite(&a_now) && finite(&omega)).then_some(ObserverStep {
            model: mp,
            law: st,
            omega_dot_nominal: a_now,
            omega_b: omega,
        })
    }

    /// The integral state at this step (initialised on the first step after a reset).
    #[inline]
    fn integral_now(&self, e: &Vector3<f64>) -> Vector3<f64> {
        if self.started {
            self.integral
        } else {
            Vector3::from_fn(|i, _| {
                let lam = self.gains.lambda[i];
                let bound = INTEGRAL_TERM_MAX / lam;
                (-e[i] / lam).clamp(-bound, bound)
            })
        }
    }

    /// Virtual command u = G⁻¹ [ω̇_ref − f − λ sig^γ(e) − k1 s − k2 |s|^ρ sat(s/φ) − ĉ] (rad).
    #[inline]
    pub fn command(
        &self,
        obs: &Observation,
        mp: &ModelPoint,
        st: &TsmcStep,
        compensation: &Vector3<f64>,
    ) -> Vector3<f64> {
        let g = &self.gains;
        let v = Vector3::from_fn(|i, _| {
            let s = st.s[i];
            obs.omega_ref_dot[i]
                - mp.f[i]
                - g.lambda[i] * st.sig_e[i]
                - g.k1[i] * s
                - g.k2[i] * s.abs().powf(g.rho) * (s / g.phi).clamp(-1.0, 1.0)
                - compensation[i]
        });
        mp.g_inv * v
    }

    /// Advances I by Δt with conditional integration; returns the per-channel saturation flags.
    #[inline]
    pub fn advance(&mut self, st: &TsmcStep, u_rad: &Vector3<f64>) -> [bool; 3] {
        let sat = saturation_flags(u_rad);
        self.integral = self.integral_now(&st.e);
        self.started = true;
        if sat.iter().any(|x| *x) {
            self.saturated_steps += 1;
        }
        for (i, &sat_i) in sat.iter().enumerate() {
            let winds_up = sat_i && st.sig_e[i] * st.s[i] > 0.0;
            if !winds_up {
                let lam = self.gains.lambda[i];
                let bound = INTEGRAL_TERM_MAX / lam;
                self.integral[i] = (self.integral[i] + DT_S * st.sig_e[i]).clamp(-bound, bound);
            }
        }
        self.last_s = st.s;
        sat
    }

    /// Diagnostics of the core: λ I per channel, last s per channel, saturated steps.
    pub fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        let li = Vector3::from_fn(|i, _| self.gains.lambda[i] * self.integral[i]);
        vec![
            ("integral_term_p", li.x),
            ("integral_term_q", li.y),
            ("integral_term_r", li.z),
            ("s_p", self.last_s.x),
            ("s_q", self.last_s.y),
            ("s_r", self.last_s.z),
            ("saturated_steps", self.saturated_steps as f64),
        ]
    }
}

/// Integral terminal sliding-mode controller (no disturbance compensation), on the nominal
/// model ([`Tsmc::new`], `"tsmc"`) or on the true model of the plant ([`Tsmc::oracle`],
/// `"tsmc_oracle"`, `oracle.rs`): the same law, only the model differs.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Tsmc {
    model: RateModel,
    core: TsmcCore,
}

impl Tsmc {
    /// The controller with its tuned default gains.
    pub fn new() -> Self {
        Self {
            model: RateModel::default(),
            core: TsmcCore::default(),
        }
    }

    /// The oracle: the same law and gains on the true model, which [`RateController::set_truth`]
    /// supplies before every step (without it the oracle acts with zero).
    pub fn oracle() -> Self {
        Self {
            model: RateModel::Truth(None),
            core: TsmcCore::default(),
        }
    }

    /// The gains.
    pub fn tsmc_gains(&self) -> &TsmcGains {
        &self.core.gains
    }
}

impl RateController for Tsmc {
    super::state_methods!();

    fn name(&self) -> &'static str {
        match self.model {
            RateModel::Nominal(_) => "tsmc",
            RateModel::Truth(_) => TSMC_ORACLE_NAME,
        }
    }

    fn reset(&mut self) {
        self.core.reset();
    }

    fn set_truth(&mut self, truth: &PlantTruth) -> Result<(), SimError> {
        match &mut self.model {
            RateModel::Truth(t) => {
                *t = Some(*truth);
                Ok(())
            }
            RateModel::Nominal(_) => Err(super::no_truth("tsmc")),
        }
    }

    fn act(&mut self, obs: &Observation) -> Vector3<f64> {
        let Some(mp): Option<ModelPoint> = self.model.eval(obs) else {
            return Vector3::zeros();
        };
        let st = self.core.surface(obs);
        if !st.s.iter().all(|v| v.is_finite()) {
            return Vector3::zeros();
        }
        let u = self.core.command(obs, &mp, &st, &Vector3::zeros());
        if !u.iter().all(|v| v.is_finite()) {
            return Vector3::zeros();
        }
        self.core.advance(&st, &u);
        normalise_action(&u)
    }

    fn set_gain(&mut self, key: &str, value: f64) -> Result<(), SimError> {
        if self.core.gains.set(key, value)? {
            Ok(())
        } else {
            Err(unknown_gain(self.name(), key, &self.gains()))
        }
    }

    fn gains(&self) -> Vec<(&'static str, f64)> {
        self.core.gains.list()
    }

    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        self.core.diagnostics()
    }
}
