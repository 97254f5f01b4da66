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
//! generator state and the explicit options.

use nalgebra::Vector3;
use rand::{Rng, RngCore};

use super::conditions::{ConditionSet, Conditions};
use super::reference::{self, ReferenceKind, ReferenceSpec};
use crate::dynamics::Uncertainty;
use crate::error::SimError;
use crate::sensors::Sensors;
use crate::shift::{ShiftProfileKind, ShiftSpec};
use crate::simulator::InitialCondition;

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

    /// Bounds [|Δx|, |Δy|, |Δz|] of the shift (m).
    pub fn shift_bounds_m(self) -> [f64; 3] {
        match self {
            Severity::Nominal => [0.0, 0.0, 0.0],
            Severity::Mild => [0.3, 0.05, 0.05],
            Severity::Moderate => [0.6, 0.15, 0.15],
            Severity::Severe => [1.0, 0.3, 0.3],
        }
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
    /// The condition set when the options name none (docs/benchmark.md §2).
    pub conditions: ConditionSet,
    /// Override of the set's aerodynamic error: each factor is 1 + U(−u, u) (`None`: the set's).
    pub aero_uncertainty: Option<f64>,
    /// Override of the set's density error: factor 1 + U(−u, u) (`None`: the set's).
    pub density_uncertainty: Option<f64>,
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
            conditions: ConditionSet::Realistic,
            aero_uncertainty: None,
            density_uncertainty: None,
        }
    }
}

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
        check_weights("profile_weights", &self.profile_weights)?;
        if let Some(w) = &self.severity_weights {
            check_weights("severity_weights", w)?;
        }
        check_weights("reference_weights", &self.reference_weights)?;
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
        Ok(())
    }

    /// The parameters of condition set `set` with this distribution's overrides.
    pub fn conditions_of(&self, set: ConditionSet) -> Conditions {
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

/// Explicit reset options; `None` means "draw it".
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ScenarioOptions {
    pub severity: Option<Severity>,
    pub shift_profile: Option<ShiftProfileKind>,
    /// (m)
    pub shift_vector_m: Option<[f64; 3]>,
    /// (s)
    pub shift_onset_s: Option<f64>,
    /// (s)
    pub shift_ramp_time_s: Option<f64>,
    /// (Hz)
    pub shift_frequency_hz: Option<f64>,
    pub reference_kind: Option<ReferenceKind>,
    /// (deg/s)
    pub reference_amplitude_deg_s: Option<[f64; 3]>,
    /// (Hz)
    pub reference_frequency_hz: Option<[f64; 3]>,
    /// (rad)
    pub reference_phase_rad: Option<[f64; 3]>,
    /// (m)
    pub initial_altitude_m: Option<f64>,
    /// (m/s)
    pub initial_velocity_m_s: Option<f64>,
    /// (deg)
    pub initial_alpha_deg: Option<f64>,
    /// (deg)
    pub initial_beta_deg: Option<f64>,
    /// (deg)
    pub initial_bank_deg: Option<f64>,
    /// Factors on [CL, CD, CY, Cl, Cm, Cn].
    pub aero_scale: Option<[f64; 6]>,
    pub density_scale: Option<f64>,
    /// Seed of the episode's own generator (random shift jumps, sensor and observation noise).
    pub episode_seed: Option<u64>,
    /// The condition set of the episode (draws every value below that is not given).
    pub conditions: Option<ConditionSet>,
    /// σ of the rate-gyro noise (deg/s).
    pub sensor_rate_noise_deg_s: Option<f64>,
    /// Gyro bias per axis (deg/s).
    pub sensor_rate_bias_deg_s: Option<[f64; 3]>,
    /// σ of the α, β, μ noise (deg).
    pub sensor_angle_noise_deg: Option<f64>,
    /// σ of the airspeed noise (m/s).
    pub sensor_airspeed_noise_m_s: Option<f64>,
    /// σ of the altitude noise (m).
    pub sensor_altitude_noise_m: Option<f64>,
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
    pub conditions: ConditionSet,
    /// The sensors of the episode.
    pub sensors: Sensors,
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
            conditions: ConditionSet::Ideal,
            sensors: Sensors::default(),
        }
    }
}

