//! Scenario severities, reset options and their sampling (docs/benchmark.md §1–§3).
//!
//! | severity | Δx (m) | Δy, Δz (m) | profiles |
//! |---|---|---|---|
//! | nominal | 0 | 0 | none |
//! | mild | ±0.3 | ±0.05 | step, ramp, sine, random |
//! | moderate | ±0.6 | ±0.15 | step, ramp, sine, random |
//! | severe | ±1.0 | ±0.3 | step, ramp, sine, random |
//!
//! Each shift component is uniform within its bound; onset t0 ∈ U[1, 6] s, ramp time ∈ U[0.5, 3] s,
//! sine (and `random` jump) frequency ∈ U[0.1, 1] Hz. Every option that a caller leaves out is drawn
//! from the episode generator, in a fixed order, so that a scenario is a pure function of the
//! generator state and the explicit options. The ranges are data, one table per section that
//! its resolver reads: [`SHIFT_DRAWS`], [`REFERENCE_DRAWS`] (with the distribution's own),
//! the condition set's ([`Conditions`]), [`FAULT_BOUNDS`] and the attitude reference's
//! ([`attitude::ATTITUDE_DRAWS`]). The explicit options are a partial scenario, one struct per
//! section (`scenario/options.rs`).
//!
//! Actuator faults and the transport delay (docs/benchmark.md §3.2, docs/model.md §7.1) are drawn
//! from a generator of their own, seeded from the episode seed (`episode_seed ^`
//! [`FAULT_SEED_MIX`]), never from the env generator: the kind with `fault_weights` over [none,
//! effectiveness, stuck, rate_limit], the surface (uniformly among those its kind may fail: no stuck
//! rudder), then t_f ∈ U[1, 6] s, λ ∈ U[0.3, 0.8],
//! Δ ∈ U[−3, 3]°, ρ ∈ U[0.2, 0.5] ([`FAULT_BOUNDS`], version 4) and d uniform over `delay_steps`. With the
//! default distribution (no fault, no delay) the episodes of the env generator are those of the
//! version-2 benchmark, value for value.

use nalgebra::Vector3;
use rand::{Rng, RngCore};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::attitude::{self, AttitudeSpec, Task};
use super::conditions::{ConditionSet, Conditions, ConditionsSpec};
use super::reference::{self, ReferenceKind, ReferenceSpec};
use crate::error::SimError;
use crate::physics::dynamics::Uncertainty;
use crate::physics::fault::{self, FaultKind, FaultParam, FaultSpec, Surface};
use crate::physics::shift::{ShiftProfileKind, ShiftSpec};
use crate::sensors::Sensors;
use crate::simulator::InitialCondition;

mod options;

pub use options::*;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// How hard the hidden centroid shift is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Severity {
    Nominal,
    Mild,
    Moderate,
    Severe,
}

impl Severity {
    /// Every severity.
    pub const ALL: [Severity; 4] = [
        Severity::Nominal,
        Severity::Mild,
        Severity::Moderate,
        Severity::Severe,
    ];

    /// The names used in options, in the order of [`Self::ALL`].
    pub const NAMES: [&'static str; 4] = ["nominal", "mild", "moderate", "severe"];

    /// The name used in options.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Parses a name.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("severity", "severity", name, &Self::ALL, Self::name)
    }

    /// Bounds [|Δx|, |Δy|, |Δz|] of the shift (m) ([`ShiftDraws::vector_bounds_m`]).
    pub fn shift_bounds_m(self) -> [f64; 3] {
        SHIFT_DRAWS.vector_bounds_m[self as usize]
    }
}

/// The distributions of the options a caller leaves out.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScenarioDistribution {
    /// Severity when the options name none.
    pub severity: Severity,
    /// If set, the severity of each episode is drawn with these weights over
    /// [nominal, mild, moderate, severe] instead (options still take precedence).
    pub severity_weights: Option<[f64; 4]>,
    /// Weights of the profiles [step, ramp, sine, random] for non-nominal severities.
    pub profile_weights: [f64; 4],
    /// Weights of the reference kinds [sine, square, zero].
    pub reference_weights: [f64; 3],
    /// Largest amplitude per axis (deg/s) (before the excursion caps).
    pub reference_amplitude_deg_s: [f64; 3],
    /// Frequency range of the references (Hz).
    pub reference_frequency_hz: [f64; 2],
    /// The condition set when the options name none (docs/benchmark.md §2): a named one or
    /// custom parameters (docs/env.md "Custom training distributions").
    pub conditions: ConditionsSpec,
    /// Override of the set's aerodynamic error: each factor is 1 + U(−u, u) (`None`: the set's).
    pub aero_uncertainty: Option<f64>,
    /// Override of the set's density error: factor 1 + U(−u, u) (`None`: the set's).
    pub density_uncertainty: Option<f64>,
    /// Weights of the fault kinds [none, effectiveness, stuck, rate_limit] (docs/benchmark.md
    /// §3.2; default: none only).
    pub fault_weights: [f64; 4],
    /// Range (low, high) of the transport delay (whole control steps; default (0, 0)).
    pub delay_steps: [u32; 2],
    /// The task (`attitude.rs`): with [`Task::Attitude`] the rate reference is `zero` and an
    /// attitude reference is resolved.
    #[serde(default)]
    pub task: Task,
}

