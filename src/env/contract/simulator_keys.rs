//! The keys of the `Simulator`'s dicts: `config` ([`SimConfig`]) and `reset(initial)`
//! ([`InitialCondition`]), with kind, unit and doc (docs/model.md §2, §5, §7).

use super::*;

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
