//! The public contract of HSVCentroid-v0, written once: every constructor keyword with its kind,
//! unit and default (read from [`EnvConfig::default`]), every `reset(options=...)` key with its
//! section, flat key and kind, the keys of the `Simulator`'s `config` and `initial` dicts
//! ([`SIMULATOR_CONFIG`], [`SIMULATOR_INITIAL`]), the enum names and the size and time bounds
//! (docs/benchmark.md §1–§3).
//! The Python binding reads values through these tables (one validation layer, in Rust), exports
//! them (`hsv_env._core.ENV_DEFAULTS`, `RESET_OPTIONS`, …) and the README's option lists are
//! generated from them. Adding a keyword or a reset option is one entry here.
//!
//! Values cross the seam as [`Value`]s: the binding converts a Python object into the [`Kind`]
//! of its entry (rejecting bool for numbers, str/complex for floats, nested sequences, out-of-range
//! integers) and the entry's setter stores it; ranges are then checked by
//! [`EnvConfig::validate`] and [`super::scenario::resolve`].

use super::conditions::{ConditionSet, Conditions, ConditionsSpec, SpeedRange, MAX_ALTITUDE_BINS};
use super::scenario::{Scenario, ScenarioOptions, Severity};
use super::EnvConfig;
use crate::env::attitude::{AttitudeKind, AttitudeSpec, Task};
use crate::env::reference::ReferenceKind;
use crate::observation::OBS_DIM_PRIVILEGED;
use crate::physics::fault::{FaultKind, Surface, MAX_DELAY_STEPS};
use crate::physics::shift::ShiftProfileKind;
use crate::simulator::{InitialCondition, SimConfig};

/// Largest `max_episode_steps` (10⁷ control steps = 10⁵ s of flight).
pub const MAX_EPISODE_STEPS_LIMIT: u64 = 10_000_000;
/// Largest `num_envs` of a vector env and `n` of a controller batch.
pub const MAX_BATCH_SIZE: u64 = 16_384;
/// Largest number of RK4 sub-steps per control step.
pub const MAX_SUBSTEPS: u64 = 1000;
/// Largest frame-history length of a policy (frames stacked into one input).
pub const MAX_HISTORY: u64 = 64;
/// Largest number of steps of one `Simulator.run` call (same as an episode's bound).
pub const MAX_RUN_STEPS: u64 = MAX_EPISODE_STEPS_LIMIT;

/// Names of the profiles that `profile_weights` weighs, in order.
pub const PROFILE_WEIGHT_NAMES: [&str; 4] = ["step", "ramp", "sine", "random"];
/// Keys of `reward_weights`, in order.
pub const REWARD_KEYS: [&str; 6] = [
    "tracking",
    "effort",
    "variation",
    "termination",
    "error_scale",
    "fine_error_scale",
];

/// How much a step's `info` dict holds (the `info` keyword): the Python layer builds it, the
/// core's step is the same at every level.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum InfoLevel {
    /// Every documented key: the true and measured state, the shift, the fault, the reward terms
    /// and, when the episode ends, why.
    #[default]
    Full,
    /// Only what reports an episode's end (`termination_reason`; in the vector env also
    /// `final_obs` of the same-step autoreset): what trainers read, for throughput.
    Minimal,
}

impl InfoLevel {
    /// The keyword's values, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["full", "minimal"];

    /// The keyword value of this level.
    pub fn name(self) -> &'static str {
        match self {
            InfoLevel::Full => "full",
            InfoLevel::Minimal => "minimal",
        }
    }

    /// The level named `name`, if any.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "full" => Some(InfoLevel::Full),
            "minimal" => Some(InfoLevel::Minimal),
            _ => None,
        }
    }
}

/// The kind of a keyword or option value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// `True`/`False` only.
    Bool,
    /// A real number (not a bool).
    Float,
    /// `None` or a real number.
    OptFloat,
    /// An integer in `[min, max]` (not a bool).
    Int { min: u64, max: u64 },
    /// `None` or an integer in `[min, max]`.
    OptInt { min: u64, max: u64 },
    /// One of the names.
    Choice(&'static [&'static str]),
    /// A flat sequence of exactly n reals.
    Floats(usize),
    /// A range (low, high) of two integers in `[min, max]`, low ≤ high.
    IntRange { min: u64, max: u64 },
    /// Weights over the names: a dict `{name: w}` (missing names weigh 0) or a sequence in order.
    Weights(&'static [&'static str]),
    /// `None` or [`Kind::Weights`].
    OptWeights(&'static [&'static str]),
    /// Observation noise: one real for every entry, or a sequence of 25 or 28 reals.
    Noise,
    /// A dict of reals whose keys are among the names (missing keys keep their defaults).
    Map(&'static [&'static str]),
    /// A sequence of at most `max` bins (lo, hi, weight), each three reals.
    Bins { max: usize },
    /// A condition set: one of the names of [`ConditionSet::NAMES`], or a dict of
    /// [`CONDITION_FIELDS`] over a named base ([`custom_conditions`]).
    Conditions,
}

impl Kind {
    /// A short description for messages and the README.
    pub fn describe(&self) -> String {
        match self {
            Kind::Bool => "bool".into(),
            Kind::Float => "float".into(),
            Kind::OptFloat => "None or float".into(),
            Kind::Int { min, max } => format!("int in [{min}, {max}]"),
            Kind::OptInt { min, max } => format!("None or int in [{min}, {max}]"),
            Kind::Choice(n) => format!("one of {}", n.join(", ")),
            Kind::Floats(n) => format!("{n} floats"),
            Kind::IntRange { min, max } => format!("(low, high) ints in [{min}, {max}]"),
            Kind::Weights(n) => format!("weights over {}", n.join(", ")),
            Kind::OptWeights(n) => format!("None or weights over {}", n.join(", ")),
            Kind::Noise => "float or 25/28 floats".into(),
            Kind::Map(n) => format!("dict with keys among {}", n.join(", ")),
            Kind::Bins { max } => format!("up to {max} (lo, hi, weight) bins"),
            Kind::Conditions => format!(
                "one of {}, or a dict (docs/env.md)",
                ConditionSet::NAMES.join(", ")
            ),
        }
    }
}

