//! U.S. Standard Atmosphere 1976 up to 86 km and inverse-square gravity (docs/model.md §4).
//!
//! Geopotential altitude H = z r0 / (r0 + z) with r0 = 6 356 766 m. In a layer with base
//! (H_b, T_b, P_b) and lapse rate L:
//! T = T_b + L (H − H_b); P = P_b (T/T_b)^(−g0/(R L)) for L ≠ 0, P = P_b exp(−g0 (H − H_b)/(R T_b))
//! for L = 0; ρ = P/(R T); a = sqrt(γ_air R T). Base pressures are carried up from P0 = 101 325 Pa.
//! Gravity g(h) = g0 (Re/(Re + h))², Re = 6 371 000 m, along NED +z.
//!
//! Written once over [`Real`]: `f64` for the `Simulator`, trim and the sensors, lane vectors for
//! the batch, with the same bits (the layer is a select, both pressure laws one exponential of
//! the lane algorithms of [`crate::num::math`]).
//!
//! Outside [0, 86 km] the nearest layer is extrapolated (the flight envelope of docs/model.md §8 ends an
//! episode long before that, but open-loop runs must not produce NaN).

use std::sync::OnceLock;

use crate::num::{Lhs, Real};

/// Standard gravity g0 (m/s²).
pub const G0: f64 = 9.80665;
/// Specific gas constant of air R (J/(kg·K)).
pub const R_AIR: f64 = 287.05287;
/// Ratio of specific heats γ_air (-).
pub const GAMMA_AIR: f64 = 1.4;
/// Effective Earth radius for geopotential altitude r0 (m).
pub const R0_GEOPOTENTIAL_M: f64 = 6_356_766.0;
/// Earth radius for gravity Re (m).
pub const RE_GRAVITY_M: f64 = 6_371_000.0;
/// Sea-level pressure P0 (Pa).
pub const P0_PA: f64 = 101_325.0;

/// Layer bases (H_b (m), T_b (K), L (K/m)); docs/model.md §4.
pub(crate) const LAYERS: [(f64, f64, f64); 7] = [
    (0.0, 288.15, -0.0065),
    (11_000.0, 216.65, 0.0),
    (20_000.0, 216.65, 0.001),
    (32_000.0, 228.65, 0.0028),
    (47_000.0, 270.65, 0.0),
    (51_000.0, 270.65, -0.0028),
    (71_000.0, 214.65, -0.002),
];

/// One evaluation of the atmosphere at a geometric altitude (`f64`, or one per lane).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtmosphereSample<T = f64> {
    /// Temperature T (K).
    pub temperature_k: T,
    /// Static pressure P (Pa).
    pub pressure_pa: T,
    /// Density ρ (kg/m³).
    pub density_kg_m3: T,
    /// Speed of sound a (m/s).
    pub speed_of_sound_m_s: T,
}

/// The exponent −g0/(R L) of each layer's pressure law (0 in an isothermal layer, where it is
/// unused).
const EXPONENTS: [f64; 7] = {
    let mut e = [0.0; 7];
    let mut i = 0;
    while i < 7 {
        let lapse = LAYERS[i].2;
        e[i] = if lapse == 0.0 {
            0.0
        } else {
            -G0 / (R_AIR * lapse)
        };
        i += 1;
    }
    e
};

/// 1/T_b of each layer (1/K): a multiplication instead of a division.
const INV_BASE_TEMPERATURES: [f64; 7] = {
    let mut r = [0.0; 7];
    let mut i = 0;
    while i < 7 {
        r[i] = 1.0 / LAYERS[i].1;
        i += 1;
    }
    r
};

/// 1/R (kg·K/J).
const INV_R_AIR: f64 = 1.0 / R_AIR;
/// γ_air R (J/(kg·K)).
const GAMMA_R_AIR: f64 = GAMMA_AIR * R_AIR;

/// P/P_b at dh = H − H_b above the base of a layer (T_b, L): both layer forms as one exponential,
/// P/P_b = exp(a) with a = −g0 dh/(R T_b) (L = 0) or a = −g0/(R L) ln(T/T_b) (L ≠ 0). `inv_tb` is
/// 1/T_b, `expo` the layer's −g0/(R L), `t` = T_b + L dh.
#[inline(always)]
fn pressure_ratio<T: Real>(lapse: T, expo: T, inv_tb: T, dh: T, t: T) -> T
where
    f64: Lhs<T>,
{
    let iso = lapse.eq(T::splat(0.0));
    let arg = T::select(iso, -G0 * dh * inv_tb * INV_R_AIR, expo * (t * inv_tb).ln());
    arg.exp()
}

/// Base pressures of the seven layers (Pa), each carried up from the one below by the layer law
/// of [`ussa76`] (the same arithmetic).
pub(crate) fn base_pressures() -> &'static [f64; 7] {
    static TABLE: OnceLock<[f64; 7]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut p = [0.0; 7];
        p[0] = P0_PA;
        for i in 1..7 {
            let (h_b, t_b, lapse) = LAYERS[i - 1];
            let dh = LAYERS[i].0 - h_b;
            let t = t_b + lapse * dh;
            let inv_tb = INV_BASE_TEMPERATURES[i - 1];
            p[i] = p[i - 1] * pressure_ratio(lapse, EXPONENTS[i - 1], inv_tb, dh, t);
        }
        p
    })
}

