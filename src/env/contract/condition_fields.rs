//! The keys of a custom condition set (docs/benchmark.md §2, docs/env.md "Custom training
//! distributions"): a named base and the fields that override it.

use super::*;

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
