//! Sliding-mode and INDI body-rate controllers, the baselines of HSVCentroid-v0
//! (docs/benchmark.md §1).
//!
//! Every controller sees only an [`Observation`] (physical units, decoded from the float32
//! observation) and the **nominal** affine rate model of docs/model.md §6.4,
//! ω̇ = f(x) + G(x) u + d, u = [δa, δe, δr] (rad), (f, G) = `dynamics::nominal_rate_model` of the
//! default vehicle (r = 0, I = J0). It never reads the true shift (`obs.shift_b` is ignored) nor the
//! true inertia; d lumps everything the shift adds. The control period is
//! `simulator::CONTROL_PERIOD_S` = 0.01 s. Each law returns the normalised virtual deflection
//! a = clip(u / 20°, −1, 1).
//!
//! - [`Tsmc`] (`"tsmc"`): integral terminal sliding mode, s = e + λ ∫ sig^γ(e) dt,
//!   u = G⁻¹ [ω̇_ref − f − λ sig^γ(e) − k1 s − k2 |s|^ρ sat(s/φ)] (see `tsmc.rs`);
//! - [`TsmcRbf`] (`"tsmc_rbf"`): the same law minus the estimate d̂ = Ŵᵀh(ξ) + ε̂ sat(χ/φ_ε) of
//!   an RBF neural-network observer (online weights, centres and widths, adaptive robust term,
//!   projection of every estimate; the paper's structure, see `rbf.rs`);
//! - [`TsmcRbfFixed`] (`"tsmc_rbf_fixed"`): the same law minus a fixed-centre Gaussian-RBF
//!   estimate Ŵᵀh(α, β) driven by s alone (σ-modification and norm projection, see `rbf_fixed.rs`);
//! - [`TsmcSmdo`] (`"tsmc_smdo"`): the same law minus the estimate d̂ of a super-twisting
//!   sliding-mode disturbance observer per channel (see `smdo.rs`);
//! - [`Mpc`] (`"mpc"`): the receding-horizon planner of [`crate::planner`] on the nominal plant
//!   in the measured state (see `mpc.rs`);
//! - [`Indi`] (`"indi"`): incremental nonlinear dynamic inversion,
//!   u = u_f + G⁻¹ (ω̇_ref − ω̇_f) + clamp(−G⁻¹ K e, ±Δu_max), with ω̇_f and u_f the measured
//!   rates and surfaces through one second-order filter (see `indi.rs`; it reads G only, never f).
//!
//! Shared here: the [`RateController`] trait, [`make`], [`act_batch`], sig/sat helpers and the
//! nominal-model evaluation ([`NominalModel`]). Hot path: `act` allocates nothing.
//!
//! Every `act` clamps the flight condition to a physical box before the model is evaluated and
//! returns a zero action, its state unchanged, when the model or the command is not finite. The
//! robustness box, the gain keys of `set_gain` with their ranges and the [`Preset`]s are listed in
//! docs/controllers.md, section "Conventions shared by every controller".

use nalgebra::{Matrix3, Vector3};

use crate::error::SimError;
use crate::observation::{Observation, OBS_DIM, OBS_DIM_PRIVILEGED};
use crate::physics::actuator;
use crate::physics::dynamics::{self, FlightCondition};
use crate::physics::vehicle::{Vehicle, SURFACE_LIMIT_RAD};

mod attitude;
mod filter;
mod indi;
mod inversion;
mod mpc;
mod oracle;
mod rbf;
mod rbf_fixed;
mod smdo;
mod tsmc;

pub use attitude::{
    invert_kinematics, wind_turn_rates, OuterGains, OuterLaw, TwoLoop, INNER_NAMES,
    PLANNER_TWO_LOOP, P_PREFIX, RATE_LIMIT_DEG_S, TSM_PREFIX, TWO_LOOP_NAMES,
};
pub use filter::{FilterGains, Filtered};
pub use indi::{
    regularised_inverse, BiquadState, Indi, IndiGains, IndiStep, SecondOrderFilter, INDI_RCOND,
};
pub use inversion::{invert_batch, model_batch, NU_MAX_RAD_S2};
pub use mpc::{Mpc, MPC_NAME};
pub use oracle::{
    true_rate_model, PlantTruth, RateModel, TRUTH_DIM, TRUTH_FIELDS, TSMC_ORACLE_NAME,
};
pub use rbf::{RbfInput, RbfNetGains, TsmcRbf, CENTRE_BOX, RBF_D_HAT_MAX, RBF_UNITS, WIDTH_RANGE};
pub use rbf_fixed::{RbfGains, TsmcRbfFixed, RBF_FIXED_SIZE};
pub use smdo::{TsmcSmdo, D_HAT_MAX};
pub use tsmc::{ObserverStep, Tsmc, TsmcCore, TsmcGains, TsmcStep, INTEGRAL_TERM_MAX};