impl Scenario {
    /// The options that replay this scenario exactly.
    pub fn to_options(&self) -> ScenarioOptions {
        ScenarioOptions {
            severity: Some(self.severity),
            shift_profile: Some(self.shift.kind),
            shift_vector_m: Some(self.shift.vector_m.into()),
            shift_onset_s: Some(self.shift.onset_s),
            shift_ramp_time_s: Some(self.shift.ramp_time_s),
            shift_frequency_hz: Some(self.shift.frequency_hz),
            reference_kind: Some(self.reference.kind),
            reference_amplitude_deg_s: Some(self.reference.amplitude_deg_s),
            reference_frequency_hz: Some(self.reference.frequency_hz),
            reference_phase_rad: Some(self.reference.phase_rad),
            initial_altitude_m: Some(self.initial.altitude_m),
            initial_velocity_m_s: Some(self.initial.airspeed_m_s),
            initial_alpha_deg: Some(self.initial_angles_deg[0]),
            initial_beta_deg: Some(self.initial_angles_deg[1]),
            initial_bank_deg: Some(self.initial_angles_deg[2]),
            aero_scale: Some(self.uncertainty.aero_scale),
            density_scale: Some(self.uncertainty.density_scale),
            episode_seed: Some(self.episode_seed),
            conditions: Some(self.conditions),
            sensor_rate_noise_deg_s: Some(self.sensors.rate_noise_deg_s),
            sensor_rate_bias_deg_s: Some(self.sensors.rate_bias_deg_s),
            sensor_angle_noise_deg: Some(self.sensors.angle_noise_deg),
            sensor_airspeed_noise_m_s: Some(self.sensors.airspeed_noise_m_s),
            sensor_altitude_noise_m: Some(self.sensors.altitude_noise_m),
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
/// options were given). Validates the result.
pub fn resolve<R: Rng + RngCore>(
    opts: &ScenarioOptions,
    dist: &ScenarioDistribution,
    rng: &mut R,
) -> Result<Scenario, SimError> {
    let drawn_severity = Severity::ALL[pick(rng, &dist.severity_weights.unwrap_or([1.0; 4]))];
    let default_severity = if dist.severity_weights.is_some() {
        drawn_severity
    } else {
        dist.severity
    };
    let severity = opts.severity.unwrap_or(default_severity);
    // --- shift (docs/benchmark.md §3)
    let kinds = [
        ShiftProfileKind::Step,
        ShiftProfileKind::Ramp,
        ShiftProfileKind::Sine,
        ShiftProfileKind::Random,
    ];
    let drawn_kind = kinds[pick(rng, &dist.profile_weights)];
    let bounds = severity.shift_bounds_m();
    let drawn_vec: [f64; 3] = std::array::from_fn(|i| uniform(rng, -bounds[i], bounds[i]));
    let drawn_onset = uniform(rng, 1.0, 6.0);
    let drawn_ramp = uniform(rng, 0.5, 3.0);
    let drawn_freq = uniform(rng, 0.1, 1.0);
    let default_kind = if severity == Severity::Nominal {
        ShiftProfileKind::None
    } else {
        drawn_kind
    };
    let kind = opts.shift_profile.unwrap_or(default_kind);
    let vector = if kind == ShiftProfileKind::None {
        opts.shift_vector_m.unwrap_or([0.0; 3])
    } else {
        opts.shift_vector_m.unwrap_or(drawn_vec)
    };
    let shift = ShiftSpec {
        kind,
        vector_m: Vector3::from(vector),
        onset_s: opts.shift_onset_s.unwrap_or(drawn_onset),
        ramp_time_s: opts.shift_ramp_time_s.unwrap_or(drawn_ramp),
        frequency_hz: opts.shift_frequency_hz.unwrap_or(drawn_freq),
    };
    shift.validate()?;
    // --- reference (docs/benchmark.md §1)
    let rkinds = ReferenceKind::ALL;
    let drawn_rkind = rkinds[pick(rng, &dist.reference_weights)];
    let rkind = opts.reference_kind.unwrap_or(drawn_rkind);
    let [f_lo, f_hi] = dist.reference_frequency_hz;
    let drawn_f: [f64; 3] = std::array::from_fn(|_| uniform(rng, f_lo, f_hi));
    let frequency = opts.reference_frequency_hz.unwrap_or(drawn_f);
    let fraction: [f64; 3] = std::array::from_fn(|_| uniform(rng, 0.3, 1.0));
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
    let reference = ReferenceSpec {
        kind: rkind,
        amplitude_deg_s: opts.reference_amplitude_deg_s.unwrap_or(drawn_amp),
        frequency_hz: frequency,
        phase_rad: opts.reference_phase_rad.unwrap_or(drawn_phase),
    };
    reference.validate()?;
    // --- conditions (docs/benchmark.md §2): initial condition, model error, sensors
    let set = opts.conditions.unwrap_or(dist.conditions);
    let cond = dist.conditions_of(set);
    let mut drawn = cond.draw(rng);
    // (version-1 stream positions: the episode seed follows; β0, μ0 and the biases after it)
    let drawn_seed = rng.next_u64();
    cond.draw_late(rng, &mut drawn);
    let altitude_m = opts.initial_altitude_m.unwrap_or(drawn.altitude_m);
    let angles_deg = [
        opts.initial_alpha_deg.unwrap_or(drawn.alpha_deg),
        opts.initial_beta_deg.unwrap_or(drawn.beta_deg),
        opts.initial_bank_deg.unwrap_or(drawn.bank_deg),
    ];
    let initial = InitialCondition {
        altitude_m,
        airspeed_m_s: opts
            .initial_velocity_m_s
            .unwrap_or_else(|| drawn.airspeed_at(&cond.speed, altitude_m)),
        alpha_rad: angles_deg[0] * DEG,
        beta_rad: angles_deg[1] * DEG,
        mu_rad: angles_deg[2] * DEG,
        ..InitialCondition::default()
    };
    initial.validate()?;
    check_initial_in_envelope(&initial)?;
    let uncertainty = Uncertainty {
        aero_scale: opts.aero_scale.unwrap_or(drawn.aero_scale),
        density_scale: opts.density_scale.unwrap_or(drawn.density_scale),
    };
    let spec = cond.sensors;
    let sensors = Sensors {
        rate_noise_deg_s: opts
            .sensor_rate_noise_deg_s
            .unwrap_or(spec.rate_noise_deg_s),
        rate_bias_deg_s: opts.sensor_rate_bias_deg_s.unwrap_or(drawn.rate_bias_deg_s),
        angle_noise_deg: opts.sensor_angle_noise_deg.unwrap_or(spec.angle_noise_deg),
        airspeed_noise_m_s: opts
            .sensor_airspeed_noise_m_s
            .unwrap_or(spec.airspeed_noise_m_s),
        altitude_noise_m: opts
            .sensor_altitude_noise_m
            .unwrap_or(spec.altitude_noise_m),
    };
    sensors.validate()?;
    Ok(Scenario {
        severity,
        shift,
        reference,
        initial,
        uncertainty,
        episode_seed: opts.episode_seed.unwrap_or(drawn_seed),
        initial_angles_deg: angles_deg,
        conditions: set,
        sensors,
    })
}

fn check_initial_in_envelope(ic: &InitialCondition) -> Result<(), SimError> {
    use crate::envelope as e;
    if !(e::ALTITUDE_MIN_M..=e::ALTITUDE_MAX_M).contains(&ic.altitude_m) {
        return Err(SimError::invalid(
            "initial.altitude",
            "must be in [20 000, 60 000] m (docs/model.md §8)",
        ));
    }
    if !(e::ALPHA_MIN_RAD..=e::ALPHA_MAX_RAD).contains(&ic.alpha_rad) {
        return Err(SimError::invalid(
            "initial.alpha",
            "must be in [-4, 12] deg (docs/model.md §8)",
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
    let mach = ic.airspeed_m_s / crate::atmosphere::ussa76(ic.altitude_m).speed_of_sound_m_s;
    if !(e::MACH_MIN..=e::MACH_MAX).contains(&mach) {
        return Err(SimError::invalid(
            "initial.velocity",
            format!("gives Mach {mach:.2}, outside [4, 24] (docs/model.md §8)"),
        ));
    }
    Ok(())
}
