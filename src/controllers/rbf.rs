//! `tsmc_rbf`: TSMC with an RBF neural-network observer of the lumped disturbance — the paper's
//! structure (adaptive weights, centres and widths, an adaptive robust term for the approximation
//! error, projection of every estimate). Per channel i ∈ {p, q, r}, on the affine rate model of
//! docs/model.md §6.4, ω̇ = f + G u_act + d (d: everything the shift of §5 adds, the inertia change
//! and every other model error; u_act the applied deflection of §7):
//!
//! ```text
//! d̂_i  = Ŵ_iᵀ h(ξ_i; c_i, b_i) + ε̂_i sat(χ_i/φ_ε),       h_j = exp(−‖ξ − c_j‖²/(2 b_j²))
//! χ_i  = s_i + β ζ_i,   ζ = ω − ω̂,   ω̂̇ = f + G u_act + d̂ + κ ζ          (rate observer)
//! Ŵ̇_i  = Γ_w (h χ_i − σ Ŵ_i)                                            (weights)
//! ċ_ij = Γ_c χ_i ŵ_ij h_ij (ξ_i − c_ij)/b_ij² − σ_c (c_ij − c⁰_ij)       (centres)
//! ḃ_ij = Γ_b χ_i ŵ_ij h_ij ‖ξ_i − c_ij‖²/b_ij³ − σ_c (b_ij − 1)          (widths)
//! ε̂̇_i  = η (|χ_i| − φ_ε)                                                (robust bound)
//! u    = G⁻¹ [ω̇_ref − f − λ sig^γ(e) − k1 s − k2 |s|^ρ sat(s/φ) − d̂]     (TSMC of tsmc.rs)
//! ```
//! The centre and width laws are the gradient forms of the adaptive-RBF sliding-mode literature
//! (Liu Jinkun's RBF neural-network control texts): ∂(Ŵᵀh)/∂c_j = ŵ_j h_j (ξ − c_j)/b_j² and
//! ∂(Ŵᵀh)/∂b_j = ŵ_j h_j ‖ξ − c_j‖²/b_j³ for this Gaussian, times the learning signal.
//!
//! The derivation, the tuning and the measured figures behind the gains are in the docs
//! (`docs/controllers.md`, section "TSMC + RBFNN").

use nalgebra::Vector3;

use super::tsmc::{ObserverStep, TsmcCore, TsmcGains};
use super::{
    axis_key, check_range, normalise_action, unknown_gain, NominalModel, RateController, DT_S,
    RATE_AXES,
};
use crate::error::SimError;
use crate::observation::Observation;

/// The `realistic` preset of `tsmc_rbf` (`Preset::gains`, docs/benchmark.md §2): the gain
/// overrides on top of the (ideal) constructor defaults, tuned for the realistic conditions (see
/// the module doc, **Realistic preset**; the TSMC part and η retuned on the `tune` split).
pub const REALISTIC: &[(&str, f64)] = &[
    ("lambda_p", 14.0),
    ("lambda_q", 2.8),
    ("lambda_r", 2.8),
    ("k1_p", 1.4),
    ("beta", 150.0),
    ("kappa_p", 100.0),
    ("kappa_q", 100.0),
    ("kappa_r", 100.0),
    ("eta", 5.6),
    ("tau_air", 0.05),
];

/// Hidden units per channel (a 5 × 3 grid of Gaussians over the two network inputs).
pub const RBF_UNITS: usize = 15;
/// Bound of |d̂| and of the network output per channel (rad/s²) (ten times the largest shift
/// disturbance of the severe severity).
pub const RBF_D_HAT_MAX: f64 = 5.0;
/// Box of the centres in normalised input units: ξ₁ ∈ ±[`CENTRE_BOX`]\[0\], ξ₂ ∈ ±[`CENTRE_BOX`]\[1\].
pub const CENTRE_BOX: [f64; 2] = [4.0, 3.0];
/// Interval of the widths b (normalised input units).
pub const WIDTH_RANGE: [f64; 2] = [0.25, 4.0];