/// A value of some [`Kind`], as it crosses the seam.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    None,
    Bool(bool),
    Int(u64),
    Float(f64),
    Str(String),
    Floats(Vec<f64>),
    Ints(Vec<u64>),
    /// Named reals (weights, reward weights), in the order of their names.
    Map(Vec<(&'static str, f64)>),
    /// Bins (lo, hi, weight).
    Bins(Vec<[f64; 3]>),
    /// A custom condition set.
    Conditions(Box<Conditions>),
}

impl Value {
    fn f64(&self) -> f64 {
        match self {
            Value::Float(x) => *x,
            _ => f64::NAN,
        }
    }
    fn array<const N: usize>(&self) -> [f64; N] {
        let mut out = [f64::NAN; N];
        if let Value::Floats(v) = self {
            for (o, x) in out.iter_mut().zip(v) {
                *o = *x;
            }
        }
        out
    }
    fn weights<const N: usize>(&self) -> Option<[f64; N]> {
        match self {
            Value::Map(m) => {
                let mut out = [0.0; N];
                for (o, (_, x)) in out.iter_mut().zip(m) {
                    *o = *x;
                }
                Some(out)
            }
            _ => None,
        }
    }
    fn u64(&self) -> Option<u64> {
        match self {
            Value::Int(n) => Some(*n),
            _ => None,
        }
    }
    fn ints<const N: usize>(&self) -> [u64; N] {
        let mut out = [u64::MAX; N];
        if let Value::Ints(v) = self {
            for (o, x) in out.iter_mut().zip(v) {
                *o = *x;
            }
        }
        out
    }
    fn bool(&self) -> bool {
        matches!(self, Value::Bool(true))
    }
    fn str(&self) -> &str {
        match self {
            Value::Str(s) => s,
            _ => "",
        }
    }
}

/// The value of a condition set: its name, or the custom parameters.
fn conditions_value(c: &ConditionsSpec) -> Value {
    match c {
        ConditionsSpec::Named(s) => Value::Str(s.name().into()),
        ConditionsSpec::Custom(c) => Value::Conditions(Box::new(*c)),
    }
}

/// The condition set of a value of [`Kind::Conditions`] (`None` for any other value).
pub fn conditions_spec(v: &Value) -> Option<ConditionsSpec> {
    match v {
        Value::Str(s) => ConditionSet::parse(s).ok().map(ConditionsSpec::Named),
        Value::Conditions(c) => Some(ConditionsSpec::Custom(**c)),
        _ => None,
    }
}

fn named(names: &'static [&'static str], w: &[f64]) -> Value {
    Value::Map(names.iter().copied().zip(w.iter().copied()).collect())
}

/// One constructor keyword of the env.
pub struct EnvParam {
    pub name: &'static str,
    pub kind: Kind,
    /// Unit of the value, `""` if none.
    pub unit: &'static str,
    pub doc: &'static str,
    /// The value in a configuration (the default: `get(&EnvConfig::default())`).
    pub get: fn(&EnvConfig) -> Value,
    /// Stores a value already converted to `kind`.
    pub set: fn(&mut EnvConfig, &Value),
}

/// One key of a `Simulator` dict (`config` of [`SimConfig`], `initial` of [`InitialCondition`]).
pub struct SimKey<C: 'static> {
    pub name: &'static str,
    pub kind: Kind,
    /// Unit of the value, `""` if none.
    pub unit: &'static str,
    pub doc: &'static str,
    /// The value in `C` (the default: `get(&C::default())`).
    pub get: fn(&C) -> Value,
    /// Stores a value already converted to `kind`.
    pub set: fn(&mut C, &Value),
}

/// A [`SimKey`] or [`EnvParam`] row of kind [`Kind::Float`] on the field path `$f` (a float).
macro_rules! float_row {
    ($row:ident, $name:literal, $unit:literal, $doc:literal, $($f:ident).+) => {
        $row {
            name: $name,
            kind: Kind::Float,
            unit: $unit,
            doc: $doc,
            get: |c| Value::Float(c.$($f).+),
            set: |c, v| c.$($f).+ = v.f64(),
        }
    };
}

/// A [`SimKey`] row of kind [`Kind::Floats`]`(2)` on the field path `$f` (a range (lo, hi)).
macro_rules! range_row {
    ($name:literal, $unit:literal, $doc:literal, $($f:ident).+) => {
        SimKey {
            name: $name,
            kind: Kind::Floats(2),
            unit: $unit,
            doc: $doc,
            get: |c| Value::Floats(c.$($f).+.to_vec()),
            set: |c, v| c.$($f).+ = v.array(),
        }
    };
}

