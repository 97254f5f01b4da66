//! The flight envelope that ends an episode (docs/model.md §8): α ∈ [−4°, 12°], |β| ≤ 5°, every body
//! rate ≤ 30°/s in magnitude, h ∈ [20 km, 60 km], M ∈ [4, 24], and a finite state.

use crate::physics::dynamics::{AirData, StateVector};

const DEG: f64 = std::f64::consts::PI / 180.0;
/// Lowest α (rad).
pub const ALPHA_MIN_RAD: f64 = -4.0 * DEG;
/// Highest α (rad).
pub const ALPHA_MAX_RAD: f64 = 12.0 * DEG;
/// Largest |β| (rad).
pub const BETA_MAX_RAD: f64 = 5.0 * DEG;
/// Largest body rate magnitude (rad/s).
pub const RATE_MAX_RAD_S: f64 = 30.0 * DEG;
/// Altitude band (m).
pub const ALTITUDE_MIN_M: f64 = 20_000.0;
/// Altitude band (m).
pub const ALTITUDE_MAX_M: f64 = 60_000.0;
/// Mach band.
pub const MACH_MIN: f64 = 4.0;
/// Mach band.
pub const MACH_MAX: f64 = 24.0;

/// Why an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum TerminationReason {
    /// α left [−4°, 12°].
    AlphaOutOfRange,
    /// |β| exceeded 5°.
    BetaOutOfRange,
    /// A body rate exceeded 30°/s.
    RateLimitExceeded,
    /// h left [20 km, 60 km].
    AltitudeOutOfRange,
    /// M left [4, 24].
    MachOutOfRange,
    /// The state is no longer finite.
    NonFiniteState,
}

impl TerminationReason {
    /// Every reason, in code order.
    pub const ALL: [TerminationReason; 6] = [
        TerminationReason::AlphaOutOfRange,
        TerminationReason::BetaOutOfRange,
        TerminationReason::RateLimitExceeded,
        TerminationReason::AltitudeOutOfRange,
        TerminationReason::MachOutOfRange,
        TerminationReason::NonFiniteState,
    ];

    /// The reason string reported in `info["termination_reason"]`.
    pub fn as_str(self) -> &'static str {
        match self {
            TerminationReason::AlphaOutOfRange => "alpha_out_of_range",
            TerminationReason::BetaOutOfRange => "beta_out_of_range",
            TerminationReason::RateLimitExceeded => "body_rate_exceeded",
            TerminationReason::AltitudeOutOfRange => "altitude_out_of_range",
            TerminationReason::MachOutOfRange => "mach_out_of_range",
            TerminationReason::NonFiniteState => "non_finite_state",
        }
    }

    /// A small integer code (index in `ALL`), for batched outputs.
    pub fn code(self) -> u8 {
        Self::ALL.iter().position(|r| *r == self).unwrap_or(0) as u8
    }
}

/// The first envelope violation of a state, or `None` inside the envelope (docs/model.md §8).
pub fn check(x: &StateVector, air: &AirData) -> Option<TerminationReason> {
    if !x.iter().all(|v| v.is_finite()) || !air.mach.is_finite() || !air.alpha_rad.is_finite() {
        return Some(TerminationReason::NonFiniteState);
    }
    if !(ALPHA_MIN_RAD..=ALPHA_MAX_RAD).contains(&air.alpha_rad) {
        return Some(TerminationReason::AlphaOutOfRange);
    }
    if air.beta_rad.abs() > BETA_MAX_RAD {
        return Some(TerminationReason::BetaOutOfRange);
    }
    let omega = x.fixed_rows::<3>(crate::physics::dynamics::idx::OMEGA);
    if omega.iter().any(|w| w.abs() > RATE_MAX_RAD_S) {
        return Some(TerminationReason::RateLimitExceeded);
    }
    if !(ALTITUDE_MIN_M..=ALTITUDE_MAX_M).contains(&air.altitude_m) {
        return Some(TerminationReason::AltitudeOutOfRange);
    }
    if !(MACH_MIN..=MACH_MAX).contains(&air.mach) {
        return Some(TerminationReason::MachOutOfRange);
    }
    None
}