impl Default for ScenarioDistribution {
    fn default() -> Self {
        Self {
            severity: Severity::Moderate,
            severity_weights: None,
            profile_weights: [1.0; 4],
            reference_weights: [0.5, 0.3, 0.2],
            reference_amplitude_deg_s: [3.0, 3.0, 1.5],
            reference_frequency_hz: [0.1, 0.5],
            conditions: ConditionsSpec::Named(ConditionSet::Realistic),
            aero_uncertainty: None,
            density_uncertainty: None,
            fault_weights: [1.0, 0.0, 0.0, 0.0],
            delay_steps: [0, 0],
            task: Task::Rate,
        }
    }
}

impl ScenarioDistribution {
    /// The distribution of `HSVCentroidFaults-v0` (docs/benchmark.md §3.2, version 4): fault
    /// kind none, effectiveness, stuck and rate_limit, 25 % each; the surface and the
    /// parameters from [`FAULT_BOUNDS`] (a stuck fault on an elevon only); delay uniform over
    /// 0…4 control steps (0–40 ms) for every kind; shift severity mild, moderate or severe,
    /// equally likely; everything else as `HSVCentroid-v0`'s. Version 3 narrowed stuck out and
    /// the delay to 0…1 with an oracle that was no floor (TSMC on the true model,
    /// docs/faults.md); version 4 judges the bounds with the planner of docs/benchmark.md §4.
    pub fn faults_benchmark() -> Self {
        Self {
            severity_weights: Some([0.0, 1.0, 1.0, 1.0]),
            fault_weights: [0.25; 4],
            delay_steps: [0, 4],
            ..Self::default()
        }
    }
}

/// Draw bounds of the fault parameters (docs/benchmark.md §3.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultBounds {
    /// Weights of the surfaces [right elevon, left elevon, rudder] per fault kind
    /// [effectiveness, stuck, rate_limit].
    pub surface_weights: [[f64; 3]; 3],
    /// Onset t_f (s).
    pub onset_s: [f64; 2],
    /// λ.
    pub effectiveness: [f64; 2],
    /// Δ (deg).
    pub offset_deg: [f64; 2],
    /// ρ.
    pub rate_factor: [f64; 2],
}

/// The bounds every drawn fault comes from (docs/benchmark.md §3.2, version 4): the surface
/// uniform among right elevon, left elevon and rudder for `effectiveness` and `rate_limit`,
/// among the two elevons for `stuck` (a stuck rudder is out of the draw: the vehicle is
/// directionally unstable, Cnβ < 0, and the elevons' differential yaw moment is an order of
/// magnitude too small to replace the rudder; it stays available as the explicit option
/// `fault.surface = "rudder"`), t_f U[1, 6] s, λ U[0.3, 0.8] (the increment from the
/// undeflected surface, docs/model.md §7.1), Δ U[−3, 3]°, ρ U[0.2, 0.5].
pub const FAULT_BOUNDS: FaultBounds = FaultBounds {
    surface_weights: [[1.0, 1.0, 1.0], [1.0, 1.0, 0.0], [1.0, 1.0, 1.0]],
    onset_s: [1.0, 6.0],
    effectiveness: [0.3, 0.8],
    offset_deg: [-3.0, 3.0],
    rate_factor: [0.2, 0.5],
};

