//! Measurement prefilter of the sliding-mode baselines (docs/benchmark.md §2: real sensors).
//!
//! Under the `realistic` conditions every entry of the observation is measured: white noise on
//! the rates (σ = 0.02 °/s), on α, β, μ (σ = 0.05°), on V and h. A sliding-mode law passes that
//! noise to the surfaces along two paths: through the feedback (the rate error e enters s and
//! sig^γ(e), and the observer's ε) and through the nominal model (f(x) depends on α and β:
//! 0.05° of β noise is a roll-acceleration noise of L_β·δβ that no loop gain removes, because it
//! is fed forward). [`Filtered`] wraps any [`RateController`] and hands it a filtered
//! observation, per step (Δt = 0.01 s), with the backward-Euler first-order low-pass
//!
//! ```text
//! y_k = y_{k−1} + Δt/(τ + Δt) · (x_k − y_{k−1})      (y_0 = x_0; τ = 0: y = x exactly)
//! ```
//! - on the **rate error** e (τ_e = `tau_rate`), and ω = ω_ref + e_f, so the filter lags the
//!   error only, never the reference (filtering ω itself would lag ω behind a moving ω_ref by
//!   τ ω̇_ref, a tracking bias of up to 0.2 °/s for τ = 0.02 s on the largest sine);
//! - on the **air data** α, β, μ, V, h, Mach, q̄ (τ_a = `tau_air`), which the model f, G reads.
//!   They move by a few degrees over seconds, so τ_a = 0.1 s biases f by less than the noise it
//!   removes (the noise σ falls by √(2τ_a/Δt) ≈ 4.5).
//!
//! The surfaces, the reference and the previous action pass unfiltered (measured exactly).
//!
//! The loop margins that set τ_e = 0 and τ_a per preset (see [`super::Preset`]) are derived in
//! docs/controllers.md, section "Measurement prefilter".
//!
//! The filter is a part of the controller: it sees only the observation, and `reset` clears it.

use nalgebra::Vector3;

use super::{check_range, RateController, DT_S};
use crate::error::SimError;
use crate::observation::Observation;
use crate::physics::dynamics::AirState;

/// Time constants of the prefilter (s); 0 disables a filter.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FilterGains {
    /// τ_e of the rate-error filter (s).
    pub tau_rate: f64,
    /// τ_a of the air-data filter (s).
    pub tau_air: f64,
}

#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
struct FilterState {
    e: Vector3<f64>,
    air: [f64; 7],
}

fn air_of(o: &Observation) -> [f64; 7] {
    let a = &o.air;
    [
        a.alpha_rad,
        a.beta_rad,
        a.mu_rad,
        a.airspeed_m_s,
        a.altitude_m,
        a.mach,
        a.qbar_pa,
    ]
}

#[inline]
fn lowpass(y: f64, x: f64, tau: f64) -> f64 {
    if tau > 0.0 {
        y + DT_S / (tau + DT_S) * (x - y)
    } else {
        x
    }
}

/// A controller fed with the filtered observation.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Filtered<C> {
    inner: C,
    gains: FilterGains,
    state: Option<FilterState>,
}

impl<C: RateController> Filtered<C> {
    /// `inner` behind a prefilter with `gains`.
    pub fn new(inner: C, gains: FilterGains) -> Self {
        Self {
            inner,
            gains,
            state: None,
        }
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The filtered observation of `obs` (advances the filter state; non-finite values pass
    /// through unfiltered and do not enter the state).
    pub fn filter(&mut self, obs: &Observation) -> Observation {
        let g = self.gains;
        if g.tau_rate == 0.0 && g.tau_air == 0.0 {
            return *obs;
        }
        let x_air = air_of(obs);
        let finite =
            obs.rate_error.iter().all(|v| v.is_finite()) && x_air.iter().all(|v| v.is_finite());
        if !finite {
            return *obs;
        }
        let st = match self.state {
            None => FilterState {
                e: obs.rate_error,
                air: x_air,
            },
            Some(prev) => FilterState {
                e: Vector3::from_fn(|i, _| lowpass(prev.e[i], obs.rate_error[i], g.tau_rate)),
                air: std::array::from_fn(|k| lowpass(prev.air[k], x_air[k], g.tau_air)),
            },
        };
        self.state = Some(st);
        let [alpha, beta, mu, v, h, mach, qbar] = st.air;
        Observation {
            omega_b: obs.omega_ref + st.e,
            rate_error: st.e,
            air: AirState {
                alpha_rad: alpha,
                beta_rad: beta,
                mu_rad: mu,
                airspeed_m_s: v,
                altitude_m: h,
                mach,
                qbar_pa: qbar,
            },
            ..*obs
        }
    }
}

impl<C> RateController for Filtered<C>
where
    C: RateController + Clone + serde::Serialize + serde::de::DeserializeOwned + 'static,
{
    super::state_methods!();

    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn reset(&mut self) {
        self.state = None;
        self.inner.reset();
    }

    fn act(&mut self, obs: &Observation) -> Vector3<f64> {
        let f = self.filter(obs);
        self.inner.act(&f)
    }

    fn set_gain(&mut self, key: &str, value: f64) -> Result<(), SimError> {
        match key {
            "tau_rate" | "tau_air" => {
                check_range(key, value, 0.0, 1.0, false, false)?;
                if key == "tau_rate" {
                    self.gains.tau_rate = value;
                } else {
                    self.gains.tau_air = value;
                }
                Ok(())
            }
            _ => self.inner.set_gain(key, value),
        }
    }

    fn gains(&self) -> Vec<(&'static str, f64)> {
        let mut v = self.inner.gains();
        v.extend([
            ("tau_rate", self.gains.tau_rate),
            ("tau_air", self.gains.tau_air),
        ]);
        v
    }

    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        self.inner.diagnostics()
    }

    fn set_truth(&mut self, truth: &super::PlantTruth) -> Result<(), SimError> {
        self.inner.set_truth(truth)
    }
}
