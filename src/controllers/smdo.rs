//! TSMC with a super-twisting sliding-mode disturbance observer (SMDO) per channel.
//!
//! Plant seen by the observer: ω̇ = a_nom + d, a_nom = f + G u_act, where u_act is the **applied**
//! virtual deflection (the observed surfaces mapped by `actuator::virtual_from_surfaces`, which is
//! what acts, not the lagging command) and d the lumped disturbance of the shift (moment −r × F,
//! inertia change, every other model error), on the affine rate model of docs/model.md §6.4. Per
//! channel:
//!
//! ```text
//! ż = a_nom + d̂,   ε = ω − z,   d̂ = k1 φ½(ε) + ν,   ν̇ = k2 φ₀(ε)
//! k1 = 1.5 √L,   k2 = 1.1 L                       (L: assumed bound of |ḋ| (rad/s³))
//! φ½(ε) = sig^½(ε), φ₀(ε) = sign(ε) for |ε| ≥ ε0;  ε/√ε0, ε/ε0 inside the layer |ε| < ε0
//! u = G⁻¹ [ω̇_ref − f − λ sig^γ(e) − k1' s − k2' |s|^ρ sat(s/φ) − d̂]     (TSMC terms of tsmc.rs)
//! ```
//! Outside the boundary layer this is Levant's super-twisting observer: ε̇ = −k1 sig^½(ε) − ν + d
//! converges in finite time to ε = 0, d̂ = d whenever |ḋ| ≤ L. In discrete time (Δt = 0.01 s) the
//! discontinuous ν̇ = ±k2 makes d̂ chatter by k2 Δt per step — with the L this plant needs, 1 to 3°
//! of rudder per step — so sig^½ and sign are replaced by their secants inside |ε| < ε0 (the
//! boundary-layer super-twisting algorithm), continuous at |ε| = ε0. Inside the layer the observer
//! is linear, ε̈ + (k1/√ε0) ε̇ + (k2/ε0) ε = ḋ, with natural frequency ω_o = √(1.1 L/ε0) and
//! damping 1.5/(2√1.1) = 0.72 whatever L: Levant's gains fix the damping, L/ε0 the bandwidth.
//!
//! The derivation, the tuning and the measured figures behind the gains are in the docs
//! (`docs/controllers.md`, section "TSMC + SMDO").

use nalgebra::Vector3;

use super::tsmc::{ObserverStep, TsmcCore, TsmcGains};
use super::{
    axis_key, check_range, normalise_action, sig, sign0, unknown_gain, NominalModel,
    RateController, DT_S, RATE_AXES,
};
use crate::error::SimError;
use crate::observation::Observation;

/// Bound of |ν| and |d̂| (rad/s²) (about ten times the largest shift disturbance of the severe
/// severity in roll).
pub const D_HAT_MAX: f64 = 5.0;

/// TSMC + super-twisting disturbance observer.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TsmcSmdo {
    model: NominalModel,
    core: TsmcCore,
    /// Assumed bound L of |ḋ| per channel (rad/s³).
    l_bound: [f64; 3],
    /// Observer state z (estimate of ω) (rad/s).
    z: Vector3<f64>,
    /// Integral part ν of the super-twisting term (rad/s²).
    nu: Vector3<f64>,
    /// Last estimate d̂ (rad/s²).
    d_hat: Vector3<f64>,
    /// Nominal acceleration at the previous observation (rad/s²).
    a_prev: Vector3<f64>,
    /// Last observer error ε (rad/s).
    eps: Vector3<f64>,
    initialised: bool,
    /// Boundary layer ε0 (rad/s) of the observer's sig^½ and sign (0: exact functions).
    eps0: f64,
    /// Time constant τ_o (s) of the observer's input prefilter (0: none).
    tau_obs: f64,
    /// Prefiltered rates ω_f (rad/s) and nominal accelerations a_f (rad/s²).
    omega_f: Vector3<f64>,
    a_f: Vector3<f64>,
}

impl Default for TsmcSmdo {
    fn default() -> Self {
        Self::new()
    }
}

impl TsmcSmdo {
    /// The controller with its tuned default gains.
    pub fn new() -> Self {
        Self {
            model: NominalModel::new(),
            core: TsmcCore::new(TsmcGains::smdo()),
            l_bound: [9.0, 4.5, 6.0],
            z: Vector3::zeros(),
            nu: Vector3::zeros(),
            d_hat: Vector3::zeros(),
            a_prev: Vector3::zeros(),
            eps: Vector3::zeros(),
            initialised: false,
            eps0: 0.0013,
            tau_obs: 0.0,
            omega_f: Vector3::zeros(),
            a_f: Vector3::zeros(),
        }
    }

    /// The current disturbance estimate d̂ (rad/s²).
    pub fn disturbance_estimate(&self) -> Vector3<f64> {
        self.d_hat
    }

