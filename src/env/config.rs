//! The configuration of HSVCentroid-v0 (docs/benchmark.md §1): the scenario distribution, κ
//! (docs/model.md §5.2), the RK4 sub-steps (§7), the extra observation noise, the privileged
//! shift, the reward weights and the episode limit, each validated with a one-line error naming
//! its key. The keyword table that exposes them to Python is `contract.rs`.

use super::contract;
use super::scenario::ScenarioDistribution;
use crate::error::SimError;
use crate::observation::{OBS_DIM, OBS_DIM_PRIVILEGED};
use crate::simulator::SimConfig;

/// Default episode length in control steps (10 s).
pub const MAX_EPISODE_STEPS: u32 = 1000;
/// Weights and scales of the reward.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RewardWeights {
    /// w_t
    pub tracking: f64,
    /// w_e
    pub effort: f64,
    /// w_v
    pub variation: f64,
    /// w_x, paid once when the episode leaves the envelope.
    pub termination: f64,
    /// E (deg/s)
    pub error_scale_deg_s: f64,
    /// E_f (deg/s)
    pub fine_error_scale_deg_s: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self {
            tracking: 1.0,
            effort: 0.05,
            variation: 0.2,
            termination: 50.0,
            error_scale_deg_s: 5.0,
            fine_error_scale_deg_s: 0.5,
        }
    }
}

impl RewardWeights {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), SimError> {
        let w = [self.tracking, self.effort, self.variation, self.termination];
        if !w
            .iter()
            .all(|x| x.is_finite() && (0.0..=1000.0).contains(x))
        {
            return Err(SimError::invalid(
                "reward_weights",
                "weights must be in [0, 1000]",
            ));
        }
        let scales = [self.error_scale_deg_s, self.fine_error_scale_deg_s];
        if !scales.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(SimError::invalid(
                "reward_weights",
                "error scales must be finite and > 0",
            ));
        }
        Ok(())
    }
}

/// Configuration of one environment.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvConfig {
    pub distribution: ScenarioDistribution,
    /// κ (docs/model.md §5.2).
    pub kappa: f64,
    /// RK4 sub-steps per control step.
    pub substeps: u32,
    /// Gaussian noise std per observation entry, in scaled observation units (an extra on top
    /// of the sensor model; 0 by default).
    pub obs_noise: [f64; OBS_DIM_PRIVILEGED],
    /// Append the true shift to the observation (privileged).
    pub observe_shift: bool,
    pub reward: RewardWeights,
    /// Truncate after this many steps (`None`: never; the Gymnasium TimeLimit does it instead).
    pub max_episode_steps: Option<u32>,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            distribution: ScenarioDistribution::default(),
            kappa: 0.05,
            substeps: 2,
            obs_noise: [0.0; OBS_DIM_PRIVILEGED],
            observe_shift: false,
            reward: RewardWeights::default(),
            max_episode_steps: None,
        }
    }
}

impl EnvConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SimError> {
        self.distribution.validate()?;
        self.reward.validate()?;
        SimConfig {
            kappa: self.kappa,
            substeps: self.substeps,
            ..SimConfig::default()
        }
        .validate()?;
        if !self
            .obs_noise
            .iter()
            .all(|x| x.is_finite() && (0.0..=10.0).contains(x))
        {
            return Err(SimError::invalid(
                "obs_noise",
                "each std must be in [0, 10] (scaled units)",
            ));
        }
        if let Some(n) = self.max_episode_steps {
            if n == 0 || n as u64 > contract::MAX_EPISODE_STEPS_LIMIT {
                return Err(SimError::invalid(
                    "max_episode_steps",
                    format!(
                        "must be in [1, {}], got {n}",
                        contract::MAX_EPISODE_STEPS_LIMIT
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        if self.observe_shift {
            OBS_DIM_PRIVILEGED
        } else {
            OBS_DIM
        }
    }
}