/// The keys of the `Simulator`'s `config` dict (docs/model.md §2, §5, §7), in documentation
/// order. Ranges are checked by [`SimConfig::validate`].
pub const SIMULATOR_CONFIG: &[SimKey<SimConfig>] = &[
    float_row! { SimKey, "kappa", "", "shift mass fraction κ ∈ [0.001, 1] (docs/model.md §5.2)", kappa },
    SimKey {
        name: "substeps",
        kind: Kind::Int {
            min: 1,
            max: MAX_SUBSTEPS,
        },
        unit: "",
        doc: "RK4 sub-steps per 10 ms control step (docs/model.md §7)",
        get: |c| Value::Int(c.substeps as u64),
        set: |c, v| {
            if let Some(n) = v.u64() {
                c.substeps = n as u32;
            }
        },
    },
    float_row! { SimKey, "ixz", "kg·m²", "product of inertia Ixz of J0 (docs/model.md §2)", ixz_kg_m2 },
    float_row! { SimKey, "thrust", "N", "constant thrust along body x through O (docs/model.md §2)", thrust_n },
    SimKey {
        name: "shift_profile",
        kind: Kind::Choice(&ShiftProfileKind::NAMES),
        unit: "",
        doc: "profile of the centroid shift (docs/model.md §5.1)",
        get: |c| Value::Str(c.shift.kind.name().into()),
        set: |c, v| {
            if let Ok(k) = ShiftProfileKind::parse(v.str()) {
                c.shift.kind = k;
            }
        },
    },
    SimKey {
        name: "shift_vector",
        kind: Kind::Floats(3),
        unit: "m",
        doc: "shift vector r̄ [Δx, Δy, Δz], body axes (|Δx| ≤ 2, |Δy|, |Δz| ≤ 0.5)",
        get: |c| Value::Floats(c.shift.vector_m.iter().copied().collect()),
        set: |c, v| c.shift.vector_m = v.array::<3>().into(),
    },
    float_row! { SimKey, "shift_onset", "s", "onset t0 of the shift", shift.onset_s },
    float_row! { SimKey, "shift_ramp_time", "s", "ramp time T_ramp of the `ramp` profile", shift.ramp_time_s },
    float_row! { SimKey, "shift_frequency", "Hz", "frequency f of the `sine` profile, mean jump rate of `random`", shift.frequency_hz },
    SimKey {
        name: "aero_scale",
        kind: Kind::Floats(6),
        unit: "",
        doc: "factors on [CL, CD, CY, Cl, Cm, Cn], each in [0.1, 2]",
        get: |c| Value::Floats(c.uncertainty.aero_scale.to_vec()),
        set: |c, v| c.uncertainty.aero_scale = v.array::<6>(),
    },
    float_row! { SimKey, "density_scale", "", "factor on the USSA-76 density, in [0.1, 2]", uncertainty.density_scale },
    SimKey {
        name: "seed",
        kind: Kind::Int {
            min: 0,
            max: u64::MAX,
        },
        unit: "",
        doc: "seed of the `random` shift profile",
        get: |c| Value::Int(c.seed),
        set: |c, v| {
            if let Some(n) = v.u64() {
                c.seed = n;
            }
        },
    },
];

/// The keys of the `Simulator`'s `initial` dict (docs/model.md §7), SI units, angles in rad.
/// Ranges are checked by [`InitialCondition::validate`].
pub const SIMULATOR_INITIAL: &[SimKey<InitialCondition>] = &[
    float_row! { SimKey, "altitude", "m", "altitude h, in [0, 86 000]", altitude_m },
    float_row! { SimKey, "velocity", "m/s", "airspeed V, in [100, 10 000]", airspeed_m_s },
    float_row! { SimKey, "alpha", "rad", "angle of attack α", alpha_rad },
    float_row! { SimKey, "beta", "rad", "sideslip β", beta_rad },
    float_row! { SimKey, "bank", "rad", "bank angle μ about the velocity", mu_rad },
    float_row! { SimKey, "gamma", "rad", "flight-path angle γ", gamma_rad },
    float_row! { SimKey, "chi", "rad", "heading χ", chi_rad },
    SimKey {
        name: "omega",
        kind: Kind::Floats(3),
        unit: "rad/s",
        doc: "body rates [p, q, r]",
        get: |c| Value::Floats(c.omega_b.iter().copied().collect()),
        set: |c, v| c.omega_b = v.array::<3>().into(),
    },
];

/// A [`CONDITION_FIELDS`] row of the speed range in `SpeedRange::$variant` (`None` when the set's
/// speed range is of the other kind).
macro_rules! speed_row {
    ($name:literal, $unit:literal, $doc:literal, $variant:ident) => {
        SimKey {
            name: $name,
            kind: Kind::Floats(2),
            unit: $unit,
            doc: $doc,
            get: |c| match c.speed {
                SpeedRange::$variant(r) => Value::Floats(r.to_vec()),
                _ => Value::None,
            },
            set: |c, v| c.speed = SpeedRange::$variant(v.array()),
        }
    };
}

/// The key of a `conditions` dict that names the set its other keys override.
pub const CONDITIONS_BASE_KEY: &str = "base";
/// What [`CONDITIONS_BASE_KEY`] means (the docs' table).
pub const CONDITIONS_BASE_DOC: &str =
    "named set the other keys override (default realistic): a key left out keeps the base's value";

/// The keys of a custom `conditions` dict: the fields of [`Conditions`], in documentation order
/// (docs/env.md "Custom training distributions"). Ranges (lo, hi) with lo = hi are fixed values.
/// Checked by [`Conditions::validate`] (errors name `conditions.<key>`).
pub const CONDITION_FIELDS: &[SimKey<Conditions>] = &[
    range_row! { "altitude", "m", "initial altitude h0 range, within [20 000, 60 000]", altitude_m },
    SimKey {
        name: "altitude_weights",
        kind: Kind::Bins {
            max: MAX_ALTITUDE_BINS,
        },
        unit: "m, m, -",
        doc: "bins (lo, hi, weight) inside altitude: h0 falls in bin i with probability weight_i / sum of weights, uniform within it (empty: uniform over altitude)",
        get: |c| Value::Bins(c.altitude_weights().to_vec()),
        set: |c, v| {
            if let Value::Bins(b) = v {
                *c = c.with_altitude_weights(b);
            }
        },
    },
    speed_row! { "mach", "", "initial Mach range, within [4, 24], V0 = M a(h0) (USSA-76); give mach or airspeed", Mach },
    speed_row! { "airspeed", "m/s", "initial airspeed range, within [100, 10 000] (instead of mach)", Airspeed },
    range_row! { "alpha", "deg", "initial angle of attack range, within [-2, 12]", alpha_deg },
    range_row! { "beta", "deg", "initial sideslip range, within [-5, 5]", beta_deg },
    range_row! { "bank", "deg", "initial bank angle range, within [-80, 80]", bank_deg },
    range_row! { "aero_factor", "", "range of each factor on CL, CD, CY, Cl, Cm, Cn, within [0.5, 1.5]", aero_factor },
    range_row! { "density_factor", "", "range of the factor on the USSA-76 density, within [0.5, 1.5]", density_factor },
    float_row! { SimKey, "rate_noise", "deg/s", "white-noise std of the rate gyros, in [0, 5]", sensors.rate_noise_deg_s },
    float_row! { SimKey, "rate_bias", "deg/s", "largest gyro bias: each axis's bias is U(-b, b) per episode, b in [0, 5]", sensors.rate_bias_max_deg_s },
    float_row! { SimKey, "angle_noise", "deg", "white-noise std of the measured alpha, beta and bank, in [0, 5]", sensors.angle_noise_deg },
    float_row! { SimKey, "airspeed_noise", "m/s", "white-noise std of the measured airspeed, in [0, 500]", sensors.airspeed_noise_m_s },
    float_row! { SimKey, "altitude_noise", "m", "white-noise std of the measured altitude, in [0, 5000]", sensors.altitude_noise_m },
];

