//! The reward of HSVCentroid-v0 (docs/benchmark.md §1), a pure function of the step.
//!
//! Reward (bounded in [1 − w_t − w_e − w_v − w_x, 1]) with e_i in °/s and a the applied action:
//! r = 1 − w_t·mean_i[½ min(|e_i|/E, 1) + ½ (1 − exp(−(e_i/E_f)²))] − w_e·mean_i a_i²
//!       − w_v·mean_i |a_i − a_prev,i|/2 − w_x·[left the envelope],
//! with (w_t, w_e, w_v, w_x) = (1, 0.05, 0.2, 50), E = 5 °/s, E_f = 0.5 °/s by default
//! ([`super::RewardWeights`]). A non-finite error (a non-finite state, which terminates) costs
//! the most, so the reward stays within its bounds.

use nalgebra::Vector3;

use super::config::RewardWeights;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Names of the reward terms, in the order of [`RewardTerms::as_array`].
pub const REWARD_TERM_NAMES: [&str; 5] =
    ["alive", "tracking", "effort", "variation", "termination"];

/// The signed contributions to one step's reward; their sum is the reward.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RewardTerms {
    pub alive: f64,
    pub tracking: f64,
    pub effort: f64,
    pub variation: f64,
    pub termination: f64,
}

impl RewardTerms {
    /// The terms in the order of [`REWARD_TERM_NAMES`].
    pub fn as_array(&self) -> [f64; 5] {
        [
            self.alive,
            self.tracking,
            self.effort,
            self.variation,
            self.termination,
        ]
    }
    /// The reward.
    pub fn total(&self) -> f64 {
        self.as_array().iter().sum()
    }
}

/// The reward terms of a step with rate error `rate_error_rad_s` = ω − ω_ref (rad/s), applied
/// action `action` and previous action `prev_action` (normalised), `terminated` if the step left
/// the envelope.
pub fn reward_terms(
    w: &RewardWeights,
    rate_error_rad_s: &Vector3<f64>,
    action: &Vector3<f64>,
    prev_action: &Vector3<f64>,
    terminated: bool,
) -> RewardTerms {
    let e = rate_error_rad_s / DEG;
    let mut track = 0.0;
    for i in 0..3 {
        let (coarse, fine) = if e[i].is_finite() {
            (
                (e[i].abs() / w.error_scale_deg_s).min(1.0),
                1.0 - (-(e[i] / w.fine_error_scale_deg_s).powi(2)).exp(),
            )
        } else {
            (1.0, 1.0)
        };
        track += 0.5 * coarse + 0.5 * fine;
    }
    let effort = action.norm_squared() / 3.0;
    let variation = (action - prev_action).abs().sum() / 6.0;
    RewardTerms {
        alive: 1.0,
        tracking: -w.tracking * track / 3.0,
        effort: -w.effort * effort,
        variation: -w.variation * variation,
        termination: if terminated { -w.termination } else { 0.0 },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The formula of the module doc, written out per term for one step.
    #[test]
    fn reward_is_its_formula() {
        let w = RewardWeights::default();
        let e_deg = [2.0, -0.3, 7.5];
        let e = Vector3::from(e_deg) * DEG;
        let a = Vector3::new(0.1, -0.4, 0.0);
        let prev = Vector3::new(0.3, -0.4, 0.2);
        let t = reward_terms(&w, &e, &a, &prev, false);
        let per_axis =
            |x: f64| 0.5 * (x.abs() / 5.0).min(1.0) + 0.5 * (1.0 - (-(x / 0.5).powi(2)).exp());
        let track = (per_axis(2.0) + per_axis(-0.3) + per_axis(7.5)) / 3.0;
        let effort = (0.01 + 0.16 + 0.0) / 3.0;
        let variation = (0.2 + 0.0 + 0.2) / 2.0 / 3.0;
        let want = 1.0 - 1.0 * track - 0.05 * effort - 0.2 * variation;
        assert!((t.total() - want).abs() < 1e-12, "{} vs {want}", t.total());
        assert!((t.tracking + track).abs() < 1e-12);
        assert!((t.effort + 0.05 * effort).abs() < 1e-15);
        assert!((t.variation + 0.2 * variation).abs() < 1e-15);
        assert_eq!((t.alive, t.termination), (1.0, 0.0));
        // Leaving the envelope costs w_x once.
        let out = reward_terms(&w, &e, &a, &prev, true);
        assert_eq!(out.termination, -50.0);
        assert_eq!(out.total(), t.total() - 50.0);
    }

    #[test]
    fn reward_bounds_and_perfect_tracking() {
        let w = RewardWeights::default();
        let z = Vector3::zeros();
        assert_eq!(reward_terms(&w, &z, &z, &z, false).total(), 1.0);
        // The worst step: errors off the scale (or non-finite), full deflection, full reversal.
        let big = Vector3::new(f64::NAN, 1.0, -1.0);
        let one = Vector3::new(1.0, -1.0, 1.0);
        let worst = reward_terms(&w, &big, &one, &(-one), true).total();
        assert!(
            (worst - (1.0 - 1.0 - 0.05 - 0.2 - 50.0)).abs() < 1e-12,
            "{worst}"
        );
    }
}
