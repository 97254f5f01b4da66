//! The oracle floor of docs/benchmark.md §4: TSMC whose rate model is the **true** one of the
//! plant it flies, instead of the nominal model of docs/model.md §6.4.
//!
//! With the true shift r and inertia I_C (docs/model.md §5.2), the true aerodynamic factors
//! k = [k_L, k_D, k_Y, k_l, k_m, k_n] and the true density factor (docs/benchmark.md §2), the
//! body-rate equation of docs/model.md §6.2 at the observed flight condition x is
//!
//! ```text
//! ω̇(x, δ) = I_C⁻¹ (M_O(x, δ) − r × F(x, δ) − ω × (I_C ω))
//! G = ∂ω̇/∂δ · M = I_C⁻¹ (∂M_O/∂δ − r̃ ∂F/∂δ) · M        (M: the mixing matrix, δ = M u)
//! f = ω̇(x, δ0) − G u0                                  (u0: the actual virtual deflection)
//! ```
//!
//! so that f + G u0 is the true ω̇ at the current state (at zero shift rate: the §6.2 form holds
//! r constant over a control step). ω̇ is evaluated by the physics' own functions
//! (`dynamics::loads_at`, `dynamics::rigid_body_cm`), ∂F/∂δ and ∂M_O/∂δ from the analytic control
//! derivatives of `aero.rs` with the true factors.
//!
//! Actuator faults (docs/model.md §7.1) are part of the truth: an `effectiveness` fault scales
//! surface j's increments from their undeflected value, C_j(0) + λ_j (C_j(δ_j) − C_j(0)), which
//! the true ω̇ (and so f) contains through `dynamics::loads_at_with_effectiveness`, and its
//! column of G by λ_j (the derivative of that form in δ_j); a `stuck` surface's column is zero, and the
//! law then allocates by weighted least squares of the moment error, u = (I_C G)⁺ I_C v (why, and
//! why it still cannot fly a stuck elevon: docs/controllers.md, "The oracle's allocation with a
//! stuck surface"). A `rate_limit` fault changes no term of the rate model.
//!
//! The oracle sees the same (measured) observation
//! as every other controller; only its model is true. It learns the truth from the env it flies
//! through one accessor, [`PlantTruth`] (`HsvEnv::truth`), never through the observation.

use nalgebra::{Matrix3, Vector3};

use super::{ModelPoint, NominalModel};
use crate::observation::Observation;
use crate::physics::actuator;
use crate::physics::aero::{self, AREA_M2, CHORD_M, SPAN_M};
use crate::physics::dynamics::{self, idx, StateVector, STATE_DIM};
use crate::physics::vehicle::Vehicle;
pub use crate::truth::{PlantTruth, TRUTH_DIM, TRUTH_FIELDS};

/// Name of TSMC on the true model (`make("tsmc_oracle")`); it is not one of the ranked
/// [`super::CONTROLLER_NAMES`] (the `oracle` floor is the planner of [`crate::planner`]).
pub const TSMC_ORACLE_NAME: &str = "tsmc_oracle";

/// The rate model a TSMC law inverts: the nominal one (every ranked controller) or the truth of
/// the plant (the oracle; `None` until the env has supplied it, and then the law acts with zero).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub enum RateModel {
    /// The nominal model of docs/model.md §6.4 (r = 0, I = J0, no model error).
    Nominal(NominalModel),
    /// The true model of the plant being flown.
    Truth(Option<PlantTruth>),
}

impl Default for RateModel {
    fn default() -> Self {
        Self::Nominal(NominalModel::new())
    }
}

impl RateModel {
    /// (f, G, G⁻¹, u0) at `obs`, or `None` when not finite, G is singular or the truth is missing.
    #[inline]
    pub fn eval(&self, obs: &Observation) -> Option<ModelPoint> {
        match self {
            Self::Nominal(m) => m.eval(obs),
            Self::Truth(Some(t)) => true_model_point(t, obs),
            Self::Truth(None) => None,
        }
    }
}

/// The state vector of an observed flight condition (attitude level: it enters no moment).
fn state_of(
    altitude_m: f64,
    vel_b: &Vector3<f64>,
    omega_b: &Vector3<f64>,
    delta: &Vector3<f64>,
) -> StateVector {
    let mut x = StateVector::zeros();
    x[idx::POS + 2] = -altitude_m;
    x.fixed_rows_mut::<3>(idx::VEL).copy_from(vel_b);
    x[idx::QUAT] = 1.0;
    x.fixed_rows_mut::<3>(idx::OMEGA).copy_from(omega_b);
    x.fixed_rows_mut::<3>(idx::DELTA).copy_from(delta);
    debug_assert_eq!(x.len(), STATE_DIM);
    x
}