/// Control period Δt (s) the controllers integrate their states with.
pub const DT_S: f64 = crate::simulator::CONTROL_PERIOD_S;

/// Scale of the normalised action: one unit is 20° of virtual deflection (rad).
pub const ACTION_SCALE_RAD: f64 = SURFACE_LIMIT_RAD;

/// Names accepted by [`make`], in a fixed order.
pub const CONTROLLER_NAMES: [&str; 6] = [
    "tsmc",
    "tsmc_rbf",
    "tsmc_rbf_fixed",
    "tsmc_smdo",
    "indi",
    MPC_NAME,
];

/// A body-rate controller: observation in, normalised action out.
pub trait RateController: Send + Sync {
    /// The controller's name (one of [`CONTROLLER_NAMES`]).
    fn name(&self) -> &'static str;
    /// Clears every internal state (integrals, adaptive weights, observer states).
    fn reset(&mut self);
    /// Normalised action [δa, δe, δr]/20° in [-1, 1] for this observation; advances internal state by dt.
    fn act(&mut self, obs: &Observation) -> Vector3<f64>;
    /// The observation of a float32 row in the layout this controller flies: the rate task's
    /// ([`Observation::decode`]) unless it flies another task (the two-loop attitude
    /// controllers of `attitude.rs` read the attitude task's).
    fn decode(&self, o: &[f32]) -> Observation {
        Observation::decode(o)
    }
    /// Set a gain by name (unknown name or out-of-range value → Err(SimError::invalid(...)) and nothing changes).
    fn set_gain(&mut self, key: &str, value: f64) -> Result<(), SimError>;
    /// Every gain, by name, in a fixed order.
    fn gains(&self) -> Vec<(&'static str, f64)>;
    /// Bounded internal states for diagnostics (integrals, RBF weight norm, observer estimates).
    fn diagnostics(&self) -> Vec<(&'static str, f64)>;
    /// Supplies the truth of the plant for the coming step: only the oracle (`oracle.rs`) takes
    /// it; every other controller refuses it.
    fn set_truth(&mut self, _truth: &PlantTruth) -> Result<(), SimError> {
        Err(no_truth(self.name()))
    }
    /// An independent copy (gains and every internal state).
    fn box_clone(&self) -> Box<dyn RateController>;
    /// The whole controller (gains and internal states) as bytes, for pickling.
    fn save(&self) -> Vec<u8>;
    /// Replaces the controller by one written by [`RateController::save`] of the same kind; on
    /// error nothing changes.
    fn load(&mut self, bytes: &[u8]) -> Result<(), SimError>;
}

/// Implements [`RateController::box_clone`], `save` and `load` for a `Clone` + serde type.
macro_rules! state_methods {
    () => {
        fn box_clone(&self) -> Box<dyn $crate::controllers::RateController> {
            Box::new(self.clone())
        }
        fn save(&self) -> Vec<u8> {
            $crate::snapshot::encode(self)
        }
        fn load(&mut self, bytes: &[u8]) -> Result<(), $crate::error::SimError> {
            *self = $crate::snapshot::decode(bytes)?;
            Ok(())
        }
    };
}
pub(crate) use state_methods;

/// `Ok` if a restored controller could have come from [`make`] and [`RateController::act`]: every
/// gain passes [`RateController::set_gain`]'s bounds, setting them again changes nothing (no
/// derived quantity disagrees with the gains), and every internal state is finite.
pub fn check_consistent(c: &dyn RateController) -> Result<(), SimError> {
    let mut probe = c.box_clone();
    for (k, v) in c.gains() {
        probe.set_gain(k, v)?;
    }
    if probe.save() != c.save() {
        return Err(SimError::invalid(
            "gains",
            "the controller's derived quantities disagree with its gains",
        ));
    }
    if !c.diagnostics().iter().all(|(_, v)| v.is_finite()) {
        return Err(SimError::invalid(
            "state",
            "the controller's internal states must be finite",
        ));
    }
    Ok(())
}

/// A set of tuned gains: for the `realistic` conditions (the default) or the `ideal` ones
/// (docs/benchmark.md §2). `ideal` is the version-1 tuning (perfect sensors, the paper's
/// point), with no prefilter; `realistic` adds the measurement prefilter of `filter.rs` and
/// retunes the laws for it (derivations in `tsmc.rs`, `smdo.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Preset {
    /// Tuned for the realistic corridor with model error and real sensors.
    #[default]
    Realistic,
    /// Tuned for perfect sensors at the paper's point.
    Ideal,
}

impl Preset {
    /// Every preset, in a fixed order.
    pub const ALL: [Preset; 2] = [Preset::Realistic, Preset::Ideal];