/// Draw ranges of the `shift` section (docs/benchmark.md §3): every value is U(low, high) of
/// its range, the vector's components U[−b, b] of the severity's bounds b.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShiftDraws {
    /// Bounds b = [|Δx|, |Δy|, |Δz|] (m) per severity, in the order of [`Severity::ALL`].
    pub vector_bounds_m: [[f64; 3]; 4],
    /// Onset t0 (s).
    pub onset_s: [f64; 2],
    /// Ramp time (s).
    pub ramp_time_s: [f64; 2],
    /// Sine frequency and mean jump rate of `random` (Hz).
    pub frequency_hz: [f64; 2],
    /// The profiles that `profile_weights` weigh, in order.
    pub profiles: [ShiftProfileKind; 4],
}

/// The shift draws of the benchmark (the table of the module doc).
pub const SHIFT_DRAWS: ShiftDraws = ShiftDraws {
    vector_bounds_m: [
        [0.0, 0.0, 0.0],
        [0.3, 0.05, 0.05],
        [0.6, 0.15, 0.15],
        [1.0, 0.3, 0.3],
    ],
    onset_s: [1.0, 6.0],
    ramp_time_s: [0.5, 3.0],
    frequency_hz: [0.1, 1.0],
    profiles: [
        ShiftProfileKind::Step,
        ShiftProfileKind::Ramp,
        ShiftProfileKind::Sine,
        ShiftProfileKind::Random,
    ],
};

/// Draw ranges of the rate task's `reference` section (docs/benchmark.md §1) beside those of
/// the distribution (`reference_amplitude_deg_s`, `reference_frequency_hz`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceDraws {
    /// U range of a drawn amplitude, as a fraction of the distribution's (capped) one.
    pub amplitude_fraction: [f64; 2],
}

/// The reference draws of the benchmark.
pub const REFERENCE_DRAWS: ReferenceDraws = ReferenceDraws {
    amplitude_fraction: [0.3, 1.0],
};

/// Mixed into the episode seed for the generator of the fault and the delay.
pub const FAULT_SEED_MIX: u64 = 0x6A09_E667_F3BC_C909;

/// Largest weight of a severity, profile or reference distribution (so that sums stay finite).
pub const MAX_WEIGHT: f64 = 1e6;

fn check_weights(field: &str, w: &[f64]) -> Result<(), SimError> {
    if !w.iter().all(|x| (0.0..=MAX_WEIGHT).contains(x)) || w.iter().sum::<f64>() <= 0.0 {
        return Err(SimError::invalid(
            field,
            format!("weights must be in [0, {MAX_WEIGHT:e}] with a positive sum, got {w:?}"),
        ));
    }
    Ok(())
}

impl ScenarioDistribution {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), SimError> {
        self.conditions.validate()?;
        check_weights("profile_weights", &self.profile_weights)?;
        if let Some(w) = &self.severity_weights {
            check_weights("severity_weights", w)?;
        }
        check_weights("reference_weights", &self.reference_weights)?;
        check_weights("fault_weights", &self.fault_weights)?;
        let [d0, d1] = self.delay_steps;
        if !(d0 <= d1 && d1 <= fault::MAX_DELAY_STEPS) {
            return Err(SimError::invalid(
                "delay_steps",
                format!(
                    "must be (low, high) with 0 <= low <= high <= {} control steps, got ({d0}, {d1})",
                    fault::MAX_DELAY_STEPS
                ),
            ));
        }
        let a = &self.reference_amplitude_deg_s;
        if !a.iter().all(|x| x.is_finite() && *x >= 0.0 && *x <= 30.0) {
            return Err(SimError::invalid(
                "reference_amplitude",
                "each must be in [0, 30] deg/s",
            ));
        }
        let [f0, f1] = self.reference_frequency_hz;
        if !(f0.is_finite()
            && f1.is_finite()
            && f0 >= reference::MIN_FREQUENCY_HZ
            && f0 <= f1
            && f1 <= reference::MAX_FREQUENCY_HZ)
        {
            return Err(SimError::invalid(
                "reference_frequency",
                format!(
                    "must be (low, high) with {} <= low <= high <= {} Hz",
                    reference::MIN_FREQUENCY_HZ,
                    reference::MAX_FREQUENCY_HZ
                ),
            ));
        }
        for (name, u) in [
            ("aero_uncertainty", self.aero_uncertainty),
            ("density_uncertainty", self.density_uncertainty),
        ] {
            let Some(u) = u else { continue };
            if !(u.is_finite() && (0.0..=0.5).contains(&u)) {
                return Err(SimError::invalid(
                    name,
                    format!("must be in [0, 0.5], got {u}"),
                ));
            }
        }
        // the overrides must leave the set valid (a custom one near the bounds)
        self.conditions_of(&self.conditions).validate()
    }

    /// The parameters of condition set `set` with this distribution's overrides.
    pub fn conditions_of(&self, set: &ConditionsSpec) -> Conditions {
        let mut c = set.conditions();
        if let Some(u) = self.aero_uncertainty {
            c = c.with_aero_uncertainty(u);
        }
        if let Some(u) = self.density_uncertainty {
            c = c.with_density_uncertainty(u);
        }
        c
    }
}