/// The true (f, G) at the observed flight condition (see the module doc).
pub fn true_rate_model(
    truth: &PlantTruth,
    obs: &Observation,
) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    let cond = NominalModel::condition(obs);
    let (sa, ca) = cond.alpha_rad.sin_cos();
    let (sb, cb) = cond.beta_rad.sin_cos();
    let v = cond.airspeed_m_s;
    let vel_b = Vector3::new(v * ca * cb, v * sb, v * sa * cb);
    let x = state_of(cond.altitude_m, &vel_b, &cond.omega_b, &cond.delta);
    let vehicle = Vehicle {
        mass_kg: truth.mass_kg,
        thrust_n: truth.thrust_n,
        ..Vehicle::default()
    };
    let unc = &truth.uncertainty;
    let inertia_c_inv = truth.inertia_c.try_inverse()?;
    let (air, ld) = dynamics::loads_at_with_effectiveness(&x, &vehicle, unc, truth.effectiveness);
    let (_, omega_dot) = dynamics::rigid_body_cm(
        1.0 / truth.mass_kg,
        &dynamics::rows(&truth.inertia_c),
        &dynamics::rows(&inertia_c_inv),
        &truth.shift_b.into(),
        &vel_b.into(),
        &cond.omega_b.into(),
        &ld.force_b,
        &ld.moment_o_b,
        &ld.gravity_b,
    );
    let omega_dot = Vector3::from(omega_dot);
    let d = aero::control_derivatives(&dynamics::aero_input(&air, &cond.omega_b, &cond.delta));
    let k = &unc.aero_scale;
    let qs = air.qbar_pa * AREA_M2;
    let c_bw = dynamics::dcm_wb(air.alpha_rad, air.beta_rad).transpose();
    // columns j = δR, δL, δr: ∂M_O/∂δ_j and ∂F/∂δ_j (body axes), times λ_j (docs/model.md
    // §7.1: ∂/∂δ_j of C_j(0) + λ_j (C_j(δ_j) − C_j(0)) is λ_j ∂C_j/∂δ_j); a stuck surface does
    // not answer its command: its column is zero.
    let mut dw_dsurf = Matrix3::zeros();
    for j in 0..3 {
        let lam = if truth.stuck[j] {
            0.0
        } else {
            truth.effectiveness[j]
        };
        let dm = Vector3::new(
            qs * SPAN_M * k[3] * d.c_roll[j],
            qs * CHORD_M * k[4] * d.c_pitch[j],
            qs * SPAN_M * k[5] * d.c_yaw[j],
        ) * lam;
        let df =
            c_bw * Vector3::new(
                -qs * k[1] * d.c_drag[j],
                qs * k[2] * d.c_side[j],
                -qs * k[0] * d.c_lift[j],
            ) * lam;
        dw_dsurf.set_column(j, &(inertia_c_inv * (dm - truth.shift_b.cross(&df))));
    }
    let g = dw_dsurf * actuator::mixing_matrix();
    let u0 = actuator::virtual_from_surfaces(&cond.delta);
    Some((omega_dot - g * u0, g))
}

/// Smallest singular value of I_C G, relative to its largest, that the allocation of a stuck
/// surface keeps (the zero direction of its removed column is dropped).
const ALLOCATION_RCOND: f64 = 1e-9;

fn true_model_point(truth: &PlantTruth, obs: &Observation) -> Option<ModelPoint> {
    let (f, g) = true_rate_model(truth, obs)?;
    if !(f.iter().all(|v| v.is_finite()) && g.iter().all(|v| v.is_finite())) {
        return None;
    }
    // A stuck surface removes its column: the law allocates over the surfaces that still move
    // by weighted least squares in moment space, u = (I_C G)⁺ I_C v (docs/benchmark.md §4);
    // otherwise G⁻¹.
    let g_inv = if truth.stuck.iter().any(|s| *s) {
        let w = truth.inertia_c;
        let svd = (w * g).svd(true, true);
        let tol = ALLOCATION_RCOND * svd.singular_values.max();
        svd.pseudo_inverse(tol).ok()? * w
    } else {
        g.try_inverse()?
    };
    if !g_inv.iter().all(|v| v.is_finite()) {
        return None;
    }
    let cond = NominalModel::condition(obs);
    Some(ModelPoint {
        f,
        g,
        g_inv,
        u_actual: actuator::virtual_from_surfaces(&cond.delta),
    })
}
