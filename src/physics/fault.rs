//! Actuator faults and the transport delay (docs/model.md §7.1).
//!
//! A fault acts on one physical surface j ∈ {right elevon, left elevon, rudder} from its onset
//! t_f on, unseen by the controller. It is sampled at the start of each control step and held
//! over it (like the shift, §5.3): it acts over control step k when t_k ≥ t_f. Kinds:
//! - `none`;
//! - `effectiveness` (version 4): every aerodynamic increment of surface j in §3.1 (its CL, CD,
//!   CY, Cl, Cm and Cn terms, the left elevon's lateral minus sign kept) is scaled by λ ∈ [0, 1]
//!   from its undeflected value, C_j(α, M, δ_j) → C_j(α, M, 0) + λ (C_j(α, M, δ_j) − C_j(α, M, 0))
//!   (`crate::physics::aero`): a fault with the surface at zero changes nothing at its onset, and λ = 1
//!   is the intact surface bit for bit; the surface moves and is measured normally;
//! - `stuck`: surface j ignores its command and moves, with its normal lag and rate limit, to
//!   clamp(δ_j(t_k*) + Δ, ±20°), δ_j(t_k*) its actual position at the start of the first faulted
//!   step k*, and stays there;
//! - `rate_limit`: surface j's rate limit becomes ρ · 100 °/s and its time constant τ/ρ,
//!   ρ ∈ (0, 1].
//!
//! [`FaultSpec`] is the fault of an episode (the reset option `fault`); [`FaultState`] follows
//! it through the episode and writes it into the actuators' hold of each step
//! ([`ActuatorHold`]: command, 1/τ, δ̇_max and λ per surface, run by the one actuator model and
//! the one aerodynamic assembly); with no active fault the hold is the nominal one (λ = 1, 1/τ,
//! 100 °/s), so that an unfaulted episode is bit for bit the model of §7. The transport delay of d whole control
//! steps (d ≤ [`MAX_DELAY_STEPS`]) is the simulator's command path (`crate::physics::command`): it acts on
//! the virtual command, before the mixing and before a stuck surface's override.

use nalgebra::Vector3;

use crate::error::SimError;
use crate::physics::actuator::{ActuatorHold, RATE_LIMIT_RAD_S, TAU_S};
use crate::physics::vehicle::SURFACE_LIMIT_RAD;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Largest transport delay (control steps of 10 ms) (docs/model.md §7.1).
pub const MAX_DELAY_STEPS: u32 = 10;
/// Largest |Δ| of a stuck surface's offset (deg): enough to reach either stop from anywhere.
pub const MAX_STUCK_OFFSET_DEG: f64 = 40.0;
/// Largest fault onset (s) (the length of the longest episode).
pub const MAX_FAULT_ONSET_S: f64 = 1.0e5;

/// The kind of an actuator fault.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum FaultKind {
    #[default]
    None,
    Effectiveness,
    Stuck,
    RateLimit,
}

impl FaultKind {
    /// Every kind, in the order of [`Self::NAMES`] (and of the weights of `fault_weights`).
    pub const ALL: [FaultKind; 4] = [
        FaultKind::None,
        FaultKind::Effectiveness,
        FaultKind::Stuck,
        FaultKind::RateLimit,
    ];

    /// The names used in options.
    pub const NAMES: [&'static str; 4] = ["none", "effectiveness", "stuck", "rate_limit"];

    /// The name used in options.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Parses a name.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("fault.kind", "fault kind", name, &Self::ALL, Self::name)
    }
}

/// A physical control surface, in the order of the state's deflections [δR, δL, δr].
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum Surface {
    #[default]
    RightElevon,
    LeftElevon,
    Rudder,
}

impl Surface {
    /// Every surface, in state order.
    pub const ALL: [Surface; 3] = [Surface::RightElevon, Surface::LeftElevon, Surface::Rudder];

    /// The names used in options.
    pub const NAMES: [&'static str; 3] = ["right_elevon", "left_elevon", "rudder"];

    /// The name used in options.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Its index in the deflection block [δR, δL, δr].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Parses a name.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("fault.surface", "surface", name, &Self::ALL, Self::name)
    }
}

