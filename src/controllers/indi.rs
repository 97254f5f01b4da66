//! Incremental nonlinear dynamic inversion (INDI) of the body rates (`"indi"`), the flight-control
//! community's model-light baseline (Sieberling, Chu & Mulder, JGCD 2010; Smeur, Chu & de Croon,
//! JGCD 2016). With the affine rate model of docs/model.md §6.4, ω̇ = f + G u + d, the law
//! inverts only the control effectiveness G and measures everything else through ω̇:
//!
//! ```text
//! u_k = u_f + G⁺(x) (ω̇_ref − ω̇_f) + c,   c = clamp(G⁺(x)(−K e), ±Δu_max),   e = ω_m − ω_ref
//! (rad: virtual δa, δe, δr; the commanded acceleration is ν = ω̇_ref + G c)
//! ω̇_f = H_d(z) ω_m,   u_f = H(z) u_m,   H(s) = ω_n²/(s² + 2ζ ω_n s + ω_n²),   H_d(s) = s H(s)
//! ```
//! ω_m the measured rates, u_m the measured surfaces mapped to [δa, δe, δr] by the inverse of the
//! mixing of docs/model.md §2 (`actuator::virtual_from_surfaces`), G the nominal effectiveness
//! (`dynamics::nominal_rate_model`, the model every controller here reads), a = clip(u/20°, ±1).
//! Both filters share H, so u_f and ω̇_f are equally delayed (Smeur et al.): with the actuator
//! A(s) the loop gives ω̇ = A ν + (1 − A H) d, the tracking ė = −K e behind the actuator, and a
//! disturbance d rejected by 1 − A H (zero at DC, no integral needed); the shift, the inertia
//! change and every model error enter d and are never modelled. H and H_d are discretised by
//! Tustin at Δt = 0.01 s ([`SecondOrderFilter`]: DC gain 1, a ramp's slope exactly after the
//! transient), started at rest at the first input after a reset. G⁺ is the inverse with its
//! singular values floored at 10⁻³ σ_max ([`regularised_inverse`]): exact when G is well
//! conditioned, bounded and finite when it is not.
//!
//! **Gains.** The error correction is bounded in surface units (Δu_max = [0.044, 0.075, 0.068] rad);
//! `ideal`: K = [120, 60, 50] 1/s, ω_n = 150 rad/s, ζ = 0.7; `realistic`: K = [70, 30, 25] 1/s,
//! ω_n = 40 rad/s, ζ = 0.7, the same Δu_max. Their derivation from the actuator and the gyro noise,
//! and the tuning run, are in docs/controllers.md, section "INDI".
//!
//! Robustness as in `mod.rs`: the flight condition is clamped before G is evaluated; if G or the
//! command is not finite the action is zero and the filter states are left unchanged.

use nalgebra::{Matrix3, Vector3};

use super::{
    axis_key, check_range, normalise_action, unknown_gain, NominalModel, RateController, DT_S,
    RATE_AXES,
};
use crate::error::SimError;
use crate::observation::Observation;
use crate::physics::actuator;

/// Floor of the singular values of G in [`regularised_inverse`], relative to the largest.
pub const INDI_RCOND: f64 = 1e-3;

/// H(s) = ω_n²/(s² + 2ζω_n s + ω_n²) and H_d(s) = s H(s), discretised by Tustin
/// (s = (2/Δt)(z − 1)/(z + 1)) as biquads with one denominator 1 + a1 z⁻¹ + a2 z⁻².
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SecondOrderFilter {
    /// Numerator of the low-pass H(z): ω_n² [1, 2, 1]/a0.
    pub b_low_pass: [f64; 3],
    /// Numerator of the differentiator H_d(z): ω_n² c [1, 0, −1]/a0, c = 2/Δt (1/s).
    pub b_derivative: [f64; 3],
    /// [a1, a2] of the shared denominator: (2ω_n² − 2c², c² − 2ζω_n c + ω_n²)/a0, with
    /// a0 = c² + 2ζω_n c + ω_n².
    pub a: [f64; 2],
}

/// The state of one biquad on three channels (transposed direct form II).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BiquadState {
    s1: Vector3<f64>,
    s2: Vector3<f64>,
}