const DEG: f64 = std::f64::consts::PI / 180.0;
const GRID_1: [f64; 5] = [-2.0, -1.0, 0.0, 1.0, 2.0];
const GRID_2: [f64; 3] = [-1.0, 0.0, 1.0];
/// The initial centres: the 5 × 3 grid GRID_1 × GRID_2 (normalised input units).
const GRID: [[f64; 2]; RBF_UNITS] = {
    let mut c = [[0.0; 2]; RBF_UNITS];
    let mut k = 0;
    while k < RBF_UNITS {
        c[k] = [GRID_1[k / 3], GRID_2[k % 3]];
        k += 1;
    }
    c
};
/// (α, β) input: ξ = ((α − 4°)/4°, β/4°), so the ξ₁ grid covers α ∈ [−4°, 12°].
const AB_SCALE_RAD: f64 = 4.0 * DEG;
const AB_OFFSET_RAD: f64 = 4.0 * DEG;

/// What the network sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RbfInput {
    /// ξ = ((α − 4°)/4°, β/4°), shared by the channels (the input of `tsmc_rbf_fixed`).
    AlphaBeta,
    /// ξ_i = (e_i / e_s, ė_i / ė_s) per channel, ė from a filtered difference of e.
    Error,
}

/// Gains of the network, its laws and the observer (per channel [p, q, r] where an array).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RbfNetGains {
    /// Network input.
    pub input: RbfInput,
    /// Weight adaptation rates Γ_w.
    pub gamma_w: [f64; 3],
    /// Centre adaptation rate Γ_c.
    pub gamma_c: f64,
    /// Width adaptation rate Γ_b.
    pub gamma_b: f64,
    /// σ-modification of the weights (1/s).
    pub sigma: f64,
    /// Leakage of the centres and widths towards their initial grid (1/s).
    pub sigma_c: f64,
    /// Projection bound on each ‖Ŵ_i‖ (rad/s²).
    pub w_max: f64,
    /// Weight β of the observer error in the learning signal χ = s + β ζ (0: s alone).
    pub beta: f64,
    /// Observer output-injection gains κ (1/s).
    pub kappa: [f64; 3],
    /// Proportional feed-through k_ζ of the observer error into d̂ (1/s; 0: the paper's d̂).
    pub k_zeta: f64,
    /// Adaptation rate η of the robust bound ε̂ (1/s).
    pub eta: f64,
    /// Upper end ε_max of the interval [0, ε_max] of ε̂ (rad/s²).
    pub eps_max: f64,
    /// Boundary layer φ_ε of the robust term and dead zone of its adaptation (rad/s).
    pub phi_eps: f64,
    /// Error scale e_s of the error input (rad/s).
    pub e_scale: f64,
    /// Error-rate scale ė_s of the error input (rad/s²).
    pub edot_scale: f64,
    /// Time constant of the ė filter (s).
    pub tau_f: f64,
}

impl Default for RbfNetGains {
    fn default() -> Self {
        Self {
            input: RbfInput::AlphaBeta,
            gamma_w: [5.0, 5.0, 5.0],
            gamma_c: 100.0,
            gamma_b: 100.0,
            sigma: 0.0,
            sigma_c: 0.2,
            w_max: 5.0,
            beta: 200.0,
            kappa: [80.0, 60.0, 60.0],
            k_zeta: 0.0,
            eta: 2.0,
            eps_max: 0.1,
            phi_eps: 0.1,
            e_scale: 0.5 * DEG,
            edot_scale: 5.0 * DEG,
            tau_f: 0.04,
        }
    }
}

/// One channel's network: weights, centres, widths, robust bound.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Net {
    w: [f64; RBF_UNITS],
    c: [[f64; 2]; RBF_UNITS],
    b: [f64; RBF_UNITS],
    eps_hat: f64,
}

impl Net {
    fn initial() -> Self {
        Self {
            w: [0.0; RBF_UNITS],
            c: GRID,
            b: [1.0; RBF_UNITS],
            eps_hat: 0.0,
        }
    }

