//! The explicit reset options of an episode (docs/env.md "Reset options"): a partial
//! [`Scenario`], one struct per section of `reset(options=...)` (`shift`, `reference`,
//! `initial`, `uncertainty`, `sensors`, `fault`, and the attitude task's `reference`,
//! [`AttitudeOptions`]) beside the top-level severity, condition set, delay and episode seed.
//! Every field is an `Option`: `None` means "draw it" ([`super::resolve`]).
//!
//! Each field has exactly one entry in the contract's table
//! (`crate::env::contract::RESET_OPTIONS`, keyed by (section, key)), which the Python binding
//! reads nested dicts through; a test of the contract checks that the fields and the entries
//! match one to one. [`Scenario::to_options`] builds the options that replay a resolved
//! scenario, section by section (struct literals without defaults: a new field that it does
//! not fill does not compile).

use super::Severity;
use super::{ConditionsSpec, Scenario};
use crate::env::attitude::AttitudeOptions;
use crate::env::reference::{ReferenceKind, ReferenceSpec};
use crate::physics::dynamics::Uncertainty;
use crate::physics::fault::{FaultKind, FaultSpec, Surface};
use crate::physics::shift::{ShiftProfileKind, ShiftSpec};
use crate::sensors::Sensors;
use crate::simulator::InitialCondition;

/// The `shift` section (docs/benchmark.md §3).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ShiftOptions {
    pub profile: Option<ShiftProfileKind>,
    /// (m)
    pub vector_m: Option<[f64; 3]>,
    /// (s)
    pub onset_s: Option<f64>,
    /// (s)
    pub ramp_time_s: Option<f64>,
    /// (Hz)
    pub frequency_hz: Option<f64>,
}

/// The `reference` section of the rate task (docs/benchmark.md §1).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ReferenceOptions {
    pub kind: Option<ReferenceKind>,
    /// (deg/s)
    pub amplitude_deg_s: Option<[f64; 3]>,
    /// (Hz)
    pub frequency_hz: Option<[f64; 3]>,
    /// (rad)
    pub phase_rad: Option<[f64; 3]>,
}

/// The `initial` section: the initial condition (docs/benchmark.md §2).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct InitialOptions {
    /// (m)
    pub altitude_m: Option<f64>,
    /// (m/s)
    pub velocity_m_s: Option<f64>,
    /// (deg)
    pub alpha_deg: Option<f64>,
    /// (deg)
    pub beta_deg: Option<f64>,
    /// (deg)
    pub bank_deg: Option<f64>,
}

/// The `uncertainty` section: the model error of the plant (docs/benchmark.md §2).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct UncertaintyOptions {
    /// Factors on [CL, CD, CY, Cl, Cm, Cn].
    pub aero_scale: Option<[f64; 6]>,
    /// Factor on the USSA-76 density.
    pub density_scale: Option<f64>,
}

/// The `sensors` section: the episode's measurement noise and gyro bias (docs/benchmark.md §2).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SensorOptions {
    /// σ of the rate-gyro noise (deg/s).
    pub rate_noise_deg_s: Option<f64>,
    /// Gyro bias per axis (deg/s).
    pub rate_bias_deg_s: Option<[f64; 3]>,
    /// σ of the α, β, μ noise (deg).
    pub angle_noise_deg: Option<f64>,
    /// σ of the airspeed noise (m/s).
    pub airspeed_noise_m_s: Option<f64>,
    /// σ of the altitude noise (m).
    pub altitude_noise_m: Option<f64>,
}

/// The `fault` section: the actuator fault (docs/model.md §7.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FaultOptions {
    pub kind: Option<FaultKind>,
    /// The faulty surface.
    pub surface: Option<Surface>,
    /// Onset t_f (s).
    pub onset_s: Option<f64>,
    /// λ.
    pub effectiveness: Option<f64>,
    /// Δ (deg).
    pub offset_deg: Option<f64>,
    /// ρ.
    pub rate_factor: Option<f64>,
}