/// A fully resolved scenario: replaying it gives the same episode.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scenario {
    pub severity: Severity,
    pub shift: ShiftSpec,
    pub reference: ReferenceSpec,
    pub initial: InitialCondition,
    pub uncertainty: Uncertainty,
    pub episode_seed: u64,
    /// α0, β0, μ0 as given or drawn (deg): kept so that the options replay them exactly (a
    /// round trip through radians is not always bit-exact).
    pub initial_angles_deg: [f64; 3],
    /// The condition set the values were drawn from.
    pub conditions: ConditionsSpec,
    /// The sensors of the episode.
    pub sensors: Sensors,
    /// The actuator fault (docs/model.md §7.1).
    pub fault: FaultSpec,
    /// The transport delay (whole control steps) (docs/model.md §7.1).
    pub delay_steps: u32,
    /// The attitude reference of an attitude-task episode (`attitude.rs`); `None` on the rate
    /// task.
    #[serde(default)]
    pub attitude: Option<AttitudeSpec>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            severity: Severity::Nominal,
            shift: ShiftSpec::none(),
            reference: ReferenceSpec::default(),
            initial: InitialCondition::default(),
            uncertainty: Uncertainty::default(),
            episode_seed: 0,
            initial_angles_deg: [2.0, 0.0, 0.0],
            conditions: ConditionsSpec::Named(ConditionSet::Ideal),
            sensors: Sensors::default(),
            fault: FaultSpec::none(),
            delay_steps: 0,
            attitude: None,
        }
    }
}

fn uniform<R: Rng>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

fn pick<R: Rng>(rng: &mut R, weights: &[f64]) -> usize {
    let total: f64 = weights.iter().sum();
    let mut x = rng.random::<f64>() * total;
    for (i, w) in weights.iter().enumerate() {
        if x < *w {
            return i;
        }
        x -= w;
    }
    weights.iter().rposition(|w| *w > 0.0).unwrap_or(0)
}

/// Resolves `opts` against `dist`, drawing every missing value from `rng` in a fixed order (every
/// draw is made whether or not the option is given, so that the stream does not depend on which
/// options were given), section by section: severity, shift, reference, conditions (with the
/// episode seed), then the fault and the delay and the attitude reference from generators
/// seeded by the episode seed. Validates the result.
pub fn resolve<R: Rng + RngCore>(
    opts: &ScenarioOptions,
    dist: &ScenarioDistribution,
    rng: &mut R,
) -> Result<Scenario, SimError> {
    let severity = resolve_severity(opts, dist, rng);
    let shift = resolve_shift(opts, dist, severity, rng)?;
    let reference = resolve_reference(opts, dist, rng)?;
    check_task_options(opts, dist.task)?;
    let c = resolve_conditions(opts, dist, rng)?;
    let episode_seed = opts.episode_seed.unwrap_or(c.drawn_seed);
    let (fault, delay_steps) = resolve_fault(opts, dist, episode_seed)?;
    let attitude = resolve_attitude(opts, dist.task, &c, episode_seed)?;
    Ok(Scenario {
        severity,
        shift,
        reference,
        initial: c.initial,
        uncertainty: c.uncertainty,
        episode_seed,
        initial_angles_deg: c.angles_deg,
        conditions: c.set,
        sensors: c.sensors,
        fault,
        delay_steps,
        attitude,
    })
}

/// The severity of the episode: given, else drawn by `severity_weights` when the distribution
/// has them, else the distribution's (the draw is made in every case).
fn resolve_severity<R: Rng + RngCore>(
    opts: &ScenarioOptions,
    dist: &ScenarioDistribution,
    rng: &mut R,
) -> Severity {
    let drawn_severity = Severity::ALL[pick(rng, &dist.severity_weights.unwrap_or([1.0; 4]))];
    let default_severity = if dist.severity_weights.is_some() {
        drawn_severity
    } else {
        dist.severity
    };
    opts.severity.unwrap_or(default_severity)
}