    /// The name used by `make` and the Python API.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Realistic => "realistic",
            Preset::Ideal => "ideal",
        }
    }

    /// Parses a name.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("preset", "gain preset", name, &Self::ALL, Self::name)
    }

    /// The gains this preset sets on top of the constructors' (ideal) defaults, per controller.
    pub fn gains(self, controller: &str) -> &'static [(&'static str, f64)] {
        match (self, controller) {
            (Preset::Ideal, _) => &[],
            (Preset::Realistic, "tsmc" | TSMC_ORACLE_NAME) => REALISTIC_TSMC,
            (Preset::Realistic, "tsmc_rbf") => rbf::REALISTIC,
            (Preset::Realistic, "tsmc_rbf_fixed") => REALISTIC_TSMC_RBF_FIXED,
            (Preset::Realistic, "tsmc_smdo") => REALISTIC_TSMC_SMDO,
            (Preset::Realistic, "indi") => indi::REALISTIC,
            (Preset::Realistic, MPC_NAME) => REALISTIC_MPC,
            _ => &[],
        }
    }
}

/// Realistic preset of TSMC (see `tsmc.rs`, "Realistic preset"): γ = 0.9, and the gains moved by
/// the coordinate descent on the `tune` split (docs/benchmark.md, "Retuned presets").
const REALISTIC_TSMC: &[(&str, f64)] = &[
    ("gamma", 0.9),
    ("lambda_q", 3.22),
    ("lambda_r", 7.28),
    ("k1_q", 7.84),
    ("k1_r", 1.4),
    ("k2_p", 1.372),
];
/// Realistic preset of the fixed-centre TSMC + RBF: the TSMC change of [`REALISTIC_TSMC`] only,
/// so that the difference between the two stays the compensation alone. (The RBFNN `tsmc_rbf`
/// has its own realistic preset, [`rbf::REALISTIC`], derived in `rbf.rs`.)
const REALISTIC_TSMC_RBF_FIXED: &[(&str, f64)] = REALISTIC_TSMC;
/// Realistic preset of TSMC + SMDO (see `smdo.rs`, "Real sensors"): γ = 0.9, air-data prefilter
/// τ_a = 0.05 s, and the gains moved by the coordinate descent on the `tune` split (observer
/// layer ε0 = 0.0084 rad/s; docs/benchmark.md, "Retuned presets").
const REALISTIC_TSMC_SMDO: &[(&str, f64)] = &[
    ("gamma", 0.9),
    ("lambda_q", 2.0),
    ("k1_p", 0.7),
    ("k1_q", 2.8),
    ("l_p", 25.2),
    ("l_r", 2.1),
    ("eps0", 0.0084),
    ("tau_air", 0.05),
];

/// Realistic preset of the MPC (see `mpc.rs`): the air-data prefilter of TSMC + SMDO
/// (τ_a = 0.05 s) under the noisy air data of docs/benchmark.md §2, and a slower disturbance
/// estimate (β = 0.3 instead of 0.5) under gyro noise; β chosen by hand on severe-shift episodes
/// of the `tune` split, never on a shipped suite.
const REALISTIC_MPC: &[(&str, f64)] = &[("tau_air", 0.05), ("disturbance_gain", 0.3)];

/// A controller by name, with the gains of the default (`realistic`) preset.
pub fn make(name: &str) -> Result<Box<dyn RateController>, SimError> {
    make_preset(name, Preset::default())
}

