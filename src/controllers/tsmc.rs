//! Integral terminal sliding-mode control (TSMC) of the body rates, per channel i ∈ {p, q, r}:
//!
//! ```text
//! e = ω − ω_ref,   s = e + λ I,   İ = sig^γ(e)            (sig^γ(x) = |x|^γ sign x, 0 < γ < 1)
//! v = ω̇_ref − f − λ sig^γ(e) − k1 s − k2 |s|^ρ sat(s/φ) − ĉ
//! u = G⁻¹ v   (rad, virtual δa, δe, δr),   a = clip(u / 20°, −1, 1)
//! ```
//! with (f, G) the nominal model of docs/model.md §6.4 at the observation and ĉ a disturbance
//! compensation (0 for plain TSMC, Ŵᵀh for `rbf.rs`, d̂ for `smdo.rs`). With ω̇ = f + G u + d the
//! surface obeys ṡ = −k1 s − k2 |s|^ρ sat(s/φ) + d − ĉ: k1 s is the linear reaching term,
//! k2 |s|^ρ sat(s/φ) the fractional-power switching term whose sign(s) is replaced by the boundary
//! layer sat(s/φ) (continuous, so no chattering; |s|^ρ with 0 < ρ < 1 gives finite-time reaching
//! outside the layer), and a constant d is rejected through the integral I (s → d/k1 while e → 0).
//!
//! **Anti-windup** (conditional integration): I_i is frozen during a step in which channel i is
//! saturated (|u_i| > 20°, or a surface it drives — elevons for δa, δe, the rudder for δr — is
//! commanded beyond ±20°) *and* the update would grow |s_i| (sig^γ(e_i) s_i > 0). λ_i |I_i| is
//! also clamped to [`INTEGRAL_TERM_MAX`] so the state stays bounded whatever happens.
//!
//! **Initialisation.** On the first step after a reset the integral starts at I(0) = −e(0)/λ, so
//! s(0) = 0: there is no reaching phase, and an initial error (a sine reference with a random
//! phase starts with a step of up to 3°/s) decays along the terminal dynamics ė = −λ sig^γ(e)
//! instead of being integrated into I and overshooting.
//!
//! **Gains from the actuator bandwidth and rate limit.** With the model inverted, each channel
//! sees ė ≈ G (u_act − u) + d, u_act the output of the actuator — lag τ = 0.02 s (bandwidth
//! 1/τ = 50 rad/s), rate limit 100°/s — behind the zero-order hold of Δt = 0.01 s (≈ Δt/2 of
//! delay). *Small signal*: the rate loop is L(s) = K e^(−sΔt/2)/(s (1 + τ s)), K the local gain
//! k1 + λ γ |e|^(γ−1); its phase margin 90° − atan(τ ω_c) − ω_c Δt/2 is 76° at ω_c = 10 rad/s,
//! 56° at 25 rad/s (= 1/(2τ)) and 31° at 50 rad/s (= 1/τ). Closed-loop sweeps with γ → 1 put the
//! stability limit of K at ≈ 70 (p), 50 (q), 35 (r) rad/s; k1_p = 35 stays at half of it.
//! *Large signal*: the lag asks δ̇ = Δu/τ, so the rate limit caps the gain that an error |e| may
//! see at K_max = δ̇_max τ / (|G⁻¹|_ii |e|) (δ̇_max τ = 0.035 rad). At the default point
//! |G⁻¹|_ii = 0.063 (δa), 0.25 (δe), 0.57 (δr) rad per rad/s², which for the largest initial
//! reference steps (3°/s in p and q, 1.5°/s in r) gives K_max ≈ 11 (p), 2.6 (q), 2.3 (r); the
//! elevons share one rate budget between roll and pitch (δR = δe + δa). With s(0) = 0 the
//! large-signal response is carried by λ sig^γ(e), whose secant gain is λ |e|^(γ−1) ≈ 1.8 λ at
//! 3°/s, while k1 acts on s, which stays small: λ is bounded by the rate budget (λ_p = 4.3 gives
//! 7.7 ≤ 11; λ_q = 2.3 gives 4.2, a brief rate saturation that the sweeps found worth its faster
//! decay), k1 by the small-signal limit, and the pitch and yaw channels, with a quarter and a
//! tenth of the roll authority, get the low k1. *Exponent*: γ = 0.8; the local gain
//! λ γ |e|^(γ−1) grows without bound as e → 0, and with γ ≤ 0.7 it crosses the discrete
//! stability limit at errors large enough to chatter (γ = 0.6 chatters at every λ tried).
//! *Switching term*: φ = 0.0018 rad/s (0.1°/s, the error the loop settles to under a shift) and
//! small k2; the disturbance margin comes from k1 s and the integral, not a large discontinuity.
//! The numbers of [`TsmcGains::default`] come from coordinate-descent sweeps of these gains on 400
//! random moderate and severe episodes (references with and without an initial step), subject to
//! the loop still succeeding and staying quiet on worst-case references (3°/s initial steps on
//! every axis) with k1 and λ multiplied by 1.5 — a gain margin at the rate-limit cliff, which is
//! where these loops fail first (a rate-limit-induced oscillation of the elevons).
//!
//! **Realistic preset** (docs/benchmark.md §2: rate noise σ = 0.02 °/s, angle noise 0.05°,
//! bias, the Mach 11–18 corridor, ±10 % aerodynamic error). Measured rate noise n enters e and
//! is fed to the surfaces through λ sig^γ(e) and k1 s. The local gain of the terminal term,
//! λ γ |e|^(γ−1), is largest exactly where noise lives (|e| ~ σ = 3.5e-4 rad/s: |e|^(−0.2) ≈ 4.9
//! for γ = 0.8, 2.2 for γ = 0.9), so the realistic preset raises γ to 0.9 and keeps every other
//! gain (until the retune below). Sweeps under realistic conditions (drawn corridor episodes, 32–48 per severity):
//! γ = 0.9 lowered the nominal RMS from 0.060 to 0.049 °/s; γ = 0.97 gave no further gain and lost
//! on severe; scaling k1 by 0.25–1 and λ by 0.5–2 found nothing better (k1 × 0.5 ties on moderate,
//! loses on severe); a rate-error prefilter (`filter.rs`, τ_e = 0.01 s) destabilises the roll
//! loop at k1_p = 35 (RMS 0.76 °/s), because it adds atan(35 · 0.01) = 19° of lag at crossover;
//! an air-data prefilter of 0.05–0.3 s made TSMC worse (its f lags β). The 1.5× margin rule
//! holds: with k1 and λ × 1.5 on worst-case references (sines starting with a full 3, 3,
//! 1.5 °/s step, 48 severe corridor episodes) success and RMS are unchanged or better (98 % and
//! 0.20 against 98 % and 0.23 °/s; the one failure is the same episode at both gains, a 3 °/s
//! step at the thin-air end of the corridor). The other gains were then retuned on the `tune`
//! split (400 realistic episodes, seeds ≥ 800 000, never a shipped suite; `train/tune_gains.py`,
//! coordinate descent with the 1.5× gain-margin rule): λ_q 2.3 → 3.22, λ_r 5.2 → 7.28,
//! k1_q 5.6 → 7.84, k1_r 0.5 → 1.4, k2_p 1.4 → 1.372, tuning score 0.0718 → 0.0658 °/s
//! (docs/benchmark.md, "Retuned presets"); the sweeps above are those of the earlier preset.

use nalgebra::Vector3;

use super::oracle::{PlantTruth, RateModel, ORACLE_NAME};
use super::{
    check_range, normalise_action, saturation_flags, sig, unknown_gain, ModelPoint, RateController,
    DT_S,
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

const AXES: [&str; 3] = ["p", "q", "r"];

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
        let axis = |prefix: &str| {
            key.strip_prefix(prefix)
                .and_then(|a| AXES.iter().position(|x| *x == a))
        };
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
/// `"oracle"`, `oracle.rs`): the same law, only the model differs.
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
            RateModel::Truth(_) => ORACLE_NAME,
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
