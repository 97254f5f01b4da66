//! The keys of `reset(options=...)` ([`ScenarioOptions`]), keyed by (section, key), with the
//! resolved value each reports in `info["scenario"]`; the attitude task's reference options.
//!
//! An entry is the one place an option is named: its (section, key) is the key of the nested
//! dicts that cross the seam (`reset(options=...)` and `info["scenario"]`, read and written by
//! the Python binding through this table), its setter the field of the section struct it
//! stores into. A test of the contract checks that every field of every section struct has
//! exactly one entry here and every entry one field.

use super::*;

/// One key of `reset(options=...)`.
pub struct ResetOption {
    /// The section (`"shift"`, …) or `""` for a top-level key.
    pub section: &'static str,
    pub key: &'static str,
    pub kind: Kind,
    pub unit: &'static str,
    pub doc: &'static str,
    /// Stores a value already converted to `kind`.
    pub set: fn(&mut ScenarioOptions, &Value),
    /// The value of a resolved scenario (what `info["scenario"]` reports).
    pub get: fn(&Scenario) -> Value,
}

impl ResetOption {
    /// `section.key`, or `key` at the top level: the name errors use.
    pub fn display(&self) -> String {
        if self.section.is_empty() {
            self.key.to_string()
        } else {
            format!("{}.{}", self.section, self.key)
        }
    }
}

