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
//! **Projection** (each estimate onto a documented bounded set, after every step): ‖Ŵ_i‖ ≤ W_max
//! (`w_max`, 5 rad/s², ten times the largest severe-shift disturbance; radial projection); each
//! centre in the box |ξ₁| ≤ [`CENTRE_BOX`]\[0\], |ξ₂| ≤ [`CENTRE_BOX`]\[1\]; each width in
//! [`WIDTH_RANGE`]; ε̂ ∈ [0, ε_max] (`eps_max`); the network output and d̂ in ±[`RBF_D_HAT_MAX`].
//! The input ξ is clamped to the box grown by 2 (the compact set on which the approximation is
//! claimed).
//!
//! **Lyapunov argument** (continuous time, per channel). Assume that on the compact input set
//! d = W*ᵀh(ξ; c*, b*) + δ with |δ| ≤ δ̄ (universal approximation; the ideal parameters inside
//! the projection sets), and linearise h about (ĉ, b̂): W*ᵀh* − Ŵᵀĥ = W̃ᵀĥ + Ŵᵀ(h_c c̃ + h_b b̃)
//! plus O(‖c̃‖², ‖b̃‖²), the remainder lumped into δ (the Taylor-expansion treatment of adjustable
//! centres and widths). With exact inversion (u_act = u) the surface and the observer error obey
//! ṡ = −k1 s − k2 |s|^ρ sat(s/φ) + (d − d̂) and ζ̇ = (d − d̂) − κ ζ. Take
//!
//! ```text
//! V = ½ s² + ½ β ζ² + ½ W̃ᵀΓ_w⁻¹W̃ + ½ c̃ᵀΓ_c⁻¹c̃ + ½ b̃ᵀΓ_b⁻¹b̃ + ½ η⁻¹ (ε* − ε̂)²,  ε* ≥ δ̄
//! V̇ = −k1 s² − k2 |s|^(1+ρ) − βκ ζ² + χ (d − d̂) − W̃ᵀΓ_w⁻¹Ŵ̇ − … − η⁻¹(ε* − ε̂) ε̂̇
//! ```
//! (outside the layer |s| ≥ φ). Because s and ζ see the same residual d − d̂, their terms combine
//! into χ (d − d̂) with χ = s + β ζ: this is why the learning signal is the composite χ (Slotine
//! and Li's composite adaptation) and not s alone. The weight, centre and width laws cancel
//! χ W̃ᵀĥ, χ Ŵᵀh_c c̃ and χ Ŵᵀh_b b̃; outside the robust layer (|χ| ≥ φ_ε) the robust term leaves
//! χ δ − ε̂ |χ| ≤ |χ| (δ̄ − ε̂), and ε̂̇ = η |χ| turns that into |χ| (δ̄ − ε*) ≤ 0. So
//! V̇ ≤ −k1 s² − k2 |s|^(1+ρ) − βκ ζ² ≤ 0: every estimate stays bounded and s, ζ → 0 (Barbalat)
//! outside the layers. Projection onto convex sets that contain the ideal parameters only adds
//! non-positive terms to V̇; the σ-modification (σ, σ_c) and the dead zone φ_ε of ε̂̇ trade the
//! asymptotic result for uniform ultimate boundedness (a residual set of size ∝ σ‖W*‖², φ_ε)
//! and keep the estimates from drifting on noise without persistent excitation.
//!
//! **What is proved and what is only tuned.** Proved (above): boundedness of s, ζ, Ŵ, ĉ, b̂, ε̂ and
//! convergence to the layers, for the continuous-time loop with exact inversion, a bounded
//! approximation error and inputs in the compact set — and boundedness of every estimate
//! unconditionally, by projection. Not proved, only tuned and measured: the discrete-time loop
//! (Δt = 0.01 s), the actuator lag and rate limit (tsmc.rs), sensor noise (which makes |χ| > 0
//! always, hence the dead zone), the size of the Taylor remainder for moving centres, and every
//! gain value. The observer is explicit Euler with the trapezoidal mean of f + G u_act over the
//! step (as in `smdo.rs`); the weights' leakage is implicit.
//!
//! **Network input ξ.** The shift is a hidden function of time: r(t) enters d through −r × F
//! (α, β, q̄) and the inertia (docs/model.md §5, §6.2), so what (α, β) spans is the slowly varying
//! aerodynamic factor, not r(t). A time-varying moment shows in the rates: in e, ė, ∫e and the
//! measured ω. Two inputs are implemented (`input`): 0 = (α, β), ξ = ((α − 4°)/4°, β/4°), shared by
//! the channels; 1 = error, ξ_i = (e_i/e_s, ė_i/ė_s) with e_s = 0.5 °/s, ė_s = 5 °/s², ė from a
//! first-order filtered difference (τ_f = 0.04 s: a raw difference of the gyro noise would be
//! ≈ 2.8 °/s² RMS, the filter divides it by √(2τ_f/Δt) ≈ 2.8). But the closed loop drives e and
//! ė to zero whatever d is, so neither input is a coordinate in which d is a fixed function:
//! what makes d̂ follow d(t) is the learning signal, not ξ. In the composite law χ = s + βζ the
//! observer error ζ is the direct measurement of d − d̂ (ζ̇ = d − d̂ − κζ), and the weights act as
//! the integral state of a disturbance observer with bandwidth set by Γ_w β ‖h‖² and κ; ξ selects
//! which units carry the estimate. Measured with `make` (realistic preset) on the `public`
//! suite (realistic conditions of docs/benchmark.md §2) and with the ideal preset on the `ideal`
//! suite: 25 episodes per severity, mean `rms_after_onset` (°/s, true rates) with 95 % percentile
//! bootstrap intervals of the mean (scipy.stats.bootstrap), moderate / severe; 100 % success for
//! every row at every severity:
//!
//! | controller | realistic moderate | realistic severe | ideal moderate | ideal severe |
//! |---|---|---|---|---|
//! | tsmc | 0.0896 [0.058, 0.131] | 0.138 [0.087, 0.197] | 0.0357 [0.025, 0.047] | 0.0543 [0.039, 0.071] |
//! | tsmc_rbf_fixed | 0.0880 | 0.132 | 0.0340 | 0.0516 |
//! | **tsmc_rbf**, ξ = (α, β) | 0.0560 [0.042, 0.078] | 0.0909 [0.057, 0.135] | 0.0214 [0.014, 0.030] | 0.0381 [0.026, 0.051] |
//! | tsmc_rbf, ξ = (e, ė) | 0.0614 | 0.0924 | 0.0209 | 0.0364 |
//! | tsmc_rbf, β = 0 (s only) | 0.163 | 0.209 | 0.0946 | 0.125 |
//! | tsmc_rbf, Γ_c = Γ_b = 0 | 0.0561 | 0.0913 | 0.0214 | 0.0381 |
//! | tsmc_smdo | 0.0509 | 0.0854 | 0.0172 | 0.0310 |
//!
//! The error input is 2–4 % better with perfect sensors and 2–10 % worse with real ones (the
//! gyro noise enters h through ξ); (α, β) is the default. The centre and width laws change the
//! figures by less than 0.5 %: with the learning signal doing the tracking there is little
//! structure in ξ left to fit. β = 0, the law driven by s alone, is worse than plain TSMC: it is
//! one more integral of s on top of TSMC's own (the limit that `rbf_fixed.rs` documents).
//!
//! **Gains.** TSMC part: [`TsmcGains::smdo`] (the lumped disturbance is compensated, so the
//! terminal term carries the loop, as for the SMDO). Observer: κ = [80, 60, 60] 1/s and
//! Γ_w β ‖h‖² ≈ 5 · 200 · 3.1 ≈ 3100 1/s² (‖h‖² ≈ 3.1 at α = 2°), i.e. a linearised observer
//! ζ̈ + κ ζ̇ + Γ_w β ‖h‖² ζ = ḋ with ω_o ≈ 56 rad/s, damping 0.55–0.7, just above the actuator
//! bandwidth (50 rad/s). Doubling Γ_w β makes the loop oscillate (ideal moderate 0.73 °/s at
//! Γ_w β = 2000) though the observer alone stays stable: the limit is the coupling through the
//! actuator lag, not the estimator. The pure-s rate Γ_w = 5 is small against the reaching gains.
//! Robust term: η = 2 1/s, ε_max = 0.1 rad/s², φ_ε = 0.1 rad/s (above the noise of χ, which is
//! ≈ β × 3.5e-4 rad/s of gyro noise; a tighter layer or a faster η turn ε̂ sat(χ/φ_ε) into a high
//! proportional gain on ζ and destabilise the loop — ideal moderate 0.17 °/s at η = 100,
//! φ_ε = 0.05). Γ_c = Γ_b = 100, σ_c = 0.2 1/s (memory 5 s: the centres and widths follow the
//! data but return to the grid, so they cannot drift over a long flight); σ = 0. All with the
//! same 1.5 × gain margin test as the other controllers (tests/controllers.rs, `gain_margin_on_worst_case_references`).
//!
//! **Realistic preset** ([`REALISTIC`]): β = 150, κ = 100 1/s on every axis (a little less
//! observer gain on the noisy gyro, a little more output injection), and the air-data prefilter
//! of `filter.rs` at τ_a = 0.05 s as for the SMDO (α, β noise reaches d̂ through f(x)): moderate
//! / severe 0.0587 / 0.0962 without the prefilter, 0.0560 / 0.0909 with it; β = 100 or 200 are
//! within 5 %. Retuned on the `tune` split (400 episodes, seeds ≥ 800 000, never a shipped
//! suite; `train/tune_gains.py`, coordinate descent with the 1.5× gain-margin rule): λ =
//! [14, 2.8, 2.8] (from [20, 4, 4]), k1_p = 1.4 (from 2) and η = 5.6 1/s (from 2), tuning score
//! 0.0565 → 0.0549 °/s (docs/benchmark.md, "Retuned presets"). The figures of the table above
//! are those of the earlier preset on the 25-per-severity suite.
//!
//! **Result and where the limit lies** (the design target: −30 % of TSMC's mean
//! `rms_after_onset` on moderate and severe with separated intervals). The means are cut by
//! 37.5 % and 34.1 %; a paired bootstrap of the cut (same episodes) gives [17 %, 53 %] and
//! [21 %, 46 %]; the unpaired intervals of the means overlap. Separation is out of reach of any
//! compensation on this suite: the same episodes flown *without a shift* give TSMC 0.052 / 0.079
//! and `tsmc_rbf` 0.050 / 0.068, so `tsmc_rbf` is already within 12 % / 35 % of its no-shift floor,
//! while TSMC's interval reaches down to 0.058 / 0.087 — and the interval of that no-shift floor,
//! [0.036, 0.074] / [0.038, 0.110], overlaps it too: a perfect shift compensation would not
//! separate either. What spreads TSMC's interval is a few
//! episodes (step shifts in Δy: a roll-moment jump of ≈ 0.4 rad/s² in one step; fast random
//! shifts), a heavy tail that 25 episodes per severity cannot average away. With perfect sensors
//! (ideal suite) the cut is 40 % / 30 %, also with overlapping intervals. The floor itself (TSMC,
//! emulated-realistic moderate episodes without a shift, during development): 0.015 °/s with
//! perfect sensors at the paper's point, 0.034 with the corridor, the aero/density error and the
//! air-data noise, 0.047 with the gyro white noise, 0.048 with its bias. Within reach of a
//! structure change: the step transients, bounded by the observer bandwidth, itself capped by the
//! actuator lag (above). A proportional feed-through of ζ into d̂ (gain `k_zeta`, 0 by default:
//! not part of the paper's d̂) is the SMDO's finite-time injection in linear form; it helps a
//! little (k_ζ = 20: 0.0546 / 0.0896) and destabilises beyond. A simple rate fusion (surface fed
//! ω̂ + low-passed ζ instead of the gyro) was tried and is worse: ω̂ follows the gyro with the
//! observer's bandwidth and adds its lag. Passing with separated intervals needs a larger suite
//! (the interval shrinks as 1/√n) or a statistic that the tail does not dominate (the IQM), not a
//! better estimate of the shift.
//!
//! **Anti-windup**: while channel i saturates in the direction d̂ pushes, the s part of χ is
//! dropped from the learning signal; the observer part stays (ζ measures what acted).
//!
//! **Gain keys** (besides the TSMC keys of `tsmc.rs`; ranges checked, a rejected value changes
//! nothing): `input` ∈ {0 (α, β), 1 (e, ė)}, `gamma_w_p/q/r` [0, 1e6], `gamma_c`, `gamma_b`
//! [0, 1e6], `sigma`, `sigma_c` [0, 100] 1/s, `w_max` (0, 100] rad/s², `beta` [0, 1e5],
//! `kappa_p/q/r` [0, 1000] 1/s, `k_zeta` [0, 1000] 1/s, `eta` [0, 1e4] 1/s, `eps_max`
//! [0, 5] rad/s², `phi_eps` (0, 1] rad/s, `e_scale` (0, 1] rad/s, `edot_scale` (0, 10] rad/s²,
//! `tau_f` [0, 1] s.

