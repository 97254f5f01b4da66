//! The observation of HSVCentroid-v0: its layout, scaling and decoding (docs/benchmark.md §1).
//!
//! Every entry is a physical value divided by a fixed scale (no offsets), stored as float32 and
//! clipped to ±[`OBS_BOUND`] — a bound that nothing inside the envelope of docs/model.md §8 comes near
//! (the largest in-envelope magnitude is 1.0). Entries 25–27 exist only with `observe_shift`.
//!
//! | index | name | physical unit | scale (unit per 1.0) |
//! |---|---|---|---|
//! | 0–2 | p, q, r | rad/s | 30°/s |
//! | 3–5 | p_ref, q_ref, r_ref | rad/s | 30°/s |
//! | 6–8 | p_ref_dot, q_ref_dot, r_ref_dot | rad/s² | 30°/s² |
//! | 9–11 | e_p, e_q, e_r (ω − ω_ref) | rad/s | 10°/s |
//! | 12 | α | rad | 12° |
//! | 13 | β | rad | 5° |
//! | 14 | μ | rad | 180° |
//! | 15 | V | m/s | 5000 m/s |
//! | 16 | h | m | 50 000 m |
//! | 17 | Mach | - | 24 |
//! | 18 | q̄ | Pa | 200 000 Pa |
//! | 19–21 | δR, δL, δr (actual) | rad | 20° |
//! | 22–24 | previous action [δa, δe, δr]/20° | - | 1 |
//! | 25–27 | Δx, Δy, Δz (privileged) | m | 2, 0.5, 0.5 m |

use nalgebra::Vector3;

use crate::physics::dynamics::{self, idx, AirData, AirState, FlightCondition, StateVector};
use crate::sensors::Measured;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Length of the observation without the privileged shift.
pub const OBS_DIM: usize = 25;
/// Length of the observation with `observe_shift`.
pub const OBS_DIM_PRIVILEGED: usize = 28;
/// Symmetric bound of every scaled entry.
pub const OBS_BOUND: f32 = 10.0;

/// Every entry of `raw` divided by its scale, rounded to float32 and clipped to ±[`OBS_BOUND`],
/// NaN mapped to 0 (the envelope check ends such an episode with `non_finite_state`): one
/// fixed-length loop, compiled for the instruction set of [`crate::num::simd_path`] (the same
/// IEEE operations per entry on every path, so the same bits).
fn scaled_f32(raw: &[f64; OBS_DIM_PRIVILEGED]) -> [f32; OBS_DIM_PRIVILEGED] {
    scaled_f32_with(crate::num::simd_path(), raw)
}

/// [`scaled_f32`] with the scales of another task's layout (the attitude task's,
/// `crate::env::attitude`), compiled as portable code: the same IEEE operations per entry.
fn scaled_f32_by(
    raw: &[f64; OBS_DIM_PRIVILEGED],
    scales: &[f64; OBS_DIM_PRIVILEGED],
) -> [f32; OBS_DIM_PRIVILEGED] {
    scale_entries_by(raw, scales)
}

/// [`scaled_f32`] on a given path (the best available one at or below it).
fn scaled_f32_with(
    path: crate::num::SimdPath,
    raw: &[f64; OBS_DIM_PRIVILEGED],
) -> [f32; OBS_DIM_PRIVILEGED] {
    use crate::num::SimdPath;
    match path.at_most() {
        // SAFETY (both arms): `at_most` returns only a path whose features pulp found on this CPU.
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx512 => unsafe { isa::scaled_f32_v4(raw) },
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 => unsafe { isa::scaled_f32_v3(raw) },
        _ => scale_entries(raw),
    }
}

#[inline(always)]
fn scale_entries(raw: &[f64; OBS_DIM_PRIVILEGED]) -> [f32; OBS_DIM_PRIVILEGED] {
    scale_entries_by(raw, &OBS_SCALES)
}

#[inline(always)]
fn scale_entries_by(
    raw: &[f64; OBS_DIM_PRIVILEGED],
    scales: &[f64; OBS_DIM_PRIVILEGED],
) -> [f32; OBS_DIM_PRIVILEGED] {
    let mut out = [0.0f32; OBS_DIM_PRIVILEGED];
    for ((o, r), scale) in out.iter_mut().zip(raw).zip(scales) {
        let v = (r / scale) as f32;
        *o = if v.is_nan() {
            0.0
        } else {
            v.clamp(-OBS_BOUND, OBS_BOUND)
        };
    }
    out
}

