//! `tsmc_rbf_fixed`: TSMC with a fixed-centre adaptive radial-basis-function (RBF) compensation
//! of the lumped disturbance, over an (α, β) grid, driven by s alone — the first TSMC + RBF of this
//! project, kept so that the paper's structure (`rbf.rs`, `tsmc_rbf`) can be measured against it:
//!
//! ```text
//! u = G⁻¹ [ω̇_ref − f − λ sig^γ(e) − k1 s − k2 |s|^ρ sat(s/φ) − Ŵ_iᵀ h(x)]      (per channel i)
//! Ŵ̇_i = Γ_i (h(x) s_i − σ Ŵ_i),   then Ŵ_i ← Ŵ_i · min(1, W_max / ‖Ŵ_i‖)        (projection)
//! ```
//! (TSMC terms as in `tsmc.rs`, on the affine rate model of docs/model.md §6.4). With
//! ω̇ = f + G u + d and d_i = W_i*ᵀ h + ε_i the surface obeys
//! ṡ_i = −k1 s_i − … + (W_i* − Ŵ_i)ᵀ h + ε_i, and V = ½ Σ (s_i² + Γ_i⁻¹ ‖W_i* − Ŵ_i‖²) gives
//! V̇ = Σ [−k1 s_i² − … + s_i ε_i + σ (W_i* − Ŵ_i)ᵀ Ŵ_i]: the sign of the update (Ŵ grows along h
//! when s > 0) is the one that drives s down; the σ-modification keeps Ŵ bounded without
//! persistent excitation, and the projection enforces ‖Ŵ_i‖ ≤ W_max outright.
//!
//! The derivation, the tuning and the measured figures behind the gains are in the docs
//! (`docs/controllers.md`, section "TSMC + RBF, fixed centres").

use nalgebra::{SVector, Vector3};

use super::tsmc::{TsmcCore, TsmcGains};
use super::{
    axis_key, check_range, normalise_action, unknown_gain, NominalModel, RateController, DT_S,
    RATE_AXES,
};
use crate::error::SimError;
use crate::observation::Observation;

/// Number of basis functions (bias + 5 × 3 Gaussians).
pub const RBF_FIXED_SIZE: usize = 16;
const DEG: f64 = std::f64::consts::PI / 180.0;
const ALPHA_CENTRES_DEG: [f64; 5] = [-4.0, 0.0, 4.0, 8.0, 12.0];
const BETA_CENTRES_DEG: [f64; 3] = [-4.0, 0.0, 4.0];
const ALPHA_WIDTH_DEG: f64 = 4.0;
const BETA_WIDTH_DEG: f64 = 4.0;

type Basis = SVector<f64, RBF_FIXED_SIZE>;

/// The basis vector h(α, β) (see the module doc).
#[inline]
pub fn basis(alpha_rad: f64, beta_rad: f64) -> SVector<f64, RBF_FIXED_SIZE> {
    let a = alpha_rad / DEG;
    let b = beta_rad / DEG;
    let mut h = Basis::zeros();
    h[0] = 1.0;
    let mut k = 1;
    for ca in ALPHA_CENTRES_DEG {
        let da = (a - ca) / ALPHA_WIDTH_DEG;
        for cb in BETA_CENTRES_DEG {
            let db = (b - cb) / BETA_WIDTH_DEG;
            h[k] = (-0.5 * (da * da + db * db)).exp();
            k += 1;
        }
    }
    h
}

/// Gains of the adaptive law.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RbfGains {
    /// Adaptation rates Γ per channel.
    pub gamma_w: [f64; 3],
    /// σ-modification leakage (1/s).
    pub sigma: f64,
    /// Projection bound W_max on each ‖Ŵ_i‖ (rad/s²).
    pub w_max: f64,
}

impl Default for RbfGains {
    fn default() -> Self {
        Self {
            gamma_w: [7.0, 5.0, 4.0],
            sigma: 0.75,
            w_max: 5.0,
        }
    }
}

/// TSMC + fixed-centre adaptive RBF compensation (`tsmc_rbf_fixed`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TsmcRbfFixed {
    model: NominalModel,
    core: TsmcCore,
    rbf: RbfGains,
    /// Ŵ_i, one row per channel.
    weights: [Basis; 3],
    /// Last compensation Ŵᵀh (rad/s²).
    last_comp: Vector3<f64>,
}

