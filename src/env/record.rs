//! What `info` reports of a step (docs/benchmark.md §1): the true rates, reference, error, shift,
//! air data ([`AirState`]) and deflections, the reward terms, the termination reason, and the
//! measured state the observation was built from (docs/benchmark.md §2), in SI units.

use super::HsvEnv;
use crate::physics::dynamics::{self, idx, AirState};
use crate::physics::envelope::TerminationReason;

/// What `info` reports after a step (or at reset), in SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepRecord {
    /// t (s).
    pub t: f64,
    /// ω (rad/s).
    pub rate: [f64; 3],
    /// ω_ref (rad/s).
    pub rate_ref: [f64; 3],
    /// ω − ω_ref (rad/s).
    pub rate_error: [f64; 3],
    /// True current shift r (m).
    pub shift: [f64; 3],
    /// True α, β, μ, M, h, V, q̄.
    pub air: AirState,
    /// True surface positions [δR, δL, δr] (rad).
    pub deflection: [f64; 3],
    /// The episode's actuator fault (docs/model.md §7.1).
    pub fault_kind: crate::physics::fault::FaultKind,
    /// Its surface.
    pub fault_surface: crate::physics::fault::Surface,
    /// Whether it acts over the coming step.
    pub fault_active: bool,
    /// Reward terms in [`super::REWARD_TERM_NAMES`] order.
    pub reward_terms: [f64; 5],
    /// Termination reason, if any.
    pub termination: Option<TerminationReason>,
    /// The measured state (what the observation is built from).
    pub measured: MeasuredRecord,
    /// [α_ref, β_ref, μ_ref] (rad) (the attitude task; zeros on the rate task).
    pub angle_ref: [f64; 3],
    /// The true angle error (rad) (the attitude task; zeros on the rate task).
    pub angle_error: [f64; 3],
}

/// The measured values of a step for `info["measured"]`, in SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeasuredRecord {
    /// ω_m (rad/s).
    pub rate: [f64; 3],
    /// ω_m − ω_ref (rad/s).
    pub rate_error: [f64; 3],
    /// α_m, β_m, μ_m, M_m, h_m, V_m, q̄_m.
    pub air: AirState,
    /// The measured angle error (rad) (the attitude task; zeros on the rate task).
    pub angle_error: [f64; 3],
}

impl HsvEnv {
    /// The record of the current state for `info`.
    pub fn record(&self) -> StepRecord {
        let x = self.sim.state();
        let rate = dynamics::block3(x, idx::OMEGA);
        let r = self.reference.value();
        let m = &self.measured;
        let attitude = self.task() == super::attitude::Task::Attitude;
        let (angle_ref, angle_error, measured_angle_error) = if attitude {
            (
                self.angle_reference().0.into(),
                self.angle_error().into(),
                self.measured_angle_error().into(),
            )
        } else {
            ([0.0; 3], [0.0; 3], [0.0; 3])
        };
        StepRecord {
            t: self.time(),
            rate: rate.into(),
            rate_ref: r.into(),
            rate_error: (rate - r).into(),
            shift: self.sim.shift_b().into(),
            air: AirState::new(&self.snapshot.air, self.snapshot.mu_rad),
            deflection: dynamics::block3(x, idx::DELTA).into(),
            fault_kind: self.scenario.fault.kind,
            fault_surface: self.scenario.fault.surface,
            fault_active: self.sim.fault().active(),
            reward_terms: self.terms.as_array(),
            termination: self.termination,
            measured: MeasuredRecord {
                rate: m.omega_b.into(),
                rate_error: (m.omega_b - r).into(),
                air: m.air,
                angle_error: measured_angle_error,
            },
            angle_ref,
            angle_error,
        }
    }
}