use nalgebra::Vector3;

use super::tsmc::{TsmcCore, TsmcGains};
use super::{check_range, normalise_action, unknown_gain, NominalModel, RateController, DT_S};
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
        let Some(mp) = self.model.eval(obs) else {
            return Vector3::zeros();
        };
        let st = self.core.surface(obs);
        let a_now = mp.omega_dot_nominal();
        let omega = NominalModel::condition(obs).omega_b;
        if !(st.s.iter().all(|v| v.is_finite())
            && a_now.iter().all(|v| v.is_finite())
            && omega.iter().all(|v| v.is_finite()))
        {
            return Vector3::zeros();
        }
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
            let net = &mut self.nets[i];
            let hi = &h[i];
            let rate = g.gamma_w[i];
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
                    let d0 = xi[i][0] - c[0];
                    let d1 = xi[i][1] - c[1];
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
            net.eps_hat =
                (net.eps_hat + DT_S * g.eta * (x.abs() - g.phi_eps)).clamp(0.0, g.eps_max);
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
        let axis = |prefix: &str| {
            key.strip_prefix(prefix)
                .and_then(|a| ["p", "q", "r"].iter().position(|x| *x == a))
        };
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
                "k_zeta" => {
                    check_range(key, value, 0.0, 1000.0, false, false)?;
                    g.k_zeta = value;
                }
                "gamma_c" => {
                    check_range(key, value, 0.0, 1e6, false, false)?;
                    g.gamma_c = value;
                }
                "gamma_b" => {
                    check_range(key, value, 0.0, 1e6, false, false)?;
                    g.gamma_b = value;
                }
                "sigma" => {
                    check_range(key, value, 0.0, 100.0, false, false)?;
                    g.sigma = value;
                }
                "sigma_c" => {
                    check_range(key, value, 0.0, 100.0, false, false)?;
                    g.sigma_c = value;
                }
                "w_max" => {
                    check_range(key, value, 0.0, 100.0, true, false)?;
                    g.w_max = value;
                    for net in &mut self.nets {
                        let n = net.w_norm();
                        if n > value {
                            net.w.iter_mut().for_each(|w| *w *= value / n);
                        }
                    }
                }
                "beta" => {
                    check_range(key, value, 0.0, 1e5, false, false)?;
                    g.beta = value;
                }
                "eta" => {
                    check_range(key, value, 0.0, 1e4, false, false)?;
                    g.eta = value;
                }
                "eps_max" => {
                    check_range(key, value, 0.0, RBF_D_HAT_MAX, false, false)?;
                    g.eps_max = value;
                    for net in &mut self.nets {
                        net.eps_hat = net.eps_hat.min(value);
                    }
                }
                "phi_eps" => {
                    check_range(key, value, 0.0, 1.0, true, false)?;
                    g.phi_eps = value;
                }
                "e_scale" => {
                    check_range(key, value, 0.0, 1.0, true, false)?;
                    g.e_scale = value;
                }
                "edot_scale" => {
                    check_range(key, value, 0.0, 10.0, true, false)?;
                    g.edot_scale = value;
                }
                "tau_f" => {
                    check_range(key, value, 0.0, 1.0, false, false)?;
                    g.tau_f = value;
                }
                _ => return Err(unknown_gain("tsmc_rbf", key, &self.gains())),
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