impl Default for TsmcRbfFixed {
    fn default() -> Self {
        Self::new()
    }
}

impl TsmcRbfFixed {
    /// The controller with its tuned default gains.
    pub fn new() -> Self {
        Self {
            model: NominalModel::new(),
            core: TsmcCore::new(TsmcGains::default()),
            rbf: RbfGains::default(),
            weights: [Basis::zeros(); 3],
            last_comp: Vector3::zeros(),
        }
    }

    /// The adaptive weights Ŵ_p, Ŵ_q, Ŵ_r.
    pub fn weights(&self) -> &[SVector<f64, RBF_FIXED_SIZE>; 3] {
        &self.weights
    }
}

impl RateController for TsmcRbfFixed {
    super::state_methods!();

    fn name(&self) -> &'static str {
        "tsmc_rbf_fixed"
    }

    fn reset(&mut self) {
        self.core.reset();
        self.weights = [Basis::zeros(); 3];
        self.last_comp = Vector3::zeros();
    }

    fn act(&mut self, obs: &Observation) -> Vector3<f64> {
        let Some(mp) = self.model.eval(obs) else {
            return Vector3::zeros();
        };
        let st = self.core.surface(obs);
        let cond = NominalModel::condition(obs);
        let h = basis(cond.alpha_rad, cond.beta_rad);
        if !(st.s.iter().all(|v| v.is_finite()) && h.iter().all(|v| v.is_finite())) {
            return Vector3::zeros();
        }
        let comp = Vector3::from_fn(|i, _| self.weights[i].dot(&h));
        let u = self.core.command(obs, &mp, &st, &comp);
        if !u.iter().all(|v| v.is_finite()) {
            return Vector3::zeros();
        }
        let sat = self.core.advance(&st, &u);
        let g = &self.rbf;
        for (i, w) in self.weights.iter_mut().enumerate() {
            let s = st.s[i];
            let learn = if sat[i] && comp[i] * s > 0.0 { 0.0 } else { s };
            let rate = g.gamma_w[i];
            // Ŵ̇ = Γ (h s − σ Ŵ), semi-implicit in the leakage (stable for any Γ σ Δt):
            // Ŵ ← (Ŵ + Δt Γ h s) / (1 + Δt Γ σ)
            let shrink = 1.0 / (1.0 + DT_S * rate * g.sigma);
            w.zip_apply(&h, |wj, hj| *wj = (*wj + DT_S * rate * hj * learn) * shrink);
            let n = w.norm();
            if n > g.w_max {
                *w *= g.w_max / n;
            }
        }
        self.last_comp = comp;
        normalise_action(&u)
    }

    fn set_gain(&mut self, key: &str, value: f64) -> Result<(), SimError> {
        if self.core.gains.set(key, value)? {
            return Ok(());
        }
        let axis = axis_key(key, "gamma_w_", RATE_AXES);
        if let Some(i) = axis {
            check_range(key, value, 0.0, 1000.0, false, false)?;
            self.rbf.gamma_w[i] = value;
        } else if key == "sigma" {
            check_range(key, value, 0.0, 100.0, false, false)?;
            self.rbf.sigma = value;
        } else if key == "w_max" {
            check_range(key, value, 0.0, 100.0, true, false)?;
            self.rbf.w_max = value;
            for w in &mut self.weights {
                let n = w.norm();
                if n > value {
                    *w *= value / n;
                }
            }
        } else {
            return Err(unknown_gain("tsmc_rbf_fixed", key, &self.gains()));
        }
        Ok(())
    }

    fn gains(&self) -> Vec<(&'static str, f64)> {
        let mut v = self.core.gains.list();
        v.extend([
            ("gamma_w_p", self.rbf.gamma_w[0]),
            ("gamma_w_q", self.rbf.gamma_w[1]),
            ("gamma_w_r", self.rbf.gamma_w[2]),
            ("sigma", self.rbf.sigma),
            ("w_max", self.rbf.w_max),
        ]);
        v
    }

    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        let mut v = self.core.diagnostics();
        v.extend([
            ("w_norm_p", self.weights[0].norm()),
            ("w_norm_q", self.weights[1].norm()),
            ("w_norm_r", self.weights[2].norm()),
            ("rbf_comp_p", self.last_comp.x),
            ("rbf_comp_q", self.last_comp.y),
            ("rbf_comp_r", self.last_comp.z),
        ]);
        v
    }
}