/// The shift of the episode (docs/benchmark.md §3): none at the nominal severity, else a drawn
/// profile with a vector within the severity's bounds and the ranges of [`SHIFT_DRAWS`].
fn resolve_shift<R: Rng + RngCore>(
    opts: &ScenarioOptions,
    dist: &ScenarioDistribution,
    severity: Severity,
    rng: &mut R,
) -> Result<ShiftSpec, SimError> {
    let d = SHIFT_DRAWS;
    let drawn_kind = d.profiles[pick(rng, &dist.profile_weights)];
    let bounds = severity.shift_bounds_m();
    let drawn_vec: [f64; 3] = std::array::from_fn(|i| uniform(rng, -bounds[i], bounds[i]));
    let [o0, o1] = d.onset_s;
    let drawn_onset = uniform(rng, o0, o1);
    let [r0, r1] = d.ramp_time_s;
    let drawn_ramp = uniform(rng, r0, r1);
    let [f0, f1] = d.frequency_hz;
    let drawn_freq = uniform(rng, f0, f1);
    let default_kind = if severity == Severity::Nominal {
        ShiftProfileKind::None
    } else {
        drawn_kind
    };
    let kind = opts.shift.profile.unwrap_or(default_kind);
    let vector = if kind == ShiftProfileKind::None {
        opts.shift.vector_m.unwrap_or([0.0; 3])
    } else {
        opts.shift.vector_m.unwrap_or(drawn_vec)
    };
    let shift = ShiftSpec {
        kind,
        vector_m: Vector3::from(vector),
        onset_s: opts.shift.onset_s.unwrap_or(drawn_onset),
        ramp_time_s: opts.shift.ramp_time_s.unwrap_or(drawn_ramp),
        frequency_hz: opts.shift.frequency_hz.unwrap_or(drawn_freq),
    };
    shift.validate()?;
    Ok(shift)
}

/// The rate reference of the episode (docs/benchmark.md §1; the zero reference on the attitude
/// task, whose draws are made all the same).
fn resolve_reference<R: Rng + RngCore>(
    opts: &ScenarioOptions,
    dist: &ScenarioDistribution,
    rng: &mut R,
) -> Result<ReferenceSpec, SimError> {
    let drawn_rkind = ReferenceKind::ALL[pick(rng, &dist.reference_weights)];
    let rkind = match dist.task {
        Task::Rate => opts.reference.kind.unwrap_or(drawn_rkind),
        Task::Attitude => ReferenceKind::Zero,
    };
    let [f_lo, f_hi] = dist.reference_frequency_hz;
    let drawn_f: [f64; 3] = std::array::from_fn(|_| uniform(rng, f_lo, f_hi));
    let frequency = opts.reference.frequency_hz.unwrap_or(drawn_f);
    let [a0, a1] = REFERENCE_DRAWS.amplitude_fraction;
    let fraction: [f64; 3] = std::array::from_fn(|_| uniform(rng, a0, a1));
    // **choice**: a drawn sine starts at ω_ref(0) = 0 (phase 0 or π, i.e. a random initial
    // direction), so that the reference is continuous with the trimmed initial state ω = 0 and
    // the tracking error measures the shift's effect rather than an initial reference step.
    // A square wave starts continuous through its filter, so its phase is uniform.
    let phase_u: [f64; 3] = std::array::from_fn(|_| rng.random::<f64>());
    let drawn_phase: [f64; 3] = std::array::from_fn(|i| match rkind {
        ReferenceKind::Sine => {
            if phase_u[i] < 0.5 {
                0.0
            } else {
                std::f64::consts::PI
            }
        }
        _ => 2.0 * std::f64::consts::PI * phase_u[i],
    });
    let drawn_amp: [f64; 3] = std::array::from_fn(|i| {
        let cap = reference::max_amplitude_deg_s(rkind, i, frequency[i].max(1e-9));
        fraction[i] * dist.reference_amplitude_deg_s[i].min(cap)
    });
    let reference = match dist.task {
        Task::Rate => ReferenceSpec {
            kind: rkind,
            amplitude_deg_s: opts.reference.amplitude_deg_s.unwrap_or(drawn_amp),
            frequency_hz: frequency,
            phase_rad: opts.reference.phase_rad.unwrap_or(drawn_phase),
        },
        Task::Attitude => ReferenceSpec::default(),
    };
    reference.validate()?;
    Ok(reference)
}

/// What the condition set of an episode gives (docs/benchmark.md §2), with the drawn episode
/// seed that its stream carries.
struct ResolvedConditions {
    set: ConditionsSpec,
    initial: InitialCondition,
    angles_deg: [f64; 3],
    uncertainty: Uncertainty,
    sensors: Sensors,
    drawn_seed: u64,
}