/// A controller by name with the gains of `preset`. Every controller sits behind the
/// measurement prefilter of `filter.rs` (disabled, τ = 0, in the ideal preset).
pub fn make_preset(name: &str, preset: Preset) -> Result<Box<dyn RateController>, SimError> {
    if name.starts_with(TSM_PREFIX) || name.starts_with(P_PREFIX) {
        return Ok(Box::new(TwoLoop::new(name, preset)?));
    }
    let mut c: Box<dyn RateController> = match name {
        "tsmc" => Box::new(Filtered::new(Tsmc::new(), FilterGains::default())),
        "tsmc_rbf" => Box::new(Filtered::new(TsmcRbf::new(), FilterGains::default())),
        "tsmc_rbf_fixed" => Box::new(Filtered::new(TsmcRbfFixed::new(), FilterGains::default())),
        "tsmc_smdo" => Box::new(Filtered::new(TsmcSmdo::new(), FilterGains::default())),
        "indi" => Box::new(Filtered::new(Indi::new(), FilterGains::default())),
        MPC_NAME => Box::new(Filtered::new(Mpc::new(), FilterGains::default())),
        TSMC_ORACLE_NAME => Box::new(Filtered::new(Tsmc::oracle(), FilterGains::default())),
        _ => {
            return Err(SimError::invalid(
                "controller",
                format!(
                    "unknown controller {name:?}; valid: {}, {TSMC_ORACLE_NAME}",
                    CONTROLLER_NAMES.join(", ")
                ),
            ))
        }
    };
    for (k, v) in preset.gains(name) {
        c.set_gain(k, *v)?;
    }
    Ok(c)
}

/// Batched: obs is n×dim row-major float32 (dim 25 or 28), out is n×3 float64 (the same
/// values the single `act` returns, through [`act_row`]).
///
/// Row i of `obs` is decoded with [`Observation::decode`] and fed to `ctrls[i]`; its action is
/// written to row i of `out`. Sizes are checked before anything runs. Large batches are split
/// across the cores by [`crate::parallel::for_each_chunk2`].
/// `c`'s action at the observation row `o`: a zero action, the controller's state unchanged,
/// when an entry of the row is not finite (the convention of every `act`, enforced here for the
/// whole row before the controller sees it: a controller's filters and observers never take in a
/// NaN).
pub fn act_row(c: &mut dyn RateController, o: &[f32]) -> Vector3<f64> {
    if !o.iter().all(|v| v.is_finite()) {
        return Vector3::zeros();
    }
    c.act(&c.decode(o))
}

pub fn act_batch(
    ctrls: &mut [Box<dyn RateController>],
    obs: &[f32],
    dim: usize,
    out: &mut [f64],
) -> Result<(), SimError> {
    if dim != OBS_DIM && dim != OBS_DIM_PRIVILEGED {
        return Err(SimError::invalid(
            "dim",
            format!("must be {OBS_DIM} or {OBS_DIM_PRIVILEGED}, got {dim}"),
        ));
    }
    let n = ctrls.len();
    if obs.len() != n * dim {
        return Err(SimError::invalid(
            "obs",
            format!("expected {n}×{dim} = {} values, got {}", n * dim, obs.len()),
        ));
    }
    if out.len() != n * 3 {
        return Err(SimError::invalid(
            "out",
            format!("expected {n}×3 = {} values, got {}", n * 3, out.len()),
        ));
    }
    let run = |c: &mut Box<dyn RateController>, o: &[f32], a: &mut [f64]| {
        let u = act_row(&mut **c, o);
        for k in 0..3 {
            a[k] = u[k];
        }
    };
    crate::parallel::for_each_chunk2(ctrls, out, 3, obs, dim, 1, |cs, outs, os| {
        for ((c, o), a) in cs.iter_mut().zip(os.chunks(dim)).zip(outs.chunks_mut(3)) {
            run(c, o, a);
        }
    });
    Ok(())
}

/// sig^γ(x) = |x|^γ sign(x) (0 at x = 0).
#[inline]
pub fn sig(x: f64, gamma: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x.abs().powf(gamma).copysign(x)
    }
}

/// sat(x) = clamp(x, −1, 1), the boundary-layer replacement of sign(x).
#[inline]
pub fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