impl SecondOrderFilter {
    /// The Tustin discretisation at period `dt_s` (s) of natural frequency `omega_n` (rad/s) and
    /// damping `zeta`.
    pub fn tustin(omega_n: f64, zeta: f64, dt_s: f64) -> Self {
        let c = 2.0 / dt_s;
        let w2 = omega_n * omega_n;
        let a0 = c * c + 2.0 * zeta * omega_n * c + w2;
        Self {
            b_low_pass: [w2 / a0, 2.0 * w2 / a0, w2 / a0],
            b_derivative: [w2 * c / a0, 0.0, -w2 * c / a0],
            a: [
                (2.0 * w2 - 2.0 * c * c) / a0,
                (c * c - 2.0 * zeta * omega_n * c + w2) / a0,
            ],
        }
    }

    /// The state in which a constant input `x` has been applied forever, for numerator `b`:
    /// output y = x Σb/(1 + a1 + a2) (x for the low-pass, 0 for the differentiator).
    fn rest(&self, b: &[f64; 3], x: &Vector3<f64>) -> BiquadState {
        let gain = (b[0] + b[1] + b[2]) / (1.0 + self.a[0] + self.a[1]);
        let y = x * gain;
        BiquadState {
            s1: y - x * b[0],
            s2: x * b[2] - y * self.a[1],
        }
    }

    #[inline]
    fn step(&self, b: &[f64; 3], st: &mut BiquadState, x: &Vector3<f64>) -> Vector3<f64> {
        let y = x * b[0] + st.s1;
        st.s1 = x * b[1] - y * self.a[0] + st.s2;
        st.s2 = x * b[2] - y * self.a[1];
        y
    }

    /// The low-pass H started at rest at input `x`.
    pub fn low_pass_at_rest(&self, x: &Vector3<f64>) -> BiquadState {
        self.rest(&self.b_low_pass, x)
    }

    /// The differentiator H_d started at rest at input `x` (output 0).
    pub fn derivative_at_rest(&self, x: &Vector3<f64>) -> BiquadState {
        self.rest(&self.b_derivative, x)
    }

    /// One step of the low-pass: y_k = H(z) x_k.
    #[inline]
    pub fn low_pass(&self, st: &mut BiquadState, x: &Vector3<f64>) -> Vector3<f64> {
        self.step(&self.b_low_pass, st, x)
    }

    /// One step of the differentiator: y_k = H_d(z) x_k (units of x per second).
    #[inline]
    pub fn derivative(&self, st: &mut BiquadState, x: &Vector3<f64>) -> Vector3<f64> {
        self.step(&self.b_derivative, st, x)
    }
}

/// G⁺ = V diag(1/max(σ_i, [`INDI_RCOND`] σ_max)) Uᵀ: the inverse of G when its condition number
/// is below 1/[`INDI_RCOND`], a bounded regularised inverse otherwise; zero when G is zero or not
/// finite (never NaN).
pub fn regularised_inverse(g: &Matrix3<f64>) -> Matrix3<f64> {
    if !g.iter().all(|v| v.is_finite()) {
        return Matrix3::zeros();
    }
    let Some(svd) = g.try_svd(true, true, f64::EPSILON, 200) else {
        return Matrix3::zeros();
    };
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Matrix3::zeros();
    };
    let s_max = svd.singular_values.max();
    if !(s_max.is_finite() && s_max > 0.0) {
        return Matrix3::zeros();
    }
    let floor = INDI_RCOND * s_max;
    let s_inv = Matrix3::from_diagonal(&svd.singular_values.map(|s| 1.0 / s.max(floor)));
    let out = v_t.transpose() * s_inv * u.transpose();
    if out.iter().all(|v| v.is_finite()) {
        out
    } else {
        Matrix3::zeros()
    }
}

/// Gains of INDI.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IndiGains {
    /// Rate-error gain K per channel [p, q, r] (1/s).
    pub k: [f64; 3],
    /// Natural frequency ω_n of the shared filter (rad/s).
    pub omega_n: f64,
    /// Damping ζ of the shared filter.
    pub zeta: f64,
    /// Bound of the error correction c = G⁺(−K e) per virtual channel [δa, δe, δr] (rad), so that
    /// a large error asks no more deflection than the rate-limited surfaces can take back
    /// (module doc).
    pub du_max: [f64; 3],
}

impl Default for IndiGains {
    /// The `ideal` gains (perfect sensors); see the module doc.
    fn default() -> Self {
        Self {
            k: [120.0, 60.0, 50.0],
            omega_n: 150.0,
            zeta: 0.7,
            du_max: [0.044, 0.075, 0.068],
        }
    }
}