/// The initial condition, the model error and the sensors of the episode from its condition
/// set (the episode seed is drawn between the set's early and late draws: version-1 stream
/// positions).
fn resolve_conditions<R: Rng + RngCore>(
    opts: &ScenarioOptions,
    dist: &ScenarioDistribution,
    rng: &mut R,
) -> Result<ResolvedConditions, SimError> {
    let set = opts.conditions.unwrap_or(dist.conditions);
    let cond = dist.conditions_of(&set);
    cond.validate()?;
    let mut drawn = cond.draw(rng);
    // (version-1 stream positions: the episode seed follows; β0, μ0 and the biases after it)
    let drawn_seed = rng.next_u64();
    cond.draw_late(rng, &mut drawn);
    let altitude_m = opts.initial.altitude_m.unwrap_or(drawn.altitude_m);
    let angles_deg = [
        opts.initial.alpha_deg.unwrap_or(drawn.alpha_deg),
        opts.initial.beta_deg.unwrap_or(drawn.beta_deg),
        opts.initial.bank_deg.unwrap_or(drawn.bank_deg),
    ];
    let initial = InitialCondition {
        altitude_m,
        airspeed_m_s: opts
            .initial
            .velocity_m_s
            .unwrap_or_else(|| drawn.airspeed_at(&cond.speed, altitude_m)),
        alpha_rad: angles_deg[0] * DEG,
        beta_rad: angles_deg[1] * DEG,
        mu_rad: angles_deg[2] * DEG,
        ..InitialCondition::default()
    };
    initial.validate()?;
    check_initial_in_envelope(&initial)?;
    let uncertainty = Uncertainty {
        aero_scale: opts.uncertainty.aero_scale.unwrap_or(drawn.aero_scale),
        density_scale: opts
            .uncertainty
            .density_scale
            .unwrap_or(drawn.density_scale),
    };
    let spec = cond.sensors;
    let sensors = Sensors {
        rate_noise_deg_s: opts
            .sensors
            .rate_noise_deg_s
            .unwrap_or(spec.rate_noise_deg_s),
        rate_bias_deg_s: opts
            .sensors
            .rate_bias_deg_s
            .unwrap_or(drawn.rate_bias_deg_s),
        angle_noise_deg: opts.sensors.angle_noise_deg.unwrap_or(spec.angle_noise_deg),
        airspeed_noise_m_s: opts
            .sensors
            .airspeed_noise_m_s
            .unwrap_or(spec.airspeed_noise_m_s),
        altitude_noise_m: opts
            .sensors
            .altitude_noise_m
            .unwrap_or(spec.altitude_noise_m),
    };
    sensors.validate()?;
    Ok(ResolvedConditions {
        set,
        initial,
        angles_deg,
        uncertainty,
        sensors,
        drawn_seed,
    })
}

/// The attitude reference of the episode (none on the rate task): drawn from the episode seed,
/// its α levels kept where the vehicle trims.
fn resolve_attitude(
    opts: &ScenarioOptions,
    task: Task,
    c: &ResolvedConditions,
    episode_seed: u64,
) -> Result<Option<AttitudeSpec>, SimError> {
    if task == Task::Rate {
        return Ok(None);
    }
    let vehicle = crate::physics::vehicle::Vehicle::default();
    let trims = |alpha_deg: f64| {
        let ic = InitialCondition {
            alpha_rad: alpha_deg * DEG,
            ..c.initial
        };
        crate::physics::trim::trim_elevator(&ic.state(&Vector3::zeros()), &vehicle, &c.uncertainty)
            .is_ok()
    };
    Ok(Some(attitude::resolve(
        &opts.attitude,
        c.angles_deg[0],
        episode_seed,
        &attitude::KIND_WEIGHTS,
        trims,
    )?))
}

/// `Ok` unless `opts` give a reference of the other task: a rate reference (other than
/// `zero`) on the attitude task, or an attitude reference on the rate task.
fn check_task_options(opts: &ScenarioOptions, task: Task) -> Result<(), SimError> {
    match task {
        Task::Rate if opts.attitude.any() => Err(SimError::invalid(
            "reference",
            "an attitude reference (times, levels) applies to the attitude task only \
             (HSVCentroidAttitude-v0)",
        )),
        Task::Attitude
            if opts
                .reference
                .kind
                .is_some_and(|k| k != ReferenceKind::Zero) =>
        {
            Err(SimError::invalid(
                "reference",
                "the attitude task has no rate reference; give its angle reference \
                 (kind step, sine or hold)",
            ))
        }
        _ => Ok(()),
    }
}