/// The parameters of a fault, by the names of the reset option `fault`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaultParam {
    Surface,
    Onset,
    Effectiveness,
    Offset,
    RateFactor,
}

impl FaultParam {
    /// Every parameter.
    pub const ALL: [FaultParam; 5] = [
        FaultParam::Surface,
        FaultParam::Onset,
        FaultParam::Effectiveness,
        FaultParam::Offset,
        FaultParam::RateFactor,
    ];

    /// The option key.
    pub fn key(self) -> &'static str {
        match self {
            FaultParam::Surface => "surface",
            FaultParam::Onset => "onset",
            FaultParam::Effectiveness => "effectiveness",
            FaultParam::Offset => "offset",
            FaultParam::RateFactor => "rate_factor",
        }
    }

    /// Whether the parameter means something for faults of `kind`.
    pub fn applies_to(self, kind: FaultKind) -> bool {
        match self {
            FaultParam::Surface | FaultParam::Onset => kind != FaultKind::None,
            FaultParam::Effectiveness => kind == FaultKind::Effectiveness,
            FaultParam::Offset => kind == FaultKind::Stuck,
            FaultParam::RateFactor => kind == FaultKind::RateLimit,
        }
    }
}

/// The fault of an episode (docs/model.md §7.1). Parameters that do not apply to its kind hold
/// their defaults ([`FaultSpec::none`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FaultSpec {
    pub kind: FaultKind,
    /// The faulty surface j.
    pub surface: Surface,
    /// Onset t_f (s).
    pub onset_s: f64,
    /// λ ∈ [0, 1]: factor on the surface's aerodynamic increments (`effectiveness`).
    pub effectiveness: f64,
    /// Δ (deg): the stuck surface's offset from its position at the onset (`stuck`).
    pub offset_deg: f64,
    /// ρ ∈ (0, 1]: factor on the rate limit, divisor of the time constant (`rate_limit`).
    pub rate_factor: f64,
}

impl Default for FaultSpec {
    fn default() -> Self {
        Self::none()
    }
}

impl FaultSpec {
    /// No fault; every parameter at its default.
    pub const fn none() -> Self {
        Self {
            kind: FaultKind::None,
            surface: Surface::RightElevon,
            onset_s: 0.0,
            effectiveness: 1.0,
            offset_deg: 0.0,
            rate_factor: 1.0,
        }
    }

    /// Whether `param` holds its default value.
    pub fn is_default(&self, param: FaultParam) -> bool {
        let d = Self::none();
        match param {
            FaultParam::Surface => self.surface == d.surface,
            FaultParam::Onset => self.onset_s == d.onset_s,
            FaultParam::Effectiveness => self.effectiveness == d.effectiveness,
            FaultParam::Offset => self.offset_deg == d.offset_deg,
            FaultParam::RateFactor => self.rate_factor == d.rate_factor,
        }
    }

    /// This fault with every parameter that does not apply to its kind at its default.
    pub fn normalized(&self) -> Self {
        let d = Self::none();
        let on = |p: FaultParam| p.applies_to(self.kind);
        Self {
            kind: self.kind,
            surface: if on(FaultParam::Surface) {
                self.surface
            } else {
                d.surface
            },
            onset_s: if on(FaultParam::Onset) {
                self.onset_s
            } else {
                d.onset_s
            },
            effectiveness: if on(FaultParam::Effectiveness) {
                self.effectiveness
            } else {
                d.effectiveness
            },
            offset_deg: if on(FaultParam::Offset) {
                self.offset_deg
            } else {
                d.offset_deg
            },
            rate_factor: if on(FaultParam::RateFactor) {
                self.rate_factor
            } else {
                d.rate_factor
            },
        }
    }