/// Geopotential altitude H (m) of a geometric altitude z (m).
#[inline(always)]
pub fn geopotential_altitude<T: Real>(z_m: T) -> T
where
    f64: Lhs<T>,
{
    z_m * R0_GEOPOTENTIAL_M / (R0_GEOPOTENTIAL_M + z_m)
}

/// USSA-76 at geometric altitude `altitude_m` (m) (docs/model.md §4), per lane: the layer is
/// chosen by a cascade of selects on H ≥ H_b (the layer constants, reciprocals included).
#[inline(always)]
pub fn ussa76<T: Real>(altitude_m: T) -> AtmosphereSample<T>
where
    f64: Lhs<T>,
{
    let pb_table = base_pressures();
    let hg = geopotential_altitude(altitude_m);
    let mut hb = T::splat(LAYERS[0].0);
    let mut tb = T::splat(LAYERS[0].1);
    let mut inv_tb = T::splat(INV_BASE_TEMPERATURES[0]);
    let mut lapse = T::splat(LAYERS[0].2);
    let mut pb = T::splat(pb_table[0]);
    let mut expo = T::splat(EXPONENTS[0]);
    for i in 1..LAYERS.len() {
        let m = hg.ge(T::splat(LAYERS[i].0));
        hb = T::select(m, T::splat(LAYERS[i].0), hb);
        tb = T::select(m, T::splat(LAYERS[i].1), tb);
        inv_tb = T::select(m, T::splat(INV_BASE_TEMPERATURES[i]), inv_tb);
        lapse = T::select(m, T::splat(LAYERS[i].2), lapse);
        pb = T::select(m, T::splat(pb_table[i]), pb);
        expo = T::select(m, T::splat(EXPONENTS[i]), expo);
    }
    let dh = hg - hb;
    let t = tb + lapse * dh;
    let p = pb * pressure_ratio(lapse, expo, inv_tb, dh, t);
    AtmosphereSample {
        temperature_k: t,
        pressure_pa: p,
        density_kg_m3: p / (R_AIR * t),
        speed_of_sound_m_s: (GAMMA_R_AIR * t).sqrt(),
    }
}

/// Gravity magnitude g(h) (m/s²) at geometric altitude h (m) (docs/model.md §4).
#[inline(always)]
pub fn gravity<T: Real>(altitude_m: T) -> T
where
    f64: Lhs<T>,
{
    let k = RE_GRAVITY_M / (RE_GRAVITY_M + altitude_m);
    G0 * k * k
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn reference_point_33km() {
        // docs/model.md §4: z = 33 000 m → T = 230.97 K, ρ = 1.15730e-2 kg/m³, a = 304.67 m/s.
        let s = ussa76(33_000.0);
        assert!(
            rel(s.temperature_k, 230.97) < 0.5e-2 / 230.97,
            "{}",
            s.temperature_k
        );
        assert!(
            rel(s.density_kg_m3, 1.15730e-2) < 1e-5,
            "{}",
            s.density_kg_m3
        );
        assert!(
            (s.speed_of_sound_m_s - 304.67).abs() < 0.005,
            "{}",
            s.speed_of_sound_m_s
        );
        let mach = 4590.0 / s.speed_of_sound_m_s;
        assert!((mach - 15.07).abs() < 0.005);
        let qbar = 0.5 * s.density_kg_m3 * 4590.0_f64.powi(2);
        assert!((qbar - 121.9e3).abs() < 50.0, "{qbar}");
    }

    #[test]
    fn sea_level_and_continuity() {
        let s = ussa76(0.0);
        assert!(rel(s.pressure_pa, P0_PA) < 1e-12);
        assert!(rel(s.density_kg_m3, 1.225) < 1e-3);
        // Pressure and temperature are continuous across every layer base.
        for &(h_b, _, _) in LAYERS.iter().skip(1) {
            let z = h_b * R0_GEOPOTENTIAL_M / (R0_GEOPOTENTIAL_M - h_b);
            let below = ussa76(z - 1e-6);
            let above = ussa76(z + 1e-6);
            assert!(rel(below.pressure_pa, above.pressure_pa) < 1e-8);
            assert!((below.temperature_k - above.temperature_k).abs() < 1e-6);
        }
        // The tabulated 86 km values: P ≈ 0.3734 Pa, T ≈ 186.87 K.
        let top = ussa76(86_000.0);
        assert!(rel(top.pressure_pa, 0.3734) < 2e-3, "{}", top.pressure_pa);
    }

    #[test]
    fn gravity_inverse_square() {
        assert_eq!(gravity(0.0), G0);
        let g = gravity(33_000.0);
        assert!(rel(g, G0 * (6_371_000.0f64 / 6_404_000.0).powi(2)) < 1e-15);
    }
}