/// The fault and the delay of an episode (docs/benchmark.md §3.2): every value is drawn, in a
/// fixed order, from the episode's fault generator (seeded from `episode_seed`, so that the env
/// generator's stream is the one of an env without faults), and the options take precedence.
/// Parameters that do not apply to the kind take their defaults; one given explicitly with
/// an explicit kind, at another value than its default, is an error naming it.
fn resolve_fault(
    opts: &ScenarioOptions,
    dist: &ScenarioDistribution,
    episode_seed: u64,
) -> Result<(FaultSpec, u32), SimError> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(episode_seed ^ FAULT_SEED_MIX);
    let b = FAULT_BOUNDS;
    let drawn_kind = FaultKind::ALL[pick(&mut rng, &dist.fault_weights)];
    let kind = opts.fault.kind.unwrap_or(drawn_kind);
    let surface_weights = match kind {
        FaultKind::None => [1.0; 3],
        k => b.surface_weights[k as usize - 1],
    };
    let drawn_surface = Surface::ALL[pick(&mut rng, &surface_weights)];
    let drawn_onset = uniform(&mut rng, b.onset_s[0], b.onset_s[1]);
    let drawn_lambda = uniform(&mut rng, b.effectiveness[0], b.effectiveness[1]);
    let drawn_offset = uniform(&mut rng, b.offset_deg[0], b.offset_deg[1]);
    let drawn_rho = uniform(&mut rng, b.rate_factor[0], b.rate_factor[1]);
    let [d0, d1] = dist.delay_steps;
    let span = (d1 - d0 + 1) as f64;
    let drawn_delay = (d0 + (rng.random::<f64>() * span) as u32).min(d1);
    let raw = FaultSpec {
        kind,
        surface: opts.fault.surface.unwrap_or(drawn_surface),
        onset_s: opts.fault.onset_s.unwrap_or(drawn_onset),
        effectiveness: opts.fault.effectiveness.unwrap_or(drawn_lambda),
        offset_deg: opts.fault.offset_deg.unwrap_or(drawn_offset),
        rate_factor: opts.fault.rate_factor.unwrap_or(drawn_rho),
    };
    raw.validate()?;
    if let Some(kind) = opts.fault.kind {
        check_fault_params(&given_fault_of(kind, opts))?;
    }
    let delay = opts.delay_steps.unwrap_or(drawn_delay);
    fault::validate_delay(delay)?;
    Ok((raw.normalized(), delay))
}

/// The fault the options give with kind `kind`, every parameter left out at its default
/// ([`FaultSpec::none`]).
fn given_fault_of(kind: FaultKind, opts: &ScenarioOptions) -> FaultSpec {
    let d = FaultSpec::none();
    FaultSpec {
        kind,
        surface: opts.fault.surface.unwrap_or(d.surface),
        onset_s: opts.fault.onset_s.unwrap_or(d.onset_s),
        effectiveness: opts.fault.effectiveness.unwrap_or(d.effectiveness),
        offset_deg: opts.fault.offset_deg.unwrap_or(d.offset_deg),
        rate_factor: opts.fault.rate_factor.unwrap_or(d.rate_factor),
    }
}

/// `Ok` unless a parameter that does not apply to the fault's kind holds another value than
/// its default (an error naming it).
fn check_fault_params(given: &FaultSpec) -> Result<(), SimError> {
    for p in FaultParam::ALL {
        if !p.applies_to(given.kind) && !given.is_default(p) {
            return Err(SimError::invalid(
                format!("fault.{}", p.key()),
                format!(
                    "does not apply to kind {:?}; leave it out or give its default",
                    given.kind.name()
                ),
            ));
        }
    }
    Ok(())
}

/// The fault that the options' `fault` section gives with nothing drawn (a `Simulator`'s, in
/// the form of the env's reset option): the kind `none` unless given, every parameter left out
/// at its default, checked as [`resolve`] checks an episode's (ranges, and no parameter that
/// does not apply to the kind).
pub fn given_fault(opts: &ScenarioOptions) -> Result<FaultSpec, SimError> {
    let given = given_fault_of(opts.fault.kind.unwrap_or(FaultKind::None), opts);
    given.validate()?;
    check_fault_params(&given)?;
    Ok(given.normalized())
}