    /// Checks every parameter's range (each error names its key).
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.onset_s.is_finite() && (0.0..=MAX_FAULT_ONSET_S).contains(&self.onset_s)) {
            return Err(SimError::invalid(
                "fault.onset",
                format!("must be in [0, 1e5] s, got {}", self.onset_s),
            ));
        }
        if !(self.effectiveness.is_finite() && (0.0..=1.0).contains(&self.effectiveness)) {
            return Err(SimError::invalid(
                "fault.effectiveness",
                format!("must be in [0, 1], got {}", self.effectiveness),
            ));
        }
        if !(self.offset_deg.is_finite() && self.offset_deg.abs() <= MAX_STUCK_OFFSET_DEG) {
            return Err(SimError::invalid(
                "fault.offset",
                format!(
                    "must be in [-{MAX_STUCK_OFFSET_DEG}, {MAX_STUCK_OFFSET_DEG}] deg, got {}",
                    self.offset_deg
                ),
            ));
        }
        if !(self.rate_factor.is_finite() && self.rate_factor > 0.0 && self.rate_factor <= 1.0) {
            return Err(SimError::invalid(
                "fault.rate_factor",
                format!("must be in (0, 1], got {}", self.rate_factor),
            ));
        }
        Ok(())
    }
}

/// Checks a transport delay (whole control steps).
pub fn validate_delay(steps: u32) -> Result<(), SimError> {
    if steps > MAX_DELAY_STEPS {
        return Err(SimError::invalid(
            "delay",
            format!("must be an integer in [0, {MAX_DELAY_STEPS}] control steps, got {steps}"),
        ));
    }
    Ok(())
}

/// A fault followed through an episode: whether it is active and a stuck surface's frozen
/// command.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FaultState {
    spec: FaultSpec,
    active: bool,
    stuck_target_rad: Option<f64>,
}

impl FaultState {
    /// The state of `spec` before the episode starts (inactive).
    pub fn new(spec: FaultSpec) -> Self {
        Self {
            spec,
            active: false,
            stuck_target_rad: None,
        }
    }

    /// The fault.
    pub fn spec(&self) -> &FaultSpec {
        &self.spec
    }

    /// Whether the fault acts over the current control step.
    pub fn active(&self) -> bool {
        self.active
    }

    /// Samples the fault at the start of control step k (time `t_k`, s) with the surfaces at
    /// `delta_rad` [δR, δL, δr] (rad): from the first step with t_k ≥ t_f on it is active, and a
    /// stuck surface freezes its command at clamp(δ_j(t_k*) + Δ, ±20°) there.
    pub fn sample(&mut self, t_k: f64, delta_rad: &Vector3<f64>) {
        if self.spec.kind == FaultKind::None || self.active || t_k < self.spec.onset_s {
            return;
        }
        self.active = true;
        if self.spec.kind == FaultKind::Stuck {
            let j = self.spec.surface.index();
            self.stuck_target_rad = Some(
                (delta_rad[j] + self.spec.offset_deg * DEG)
                    .clamp(-SURFACE_LIMIT_RAD, SURFACE_LIMIT_RAD),
            );
        }
    }

    /// `Ok` if this is the state that [`FaultState::new`] of `spec` and [`FaultState::sample`]
    /// at the control steps up to `t_k` (s) produce: the same (valid) spec, active exactly when
    /// it has a kind and t_k ≥ t_f, and a frozen command, within ±20°, only for an active
    /// `stuck` fault (a snapshot from outside is checked with it).
    pub fn check_consistent(&self, spec: &FaultSpec, t_k: f64) -> Result<(), SimError> {
        if self.spec != *spec {
            return Err(SimError::invalid(
                "fault",
                "the live fault differs from the configuration's",
            ));
        }
        self.spec.validate()?;
        let active = spec.kind != FaultKind::None && t_k >= spec.onset_s;
        if self.active != active {
            return Err(SimError::invalid(
                "fault.active",
                "disagrees with the onset and the time",
            ));
        }
        let stuck = active && spec.kind == FaultKind::Stuck;
        let ok = match self.stuck_target_rad {
            None => !stuck,
            Some(t) => stuck && t.is_finite() && t.abs() <= SURFACE_LIMIT_RAD,
        };
        if !ok {
            return Err(SimError::invalid(
                "fault.stuck_target",
                "a frozen command in [-20°, 20°] exactly for an active stuck fault",
            ));
        }
        Ok(())
    }

    /// The surface commands [δR, δL, δr] (rad) with a stuck surface's frozen command in its
    /// place.
    #[inline]
    pub fn override_commands(&self, surface_cmd: [f64; 3]) -> [f64; 3] {
        let mut c = surface_cmd;
        if let Some(target) = self.stuck_target_rad {
            c[self.spec.surface.index()] = target;
        }
        c
    }