    /// h_j(ξ) = exp(−‖ξ − c_j‖² / (2 b_j²)).
    #[inline]
    fn basis(&self, xi: &[f64; 2]) -> [f64; RBF_UNITS] {
        let mut h = [0.0; RBF_UNITS];
        for (j, hj) in h.iter_mut().enumerate() {
            let d0 = xi[0] - self.c[j][0];
            let d1 = xi[1] - self.c[j][1];
            *hj = (-(d0 * d0 + d1 * d1) / (2.0 * self.b[j] * self.b[j])).exp();
        }
        h
    }

    fn w_norm(&self) -> f64 {
        self.w.iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    fn centre_drift(&self) -> f64 {
        self.c
            .iter()
            .zip(GRID.iter())
            .map(|(c, c0)| ((c[0] - c0[0]).powi(2) + (c[1] - c0[1]).powi(2)).sqrt())
            .fold(0.0, f64::max)
    }
}

/// A scalar gain of the network: (key, low, high, low excluded, the field).
type ScalarGain = (
    &'static str,
    f64,
    f64,
    bool,
    fn(&mut RbfNetGains) -> &mut f64,
);

/// The scalar gains of [`RbfNetGains`] with their ranges (`input` and the per-axis gains are
/// read apart).
const SCALAR_GAINS: [ScalarGain; 13] = [
    ("k_zeta", 0.0, 1000.0, false, |g| &mut g.k_zeta),
    ("gamma_c", 0.0, 1e6, false, |g| &mut g.gamma_c),
    ("gamma_b", 0.0, 1e6, false, |g| &mut g.gamma_b),
    ("sigma", 0.0, 100.0, false, |g| &mut g.sigma),
    ("sigma_c", 0.0, 100.0, false, |g| &mut g.sigma_c),
    ("w_max", 0.0, 100.0, true, |g| &mut g.w_max),
    ("beta", 0.0, 1e5, false, |g| &mut g.beta),
    ("eta", 0.0, 1e4, false, |g| &mut g.eta),
    ("eps_max", 0.0, RBF_D_HAT_MAX, false, |g| &mut g.eps_max),
    ("phi_eps", 0.0, 1.0, true, |g| &mut g.phi_eps),
    ("e_scale", 0.0, 1.0, true, |g| &mut g.e_scale),
    ("edot_scale", 0.0, 10.0, true, |g| &mut g.edot_scale),
    ("tau_f", 0.0, 1.0, false, |g| &mut g.tau_f),
];

/// Keeps the networks inside a new bound: ‖Ŵ‖ ≤ `w_max`, ε̂ ≤ `eps_max`.
fn bound_nets(nets: &mut [Net; 3], key: &str, value: f64) {
    match key {
        "w_max" => {
            for net in nets {
                let n = net.w_norm();
                if n > value {
                    net.w.iter_mut().for_each(|w| *w *= value / n);
                }
            }
        }
        "eps_max" => {
            for net in nets {
                net.eps_hat = net.eps_hat.min(value);
            }
        }
        _ => {}
    }
}

/// One adaptation step of a channel's network (the laws of the module doc) with the learning
/// signal `x` and the basis `hi` at the input `xi`: the centres and widths by their gradient
/// forms with leakage towards the grid, Ŵ̇ = Γ_w (h χ − σ Ŵ) with ‖Ŵ‖ ≤ W_max, and
/// ε̂̇ = η (|χ| − φ_ε) with ε̂ ∈ [0, ε_max].
fn adapt(net: &mut Net, g: &RbfNetGains, xi: &[f64; 2], hi: &[f64; RBF_UNITS], x: f64, rate: f64) {
    // Gradient forms (∂(Ŵᵀh)/∂c_j, ∂(Ŵᵀh)/∂b_j) with the weights before the update.
    if g.gamma_c > 0.0 || g.gamma_b > 0.0 {
        let leak = 1.0 / (1.0 + DT_S * g.sigma_c);
        for ((((c, b), w), hj), c0) in net
            .c
            .iter_mut()
            .zip(net.b.iter_mut())
            .zip(net.w.iter())
            .zip(hi.iter())
            .zip(GRID.iter())
        {
            let d0 = xi[0] - c[0];
            let d1 = xi[1] - c[1];
            let common = x * w * hj;
            let dc = DT_S * g.gamma_c * common / (*b * *b);
            let db = DT_S * g.gamma_b * common * (d0 * d0 + d1 * d1) / (*b * *b * *b);
            // explicit gradient step, implicit leakage towards the grid (c0, b0 = 1)
            let c_new = [
                c0[0] + (c[0] + dc * d0 - c0[0]) * leak,
                c0[1] + (c[1] + dc * d1 - c0[1]) * leak,
            ];
            c[0] = c_new[0].clamp(-CENTRE_BOX[0], CENTRE_BOX[0]);
            c[1] = c_new[1].clamp(-CENTRE_BOX[1], CENTRE_BOX[1]);
            *b = (1.0 + (*b + db - 1.0) * leak).clamp(WIDTH_RANGE[0], WIDTH_RANGE[1]);
        }
    }
    // Ŵ̇ = Γ_w (h χ − σ Ŵ), implicit in the leakage; then ‖Ŵ‖ ≤ W_max.
    let shrink = 1.0 / (1.0 + DT_S * rate * g.sigma);
    for (w, hj) in net.w.iter_mut().zip(hi.iter()) {
        *w = (*w + DT_S * rate * hj * x) * shrink;
    }
    let n = net.w_norm();
    if n > g.w_max {
        let k = g.w_max / n;
        net.w.iter_mut().for_each(|w| *w *= k);
    }
    // ε̂̇ = η (|χ| − φ_ε): grows outside the layer, decays inside; ε̂ ∈ [0, ε_max].
    net.eps_hat = (net.eps_hat + DT_S * g.eta * (x.abs() - g.phi_eps)).clamp(0.0, g.eps_max);
}

/// TSMC + RBF neural-network disturbance observer (`tsmc_rbf`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TsmcRbf {
    model: NominalModel,
    core: TsmcCore,
    g: RbfNetGains,
    nets: [Net; 3],
    /// Observer state ω̂ (rad/s).
    omega_hat: Vector3<f64>,
    /// Observer error ζ = ω − ω̂ of the last step (rad/s).
    zeta: Vector3<f64>,
    /// Last total estimate d̂ (rad/s²).
    d_hat: Vector3<f64>,
    /// Last network output Ŵᵀh (rad/s²).
    nn_out: Vector3<f64>,
    /// Nominal acceleration at the previous observation (rad/s²).
    a_prev: Vector3<f64>,
    /// Previous rate error (rad/s) and filtered error rate (rad/s²).
    e_prev: Vector3<f64>,
    edot_f: Vector3<f64>,
    initialised: bool,
}