/// Realistic preset of INDI (module doc, docs/controllers.md): a slower filter for the gyro noise.
pub(super) const REALISTIC: &[(&str, f64)] = &[
    ("k_p", 70.0),
    ("k_q", 30.0),
    ("k_r", 25.0),
    ("omega_n", 40.0),
];

/// Incremental nonlinear dynamic inversion on the nominal effectiveness G.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Indi {
    model: NominalModel,
    gains: IndiGains,
    filter: SecondOrderFilter,
    /// State of H_d on the measured rates.
    omega_state: BiquadState,
    /// State of H on the measured virtual deflection.
    u_state: BiquadState,
    started: bool,
    /// Last ω̇_f (rad/s²), u_f (rad), ν (rad/s²) and increment Δu (rad), for diagnostics.
    omega_dot_f: Vector3<f64>,
    u_f: Vector3<f64>,
    nu: Vector3<f64>,
    delta_u: Vector3<f64>,
}

impl Default for Indi {
    fn default() -> Self {
        Self::new()
    }
}

/// One evaluated INDI step (what `act` commits).
#[derive(Clone, Copy, Debug)]
pub struct IndiStep {
    /// Filtered angular acceleration ω̇_f (rad/s²).
    pub omega_dot_f: Vector3<f64>,
    /// Filtered virtual deflection u_f (rad).
    pub u_f: Vector3<f64>,
    /// Commanded acceleration ν = ω̇_ref + G c (rad/s²), c the bounded correction.
    pub nu: Vector3<f64>,
    /// Nominal effectiveness G (rad/s² per rad).
    pub g: Matrix3<f64>,
    /// Increment Δu = G⁺ (ν − ω̇_f) (rad).
    pub delta_u: Vector3<f64>,
    /// Command u = u_f + Δu (rad), before the ±20° clip.
    pub u: Vector3<f64>,
}

impl Indi {
    /// The controller with the `ideal` gains.
    pub fn new() -> Self {
        let gains = IndiGains::default();
        Self {
            model: NominalModel::new(),
            gains,
            filter: SecondOrderFilter::tustin(gains.omega_n, gains.zeta, DT_S),
            omega_state: BiquadState::default(),
            u_state: BiquadState::default(),
            started: false,
            omega_dot_f: Vector3::zeros(),
            u_f: Vector3::zeros(),
            nu: Vector3::zeros(),
            delta_u: Vector3::zeros(),
        }
    }

    /// The gains.
    pub fn indi_gains(&self) -> &IndiGains {
        &self.gains
    }

    /// The filter in use.
    pub fn filter(&self) -> &SecondOrderFilter {
        &self.filter
    }

    /// The step `act` would take at `obs`, without advancing any state (`None`: G or the
    /// command is not finite).
    pub fn evaluate(&self, obs: &Observation) -> Option<IndiStep> {
        self.evaluate_with(obs).map(|(st, _, _)| st)
    }

    fn evaluate_with(&self, obs: &Observation) -> Option<(IndiStep, BiquadState, BiquadState)> {
        let cond = NominalModel::condition(obs);
        let g = self.model.effectiveness(&cond)?;
        let omega = cond.omega_b;
        let u_m = actuator::virtual_from_surfaces(&cond.delta);
        let e = obs.rate_error;
        if !(omega.iter().all(|v| v.is_finite())
            && u_m.iter().all(|v| v.is_finite())
            && e.iter().all(|v| v.is_finite())
            && obs.omega_ref_dot.iter().all(|v| v.is_finite()))
        {
            return None;
        }
        let (mut ws, mut us) = if self.started {
            (self.omega_state, self.u_state)
        } else {
            (
                self.filter.derivative_at_rest(&omega),
                self.filter.low_pass_at_rest(&u_m),
            )
        };
        let omega_dot_f = self.filter.derivative(&mut ws, &omega);
        let u_f = self.filter.low_pass(&mut us, &u_m);
        let k = &self.gains.k;
        let g_inv = regularised_inverse(&g);
        let du_max = &self.gains.du_max;
        let correction = (g_inv * Vector3::from_fn(|i, _| -k[i] * e[i]))
            .zip_map(&Vector3::from(*du_max), |c, m| c.clamp(-m, m));
        let delta_u = g_inv * (obs.omega_ref_dot - omega_dot_f) + correction;
        let nu = obs.omega_ref_dot + g * correction;
        let u = u_f + delta_u;
        if !u.iter().all(|v| v.is_finite()) {
            return None;
        }
        let st = IndiStep {
            omega_dot_f,
            u_f,
            nu,
            g,
            delta_u,
            u,
        };
        Some((st, ws, us))
    }