/// Lowest initial angle of attack (rad) accepted: the envelope's −4° would be, but below about
/// −2.5° the symmetric elevon cannot trim the vehicle within ±20° (the trim of docs/model.md §7
/// fails at −4° at every condition, at −3° at some); −2° trims at every condition of both sets.
pub const INITIAL_ALPHA_MIN_RAD: f64 = -2.0 * DEG;

/// `Ok` if a reset can start an episode anywhere in the condition set `c`: at each of its 128
/// corners (h0, the speed, α0, β0 and μ0 at both ends of their ranges, the six aero factors
/// together and the density factor at both ends) the initial condition is inside the envelope
/// (docs/model.md §8: Mach in [4, 24] among others) and the trim exists (trim.rs). A set accepted
/// here cannot fail a later reset inside a training run (the check of every surface that takes
/// a set: the constructor, `set_conditions`, a curriculum stage, an oversampled band). The
/// ranges are checked first ([`Conditions::validate`]).
pub fn check_conditions_feasible(c: &Conditions) -> Result<(), SimError> {
    use super::conditions::SpeedRange;
    c.validate()?;
    let vehicle = crate::physics::vehicle::Vehicle::default();
    let (speeds, mach) = match c.speed {
        SpeedRange::Mach(r) => (r, true),
        SpeedRange::Airspeed(r) => (r, false),
    };
    for corner in 0..128u32 {
        let end = |bit: u32, r: [f64; 2]| r[((corner >> bit) & 1) as usize];
        let h = end(0, c.altitude_m);
        let speed = end(1, speeds);
        let v = if mach {
            speed * crate::physics::atmosphere::ussa76(h).speed_of_sound_m_s
        } else {
            speed
        };
        let (alpha, beta, bank) = (end(2, c.alpha_deg), end(3, c.beta_deg), end(4, c.bank_deg));
        let unc = Uncertainty {
            aero_scale: [end(5, c.aero_factor); 6],
            density_scale: end(6, c.density_factor),
        };
        let ic = InitialCondition {
            altitude_m: h,
            airspeed_m_s: v,
            alpha_rad: alpha * DEG,
            beta_rad: beta * DEG,
            mu_rad: bank * DEG,
            ..InitialCondition::default()
        };
        let at = || {
            format!(
                "no episode can start at the corner h0 = {h} m, {} = {speed}, alpha = {alpha}°, \
                 beta = {beta}°, bank = {bank}°, aero factor {}, density factor {}",
                if mach { "Mach" } else { "airspeed" },
                unc.aero_scale[0],
                unc.density_scale
            )
        };
        ic.validate()
            .and_then(|_| check_initial_in_envelope(&ic))
            .and_then(|_| {
                crate::physics::trim::trim_elevator(&ic.state(&Vector3::zeros()), &vehicle, &unc)
            })
            .map_err(|e| SimError::invalid("conditions", format!("{}: {e}", at())))?;
    }
    Ok(())
}

fn check_initial_in_envelope(ic: &InitialCondition) -> Result<(), SimError> {
    use crate::physics::envelope as e;
    if !(e::ALTITUDE_MIN_M..=e::ALTITUDE_MAX_M).contains(&ic.altitude_m) {
        return Err(SimError::invalid(
            "initial.altitude",
            "must be in [20 000, 60 000] m (docs/model.md §8)",
        ));
    }
    if !(INITIAL_ALPHA_MIN_RAD..=e::ALPHA_MAX_RAD).contains(&ic.alpha_rad) {
        return Err(SimError::invalid(
            "initial.alpha",
            "must be in [-2, 12] deg (the envelope of docs/model.md §8 is [-4, 12] deg; below -2 \
             deg the elevons cannot trim the vehicle within their 20 deg limit)",
        ));
    }
    if ic.beta_rad.abs() > e::BETA_MAX_RAD {
        return Err(SimError::invalid(
            "initial.beta",
            "must be in [-5, 5] deg (docs/model.md §8)",
        ));
    }
    if ic.mu_rad.abs() > 80.0 * DEG {
        return Err(SimError::invalid(
            "initial.bank",
            "must be in [-80, 80] deg",
        ));
    }
    let mach =
        ic.airspeed_m_s / crate::physics::atmosphere::ussa76(ic.altitude_m).speed_of_sound_m_s;
    if !(e::MACH_MIN..=e::MACH_MAX).contains(&mach) {
        return Err(SimError::invalid(
            "initial.velocity",
            format!("gives Mach {mach:.2}, outside [4, 24] (docs/model.md §8)"),
        ));
    }
    Ok(())
}
