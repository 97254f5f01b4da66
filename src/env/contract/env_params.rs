//! The constructor keywords of HSVCentroid-v0 ([`EnvConfig`]), in documentation order, and
//! the retired ones with what replaces them.

use super::*;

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
