//! The public contract of HSVCentroid-v0, written once: every constructor keyword with its kind,
//! unit and default (read from [`EnvConfig::default`]), every `reset(options=...)` key with its
//! (section, key) and kind, the keys of the `Simulator`'s `config` and `initial` dicts
//! ([`SIMULATOR_CONFIG`], [`SIMULATOR_INITIAL`]), the enum names and the size and time bounds
//! (docs/benchmark.md §1–§3). One file per table: `simulator_keys.rs`, `condition_fields.rs`,
//! `env_params.rs`, `reset_options.rs`; this file holds the kinds and values that cross the seam.
//!
//! The Python binding reads values through these tables (one validation layer, in Rust), exports
//! them (`hsv_env._core.ENV_DEFAULTS`, `RESET_OPTIONS`, …) and the README's option lists are
//! generated from them. Adding a keyword or a reset option is one entry in its table.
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

mod condition_fields;
mod env_params;
mod reset_options;
mod simulator_keys;

pub use condition_fields::*;
pub use env_params::*;
pub use reset_options::*;
pub use simulator_keys::*;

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
        assert_eq!(o, a.to_options());
        assert_eq!(a.to_options().reference, Default::default());
        // (section, key) names one entry
        for task in [Task::Rate, Task::Attitude] {
            let keys: Vec<(&str, &str)> = reset_options_of(task)
                .iter()
                .map(|r| (r.section, r.key))
                .collect();
            let mut dedup = keys.clone();
            dedup.sort();
            dedup.dedup();
            assert_eq!(dedup.len(), keys.len());
        }
    }

    /// The (section, field) of every leaf of `o` that is given (`None`-valued leaves left out
    /// unless `all`), read off its serde form: top-level fields under `""`, a section struct's
    /// under its field name (`attitude` for the attitude task's reference section). A section
    /// is a field that is a map in the default options (a given value may be a map too: a
    /// custom condition set).
    fn option_leaves(o: &ScenarioOptions, all: bool) -> Vec<(String, String)> {
        use ciborium::Value as V;
        let text = |k: &V| k.as_text().expect("a field name").to_string();
        let map = |o: &ScenarioOptions| match V::serialized(o).unwrap() {
            V::Map(m) => m,
            _ => panic!("ScenarioOptions serializes as a map"),
        };
        let sections: Vec<String> = map(&ScenarioOptions::default())
            .iter()
            .filter(|(_, v)| v.is_map())
            .map(|(k, _)| text(k))
            .collect();
        let mut out = Vec::new();
        for (k, v) in &map(o) {
            match v.as_map() {
                Some(fields) if sections.contains(&text(k)) => {
                    for (f, x) in fields {
                        if all || !x.is_null() {
                            out.push((text(k), text(f)));
                        }
                    }
                }
                _ if all || !v.is_null() => out.push((String::new(), text(k))),
                _ => {}
            }
        }
        out
    }

    /// A value of `kind` that its setter accepts.
    fn sample(kind: &Kind) -> Value {
        match kind {
            Kind::Float => Value::Float(1.0),
            Kind::Floats(n) => Value::Floats(vec![1.0; *n]),
            Kind::Int { min, .. } => Value::Int(*min),
            Kind::Choice(names) => Value::Str(names[0].into()),
            Kind::Conditions => Value::Str(ConditionSet::NAMES[0].into()),
            other => panic!("no reset option has the kind {other:?}: give it a sample here"),
        }
    }

    /// Adding a reset option is one entry in the table: every field of every section struct
    /// of [`ScenarioOptions`] has exactly one entry of [`RESET_OPTIONS`] or
    /// [`ATTITUDE_REFERENCE_OPTIONS`] (in the section of that name) whose setter stores into it,
    /// and every entry stores into exactly one field. A field without an entry (an option the
    /// binding could not read) or an entry without its own field fails here.
    #[test]
    fn every_option_field_has_exactly_one_entry_and_every_entry_one_field() {
        let fields = option_leaves(&ScenarioOptions::default(), true);
        assert!(fields.len() >= 30, "{fields:?}");
        let tables = [
            (RESET_OPTIONS, None),
            (ATTITUDE_REFERENCE_OPTIONS, Some("attitude")),
        ];
        let mut hit: Vec<(String, String)> = Vec::new();
        for (table, struct_field) in tables {
            for r in table {
                let mut o = ScenarioOptions::default();
                (r.set)(&mut o, &sample(&r.kind));
                let set = option_leaves(&o, false);
                assert_eq!(set.len(), 1, "{} stores into {set:?}", r.display());
                let (section, field) = set[0].clone();
                assert_eq!(
                    section,
                    struct_field.unwrap_or(r.section),
                    "{} stores into {section}.{field}",
                    r.display()
                );
                assert!(
                    !hit.contains(&set[0]),
                    "{section}.{field} has a second entry, {}",
                    r.display()
                );
                hit.push(set[0].clone());
            }
        }
        let missing: Vec<_> = fields.iter().filter(|f| !hit.contains(f)).collect();
        assert!(
            missing.is_empty(),
            "fields without a reset option: {missing:?}"
        );
        assert_eq!(hit.len(), fields.len());
    }
}