/// sign(x) with sign(0) = 0.
#[inline]
pub fn sign0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The nominal affine rate model of docs/model.md §6.4 as the controllers evaluate it.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct NominalModel {
    vehicle: Vehicle,
    j0_inv: Matrix3<f64>,
}

impl Default for NominalModel {
    fn default() -> Self {
        Self::new()
    }
}

/// One evaluation of the nominal model at an observation.
#[derive(Clone, Copy, Debug)]
pub struct ModelPoint {
    /// f(x) (rad/s²) (drift about the current deflection, so that f + G u0 = ω̇_nominal).
    pub f: Vector3<f64>,
    /// G(x) (rad/s² per rad of virtual deflection).
    pub g: Matrix3<f64>,
    /// G⁻¹.
    pub g_inv: Matrix3<f64>,
    /// Actual virtual deflection u0 = [δa, δe, δr] (rad) (from the observed surfaces).
    pub u_actual: Vector3<f64>,
}

impl ModelPoint {
    /// Nominal ω̇ at the observed state with the actual deflection: f + G u0.
    #[inline]
    pub fn omega_dot_nominal(&self) -> Vector3<f64> {
        self.f + self.g * self.u_actual
    }
}

impl NominalModel {
    /// The model of the default vehicle (Ixz = 0, no thrust): J0 and its inverse.
    pub fn new() -> Self {
        let vehicle = Vehicle::default();
        let j0_inv = vehicle
            .j0
            .try_inverse()
            .expect("J0 of the default vehicle is diagonal and positive");
        Self { vehicle, j0_inv }
    }

    /// The flight condition of `obs`, clamped to a physically meaningful box (identity inside the
    /// envelope of docs/model.md §8).
    #[inline]
    pub fn condition(obs: &Observation) -> FlightCondition {
        let lim = 60.0_f64.to_radians();
        let c = |x: f64, lo: f64, hi: f64| if x.is_nan() { x } else { x.clamp(lo, hi) };
        FlightCondition {
            altitude_m: c(obs.air.altitude_m, 0.0, 86_000.0),
            airspeed_m_s: c(obs.air.airspeed_m_s, 100.0, 10_000.0),
            alpha_rad: c(obs.air.alpha_rad, -lim, lim),
            beta_rad: c(obs.air.beta_rad, -lim, lim),
            omega_b: obs.omega_b.map(|w| c(w, -10.0, 10.0)),
            delta: obs
                .delta
                .map(|d| c(d, -SURFACE_LIMIT_RAD, SURFACE_LIMIT_RAD)),
        }
    }

    /// G(x) alone (rad/s² per rad of virtual deflection) at a flight condition (clamped by
    /// [`NominalModel::condition`]), or `None` when it is not finite.
    #[inline]
    pub fn effectiveness(&self, cond: &FlightCondition) -> Option<Matrix3<f64>> {
        let (_, g) = dynamics::nominal_rate_model(&self.vehicle, &self.j0_inv, cond);
        g.iter().all(|v| v.is_finite()).then_some(g)
    }

    /// (f, G, G⁻¹, u0) at `obs`, or `None` when anything is not finite or G is singular.
    #[inline]
    pub fn eval(&self, obs: &Observation) -> Option<ModelPoint> {
        let cond = Self::condition(obs);
        let (f, g) = dynamics::nominal_rate_model(&self.vehicle, &self.j0_inv, &cond);
        if !(f.iter().all(|v| v.is_finite()) && g.iter().all(|v| v.is_finite())) {
            return None;
        }
        let g_inv = g.try_inverse()?;
        if !g_inv.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(ModelPoint {
            f,
            g,
            g_inv,
            u_actual: actuator::virtual_from_surfaces(&cond.delta),
        })
    }
}

/// Saturation flags of a virtual command (rad) per channel [δa, δe, δr]: a channel is saturated
/// when its own normalised value leaves [-1, 1] or a surface it drives (elevons for δa and δe,
/// rudder for δr) is commanded beyond ±20°.
#[inline]
pub fn saturation_flags(u_rad: &Vector3<f64>) -> [bool; 3] {
    let lim = SURFACE_LIMIT_RAD;
    let elevon = (u_rad.y + u_rad.x).abs() > lim || (u_rad.y - u_rad.x).abs() > lim;
    [
        u_rad.x.abs() > lim || elevon,
        u_rad.y.abs() > lim || elevon,
        u_rad.z.abs() > lim,
    ]
}