/// [`scale_entries`] compiled for x86-64-v3 and x86-64-v4 (pulp's `V3` and `V4` feature sets).
#[cfg(target_arch = "x86_64")]
mod isa {
    use super::{scale_entries, OBS_DIM_PRIVILEGED};

    #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c")]
    pub(super) fn scaled_f32_v3(raw: &[f64; OBS_DIM_PRIVILEGED]) -> [f32; OBS_DIM_PRIVILEGED] {
        scale_entries(raw)
    }

    #[target_feature(
        enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,avx512f,avx512dq,avx512bw,avx512cd,avx512vl"
    )]
    pub(super) fn scaled_f32_v4(raw: &[f64; OBS_DIM_PRIVILEGED]) -> [f32; OBS_DIM_PRIVILEGED] {
        scale_entries(raw)
    }
}

/// Names of the entries, in order.
pub const OBS_NAMES: [&str; OBS_DIM_PRIVILEGED] = [
    "p",
    "q",
    "r",
    "p_ref",
    "q_ref",
    "r_ref",
    "p_ref_dot",
    "q_ref_dot",
    "r_ref_dot",
    "e_p",
    "e_q",
    "e_r",
    "alpha",
    "beta",
    "mu",
    "V",
    "h",
    "mach",
    "qbar",
    "delta_R",
    "delta_L",
    "delta_r",
    "prev_action_a",
    "prev_action_e",
    "prev_action_r",
    "shift_x",
    "shift_y",
    "shift_z",
];

/// Physical value of one scaled unit of each entry (SI: rad, rad/s, rad/s², m/s, m, Pa).
pub const OBS_SCALES: [f64; OBS_DIM_PRIVILEGED] = [
    30.0 * DEG,
    30.0 * DEG,
    30.0 * DEG,
    30.0 * DEG,
    30.0 * DEG,
    30.0 * DEG,
    30.0 * DEG,
    30.0 * DEG,
    30.0 * DEG,
    10.0 * DEG,
    10.0 * DEG,
    10.0 * DEG,
    12.0 * DEG,
    5.0 * DEG,
    180.0 * DEG,
    5000.0,
    50_000.0,
    24.0,
    200_000.0,
    20.0 * DEG,
    20.0 * DEG,
    20.0 * DEG,
    1.0,
    1.0,
    1.0,
    2.0,
    0.5,
    0.5,
];

/// A named group of consecutive observation entries (what `decode_observation` returns).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsGroup {
    /// Key of the group in `decode_observation`'s dict.
    pub name: &'static str,
    /// First index.
    pub start: usize,
    /// One past the last index.
    pub stop: usize,
    /// Physical unit of the decoded values.
    pub unit: &'static str,
    /// The physical value of 1.0 (the entries' [`OBS_SCALES`]), for people.
    pub scale: &'static str,
}

/// The observation's groups, in index order; together they cover every entry once.
pub const OBS_LAYOUT: [ObsGroup; 14] = [
    group("omega", 0, 3, "rad/s", "30 °/s"),
    group("omega_ref", 3, 6, "rad/s", "30 °/s"),
    group("omega_ref_dot", 6, 9, "rad/s²", "30 °/s²"),
    group("rate_error", 9, 12, "rad/s", "10 °/s"),
    group("alpha", 12, 13, "rad", "12°"),
    group("beta", 13, 14, "rad", "5°"),
    group("mu", 14, 15, "rad", "180°"),
    group("airspeed", 15, 16, "m/s", "5000 m/s"),
    group("altitude", 16, 17, "m", "50 000 m"),
    group("mach", 17, 18, "-", "24"),
    group("qbar", 18, 19, "Pa", "200 000 Pa"),
    group("deflection", 19, 22, "rad", "20°"),
    group("previous_action", 22, 25, "-", "1"),
    group("shift", 25, 28, "m", "2, 0.5, 0.5 m"),
];

const fn group(
    name: &'static str,
    start: usize,
    stop: usize,
    unit: &'static str,
    scale: &'static str,
) -> ObsGroup {
    ObsGroup {
        name,
        start,
        stop,
        unit,
        scale,
    }
}

/// The group named `name`.
pub fn obs_group(name: &str) -> Option<&'static ObsGroup> {
    OBS_LAYOUT.iter().find(|g| g.name == name)
}