    /// Writes the fault of the current control step into the actuators' hold: λ_j
    /// (`effectiveness`), ρ/τ and ρ δ̇_max (`rate_limit`), the frozen command (`stuck`). An
    /// inactive fault leaves the hold as it is.
    pub fn apply(&self, hold: &mut ActuatorHold) {
        if !self.active {
            return;
        }
        let j = self.spec.surface.index();
        match self.spec.kind {
            FaultKind::None => {}
            FaultKind::Effectiveness => hold.effectiveness[j] = self.spec.effectiveness,
            FaultKind::Stuck => hold.command_rad = self.override_commands(hold.command_rad),
            FaultKind::RateLimit => {
                hold.inv_tau_per_s[j] = self.spec.rate_factor * (1.0 / TAU_S);
                hold.rate_limit_rad_s[j] = self.spec.rate_factor * RATE_LIMIT_RAD_S;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_activates_at_the_first_step_at_or_after_the_onset() {
        let spec = FaultSpec {
            kind: FaultKind::Stuck,
            surface: Surface::Rudder,
            onset_s: 0.05,
            offset_deg: 25.0,
            ..FaultSpec::none()
        };
        let mut s = FaultState::new(spec);
        let d = Vector3::new(0.0, 0.0, -DEG);
        let nominal = ActuatorHold::nominal([0.1, 0.2, 0.3]);
        let mut hold = nominal;
        s.sample(0.04, &d);
        s.apply(&mut hold);
        assert!(!s.active() && hold == nominal);
        s.sample(0.05, &d);
        assert!(s.active());
        // 24° clamped to the 20° stop, frozen: later positions do not move it
        s.sample(0.06, &Vector3::zeros());
        s.apply(&mut hold);
        assert_eq!(hold.command_rad, [0.1, 0.2, SURFACE_LIMIT_RAD]);
        assert_eq!(hold.inv_tau_per_s, nominal.inv_tau_per_s);
    }

    #[test]
    fn rate_factor_scales_rate_and_time_constant() {
        let spec = FaultSpec {
            kind: FaultKind::RateLimit,
            surface: Surface::LeftElevon,
            rate_factor: 0.25,
            ..FaultSpec::none()
        };
        let mut s = FaultState::new(spec);
        s.sample(0.0, &Vector3::zeros());
        let mut hold = ActuatorHold::nominal([0.0; 3]);
        s.apply(&mut hold);
        assert_eq!(hold.inv_tau_per_s, [1.0 / TAU_S, 0.25 / TAU_S, 1.0 / TAU_S]);
        assert_eq!(
            hold.rate_limit_rad_s,
            [RATE_LIMIT_RAD_S, 0.25 * RATE_LIMIT_RAD_S, RATE_LIMIT_RAD_S]
        );
        assert_eq!(hold.effectiveness, [1.0; 3]);
    }

    #[test]
    fn ranges_name_their_key() {
        for (spec, key) in [
            (
                FaultSpec {
                    effectiveness: 1.5,
                    ..FaultSpec::none()
                },
                "fault.effectiveness",
            ),
            (
                FaultSpec {
                    rate_factor: 0.0,
                    ..FaultSpec::none()
                },
                "fault.rate_factor",
            ),
            (
                FaultSpec {
                    offset_deg: -41.0,
                    ..FaultSpec::none()
                },
                "fault.offset",
            ),
            (
                FaultSpec {
                    onset_s: f64::NAN,
                    ..FaultSpec::none()
                },
                "fault.onset",
            ),
        ] {
            let e = spec.validate().unwrap_err().to_string();
            assert!(e.starts_with(&format!("invalid {key}:")), "{e}");
        }
        assert!(validate_delay(10).is_ok());
        assert!(validate_delay(11)
            .unwrap_err()
            .to_string()
            .starts_with("invalid delay:"));
        assert_eq!(
            FaultSpec {
                kind: FaultKind::Stuck,
                effectiveness: 0.5,
                offset_deg: 2.0,
                ..FaultSpec::none()
            }
            .normalized(),
            FaultSpec {
                kind: FaultKind::Stuck,
                offset_deg: 2.0,
                ..FaultSpec::none()
            }
        );
    }
}