    fn refilter(&mut self) {
        self.filter = SecondOrderFilter::tustin(self.gains.omega_n, self.gains.zeta, DT_S);
    }
}

impl RateController for Indi {
    super::state_methods!();

    fn name(&self) -> &'static str {
        "indi"
    }

    fn reset(&mut self) {
        self.omega_state = BiquadState::default();
        self.u_state = BiquadState::default();
        self.started = false;
        self.omega_dot_f = Vector3::zeros();
        self.u_f = Vector3::zeros();
        self.nu = Vector3::zeros();
        self.delta_u = Vector3::zeros();
    }

    fn act(&mut self, obs: &Observation) -> Vector3<f64> {
        let Some((st, ws, us)) = self.evaluate_with(obs) else {
            return Vector3::zeros();
        };
        self.omega_state = ws;
        self.u_state = us;
        self.started = true;
        self.omega_dot_f = st.omega_dot_f;
        self.u_f = st.u_f;
        self.nu = st.nu;
        self.delta_u = st.delta_u;
        normalise_action(&st.u)
    }

    fn set_gain(&mut self, key: &str, value: f64) -> Result<(), SimError> {
        let axis = axis_key(key, "k_", RATE_AXES);
        if let Some(i) = axis {
            check_range(key, value, 0.0, 200.0, true, false)?;
            self.gains.k[i] = value;
        } else if key == "omega_n" {
            check_range(key, value, 0.0, 300.0, true, false)?;
            self.gains.omega_n = value;
            self.refilter();
        } else if key == "zeta" {
            check_range(key, value, 0.0, 2.0, true, false)?;
            self.gains.zeta = value;
            self.refilter();
        } else if let Some(i) = axis_key(key, "du_max_", ["a", "e", "r"]) {
            check_range(key, value, 0.0, 0.7, true, false)?;
            self.gains.du_max[i] = value;
        } else {
            return Err(unknown_gain("indi", key, &self.gains()));
        }
        Ok(())
    }

    fn gains(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("k_p", self.gains.k[0]),
            ("k_q", self.gains.k[1]),
            ("k_r", self.gains.k[2]),
            ("omega_n", self.gains.omega_n),
            ("zeta", self.gains.zeta),
            ("du_max_a", self.gains.du_max[0]),
            ("du_max_e", self.gains.du_max[1]),
            ("du_max_r", self.gains.du_max[2]),
        ]
    }

    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("omega_dot_f_p", self.omega_dot_f.x),
            ("omega_dot_f_q", self.omega_dot_f.y),
            ("omega_dot_f_r", self.omega_dot_f.z),
            ("u_f_a", self.u_f.x),
            ("u_f_e", self.u_f.y),
            ("u_f_r", self.u_f.z),
            ("nu_p", self.nu.x),
            ("nu_q", self.nu.y),
            ("nu_r", self.nu.z),
            ("delta_u_a", self.delta_u.x),
            ("delta_u_e", self.delta_u.y),
            ("delta_u_r", self.delta_u.z),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regularised_inverse_is_exact_when_well_conditioned_and_bounded_when_not() {
        let g = Matrix3::new(16.0, 0.3, -1.2, 0.1, 4.0, 0.05, 0.8, 0.02, -1.75);
        let gi = regularised_inverse(&g);
        assert!((g * gi - Matrix3::identity()).norm() < 1e-13);
        let singular = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1.0);
        let si = regularised_inverse(&singular);
        assert!(si.iter().all(|v| v.is_finite()));
        let s_max = singular.singular_values().max();
        assert!(si.norm() <= 3.0_f64.sqrt() / (INDI_RCOND * s_max) * (1.0 + 1e-12));
        assert_eq!(regularised_inverse(&Matrix3::zeros()), Matrix3::zeros());
        let mut nan = g;
        nan[(1, 1)] = f64::NAN;
        assert_eq!(regularised_inverse(&nan), Matrix3::zeros());
    }
}