/// Every key of `reset(options=...)`, in the order of `info["scenario"]`: the severity, the
/// sections, then the other top-level keys (the documentation groups the top-level keys first).
pub const RESET_OPTIONS: &[ResetOption] = &[
    ResetOption {
        section: "",
        key: "severity",
        kind: Kind::Choice(&Severity::NAMES),
        unit: "",
        doc: "severity of this episode",
        set: |o, v| o.severity = Severity::parse(v.str()).ok(),
        get: |s| Value::Str(s.severity.name().into()),
    },
    ResetOption {
        section: "shift",
        key: "profile",
        kind: Kind::Choice(&ShiftProfileKind::NAMES),
        unit: "",
        doc: "time law of the shift",
        set: |o, v| o.shift.profile = ShiftProfileKind::parse(v.str()).ok(),
        get: |s| Value::Str(s.shift.kind.name().into()),
    },
    ResetOption {
        section: "shift",
        key: "vector",
        kind: Kind::Floats(3),
        unit: "m",
        doc: "shift vector [dx, dy, dz], abs(dx) <= 2, abs(dy) and abs(dz) <= 0.5",
        set: |o, v| o.shift.vector_m = Some(v.array()),
        get: |s| Value::Floats(s.shift.vector_m.iter().copied().collect()),
    },
    ResetOption {
        section: "shift",
        key: "onset",
        kind: Kind::Float,
        unit: "s",
        doc: "onset time, in [0, 1e5]",
        set: |o, v| o.shift.onset_s = Some(v.f64()),
        get: |s| Value::Float(s.shift.onset_s),
    },
    ResetOption {
        section: "shift",
        key: "ramp_time",
        kind: Kind::Float,
        unit: "s",
        doc: "ramp duration, in (0, 1e5]",
        set: |o, v| o.shift.ramp_time_s = Some(v.f64()),
        get: |s| Value::Float(s.shift.ramp_time_s),
    },
    ResetOption {
        section: "shift",
        key: "frequency",
        kind: Kind::Float,
        unit: "Hz",
        doc: "sine frequency and mean jump rate of random, in (0, 50]",
        set: |o, v| o.shift.frequency_hz = Some(v.f64()),
        get: |s| Value::Float(s.shift.frequency_hz),
    },
    ResetOption {
        section: "reference",
        key: "kind",
        kind: Kind::Choice(&ReferenceKind::NAMES),
        unit: "",
        doc: "shape of the rate reference",
        set: |o, v| o.reference.kind = ReferenceKind::parse(v.str()).ok(),
        get: |s| Value::Str(s.reference.kind.name().into()),
    },
    ResetOption {
        section: "reference",
        key: "amplitude",
        kind: Kind::Floats(3),
        unit: "deg/s",
        doc: "amplitude per axis (excursion caps: bank 10, alpha 3, beta 2 deg)",
        set: |o, v| o.reference.amplitude_deg_s = Some(v.array()),
        get: |s| Value::Floats(s.reference.amplitude_deg_s.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "frequency",
        kind: Kind::Floats(3),
        unit: "Hz",
        doc: "frequency per axis, in [0.01, 5]",
        set: |o, v| o.reference.frequency_hz = Some(v.array()),
        get: |s| Value::Floats(s.reference.frequency_hz.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "phase",
        kind: Kind::Floats(3),
        unit: "rad",
        doc: "phase per axis, finite",
        set: |o, v| o.reference.phase_rad = Some(v.array()),
        get: |s| Value::Floats(s.reference.phase_rad.to_vec()),
    },
    ResetOption {
        section: "initial",
        key: "altitude",
        kind: Kind::Float,
        unit: "m",
        doc: "initial altitude, in [20 000, 60 000]",
        set: |o, v| o.initial.altitude_m = Some(v.f64()),
        get: |s| Value::Float(s.initial.altitude_m),
    },
    ResetOption {
        section: "initial",
        key: "velocity",
        kind: Kind::Float,
        unit: "m/s",
        doc: "initial airspeed (Mach in [4, 24])",
        set: |o, v| o.initial.velocity_m_s = Some(v.f64()),
        get: |s| Value::Float(s.initial.airspeed_m_s),
    },
    ResetOption {
        section: "initial",
        key: "alpha",
        kind: Kind::Float,
        unit: "deg",
        doc: "initial angle of attack, in [-2, 12] (the elevons cannot trim below -2)",
        set: |o, v| o.initial.alpha_deg = Some(v.f64()),
        get: |s| Value::Float(s.initial_angles_deg[0]),
    },
    ResetOption {
        section: "initial",
        key: "beta",
        kind: Kind::Float,
        unit: "deg",
        doc: "initial sideslip, in [-5, 5]",
        set: |o, v| o.initial.beta_deg = Some(v.f64()),
        get: |s| Value::Float(s.initial_angles_deg[1]),
    },
    ResetOption {
        section: "initial",
        key: "bank",
        kind: Kind::Float,
        unit: "deg",
        doc: "initial bank angle, in [-80, 80]",
        set: |o, v| o.initial.bank_deg = Some(v.f64()),
        get: |s| Value::Float(s.initial_angles_deg[2]),
    },
    ResetOption {
        section: "uncertainty",
        key: "aero",
        kind: Kind::Floats(6),
        unit: "",
        doc: "factors on CL, CD, CY, Cl, Cm, Cn, each in [0.1, 2]",
        set: |o, v| o.uncertainty.aero_scale = Some(v.array()),
        get: |s| Value::Floats(s.uncertainty.aero_scale.to_vec()),
    },
    ResetOption {
        section: "uncertainty",
        key: "density",
        kind: Kind::Float,
        unit: "",
        doc: "factor on the USSA-76 density, in [0.1, 2]",
        set: |o, v| o.uncertainty.density_scale = Some(v.f64()),
        get: |s| Value::Float(s.uncertainty.density_scale),
    },
    ResetOption {
        section: "sensors",
        key: "rate_noise",
        kind: Kind::Float,
        unit: "deg/s",
        doc: "white-noise std of the rate gyros, per axis, in [0, 5]",
        set: |o, v| o.sensors.rate_noise_deg_s = Some(v.f64()),
        get: |s| Value::Float(s.sensors.rate_noise_deg_s),
    },
    ResetOption {
        section: "sensors",
        key: "rate_bias",
        kind: Kind::Floats(3),
        unit: "deg/s",
        doc: "gyro bias [p, q, r] of the episode, each in [-5, 5]",
        set: |o, v| o.sensors.rate_bias_deg_s = Some(v.array()),
        get: |s| Value::Floats(s.sensors.rate_bias_deg_s.to_vec()),
    },
    ResetOption {
        section: "sensors",
        key: "angle_noise",
        kind: Kind::Float,
        unit: "deg",
        doc: "white-noise std of the measured alpha, beta and bank, in [0, 5]",
        set: |o, v| o.sensors.angle_noise_deg = Some(v.f64()),
        get: |s| Value::Float(s.sensors.angle_noise_deg),
    },
    ResetOption {
        section: "sensors",
        key: "airspeed_noise",
        kind: Kind::Float,
        unit: "m/s",
        doc: "white-noise std of the measured airspeed, in [0, 500]",
        set: |o, v| o.sensors.airspeed_noise_m_s = Some(v.f64()),
        get: |s| Value::Float(s.sensors.airspeed_noise_m_s),
    },
    ResetOption {
        section: "sensors",
        key: "altitude_noise",
        kind: Kind::Float,
        unit: "m",
        doc: "white-noise std of the measured altitude, in [0, 5000]",
        set: |o, v| o.sensors.altitude_noise_m = Some(v.f64()),
        get: |s| Value::Float(s.sensors.altitude_noise_m),
    },
    ResetOption {
        section: "fault",
        key: "kind",
        kind: Kind::Choice(&FaultKind::NAMES),
        unit: "",
        doc: "actuator fault of one surface from the onset on (docs/model.md §7.1)",
        set: |o, v| o.fault.kind = FaultKind::parse(v.str()).ok(),
        get: |s| Value::Str(s.fault.kind.name().into()),
    },
    ResetOption {
        section: "fault",
        key: "surface",
        kind: Kind::Choice(&Surface::NAMES),
        unit: "",
        doc: "the faulty surface",
        set: |o, v| o.fault.surface = Surface::parse(v.str()).ok(),
        get: |s| Value::Str(s.fault.surface.name().into()),
    },
    ResetOption {
        section: "fault",
        key: "onset",
        kind: Kind::Float,
        unit: "s",
        doc: "fault onset t_f, in [0, 1e5]; the fault acts over every control step that starts at or after it",
        set: |o, v| o.fault.onset_s = Some(v.f64()),
        get: |s| Value::Float(s.fault.onset_s),
    },
    ResetOption {
        section: "fault",
        key: "effectiveness",
        kind: Kind::Float,
        unit: "",
        doc: "effectiveness: factor lambda on the surface's aerodynamic increments from their undeflected value, in [0, 1] (default 1)",
        set: |o, v| o.fault.effectiveness = Some(v.f64()),
        get: |s| Value::Float(s.fault.effectiveness),
    },
    ResetOption {
        section: "fault",
        key: "offset",
        kind: Kind::Float,
        unit: "deg",
        doc: "stuck: the surface holds its position at the onset plus this offset, clamped to +-20 deg; in [-40, 40] (default 0)",
        set: |o, v| o.fault.offset_deg = Some(v.f64()),
        get: |s| Value::Float(s.fault.offset_deg),
    },
    ResetOption {
        section: "fault",
        key: "rate_factor",
        kind: Kind::Float,
        unit: "",
        doc: "rate_limit: factor rho on the rate limit (time constant tau/rho), in (0, 1] (default 1)",
        set: |o, v| o.fault.rate_factor = Some(v.f64()),
        get: |s| Value::Float(s.fault.rate_factor),
    },
    ResetOption {
        section: "",
        key: "conditions",
        kind: Kind::Conditions,
        unit: "",
        doc: "condition set this episode's values are drawn from (docs/benchmark.md §2), or a custom dict",
        set: |o, v| o.conditions = conditions_spec(v),
        get: |s| conditions_value(&s.conditions),
    },
    ResetOption {
        section: "",
        key: "delay",
        kind: Kind::Int {
            min: 0,
            max: MAX_DELAY_STEPS as u64,
        },
        unit: "steps",
        doc: "transport delay of the virtual command, in 10 ms control steps; the trim command is applied until the first action arrives",
        set: |o, v| o.delay_steps = v.u64().map(|d| d as u32),
        get: |s| Value::Int(s.delay_steps as u64),
    },
    ResetOption {
        section: "",
        key: "episode_seed",
        kind: Kind::Int {
            min: 0,
            max: u64::MAX,
        },
        unit: "",
        doc: "seed of the episode's generators (random shift jumps, sensor and observation noise)",
        set: |o, v| o.episode_seed = v.u64(),
        get: |s| Value::Int(s.episode_seed),
    },
];

/// The attitude task's `reference` section (docs/attitude.md), in place of the rate
/// reference's: the same keys for kind, amplitude and frequency, and its own times and levels.
pub const ATTITUDE_REFERENCE_OPTIONS: &[ResetOption] = &[
    ResetOption {
        section: "reference",
        key: "kind",
        kind: Kind::Choice(&AttitudeKind::NAMES),
        unit: "",
        doc: "shape of the unit angle signal: step (one to three filtered steps), sine or hold",
        set: |o, v| o.attitude.kind = AttitudeKind::parse(v.str()).ok(),
        get: |s| Value::Str(attitude_of(s).kind.name().into()),
    },
    ResetOption {
        section: "reference",
        key: "amplitude",
        kind: Kind::Floats(3),
        unit: "deg",
        doc: "signed amplitude [alpha, beta, bank] about the trimmed alpha0, 0 and mu0; abs at most 3, 0.5, 20; alpha_ref inside [-2, 12]",
        set: |o, v| o.attitude.amplitude_deg = Some(v.array()),
        get: |s| Value::Floats(attitude_of(s).amplitude_deg.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "times",
        kind: Kind::Floats(3),
        unit: "s",
        doc: "step times, ordered, in [0, 1e5] (step)",
        set: |o, v| o.attitude.times_s = Some(v.array()),
        get: |s| Value::Floats(attitude_of(s).times_s.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "levels",
        kind: Kind::Floats(3),
        unit: "",
        doc: "level of the unit signal after each step, in [-1, 1] (step; a repeated level is no step)",
        set: |o, v| o.attitude.levels = Some(v.array()),
        get: |s| Value::Floats(attitude_of(s).levels.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "frequency",
        kind: Kind::Floats(3),
        unit: "Hz",
        doc: "frequency per axis, in [0.05, 0.3] (sine)",
        set: |o, v| o.attitude.frequency_hz = Some(v.array()),
        get: |s| Value::Floats(attitude_of(s).frequency_hz.to_vec()),
    },
];

pub(super) fn attitude_of(s: &Scenario) -> AttitudeSpec {
    s.attitude.unwrap_or_default()
}

/// Every reset option of `task`, in documentation order: [`RESET_OPTIONS`], with the attitude
/// task's `reference` section ([`ATTITUDE_REFERENCE_OPTIONS`]) in place of the rate one's.
pub fn reset_options_of(task: Task) -> Vec<&'static ResetOption> {
    match task {
        Task::Rate => RESET_OPTIONS.iter().collect(),
        Task::Attitude => {
            let mut out = Vec::new();
            for o in RESET_OPTIONS {
                if o.section == "reference" {
                    if o.key == "kind" {
                        out.extend(ATTITUDE_REFERENCE_OPTIONS.iter());
                    }
                } else {
                    out.push(o);
                }
            }
            out
        }
    }
}

/// The reset option of `task` at (`section`, `key`) (`section` `""` for a top-level key), if any.
pub fn reset_option_of(task: Task, section: &str, key: &str) -> Option<&'static ResetOption> {
    let at = |o: &&ResetOption| o.section == section && o.key == key;
    match task {
        Task::Rate => RESET_OPTIONS.iter().find(at),
        Task::Attitude => reset_options_of(task).into_iter().find(at),
    }
}

/// The sections of the reset options, in order (`""` excluded).
pub fn reset_sections() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for o in RESET_OPTIONS {
        if !o.section.is_empty() && !out.contains(&o.section) {
            out.push(o.section);
        }
    }
    out
}