/// Explicit reset options, a partial [`Scenario`]; `None` means "draw it".
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ScenarioOptions {
    pub severity: Option<Severity>,
    /// The condition set of the episode (draws every value below that is not given).
    pub conditions: Option<ConditionsSpec>,
    pub shift: ShiftOptions,
    /// The rate reference (the rate task only).
    pub reference: ReferenceOptions,
    pub initial: InitialOptions,
    pub uncertainty: UncertaintyOptions,
    pub sensors: SensorOptions,
    pub fault: FaultOptions,
    /// Transport delay (whole control steps).
    pub delay_steps: Option<u32>,
    /// Seed of the episode's own generator (random shift jumps, sensor and observation noise).
    pub episode_seed: Option<u64>,
    /// The attitude reference (the attitude task only, `attitude.rs`): the attitude task's
    /// `reference` section.
    pub attitude: AttitudeOptions,
}

impl ShiftOptions {
    /// The options that replay `s`.
    pub fn of(s: &ShiftSpec) -> Self {
        Self {
            profile: Some(s.kind),
            vector_m: Some(s.vector_m.into()),
            onset_s: Some(s.onset_s),
            ramp_time_s: Some(s.ramp_time_s),
            frequency_hz: Some(s.frequency_hz),
        }
    }
}

impl ReferenceOptions {
    /// The options that replay `r`.
    pub fn of(r: &ReferenceSpec) -> Self {
        Self {
            kind: Some(r.kind),
            amplitude_deg_s: Some(r.amplitude_deg_s),
            frequency_hz: Some(r.frequency_hz),
            phase_rad: Some(r.phase_rad),
        }
    }
}

impl InitialOptions {
    /// The options that replay `ic` with the angles `angles_deg` (α0, β0, μ0) as given or drawn
    /// (kept in degrees: a round trip through radians is not always bit-exact).
    pub fn of(ic: &InitialCondition, angles_deg: [f64; 3]) -> Self {
        Self {
            altitude_m: Some(ic.altitude_m),
            velocity_m_s: Some(ic.airspeed_m_s),
            alpha_deg: Some(angles_deg[0]),
            beta_deg: Some(angles_deg[1]),
            bank_deg: Some(angles_deg[2]),
        }
    }
}

impl UncertaintyOptions {
    /// The options that replay `u`.
    pub fn of(u: &Uncertainty) -> Self {
        Self {
            aero_scale: Some(u.aero_scale),
            density_scale: Some(u.density_scale),
        }
    }
}

impl SensorOptions {
    /// The options that replay `s`.
    pub fn of(s: &Sensors) -> Self {
        Self {
            rate_noise_deg_s: Some(s.rate_noise_deg_s),
            rate_bias_deg_s: Some(s.rate_bias_deg_s),
            angle_noise_deg: Some(s.angle_noise_deg),
            airspeed_noise_m_s: Some(s.airspeed_noise_m_s),
            altitude_noise_m: Some(s.altitude_noise_m),
        }
    }
}

impl FaultOptions {
    /// The options that replay `f`.
    pub fn of(f: &FaultSpec) -> Self {
        Self {
            kind: Some(f.kind),
            surface: Some(f.surface),
            onset_s: Some(f.onset_s),
            effectiveness: Some(f.effectiveness),
            offset_deg: Some(f.offset_deg),
            rate_factor: Some(f.rate_factor),
        }
    }
}

impl Scenario {
    /// The options that replay this scenario exactly, section by section (on the attitude task
    /// its angle reference, and no rate reference).
    pub fn to_options(&self) -> ScenarioOptions {
        ScenarioOptions {
            severity: Some(self.severity),
            conditions: Some(self.conditions),
            shift: ShiftOptions::of(&self.shift),
            reference: match self.attitude {
                None => ReferenceOptions::of(&self.reference),
                Some(_) => ReferenceOptions::default(),
            },
            initial: InitialOptions::of(&self.initial, self.initial_angles_deg),
            uncertainty: UncertaintyOptions::of(&self.uncertainty),
            sensors: SensorOptions::of(&self.sensors),
            fault: FaultOptions::of(&self.fault),
            delay_steps: Some(self.delay_steps),
            episode_seed: Some(self.episode_seed),
            attitude: self.attitude.map(|a| a.to_options()).unwrap_or_default(),
        }
    }
}