/// Normalised, clipped action from a virtual command (rad); non-finite entries become 0.
#[inline]
pub fn normalise_action(u_rad: &Vector3<f64>) -> Vector3<f64> {
    u_rad.map(|u| {
        let a = u / ACTION_SCALE_RAD;
        if a.is_nan() {
            0.0
        } else {
            a.clamp(-1.0, 1.0)
        }
    })
}

/// Checks that `value` is finite and inside [lo, hi] (strict bounds where `open_lo`/`open_hi`).
pub(crate) fn check_range(
    key: &str,
    value: f64,
    lo: f64,
    hi: f64,
    open_lo: bool,
    open_hi: bool,
) -> Result<(), SimError> {
    let ok = value.is_finite()
        && if open_lo { value > lo } else { value >= lo }
        && if open_hi { value < hi } else { value <= hi };
    if ok {
        Ok(())
    } else {
        let l = if open_lo { "(" } else { "[" };
        let r = if open_hi { ")" } else { "]" };
        Err(SimError::invalid(
            format!("gain.{key}"),
            format!("must be finite and in {l}{lo}, {hi}{r}, got {value}"),
        ))
    }
}

/// The per-axis rate channels p, q, r, as gain keys name them (`lambda_p`, `k1_q`, …).
pub(crate) const RATE_AXES: [&str; 3] = ["p", "q", "r"];

/// The axis index of a per-axis gain key: `axis_key("k1_q", "k1_", RATE_AXES) == Some(1)`;
/// `None` when `key` is not `prefix` followed by one of `axes`.
pub(crate) fn axis_key(key: &str, prefix: &str, axes: [&str; 3]) -> Option<usize> {
    key.strip_prefix(prefix)
        .and_then(|a| axes.iter().position(|x| *x == a))
}

/// The error of a truth given to a controller that flies the nominal model.
pub(crate) fn no_truth(controller: &str) -> SimError {
    SimError::invalid(
        "truth",
        format!(
            "{controller} flies the nominal model and takes no truth (only {TSMC_ORACLE_NAME} does)"
        ),
    )
}

/// The error of an unknown gain key.
pub(crate) fn unknown_gain(controller: &str, key: &str, valid: &[(&'static str, f64)]) -> SimError {
    let names: Vec<&str> = valid.iter().map(|(k, _)| *k).collect();
    SimError::invalid(
        "gain",
        format!(
            "unknown gain {key:?} for {controller}; valid: {}",
            names.join(", ")
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers() {
        assert_eq!(sig(0.0, 0.5), 0.0);
        assert!((sig(-4.0, 0.5) + 2.0).abs() < 1e-15);
        assert_eq!(sat(3.0), 1.0);
        assert_eq!(sat(-0.25), -0.25);
        assert_eq!(sign0(0.0), 0.0);
        let f = saturation_flags(&Vector3::new(0.2, 0.2, 0.0));
        assert_eq!(f, [true, true, false]);
        assert_eq!(axis_key("k1_q", "k1_", RATE_AXES), Some(1));
        assert_eq!(axis_key("k1_x", "k1_", RATE_AXES), None);
        assert_eq!(axis_key("k2_q", "k1_", RATE_AXES), None);
        assert_eq!(axis_key("du_max_r", "du_max_", ["a", "e", "r"]), Some(2));
        let a = normalise_action(&Vector3::new(f64::NAN, 1.0, -0.1));
        assert_eq!(a.x, 0.0);
        assert_eq!(a.y, 1.0);
    }

    #[test]
    fn rbf_basis_norm() {
        // rbf_fixed.rs: ‖h‖² = 4.07 at α = 2°, β = 0 and within [2.6, 4.08] inside the envelope.
        let d = 1f64.to_radians();
        let n2 = |a: f64, b: f64| rbf_fixed::basis(a * d, b * d).norm_squared();
        assert!((n2(2.0, 0.0) - 4.07).abs() < 0.01, "{}", n2(2.0, 0.0));
        for a in [-4.0, 0.0, 2.0, 7.0, 12.0] {
            for b in [-5.0, 0.0, 5.0] {
                assert!((2.6..=4.08).contains(&n2(a, b)), "{a} {b}: {}", n2(a, b));
            }
        }
    }
}