impl Default for TsmcRbf {
    fn default() -> Self {
        Self::new()
    }
}

impl TsmcRbf {
    /// The controller with its tuned default gains.
    pub fn new() -> Self {
        Self {
            model: NominalModel::new(),
            core: TsmcCore::new(TsmcGains::smdo()),
            g: RbfNetGains::default(),
            nets: [Net::initial(); 3],
            omega_hat: Vector3::zeros(),
            zeta: Vector3::zeros(),
            d_hat: Vector3::zeros(),
            nn_out: Vector3::zeros(),
            a_prev: Vector3::zeros(),
            e_prev: Vector3::zeros(),
            edot_f: Vector3::zeros(),
            initialised: false,
        }
    }

    /// The current disturbance estimate d̂ (rad/s²).
    pub fn disturbance_estimate(&self) -> Vector3<f64> {
        self.d_hat
    }

    /// The network input of channel i.
    #[inline]
    fn input(&self, i: usize, obs: &Observation, e: f64, edot: f64) -> [f64; 2] {
        let g = &self.g;
        let xi = match g.input {
            RbfInput::AlphaBeta => {
                let c = NominalModel::condition(obs);
                [
                    (c.alpha_rad - AB_OFFSET_RAD) / AB_SCALE_RAD,
                    c.beta_rad / AB_SCALE_RAD,
                ]
            }
            RbfInput::Error => {
                let _ = i;
                [e / g.e_scale, edot / g.edot_scale]
            }
        };
        // The network is only trusted on the compact set its centres can reach.
        [
            xi[0].clamp(-CENTRE_BOX[0] - 2.0, CENTRE_BOX[0] + 2.0),
            xi[1].clamp(-CENTRE_BOX[1] - 2.0, CENTRE_BOX[1] + 2.0),
        ]
    }
}