    /// Observer gains (k1, k2) of channel i: 1.5 √L, 1.1 L.
    pub fn observer_gains(&self, i: usize) -> (f64, f64) {
        let l = self.l_bound[i];
        (1.5 * l.sqrt(), 1.1 * l)
    }
}

impl RateController for TsmcSmdo {
    super::state_methods!();

    fn name(&self) -> &'static str {
        "tsmc_smdo"
    }

    fn reset(&mut self) {
        self.core.reset();
        self.z = Vector3::zeros();
        self.nu = Vector3::zeros();
        self.d_hat = Vector3::zeros();
        self.a_prev = Vector3::zeros();
        self.eps = Vector3::zeros();
        self.initialised = false;
        self.omega_f = Vector3::zeros();
        self.a_f = Vector3::zeros();
    }

    fn act(&mut self, obs: &Observation) -> Vector3<f64> {
        let Some(ObserverStep {
            model: mp,
            law: st,
            omega_dot_nominal: a_now,
            omega_b: omega,
        }) = self.core.observer_step(&self.model, obs)
        else {
            return Vector3::zeros();
        };
        // Observer input: the rates and the nominal accelerations through the same first-order
        // prefilter (identity for τ_o = 0), so that the observer estimates the filtered d.
        let (omega, a_now) = if self.tau_obs > 0.0 && self.initialised {
            let c = DT_S / (self.tau_obs + DT_S);
            (
                self.omega_f + c * (omega - self.omega_f),
                self.a_f + c * (a_now - self.a_f),
            )
        } else {
            (omega, a_now)
        };
        // Observer update over the interval that just ended.
        let (z, nu, d_hat, eps) = if self.initialised {
            let z = self.z + DT_S * (0.5 * (self.a_prev + a_now) + self.d_hat);
            let eps = omega - z;
            let mut d_hat = Vector3::zeros();
            let mut nu = self.nu;
            for i in 0..3 {
                let (k1, k2) = self.observer_gains(i);
                let (sq, sg) = if eps[i].abs() < self.eps0 {
                    (eps[i] / self.eps0.sqrt(), eps[i] / self.eps0)
                } else {
                    (sig(eps[i], 0.5), sign0(eps[i]))
                };
                d_hat[i] = (k1 * sq + self.nu[i]).clamp(-D_HAT_MAX, D_HAT_MAX);
                nu[i] = (self.nu[i] + DT_S * k2 * sg).clamp(-D_HAT_MAX, D_HAT_MAX);
            }
            (z, nu, d_hat, eps)
        } else {
            (omega, Vector3::zeros(), Vector3::zeros(), Vector3::zeros())
        };
        let u = self.core.command(obs, &mp, &st, &d_hat);
        if !u.iter().all(|v| v.is_finite()) {
            return Vector3::zeros();
        }
        self.core.advance(&st, &u);
        self.z = z;
        self.nu = nu;
        self.d_hat = d_hat;
        self.eps = eps;
        self.a_prev = a_now;
        self.omega_f = omega;
        self.a_f = a_now;
        self.initialised = true;
        normalise_action(&u)
    }

    fn set_gain(&mut self, key: &str, value: f64) -> Result<(), SimError> {
        if self.core.gains.set(key, value)? {
            return Ok(());
        }
        let axis = axis_key(key, "l_", RATE_AXES);
        if let Some(i) = axis {
            check_range(key, value, 0.0, 1000.0, false, false)?;
            self.l_bound[i] = value;
            Ok(())
        } else if key == "eps0" {
            check_range(key, value, 0.0, 1.0, false, false)?;
            self.eps0 = value;
            Ok(())
        } else if key == "tau_obs" {
            check_range(key, value, 0.0, 1.0, false, false)?;
            self.tau_obs = value;
            Ok(())
        } else {
            Err(unknown_gain("tsmc_smdo", key, &self.gains()))
        }
    }

    fn gains(&self) -> Vec<(&'static str, f64)> {
        let mut v = self.core.gains.list();
        v.extend([
            ("l_p", self.l_bound[0]),
            ("l_q", self.l_bound[1]),
            ("l_r", self.l_bound[2]),
            ("eps0", self.eps0),
            ("tau_obs", self.tau_obs),
        ]);
        v
    }

    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        let mut v = self.core.diagnostics();
        v.extend([
            ("d_hat_p", self.d_hat.x),
            ("d_hat_q", self.d_hat.y),
            ("d_hat_r", self.d_hat.z),
            ("nu_p", self.nu.x),
            ("nu_q", self.nu.y),
            ("nu_r", self.nu.z),
            ("observer_error_p", self.eps.x),
            ("observer_error_q", self.eps.y),
            ("observer_error_r", self.eps.z),
        ]);
        v
    }
}