/// The key `name` of a `conditions` dict, if any.
pub fn condition_field(name: &str) -> Option<&'static SimKey<Conditions>> {
    CONDITION_FIELDS.iter().find(|k| k.name == name)
}

/// A custom condition set from the entries of a `conditions` dict, each value already converted
/// to its key's kind ([`Value::None`]: keep the base's): the base (`base`, default realistic),
/// then every other key over it. Giving both `mach` and `airspeed` is an error; the result is
/// validated ([`Conditions::validate`]).
pub fn custom_conditions(
    entries: &[(&'static str, Value)],
) -> Result<Conditions, crate::error::SimError> {
    use crate::error::SimError;
    let base = match entries.iter().find(|(k, _)| *k == CONDITIONS_BASE_KEY) {
        Some((_, Value::Str(name))) => ConditionSet::parse(name).map_err(|_| {
            SimError::invalid(
                "conditions.base",
                format!("{name:?} is not one of {}", ConditionSet::NAMES.join(", ")),
            )
        })?,
        _ => ConditionSet::default(),
    };
    let given = |k: &str| entries.iter().any(|(n, v)| *n == k && *v != Value::None);
    if given("mach") && given("airspeed") {
        return Err(SimError::invalid(
            "conditions.mach",
            "give mach or airspeed, not both",
        ));
    }
    let mut c = base.conditions();
    for (name, value) in entries {
        if *name == CONDITIONS_BASE_KEY || *value == Value::None {
            continue;
        }
        let Some(field) = condition_field(name) else {
            return Err(SimError::invalid(
                format!("conditions.{name}"),
                "unknown key",
            ));
        };
        (field.set)(&mut c, value);
    }
    c.validate()?;
    Ok(c)
}

/// Every constructor keyword of HSVCentroid-v0 (the single env, the vector envs and the SB3
/// adapter share them), in documentation order.
pub const ENV_PARAMS: &[EnvParam] = &[
    EnvParam {
        name: "severity",
        kind: Kind::Choice(&Severity::NAMES),
        unit: "",
        doc: "severity of the hidden shift when the options name none",
        get: |c| Value::Str(c.distribution.severity.name().into()),
        set: |c, v| {
            if let Ok(s) = Severity::parse(v.str()) {
                c.distribution.severity = s;
            }
        },
    },
    EnvParam {
        name: "severity_weights",
        kind: Kind::OptWeights(&Severity::NAMES),
        unit: "",
        doc: "if set, the severity of each episode is drawn with these weights",
        get: |c| match c.distribution.severity_weights {
            Some(w) => named(&Severity::NAMES, &w),
            None => Value::None,
        },
        set: |c, v| c.distribution.severity_weights = v.weights(),
    },
    EnvParam {
        name: "profile_weights",
        kind: Kind::Weights(&PROFILE_WEIGHT_NAMES),
        unit: "",
        doc: "weights of the shift profiles of non-nominal episodes",
        get: |c| named(&PROFILE_WEIGHT_NAMES, &c.distribution.profile_weights),
        set: |c, v| c.distribution.profile_weights = v.weights().unwrap_or([f64::NAN; 4]),
    },
    EnvParam {
        name: "reference_weights",
        kind: Kind::Weights(&ReferenceKind::NAMES),
        unit: "",
        doc: "weights of the reference kinds",
        get: |c| named(&ReferenceKind::NAMES, &c.distribution.reference_weights),
        set: |c, v| c.distribution.reference_weights = v.weights().unwrap_or([f64::NAN; 3]),
    },
    EnvParam {
        name: "reference_amplitude",
        kind: Kind::Floats(3),
        unit: "deg/s",
        doc: "largest drawn reference amplitude per axis, each in [0, 30]",
        get: |c| Value::Floats(c.distribution.reference_amplitude_deg_s.to_vec()),
        set: |c, v| c.distribution.reference_amplitude_deg_s = v.array(),
    },
    EnvParam {
        name: "reference_frequency",
        kind: Kind::Floats(2),
        unit: "Hz",
        doc: "(low, high) range of the drawn reference frequencies, within [0.01, 5]",
        get: |c| Value::Floats(c.distribution.reference_frequency_hz.to_vec()),
        set: |c, v| c.distribution.reference_frequency_hz = v.array(),
    },
    EnvParam {
        name: "obs_noise",
        kind: Kind::Noise,
        unit: "scaled units",
        doc: "Gaussian std per observation entry, each in [0, 10]",
        get: |c| {
            let n = &c.obs_noise;
            if n.iter().all(|x| *x == n[0]) {
                Value::Float(n[0])
            } else {
                Value::Floats(n.to_vec())
            }
        },
        set: |c, v| {
            c.obs_noise = match v {
                Value::Float(x) => [*x; OBS_DIM_PRIVILEGED],
                _ => {
                    let mut n = [0.0; OBS_DIM_PRIVILEGED];
                    if let Value::Floats(f) = v {
                        n[..f.len()].copy_from_slice(f);
                    }
                    n
                }
            }
        },
    },
    EnvParam {
        name: "conditions",
        kind: Kind::Conditions,
        unit: "",
        doc: "condition set when the options name none: realistic (corridor, model error, sensors), ideal (the paper's point, exact model, perfect sensors) or a custom dict",
        get: |c| conditions_value(&c.distribution.conditions),
        set: |c, v| {
            if let Some(s) = conditions_spec(v) {
                c.distribution.conditions = s;
            }
        },
    },
    EnvParam {
        name: "aero_uncertainty",
        kind: Kind::OptFloat,
        unit: "",
        doc: "override of the condition set's aerodynamic error: factors 1 + U[-u, u], u in [0, 0.5] (None: the set's, 0.1 realistic, 0 ideal)",
        get: |c| c.distribution.aero_uncertainty.map_or(Value::None, Value::Float),
        set: |c, v| {
            c.distribution.aero_uncertainty = match v {
                Value::Float(x) => Some(*x),
                _ => None,
            }
        },
    },
    EnvParam {
        name: "density_uncertainty",
        kind: Kind::OptFloat,
        unit: "",
        doc: "override of the condition set's density error: factor 1 + U[-u, u], u in [0, 0.5] (None: the set's, 0.1 realistic, 0 ideal)",
        get: |c| c.distribution.density_uncertainty.map_or(Value::None, Value::Float),
        set: |c, v| {
            c.distribution.density_uncertainty = match v {
                Value::Float(x) => Some(*x),
                _ => None,
            }
        },
    },
    EnvParam {
        name: "fault_weights",
        kind: Kind::Weights(&FaultKind::NAMES),
        unit: "",
        doc: "weights of the actuator-fault kinds of each episode (docs/model.md §7.1; default none only: no fault)",
        get: |c| named(&FaultKind::NAMES, &c.distribution.fault_weights),
        set: |c, v| c.distribution.fault_weights = v.weights().unwrap_or([f64::NAN; 4]),
    },
    EnvParam {
        name: "delay_steps",
        kind: Kind::IntRange {
            min: 0,
            max: MAX_DELAY_STEPS as u64,
        },
        unit: "steps",
        doc: "(low, high) range of the drawn transport delay, in 10 ms control steps (default (0, 0): none)",
        get: |c| Value::Ints(c.distribution.delay_steps.iter().map(|d| *d as u64).collect()),
        set: |c, v| {
            c.distribution.delay_steps = v
                .ints::<2>()
                .map(|d| u32::try_from(d).unwrap_or(u32::MAX))
        },
    },
    float_row! { EnvParam, "kappa", "", "shift mass fraction, in [0.001, 1]", kappa },
    EnvParam {
        name: "substeps",
        kind: Kind::Int {
            min: 1,
            max: MAX_SUBSTEPS,
        },
        unit: "",
        doc: "RK4 sub-steps per 10 ms control step",
        get: |c| Value::Int(c.substeps as u64),
        set: |c, v| c.substeps = v.u64().unwrap_or(0) as u32,
    },
    EnvParam {
        name: "observe_shift",
        kind: Kind::Bool,
        unit: "",
        doc: "append the true shift to the observation (privileged, 28 entries)",
        get: |c| Value::Bool(c.observe_shift),
        set: |c, v| c.observe_shift = v.bool(),
    },
    EnvParam {
        name: "reward_weights",
        kind: Kind::Map(&REWARD_KEYS),
        unit: "",
        doc: "reward weights (each in [0, 1000]) and error scales (deg/s, > 0)",
        get: |c| {
            let r = &c.reward;
            named(
                &REWARD_KEYS,
                &[
                    r.tracking,
                    r.effort,
                    r.variation,
                    r.termination,
                    r.error_scale_deg_s,
                    r.fine_error_scale_deg_s,
                ],
            )
        },
        set: |c, v| {
            if let Value::Map(m) = v {
                for (k, x) in m {
                    let r = &mut c.reward;
                    match *k {
                        "tracking" => r.tracking = *x,
                        "effort" => r.effort = *x,
                        "variation" => r.variation = *x,
                        "termination" => r.termination = *x,
                        "error_scale" => r.error_scale_deg_s = *x,
                        _ => r.fine_error_scale_deg_s = *x,
                    }
                }
            }
        },
    },
    EnvParam {
        name: "max_episode_steps",
        kind: Kind::OptInt {
            min: 1,
            max: MAX_EPISODE_STEPS_LIMIT,
        },
        unit: "steps",
        doc: "truncate after this many steps (None: never; gym.make's TimeLimit truncates at MAX_EPISODE_STEPS)",
        get: |c| match c.max_episode_steps {
            Some(n) => Value::Int(n as u64),
            None => Value::None,
        },
        set: |c, v| c.max_episode_steps = v.u64().map(|n| n as u32),
    },
    EnvParam {
        name: "task",
        kind: Kind::Choice(&Task::NAMES),
        unit: "",
        doc: "what the env tracks: rate (body rates, HSVCentroid-v0) or attitude (aerodynamic angles, HSVCentroidAttitude-v0; docs/attitude.md)",
        get: |c| Value::Str(c.distribution.task.name().into()),
        set: |c, v| {
            if let Ok(t) = Task::parse(v.str()) {
                c.distribution.task = t;
            }
        },
    },
    EnvParam {
        name: "info",
        kind: Kind::Choice(&InfoLevel::NAMES),
        unit: "",
        doc: "what a step's info holds: full (every documented key) or minimal (only termination_reason when the episode ends, and final_obs of a same-step autoreset; reset's info is full)",
        get: |c| Value::Str(c.info.name().into()),
        set: |c, v| {
            if let Some(l) = InfoLevel::parse(v.str()) {
                c.info = l;
            }
        },
    },
];

/// The keyword `name`, if any.
/// Constructor keywords that were retired, with the message that says what replaces them.
pub const RETIRED_PARAMS: &[(&str, &str)] = &[(
    "randomize_initial",
    "retired with benchmark v2: the initial condition is drawn by the condition set \
     (conditions='realistic' flies the h0 26-42 km, Mach 11-18 corridor; 'ideal' the paper's point); \
     give reset(options={'initial': ...}) for a fixed one",
)];

/// The constructor keyword `name`, if any.
pub fn env_param(name: &str) -> Option<&'static EnvParam> {
    ENV_PARAMS.iter().find(|p| p.name == name)
}

/// One key of `reset(options=...)`.
pub struct ResetOption {
    /// The section (`"shift"`, …) or `""` for a top-level key.
    pub section: &'static str,
    pub key: &'static str,
    /// The key of the flat dict that crosses the seam.
    pub flat: &'static str,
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

/// Every key of `reset(options=...)`, in documentation order.
pub const RESET_OPTIONS: &[ResetOption] = &[
    ResetOption {
        section: "",
        key: "severity",
        flat: "severity",
        kind: Kind::Choice(&Severity::NAMES),
        unit: "",
        doc: "severity of this episode",
        set: |o, v| o.severity = Severity::parse(v.str()).ok(),
        get: |s| Value::Str(s.severity.name().into()),
    },
    ResetOption {
        section: "",
        key: "conditions",
        flat: "conditions",
        kind: Kind::Conditions,
        unit: "",
        doc: "condition set this episode's values are drawn from (docs/benchmark.md §2), or a custom dict",
        set: |o, v| o.conditions = conditions_spec(v),
        get: |s| conditions_value(&s.conditions),
    },
    ResetOption {
        section: "shift",
        key: "profile",
        flat: "shift_profile",
        kind: Kind::Choice(&ShiftProfileKind::NAMES),
        unit: "",
        doc: "time law of the shift",
        set: |o, v| o.shift_profile = ShiftProfileKind::parse(v.str()).ok(),
        get: |s| Value::Str(s.shift.kind.name().into()),
    },
    ResetOption {
        section: "shift",
        key: "vector",
        flat: "shift_vector",
        kind: Kind::Floats(3),
        unit: "m",
        doc: "shift vector [dx, dy, dz], abs(dx) <= 2, abs(dy) and abs(dz) <= 0.5",
        set: |o, v| o.shift_vector_m = Some(v.array()),
        get: |s| Value::Floats(s.shift.vector_m.iter().copied().collect()),
    },
    ResetOption {
        section: "shift",
        key: "onset",
        flat: "shift_onset",
        kind: Kind::Float,
        unit: "s",
        doc: "onset time, in [0, 1e5]",
        set: |o, v| o.shift_onset_s = Some(v.f64()),
        get: |s| Value::Float(s.shift.onset_s),
    },
    ResetOption {
        section: "shift",
        key: "ramp_time",
        flat: "shift_ramp_time",
        kind: Kind::Float,
        unit: "s",
        doc: "ramp duration, in (0, 1e5]",
        set: |o, v| o.shift_ramp_time_s = Some(v.f64()),
        get: |s| Value::Float(s.shift.ramp_time_s),
    },
    ResetOption {
        section: "shift",
        key: "frequency",
        flat: "shift_frequency",
        kind: Kind::Float,
        unit: "Hz",
        doc: "sine frequency and mean jump rate of random, in (0, 50]",
        set: |o, v| o.shift_frequency_hz = Some(v.f64()),
        get: |s| Value::Float(s.shift.frequency_hz),
    },
    ResetOption {
        section: "reference",
        key: "kind",
        flat: "reference_kind",
        kind: Kind::Choice(&ReferenceKind::NAMES),
        unit: "",
        doc: "shape of the rate reference",
        set: |o, v| o.reference_kind = ReferenceKind::parse(v.str()).ok(),
        get: |s| Value::Str(s.reference.kind.name().into()),
    },
    ResetOption {
        section: "reference",
        key: "amplitude",
        flat: "reference_amplitude",
        kind: Kind::Floats(3),
        unit: "deg/s",
        doc: "amplitude per axis (excursion caps: bank 10, alpha 3, beta 2 deg)",
        set: |o, v| o.reference_amplitude_deg_s = Some(v.array()),
        get: |s| Value::Floats(s.reference.amplitude_deg_s.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "frequency",
        flat: "reference_frequency",
        kind: Kind::Floats(3),
        unit: "Hz",
        doc: "frequency per axis, in [0.01, 5]",
        set: |o, v| o.reference_frequency_hz = Some(v.array()),
        get: |s| Value::Floats(s.reference.frequency_hz.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "phase",
        flat: "reference_phase",
        kind: Kind::Floats(3),
        unit: "rad",
        doc: "phase per axis, finite",
        set: |o, v| o.reference_phase_rad = Some(v.array()),
        get: |s| Value::Floats(s.reference.phase_rad.to_vec()),
    },
    ResetOption {
        section: "initial",
        key: "altitude",
        flat: "initial_altitude",
        kind: Kind::Float,
        unit: "m",
        doc: "initial altitude, in [20 000, 60 000]",
        set: |o, v| o.initial_altitude_m = Some(v.f64()),
        get: |s| Value::Float(s.initial.altitude_m),
    },
    ResetOption {
        section: "initial",
        key: "velocity",
        flat: "initial_velocity",
        kind: Kind::Float,
        unit: "m/s",
        doc: "initial airspeed (Mach in [4, 24])",
        set: |o, v| o.initial_velocity_m_s = Some(v.f64()),
        get: |s| Value::Float(s.initial.airspeed_m_s),
    },
    ResetOption {
        section: "initial",
        key: "alpha",
        flat: "initial_alpha",
        kind: Kind::Float,
        unit: "deg",
        doc: "initial angle of attack, in [-2, 12] (the elevons cannot trim below -2)",
        set: |o, v| o.initial_alpha_deg = Some(v.f64()),
        get: |s| Value::Float(s.initial_angles_deg[0]),
    },
    ResetOption {
        section: "initial",
        key: "beta",
        flat: "initial_beta",
        kind: Kind::Float,
        unit: "deg",
        doc: "initial sideslip, in [-5, 5]",
        set: |o, v| o.initial_beta_deg = Some(v.f64()),
        get: |s| Value::Float(s.initial_angles_deg[1]),
    },
    ResetOption {
        section: "initial",
        key: "bank",
        flat: "initial_bank",
        kind: Kind::Float,
        unit: "deg",
        doc: "initial bank angle, in [-80, 80]",
        set: |o, v| o.initial_bank_deg = Some(v.f64()),
        get: |s| Value::Float(s.initial_angles_deg[2]),
    },
    ResetOption {
        section: "uncertainty",
        key: "aero",
        flat: "aero_scale",
        kind: Kind::Floats(6),
        unit: "",
        doc: "factors on CL, CD, CY, Cl, Cm, Cn, each in [0.1, 2]",
        set: |o, v| o.aero_scale = Some(v.array()),
        get: |s| Value::Floats(s.uncertainty.aero_scale.to_vec()),
    },
    ResetOption {
        section: "uncertainty",
        key: "density",
        flat: "density_scale",
        kind: Kind::Float,
        unit: "",
        doc: "factor on the USSA-76 density, in [0.1, 2]",
        set: |o, v| o.density_scale = Some(v.f64()),
        get: |s| Value::Float(s.uncertainty.density_scale),
    },
    ResetOption {
        section: "sensors",
        key: "rate_noise",
        flat: "sensor_rate_noise",
        kind: Kind::Float,
        unit: "deg/s",
        doc: "white-noise std of the rate gyros, per axis, in [0, 5]",
        set: |o, v| o.sensor_rate_noise_deg_s = Some(v.f64()),
        get: |s| Value::Float(s.sensors.rate_noise_deg_s),
    },
    ResetOption {
        section: "sensors",
        key: "rate_bias",
        flat: "sensor_rate_bias",
        kind: Kind::Floats(3),
        unit: "deg/s",
        doc: "gyro bias [p, q, r] of the episode, each in [-5, 5]",
        set: |o, v| o.sensor_rate_bias_deg_s = Some(v.array()),
        get: |s| Value::Floats(s.sensors.rate_bias_deg_s.to_vec()),
    },
    ResetOption {
        section: "sensors",
        key: "angle_noise",
        flat: "sensor_angle_noise",
        kind: Kind::Float,
        unit: "deg",
        doc: "white-noise std of the measured alpha, beta and bank, in [0, 5]",
        set: |o, v| o.sensor_angle_noise_deg = Some(v.f64()),
        get: |s| Value::Float(s.sensors.angle_noise_deg),
    },
    ResetOption {
        section: "sensors",
        key: "airspeed_noise",
        flat: "sensor_airspeed_noise",
        kind: Kind::Float,
        unit: "m/s",
        doc: "white-noise std of the measured airspeed, in [0, 500]",
        set: |o, v| o.sensor_airspeed_noise_m_s = Some(v.f64()),
        get: |s| Value::Float(s.sensors.airspeed_noise_m_s),
    },
    ResetOption {
        section: "sensors",
        key: "altitude_noise",
        flat: "sensor_altitude_noise",
        kind: Kind::Float,
        unit: "m",
        doc: "white-noise std of the measured altitude, in [0, 5000]",
        set: |o, v| o.sensor_altitude_noise_m = Some(v.f64()),
        get: |s| Value::Float(s.sensors.altitude_noise_m),
    },
    ResetOption {
        section: "fault",
        key: "kind",
        flat: "fault_kind",
        kind: Kind::Choice(&FaultKind::NAMES),
        unit: "",
        doc: "actuator fault of one surface from the onset on (docs/model.md §7.1)",
        set: |o, v| o.fault_kind = FaultKind::parse(v.str()).ok(),
        get: |s| Value::Str(s.fault.kind.name().into()),
    },
    ResetOption {
        section: "fault",
        key: "surface",
        flat: "fault_surface",
        kind: Kind::Choice(&Surface::NAMES),
        unit: "",
        doc: "the faulty surface",
        set: |o, v| o.fault_surface = Surface::parse(v.str()).ok(),
        get: |s| Value::Str(s.fault.surface.name().into()),
    },
    ResetOption {
        section: "fault",
        key: "onset",
        flat: "fault_onset",
        kind: Kind::Float,
        unit: "s",
        doc: "fault onset t_f, in [0, 1e5]; the fault acts over every control step that starts at or after it",
        set: |o, v| o.fault_onset_s = Some(v.f64()),
        get: |s| Value::Float(s.fault.onset_s),
    },
    ResetOption {
        section: "fault",
        key: "effectiveness",
        flat: "fault_effectiveness",
        kind: Kind::Float,
        unit: "",
        doc: "effectiveness: factor lambda on the surface's aerodynamic increments from their undeflected value, in [0, 1] (default 1)",
        set: |o, v| o.fault_effectiveness = Some(v.f64()),
        get: |s| Value::Float(s.fault.effectiveness),
    },
    ResetOption {
        section: "fault",
        key: "offset",
        flat: "fault_offset",
        kind: Kind::Float,
        unit: "deg",
        doc: "stuck: the surface holds its position at the onset plus this offset, clamped to +-20 deg; in [-40, 40] (default 0)",
        set: |o, v| o.fault_offset_deg = Some(v.f64()),
        get: |s| Value::Float(s.fault.offset_deg),
    },
    ResetOption {
        section: "fault",
        key: "rate_factor",
        flat: "fault_rate_factor",
        kind: Kind::Float,
        unit: "",
        doc: "rate_limit: factor rho on the rate limit (time constant tau/rho), in (0, 1] (default 1)",
        set: |o, v| o.fault_rate_factor = Some(v.f64()),
        get: |s| Value::Float(s.fault.rate_factor),
    },
    ResetOption {
        section: "",
        key: "delay",
        flat: "delay",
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
        flat: "episode_seed",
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

/// The reset option whose flat key is `flat`, if any.
pub fn reset_option(flat: &str) -> Option<&'static ResetOption> {
    RESET_OPTIONS.iter().find(|o| o.flat == flat)
}

/// The attitude task's `reference` section (docs/attitude.md), in place of the rate
/// reference's: the same flat keys for kind, amplitude and frequency, and its own times and
/// levels.
pub const ATTITUDE_REFERENCE_OPTIONS: &[ResetOption] = &[
    ResetOption {
        section: "reference",
        key: "kind",
        flat: "reference_kind",
        kind: Kind::Choice(&AttitudeKind::NAMES),
        unit: "",
        doc: "shape of the unit angle signal: step (one to three filtered steps), sine or hold",
        set: |o, v| o.attitude.kind = AttitudeKind::parse(v.str()).ok(),
        get: |s| Value::Str(attitude_of(s).kind.name().into()),
    },
    ResetOption {
        section: "reference",
        key: "amplitude",
        flat: "reference_amplitude",
        kind: Kind::Floats(3),
        unit: "deg",
        doc: "signed amplitude [alpha, beta, bank] about the trimmed alpha0, 0 and mu0; abs at most 3, 0.5, 20; alpha_ref inside [-2, 12]",
        set: |o, v| o.attitude.amplitude_deg = Some(v.array()),
        get: |s| Value::Floats(attitude_of(s).amplitude_deg.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "times",
        flat: "reference_times",
        kind: Kind::Floats(3),
        unit: "s",
        doc: "step times, ordered, in [0, 1e5] (step)",
        set: |o, v| o.attitude.times_s = Some(v.array()),
        get: |s| Value::Floats(attitude_of(s).times_s.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "levels",
        flat: "reference_levels",
        kind: Kind::Floats(3),
        unit: "",
        doc: "level of the unit signal after each step, in [-1, 1] (step; a repeated level is no step)",
        set: |o, v| o.attitude.levels = Some(v.array()),
        get: |s| Value::Floats(attitude_of(s).levels.to_vec()),
    },
    ResetOption {
        section: "reference",
        key: "frequency",
        flat: "reference_frequency",
        kind: Kind::Floats(3),
        unit: "Hz",
        doc: "frequency per axis, in [0.05, 0.3] (sine)",
        set: |o, v| o.attitude.frequency_hz = Some(v.array()),
        get: |s| Value::Floats(attitude_of(s).frequency_hz.to_vec()),
    },
];

fn attitude_of(s: &Scenario) -> AttitudeSpec {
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

/// The reset option of `task` whose flat key is `flat`, if any.
pub fn reset_option_of(task: Task, flat: &str) -> Option<&'static ResetOption> {
    match task {
        Task::Rate => reset_option(flat),
        Task::Attitude => reset_options_of(task).into_iter().find(|o| o.flat == flat),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_the_setters() {
        let d = EnvConfig::default();
        let mut c = EnvConfig::default();
        for p in ENV_PARAMS {
            (p.set)(&mut c, &(p.get)(&d));
        }
        assert_eq!(c, d);
        c.validate().unwrap();
    }

    #[test]
    fn condition_fields_round_trip_and_override_a_base() {
        for set in ConditionSet::ALL {
            let c = set.conditions();
            let entries: Vec<(&'static str, Value)> = CONDITION_FIELDS
                .iter()
                .map(|f| (f.name, (f.get)(&c)))
                .collect();
            assert_eq!(custom_conditions(&entries).unwrap(), c);
            // a base alone is that set
            let base = [(CONDITIONS_BASE_KEY, Value::Str(set.name().into()))];
            assert_eq!(custom_conditions(&base).unwrap(), c);
        }
        // the default base is realistic; given keys override it, the others stay
        let c = custom_conditions(&[
            ("rate_noise", Value::Float(0.0)),
            ("airspeed", Value::Floats(vec![4000.0, 4200.0])),
            (
                "altitude_weights",
                Value::Bins(vec![[38_000.0, 42_000.0, 1.0]]),
            ),
        ])
        .unwrap();
        let r = Conditions::realistic();
        assert_eq!(c.sensors.rate_noise_deg_s, 0.0);
        assert_eq!(c.sensors.angle_noise_deg, r.sensors.angle_noise_deg);
        assert_eq!(c.speed, SpeedRange::Airspeed([4000.0, 4200.0]));
        assert_eq!(c.altitude_weights(), &[[38_000.0, 42_000.0, 1.0]]);
        assert_eq!((c.altitude_m, c.aero_factor), (r.altitude_m, r.aero_factor));
    }

    #[test]
    fn bad_condition_dicts_name_their_key() {
        let field = |e: &[(&'static str, Value)]| match custom_conditions(e) {
            Err(crate::error::SimError::InvalidInput { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let both = [
            ("mach", Value::Floats(vec![11.0, 12.0])),
            ("airspeed", Value::Floats(vec![4000.0, 4100.0])),
        ];
        assert_eq!(field(&both), "conditions.mach");
        assert_eq!(field(&[("nope", Value::Float(1.0))]), "conditions.nope");
        let base = [(CONDITIONS_BASE_KEY, Value::Str("nice".into()))];
        assert_eq!(field(&base), "conditions.base");
        let low = [("altitude", Value::Floats(vec![10.0, 20.0]))];
        assert_eq!(field(&low), "conditions.altitude");
        let outside = [(
            "altitude_weights",
            Value::Bins(vec![[20_000.0, 30_000.0, 1.0]]),
        )];
        assert_eq!(field(&outside), "conditions.altitude_weights");
    }

    #[test]
    fn scenario_round_trips_through_the_options() {
        let s = Scenario::default();
        let mut o = ScenarioOptions::default();
        for r in RESET_OPTIONS {
            (r.set)(&mut o, &(r.get)(&s));
        }
        assert_eq!(o, s.to_options());
        // the attitude task's options round-trip its scenario
        let a = Scenario {
            attitude: Some(AttitudeSpec {
                kind: AttitudeKind::Step,
                amplitude_deg: [1.0, -0.25, 10.0],
                ..AttitudeSpec::default()
            }),
            ..Scenario::default()
        };
        let mut o = ScenarioOptions::default();
        for r in reset_options_of(Task::Attitude) {
            (r.set)(&mut o, &(r.get)(&a));
        }
        let mut want = a.to_options();
        (
            want.reference_kind,
            want.reference_amplitude_deg_s,
            want.reference_frequency_hz,
            want.reference_phase_rad,
        ) = (None, None, None, None);
        assert_eq!(o, want);
        let flats: Vec<&str> = RESET_OPTIONS.iter().map(|r| r.flat).collect();
        let mut dedup = flats.clone();
        dedup.sort();
        dedup.dedup();
        assert_eq!(dedup.len(), flats.len());
    }
}