impl RateController for TsmcRbf {
    super::state_methods!();

    fn name(&self) -> &'static str {
        "tsmc_rbf"
    }

    fn reset(&mut self) {
        self.core.reset();
        self.nets = [Net::initial(); 3];
        self.omega_hat = Vector3::zeros();
        self.zeta = Vector3::zeros();
        self.d_hat = Vector3::zeros();
        self.nn_out = Vector3::zeros();
        self.a_prev = Vector3::zeros();
        self.e_prev = Vector3::zeros();
        self.edot_f = Vector3::zeros();
        self.initialised = false;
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
        let g = self.g;
        // Observer over the interval that just ended: ω̂̇ = a_nom + d̂ + κ ζ (trapezoidal a_nom).
        let (omega_hat, zeta, edot_f) = if self.initialised {
            let kz = Vector3::from_fn(|i, _| g.kappa[i] * self.zeta[i]);
            let oh = self.omega_hat + DT_S * (0.5 * (self.a_prev + a_now) + self.d_hat + kz);
            let raw = (st.e - self.e_prev) / DT_S;
            let a = DT_S / (g.tau_f + DT_S);
            (oh, omega - oh, self.edot_f + a * (raw - self.edot_f))
        } else {
            (omega, Vector3::zeros(), Vector3::zeros())
        };
        let mut h = [[0.0; RBF_UNITS]; 3];
        let mut xi = [[0.0; 2]; 3];
        let mut chi = Vector3::zeros();
        let mut nn = Vector3::zeros();
        let mut d_hat = Vector3::zeros();
        for i in 0..3 {
            xi[i] = self.input(i, obs, st.e[i], edot_f[i]);
            h[i] = self.nets[i].basis(&xi[i]);
            nn[i] = self.nets[i]
                .w
                .iter()
                .zip(h[i].iter())
                .map(|(w, h)| w * h)
                .sum::<f64>()
                .clamp(-RBF_D_HAT_MAX, RBF_D_HAT_MAX);
            chi[i] = st.s[i] + g.beta * zeta[i];
            let robust = self.nets[i].eps_hat * (chi[i] / g.phi_eps).clamp(-1.0, 1.0);
            d_hat[i] = (nn[i] + robust + g.k_zeta * zeta[i]).clamp(-RBF_D_HAT_MAX, RBF_D_HAT_MAX);
        }
        if !(d_hat.iter().all(|v| v.is_finite()) && zeta.iter().all(|v| v.is_finite())) {
            return Vector3::zeros();
        }
        let u = self.core.command(obs, &mp, &st, &d_hat);
        if !u.iter().all(|v| v.is_finite()) {
            return Vector3::zeros();
        }
        let sat = self.core.advance(&st, &u);
        for i in 0..3 {
            // Anti-windup: the s part of the learning signal is dropped while channel i saturates
            // in the direction the estimate pushes; the observer part sees what acted and stays.
            let s_part = if sat[i] && d_hat[i] * st.s[i] > 0.0 {
                0.0
            } else {
                st.s[i]
            };
            let x = s_part + g.beta * zeta[i];
            adapt(&mut self.nets[i], &g, &xi[i], &h[i], x, g.gamma_w[i]);
        }
        self.omega_hat = omega_hat;
        self.zeta = zeta;
        self.d_hat = d_hat;
        self.nn_out = nn;
        self.a_prev = a_now;
        self.e_prev = st.e;
        self.edot_f = edot_f;
        self.initialised = true;
        normalise_action(&u)
    }

    fn set_gain(&mut self, key: &str, value: f64) -> Result<(), SimError> {
        if self.core.gains.set(key, value)? {
            return Ok(());
        }
        let axis = |prefix: &str| axis_key(key, prefix, RATE_AXES);
        let g = &mut self.g;
        if let Some(i) = axis("gamma_w_") {
            check_range(key, value, 0.0, 1e6, false, false)?;
            g.gamma_w[i] = value;
        } else if let Some(i) = axis("kappa_") {
            check_range(key, value, 0.0, 1000.0, false, false)?;
            g.kappa[i] = value;
        } else {
            match key {
                "input" => {
                    if value == 0.0 {
                        g.input = RbfInput::AlphaBeta;
                    } else if value == 1.0 {
                        g.input = RbfInput::Error;
                    } else {
                        return Err(SimError::invalid(
                            "gain.input",
                            format!("must be 0 (alpha, beta) or 1 (error), got {value}"),
                        ));
                    }
                }
                _ => {
                    let Some((_, lo, hi, open, field)) =
                        SCALAR_GAINS.iter().find(|(name, ..)| *name == key)
                    else {
                        return Err(unknown_gain("tsmc_rbf", key, &self.gains()));
                    };
                    check_range(key, value, *lo, *hi, *open, false)?;
                    *field(g) = value;
                    bound_nets(&mut self.nets, key, value);
                }
            }
        }
        Ok(())
    }

    fn gains(&self) -> Vec<(&'static str, f64)> {
        let g = &self.g;
        let mut v = self.core.gains.list();
        v.extend([
            (
                "input",
                match g.input {
                    RbfInput::AlphaBeta => 0.0,
                    RbfInput::Error => 1.0,
                },
            ),
            ("gamma_w_p", g.gamma_w[0]),
            ("gamma_w_q", g.gamma_w[1]),
            ("gamma_w_r", g.gamma_w[2]),
            ("gamma_c", g.gamma_c),
            ("gamma_b", g.gamma_b),
            ("sigma", g.sigma),
            ("sigma_c", g.sigma_c),
            ("w_max", g.w_max),
            ("beta", g.beta),
            ("kappa_p", g.kappa[0]),
            ("kappa_q", g.kappa[1]),
            ("kappa_r", g.kappa[2]),
            ("k_zeta", g.k_zeta),
            ("eta", g.eta),
            ("eps_max", g.eps_max),
            ("phi_eps", g.phi_eps),
            ("e_scale", g.e_scale),
            ("edot_scale", g.edot_scale),
            ("tau_f", g.tau_f),
        ]);
        v
    }

    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        let mut v = self.core.diagnostics();
        let n = &self.nets;
        let wmin = |k: usize| n[k].b.iter().cloned().fold(f64::INFINITY, f64::min);
        let wmax = |k: usize| n[k].b.iter().cloned().fold(0.0, f64::max);
        v.extend([
            ("w_norm_p", n[0].w_norm()),
            ("w_norm_q", n[1].w_norm()),
            ("w_norm_r", n[2].w_norm()),
            ("centre_drift_p", n[0].centre_drift()),
            ("centre_drift_q", n[1].centre_drift()),
            ("centre_drift_r", n[2].centre_drift()),
            ("width_min_p", wmin(0)),
            ("width_min_q", wmin(1)),
            ("width_min_r", wmin(2)),
            ("width_max_p", wmax(0)),
            ("width_max_q", wmax(1)),
            ("width_max_r", wmax(2)),
            ("eps_hat_p", n[0].eps_hat),
            ("eps_hat_q", n[1].eps_hat),
            ("eps_hat_r", n[2].eps_hat),
            ("d_hat_p", self.d_hat.x),
            ("d_hat_q", self.d_hat.y),
            ("d_hat_r", self.d_hat.z),
            ("rbf_out_p", self.nn_out.x),
            ("rbf_out_q", self.nn_out.y),
            ("rbf_out_r", self.nn_out.z),
            ("observer_error_p", self.zeta.x),
            ("observer_error_q", self.zeta.y),
            ("observer_error_r", self.zeta.z),
        ]);
        v
    }
}
