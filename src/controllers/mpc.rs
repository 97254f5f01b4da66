//! `mpc`: the receding-horizon planner of [`crate::planner`] without privileges, a modern
//! baseline (docs/benchmark.md §4).
//!
//! At each control step it builds a copy of the **nominal** plant of docs/model.md §6 (no shift,
//! no fault, no model error, no delay: the default vehicle with I = J0) in the state that the
//! observation measures, behind the measurement prefilter of `filter.rs`:
//!
//! ```text
//! x = state(h_m, V_m, α_m, β_m, μ_m, γ = 0, χ = 0) with ω = ω_m and δ = δ_m (§7)
//! ω_ref(t_k + τ) ≈ ω_ref,k + ω̇_ref,k τ          (the observed reference, extrapolated)
//! ```
//!
//! and plans on it with the oracle's planner: Gauss–Newton over move-blocked action corrections
//! for the benchmark's objective, warm-started from its last plan, the first action applied. It
//! knows nothing that the other controllers do not (γ and χ are not measured; they barely move
//! the rate dynamics over a horizon). What the nominal model misses (the shift, the model error)
//! it estimates as an angular acceleration from its own one-step predictions,
//!
//! ```text
//! â_k = (1 − β) â_{k−1} + β (ω_m,k − ω̂_k) / Δt,   ω̂_k: the model's rates predicted at k − 1
//! ```
//!
//! and plans the model's rates onto ω_ref − â τ (offset-free tracking). Gains: the planner's
//! `effort_weight` and `variation_weight`, and β (`disturbance_gain`).

use nalgebra::Vector3;

use super::{check_range, unknown_gain, RateController};
use crate::env::scenario::Scenario;
use crate::env::{EnvConfig, HsvEnv};
use crate::error::SimError;
use crate::observation::Observation;
use crate::planner::{Planner, PlannerConfig, ReferenceSource};
use crate::simulator::{InitialCondition, CONTROL_PERIOD_S};

/// Name of the controller (`make("mpc")`).
pub const MPC_NAME: &str = "mpc";

/// Default gain β of the disturbance estimate (per control step).
pub const DISTURBANCE_GAIN: f64 = 0.5;

/// The planner on the nominal plant, from the observation.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Mpc {
    planner: Planner,
    /// The nominal plant the plans are flown on (its state set from each observation).
    plant: HsvEnv,
    /// β of the disturbance estimate (0: none).
    disturbance_gain: f64,
    /// â (rad/s²): the angular acceleration the nominal model misses, estimated.
    disturbance: Vector3<f64>,
    /// The nominal model's rates (rad/s) at this step, predicted at the last one.
    predicted: Option<Vector3<f64>>,
}

impl Default for Mpc {
    fn default() -> Self {
        Self::new()
    }
}

impl Mpc {
    /// The planner's default settings on the nominal plant.
    pub fn new() -> Self {
        let config = PlannerConfig::default();
        let planner = Planner::new(config).expect("the default planner settings are valid");
        let mut plant =
            HsvEnv::new(EnvConfig::default(), 0).expect("the default env configuration is valid");
        plant
            .start(Scenario::default())
            .expect("the nominal scenario is valid");
        Self {
            planner,
            plant,
            disturbance_gain: DISTURBANCE_GAIN,
            disturbance: Vector3::zeros(),
            predicted: None,
        }
    }

    /// The nominal model's rates after one step of `action` from the current plant.
    fn predict(&self, action: &[f64; 3]) -> Option<Vector3<f64>> {
        let mut next = self.plant.clone();
        next.step(action).ok()?;
        let w = next.rate();
        w.iter().all(|v| v.is_finite()).then_some(w)
    }

    /// The nominal plant in the state the observation measures.
    fn measured_plant(&mut self, obs: &Observation) -> Result<(), SimError> {
        let a = &obs.air;
        let ic = InitialCondition {
            altitude_m: a.altitude_m,
            airspeed_m_s: a.airspeed_m_s,
            alpha_rad: a.alpha_rad,
            beta_rad: a.beta_rad,
            mu_rad: a.mu_rad,
            gamma_rad: 0.0,
            chi_rad: 0.0,
            omega_b: obs.omega_b,
        };
        ic.validate()?;
        if !obs.delta.iter().all(|d| d.is_finite()) {
            return Err(SimError::invalid("obs", "deflections must be finite"));
        }
        self.plant
            .set_plant_state(ic.state(&obs.delta), obs.previous_action)
    }
}

impl RateController for Mpc {
    fn name(&self) -> &'static str {
        MPC_NAME
    }

    fn reset(&mut self) {
        self.planner.reset();
        self.disturbance = Vector3::zeros();
        self.predicted = None;
    }

    fn act(&mut self, obs: &Observation) -> Vector3<f64> {
        let finite = obs
            .omega_ref
            .iter()
            .chain(obs.omega_ref_dot.iter())
            .all(|v| v.is_finite());
        if !finite || self.measured_plant(obs).is_err() {
            return Vector3::zeros();
        }
        if let Some(w) = self.predicted {
            // The innovation of the last prediction: what the nominal model missed, per second.
            let b = self.disturbance_gain;
            let miss = (obs.omega_b - w) / CONTROL_PERIOD_S;
            if miss.iter().all(|v| v.is_finite()) {
                self.disturbance = self.disturbance * (1.0 - b) + miss * b;
            }
        }
        // The model's rates miss â τ over the horizon: it aims at ω_ref − â τ.
        let reference = ReferenceSource::Extrapolated {
            value: obs.omega_ref,
            rate: obs.omega_ref_dot - self.disturbance,
        };
        let a = self.planner.act_with(&self.plant, reference);
        self.predicted = self.predict(&a);
        Vector3::from(a)
    }

    fn set_gain(&mut self, key: &str, value: f64) -> Result<(), SimError> {
        let mut c = self.planner.config().clone();
        match key {
            "effort_weight" => {
                check_range(key, value, 0.0, 1.0e3, false, false)?;
                c.effort_weight = value;
            }
            "variation_weight" => {
                check_range(key, value, 0.0, 1.0e3, false, false)?;
                c.variation_weight = value;
            }
            "disturbance_gain" => {
                check_range(key, value, 0.0, 1.0, false, false)?;
                self.disturbance_gain = value;
                return Ok(());
            }
            _ => return Err(unknown_gain(MPC_NAME, key, &self.gains())),
        }
        self.planner.set_config(c)
    }

    fn gains(&self) -> Vec<(&'static str, f64)> {
        let c = self.planner.config();
        vec![
            ("effort_weight", c.effort_weight),
            ("variation_weight", c.variation_weight),
            ("disturbance_gain", self.disturbance_gain),
        ]
    }

    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        let s = self.planner.stats();
        vec![
            ("steps", s.steps as f64),
            ("rollouts", s.rollouts as f64),
            ("d_hat_p", self.disturbance.x),
            ("d_hat_q", self.disturbance.y),
            ("d_hat_r", self.disturbance.z),
        ]
    }

    super::state_methods!();
}