/// The observation in physical units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Observation {
    /// Body rates ω (rad/s).
    pub omega_b: Vector3<f64>,
    /// Reference rates ω_ref (rad/s).
    pub omega_ref: Vector3<f64>,
    /// Reference rate derivatives ω̇_ref (rad/s²).
    pub omega_ref_dot: Vector3<f64>,
    /// Rate errors e = ω − ω_ref (rad/s).
    pub rate_error: Vector3<f64>,
    /// α, β, μ, M, h, V, q̄.
    pub air: AirState,
    /// Actual surface deflections [δR, δL, δr] (rad).
    pub delta: Vector3<f64>,
    /// Previous normalised action [δa, δe, δr]/20°.
    pub previous_action: Vector3<f64>,
    /// True shift r (m) (privileged observation only).
    pub shift_b: Option<Vector3<f64>>,
}

impl Observation {
    /// Length of the encoded vector.
    pub fn dim(&self) -> usize {
        if self.shift_b.is_some() {
            OBS_DIM_PRIVILEGED
        } else {
            OBS_DIM
        }
    }

    /// Writes the scaled, clipped float32 encoding into `out` (length `dim()`).
    pub fn encode(&self, out: &mut [f32]) {
        let scaled = scaled_f32(&self.raw());
        let n = self.dim().min(out.len());
        out[..n].copy_from_slice(&scaled[..n]);
    }

    /// [`Self::encode`] with the scales of another layout (the attitude task's).
    pub fn encode_by(&self, scales: &[f64; OBS_DIM_PRIVILEGED], out: &mut [f32]) {
        let scaled = scaled_f32_by(&self.raw(), scales);
        let n = self.dim().min(out.len());
        out[..n].copy_from_slice(&scaled[..n]);
    }

    /// The entries in physical units, in layout order (zeros past `dim()`).
    fn raw(&self) -> [f64; OBS_DIM_PRIVILEGED] {
        let mut raw = [0.0f64; OBS_DIM_PRIVILEGED];
        raw[0..3].copy_from_slice(self.omega_b.as_slice());
        raw[3..6].copy_from_slice(self.omega_ref.as_slice());
        raw[6..9].copy_from_slice(self.omega_ref_dot.as_slice());
        raw[9..12].copy_from_slice(self.rate_error.as_slice());
        let a = &self.air;
        raw[12] = a.alpha_rad;
        raw[13] = a.beta_rad;
        raw[14] = a.mu_rad;
        raw[15] = a.airspeed_m_s;
        raw[16] = a.altitude_m;
        raw[17] = a.mach;
        raw[18] = a.qbar_pa;
        raw[19..22].copy_from_slice(self.delta.as_slice());
        raw[22..25].copy_from_slice(self.previous_action.as_slice());
        if let Some(s) = self.shift_b {
            raw[25..28].copy_from_slice(s.as_slice());
        }
        raw
    }

    /// Decodes a scaled vector of length 25 or 28.
    pub fn decode(obs: &[f32]) -> Self {
        Self::decode_by(obs, &OBS_SCALES)
    }

    /// [`Self::decode`] with the scales of another layout (the attitude task's).
    pub fn decode_by(obs: &[f32], scales: &[f64; OBS_DIM_PRIVILEGED]) -> Self {
        let v = |i: usize| obs[i] as f64 * scales[i];
        let v3 = |i: usize| Vector3::new(v(i), v(i + 1), v(i + 2));
        Self {
            omega_b: v3(0),
            omega_ref: v3(3),
            omega_ref_dot: v3(6),
            rate_error: v3(9),
            air: AirState {
                alpha_rad: v(12),
                beta_rad: v(13),
                mu_rad: v(14),
                airspeed_m_s: v(15),
                altitude_m: v(16),
                mach: v(17),
                qbar_pa: v(18),
            },
            delta: v3(19),
            previous_action: v3(22),
            shift_b: (obs.len() >= OBS_DIM_PRIVILEGED).then(|| v3(25)),
        }
    }

    /// The observation of a simulated state: rates, air data, bank μ (rad) and deflections from
    /// `x` and `air`, with the reference, the previous action and (privileged) the shift.
    pub fn of_state(
        x: &StateVector,
        air: &AirData,
        mu_rad: f64,
        omega_ref: Vector3<f64>,
        omega_ref_dot: Vector3<f64>,
        previous_action: Vector3<f64>,
        shift_b: Option<Vector3<f64>>,
    ) -> Self {
        let omega = dynamics::block3(x, idx::OMEGA);
        Self {
            omega_b: omega,
            omega_ref,
            omega_ref_dot,
            rate_error: omega - omega_ref,
            air: AirState::new(air, mu_rad),
            delta: dynamics::block3(x, idx::DELTA),
            previous_action,
            shift_b,
        }
    }

    /// The observation of a measured state (docs/benchmark.md §2): every entry from the
    /// flight computer's view `m` — the rate errors are ω_m − ω_ref — with the surfaces
    /// `delta` (rad, measured exactly), the reference, the previous action and (privileged) the
    /// true shift.
    pub fn from_measured(
        m: &Measured,
        delta: Vector3<f64>,
        omega_ref: Vector3<f64>,
        omega_ref_dot: Vector3<f64>,
        previous_action: Vector3<f64>,
        shift_b: Option<Vector3<f64>>,
    ) -> Self {
        Self {
            omega_b: m.omega_b,
            omega_ref,
            omega_ref_dot,
            rate_error: m.omega_b - omega_ref,
            air: m.air,
            delta,
            previous_action,
            shift_b,
        }
    }

    /// The flight condition a model-based controller rebuilds from this observation.
    pub fn flight_condition(&self) -> FlightCondition {
        FlightCondition {
            altitude_m: self.air.altitude_m,
            airspeed_m_s: self.air.airspeed_m_s,
            alpha_rad: self.air.alpha_rad,
            beta_rad: self.air.beta_rad,
            omega_b: self.omega_b,
            delta: self.delta,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::SimdPath;

    /// Every lane path scales, rounds and clips each entry with the bits of the scalar division
    /// (values in range, on the bound, beyond it, infinite and NaN).
    #[test]
    fn scaling_is_the_same_on_every_path() {
        let specials = [
            0.0,
            -0.0,
            1e-310,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for k in 0..200 {
            let mut raw = [0.0; OBS_DIM_PRIVILEGED];
            for (i, r) in raw.iter_mut().enumerate() {
                let u = ((k * 31 + i * 17) % 97) as f64 / 97.0 - 0.5;
                *r = if (k + i) % 13 == 0 {
                    specials[(k + i) % specials.len()]
                } else {
                    u * OBS_SCALES[i] * [0.3, 3.0, 25.0][(k + i) % 3]
                };
            }
            let want: Vec<u32> = raw
                .iter()
                .zip(&OBS_SCALES)
                .map(|(r, s)| {
                    let v = (r / s) as f32;
                    if v.is_nan() {
                        0.0f32
                    } else {
                        v.clamp(-OBS_BOUND, OBS_BOUND)
                    }
                    .to_bits()
                })
                .collect();
            for path in SimdPath::ALL.into_iter().filter(|p| p.available()) {
                let got: Vec<u32> = scaled_f32_with(path, &raw).map(f32::to_bits).to_vec();
                assert_eq!(got, want, "{path:?}, case {k}");
            }
        }
    }

    #[test]
    fn round_trip() {
        let o = Observation {
            omega_b: Vector3::new(0.01, -0.02, 0.003),
            omega_ref: Vector3::new(0.02, 0.0, -0.01),
            omega_ref_dot: Vector3::new(0.1, -0.1, 0.0),
            rate_error: Vector3::new(-0.01, -0.02, 0.013),
            air: AirState {
                alpha_rad: 0.03,
                beta_rad: -0.01,
                mu_rad: 0.2,
                airspeed_m_s: 4590.0,
                altitude_m: 33_000.0,
                mach: 15.07,
                qbar_pa: 121_900.0,
            },
            delta: Vector3::new(-0.04, -0.05, 0.01),
            previous_action: Vector3::new(0.1, -0.2, 0.0),
            shift_b: Some(Vector3::new(0.3, 0.1, -0.05)),
        };
        let mut buf = [0f32; OBS_DIM_PRIVILEGED];
        o.encode(&mut buf);
        let back = Observation::decode(&buf);
        assert!((back.air.altitude_m - 33_000.0).abs() < 0.01);
        assert!((back.omega_b - o.omega_b).norm() < 1e-8);
        assert!((back.shift_b.unwrap() - o.shift_b.unwrap()).norm() < 1e-7);
        assert!(buf.iter().all(|x| x.abs() <= 1.0));
    }

    #[test]
    fn clipping_and_nan() {
        let o = Observation {
            omega_b: Vector3::new(100.0, f64::NAN, 0.0),
            ..Default::default()
        };
        let mut buf = [0f32; OBS_DIM];
        o.encode(&mut buf);
        assert_eq!(buf[0], OBS_BOUND);
        assert_eq!(buf[1], 0.0);
    }
}
