//! The sensor model of HSVCentroid-v0 (docs/benchmark.md §2): a measured state built from the
//! true one, from which the whole observation is computed.
//!
//! Per control step, with n a standard normal draw from the episode's sensor generator:
//!
//! ```text
//! ω_m = ω + b + σ_ω n        (per axis; b the gyro bias of the episode)
//! α_m = α + σ_a n,  β_m = β + σ_a n,  μ_m = μ + σ_a n
//! V_m = V + σ_V n,  h_m = h + σ_h n
//! M_m = V_m / a(h_m),  q̄_m = ½ ρ(h_m) V_m²      (nominal USSA-76: no density error)
//! ```
//! Eight normals are drawn per step in the order p, q, r, α, β, μ, V, h, whatever the σ (so the
//! stream does not depend on the values); a zero σ or bias leaves its value exactly true. They
//! are Box–Muller draws, √(−2 ln u₁) cos(2π u₂) with u₁ = 1 − U, u₂ = U from the generator,
//! computed as one 8-lane vector by [`crate::num::normals8`] (the same bits on every SIMD path;
//! within a few ulps of [`normal`]). The
//! rate errors of the observation are ω_m − ω_ref; the surface positions are measured exactly.
//! So every entry of the observation agrees with every other, as a flight computer's would.
//! The true state is kept for everything that judges a controller (metrics, envelope,
//! reward).
//!
//! M_m and q̄_m go through the nominal atmosphere in lanes: [`mach_and_qbar8`] evaluates eight
//! measured (V_m, h_m) at once on the run-time lane path (a batch's lane group; the single env
//! fills one), with the bits of the `f64` [`atmosphere::ussa76`] in every lane.
//!
//! Units of the parameters (also those of the `sensors` reset option): rate noise σ_ω and bias b
//! in deg/s, angle noise σ_a in deg, airspeed noise σ_V in m/s, altitude noise σ_h in m.

use nalgebra::Vector3;
use rand::Rng;

use crate::error::SimError;
use crate::num::{simd_path, Lhs, Real, SimdPath, V};
use crate::physics::atmosphere;
use crate::physics::dynamics::{self, AirData, AirState};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Largest accepted noise σ and bias per quantity: rate (deg/s), angle (deg), airspeed (m/s),
/// altitude (m) — far beyond any real sensor, small enough that the measured state stays
/// meaningful for the nominal model.
pub const SENSOR_LIMITS: [f64; 4] = [5.0, 5.0, 500.0, 5000.0];

/// A standard normal draw (Box–Muller; 1 − U ∈ (0, 1] keeps the log finite).
pub fn normal<R: Rng>(rng: &mut R) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// The sensor part of a condition set: noise levels and the bound of the gyro bias.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorSpec {
    /// σ of the rate-gyro white noise per axis (deg/s).
    pub rate_noise_deg_s: f64,
    /// The gyro bias of each axis is drawn U(−b, b) per episode (deg/s).
    pub rate_bias_max_deg_s: f64,
    /// σ of the α, β and μ noise (deg).
    pub angle_noise_deg: f64,
    /// σ of the airspeed noise (m/s).
    pub airspeed_noise_m_s: f64,
    /// σ of the altitude noise (m).
    pub altitude_noise_m: f64,
}

impl SensorSpec {
    /// The realistic sensors of docs/benchmark.md §2.
    pub fn realistic() -> Self {
        Self {
            rate_noise_deg_s: 0.02,
            rate_bias_max_deg_s: 0.01,
            angle_noise_deg: 0.05,
            airspeed_noise_m_s: 1.0,
            altitude_noise_m: 5.0,
        }
    }

    /// Perfect sensors.
    pub fn perfect() -> Self {
        Self {
            rate_noise_deg_s: 0.0,
            rate_bias_max_deg_s: 0.0,
            angle_noise_deg: 0.0,
            airspeed_noise_m_s: 0.0,
            altitude_noise_m: 0.0,
        }
    }

    /// The episode's sensors with the drawn gyro bias.
    pub fn with_bias(&self, rate_bias_deg_s: [f64; 3]) -> Sensors {
        Sensors {
            rate_noise_deg_s: self.rate_noise_deg_s,
            rate_bias_deg_s,
            angle_noise_deg: self.angle_noise_deg,
            airspeed_noise_m_s: self.airspeed_noise_m_s,
            altitude_noise_m: self.altitude_noise_m,
        }
    }

    /// Checks ranges.
    pub fn validate(&self) -> Result<(), SimError> {
        self.with_bias([self.rate_bias_max_deg_s; 3]).validate()
    }
}

/// The sensors of one episode (all values written out in the scenario, so it replays).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sensors {
    /// σ of the rate-gyro noise (deg/s).
    pub rate_noise_deg_s: f64,
    /// Gyro bias per axis p, q, r (deg/s).
    pub rate_bias_deg_s: [f64; 3],
    /// σ of the α, β, μ noise (deg).
    pub angle_noise_deg: f64,
    /// σ of the airspeed noise (m/s).
    pub airspeed_noise_m_s: f64,
    /// σ of the altitude noise (m).
    pub altitude_noise_m: f64,
}

impl Default for Sensors {
    fn default() -> Self {
        SensorSpec::perfect().with_bias([0.0; 3])
    }
}

fn check(key: &str, v: f64, max: f64, signed: bool, unit: &str) -> Result<(), SimError> {
    let lo = if signed { -max } else { 0.0 };
    if v.is_finite() && (lo..=max).contains(&v) {
        Ok(())
    } else {
        Err(SimError::invalid(
            format!("sensors.{key}"),
            format!("must be finite and in [{lo}, {max}] {unit}, got {v}"),
        ))
    }
}

impl Sensors {
    /// Checks every value (σ ≥ 0; limits [`SENSOR_LIMITS`]).
    pub fn validate(&self) -> Result<(), SimError> {
        let [lr, la, lv, lh] = SENSOR_LIMITS;
        check("rate_noise", self.rate_noise_deg_s, lr, false, "deg/s")?;
        for b in self.rate_bias_deg_s {
            check("rate_bias", b, lr, true, "deg/s")?;
        }
        check("angle_noise", self.angle_noise_deg, la, false, "deg")?;
        check("airspeed_noise", self.airspeed_noise_m_s, lv, false, "m/s")?;
        check("altitude_noise", self.altitude_noise_m, lh, false, "m")
    }

    /// The measured state of the true rates ω (rad/s), air data and bank μ (rad) with M_m and q̄_m
    /// still zero (a batch fills those of many sub-envs in lanes: [`mach_and_qbar8`]); draws
    /// eight normals from `rng`.
    pub fn measure_without_air_data<R: Rng>(
        &self,
        omega_b: &Vector3<f64>,
        air: &AirData,
        mu_rad: f64,
        rng: &mut R,
    ) -> Measured {
        // The same uniforms as eight calls of [`normal`], transformed in one 8-lane vector.
        let mut u1 = [0.0; 8];
        let mut u2 = [0.0; 8];
        for k in 0..8 {
            u1[k] = 1.0 - rng.random::<f64>();
            u2[k] = rng.random::<f64>();
        }
        let n = crate::num::normals8(u1, u2);
        let noisy = |x: f64, sigma: f64, k: usize| if sigma > 0.0 { x + sigma * n[k] } else { x };
        let omega = Vector3::from_fn(|i, _| {
            let b = self.rate_bias_deg_s[i] * DEG;
            let biased = if b != 0.0 { omega_b[i] + b } else { omega_b[i] };
            noisy(biased, self.rate_noise_deg_s * DEG, i)
        });
        let sa = self.angle_noise_deg * DEG;
        Measured::without_air_data(
            omega,
            noisy(air.alpha_rad, sa, 3),
            noisy(air.beta_rad, sa, 4),
            noisy(mu_rad, sa, 5),
            noisy(air.airspeed_m_s, self.airspeed_noise_m_s, 6),
            noisy(air.altitude_m, self.altitude_noise_m, 7),
        )
    }

    /// The measured state of the true rates ω (rad/s), air data and bank μ (rad); draws eight
    /// normals from `rng`: [`Self::measure_without_air_data`], then Mach and q̄ by
    /// [`Measured::fill_air_data`].
    pub fn measure<R: Rng>(
        &self,
        omega_b: &Vector3<f64>,
        air: &AirData,
        mu_rad: f64,
        rng: &mut R,
    ) -> Measured {
        let mut m = self.measure_without_air_data(omega_b, air, mu_rad, rng);
        m.fill_air_data();
        m
    }
}

/// The state as the flight computer measures it (SI units).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measured {
    /// ω_m (rad/s).
    pub omega_b: Vector3<f64>,
    /// α_m, β_m, μ_m, V_m, h_m, and M_m = V_m / a(h_m), q̄_m = ½ ρ(h_m) V_m² through the nominal
    /// atmosphere.
    pub air: AirState,
}

impl Measured {
    /// The measured state from measured rates, angles, V and h: Mach and q̄ through the nominal
    /// atmosphere (the same arithmetic as `dynamics::air` with density factor 1, so perfect
    /// sensors reproduce the true Mach, and q̄ when the density has no error).
    pub fn from_air_data(
        omega_b: Vector3<f64>,
        alpha_rad: f64,
        beta_rad: f64,
        mu_rad: f64,
        airspeed_m_s: f64,
        altitude_m: f64,
    ) -> Self {
        let mut m = Self::without_air_data(
            omega_b,
            alpha_rad,
            beta_rad,
            mu_rad,
            airspeed_m_s,
            altitude_m,
        );
        m.fill_air_data();
        m
    }

    /// [`Self::from_air_data`] with M_m and q̄_m left zero (for [`Self::fill_air_data`] or
    /// [`mach_and_qbar8`]).
    pub fn without_air_data(
        omega_b: Vector3<f64>,
        alpha_rad: f64,
        beta_rad: f64,
        mu_rad: f64,
        airspeed_m_s: f64,
        altitude_m: f64,
    ) -> Self {
        Self {
            omega_b,
            air: AirState {
                alpha_rad,
                beta_rad,
                mu_rad,
                airspeed_m_s,
                altitude_m,
                mach: 0.0,
                qbar_pa: 0.0,
            },
        }
    }

    /// Sets M_m and q̄_m from V_m and h_m ([`mach_and_qbar8`] with one vehicle: the same bits as
    /// in any lane of a batch).
    pub fn fill_air_data(&mut self) {
        let (mach, qbar) = mach_and_qbar8([self.air.airspeed_m_s; 8], [self.air.altitude_m; 8]);
        self.air.mach = mach[0];
        self.air.qbar_pa = qbar[0];
    }
}

/// M = V/a(h) and q̄ = ½ ρ(h) V² through the nominal USSA-76 (docs/model.md §1, §4), per lane.
#[inline(always)]
fn mach_and_qbar<T: Real>(airspeed_m_s: T, altitude_m: T) -> (T, T)
where
    f64: Lhs<T>,
{
    let atm = atmosphere::ussa76(altitude_m);
    dynamics::mach_and_dynamic_pressure(airspeed_m_s, atm.speed_of_sound_m_s, atm.density_kg_m3)
}

/// Measured Mach and q̄ (Pa) of eight measured airspeeds V_m (m/s) and altitudes h_m (m) at once:
/// one 8-lane evaluation of the atmosphere on [`simd_path`] (the lane algorithms of
/// [`crate::num::math`], so the same bits on every path and in every lane as the `f64`
/// arithmetic of [`atmosphere::ussa76`]).
pub fn mach_and_qbar8(airspeed_m_s: [f64; 8], altitude_m: [f64; 8]) -> ([f64; 8], [f64; 8]) {
    mach_and_qbar8_with(simd_path(), airspeed_m_s, altitude_m)
}

/// [`mach_and_qbar8`] on a given path (the best available one at or below it).
pub fn mach_and_qbar8_with(
    path: SimdPath,
    airspeed_m_s: [f64; 8],
    altitude_m: [f64; 8],
) -> ([f64; 8], [f64; 8]) {
    match path.at_most() {
        // SAFETY (both arms): `at_most` returns only a path whose features pulp found on this CPU.
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx512 => unsafe { isa::mach_and_qbar8_v4(airspeed_m_s, altitude_m) },
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 => unsafe { isa::mach_and_qbar8_v3(airspeed_m_s, altitude_m) },
        _ => {
            let (mut m, mut q) = ([0.0; 8], [0.0; 8]);
            for l in 0..8 {
                (m[l], q[l]) = mach_and_qbar(airspeed_m_s[l], altitude_m[l]);
            }
            (m, q)
        }
    }
}

/// [`mach_and_qbar`] compiled for x86-64-v3 and x86-64-v4 (pulp's `V3` and `V4` feature sets).
#[cfg(target_arch = "x86_64")]
mod isa {
    use super::{mach_and_qbar, V};

    #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c")]
    pub(super) fn mach_and_qbar8_v3(v: [f64; 8], h: [f64; 8]) -> ([f64; 8], [f64; 8]) {
        let (m, q) = mach_and_qbar(V(v), V(h));
        (m.0, q.0)
    }

    #[target_feature(
        enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,avx512f,avx512dq,avx512bw,avx512cd,avx512vl"
    )]
    pub(super) fn mach_and_qbar8_v4(v: [f64; 8], h: [f64; 8]) -> ([f64; 8], [f64; 8]) {
        let (m, q) = mach_and_qbar(V(v), V(h));
        (m.0, q.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::dynamics;
    use rand_xoshiro::rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn truth() -> (Vector3<f64>, AirData, f64) {
        let vel = Vector3::new(4500.0, 10.0, 150.0);
        let air = dynamics::air_data(31_000.0, &vel, 1.07);
        (Vector3::new(0.01, -0.02, 0.005), air, 0.03)
    }

    #[test]
    fn perfect_sensors_measure_the_truth() {
        let (w, air, mu) = truth();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let m = Sensors::default().measure(&w, &air, mu, &mut rng);
        assert_eq!(m.omega_b, w);
        let truth = AirState::new(&air, mu);
        assert_eq!(
            AirState {
                qbar_pa: truth.qbar_pa,
                ..m.air
            },
            truth
        );
        // q̄ through the nominal atmosphere: the true one divided by the density factor
        assert!((m.air.qbar_pa * 1.07 / air.qbar_pa - 1.0).abs() < 1e-12);
    }

    #[test]
    fn noise_statistics_and_bias() {
        // Over many draws the measured-minus-true rates have mean b and std σ.
        let (w, air, mu) = truth();
        let s = SensorSpec::realistic().with_bias([0.01, -0.005, 0.0]);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let n = 40_000;
        let (mut sum, mut sq) = (Vector3::zeros(), Vector3::zeros());
        let (mut sh, mut shh) = (0.0, 0.0);
        for _ in 0..n {
            let m = s.measure(&w, &air, mu, &mut rng);
            let d = (m.omega_b - w) / DEG;
            sum += d;
            sq += d.component_mul(&d);
            let dh = m.air.altitude_m - air.altitude_m;
            sh += dh;
            shh += dh * dh;
        }
        let mean = sum / n as f64;
        for i in 0..3 {
            let var = sq[i] / n as f64 - mean[i] * mean[i];
            assert!((mean[i] - s.rate_bias_deg_s[i]).abs() < 4.0 * 0.02 / (n as f64).sqrt());
            assert!((var.sqrt() / 0.02 - 1.0).abs() < 0.02, "{}", var.sqrt());
        }
        let sd_h = (shh / n as f64 - (sh / n as f64).powi(2)).sqrt();
        assert!((sd_h / 5.0 - 1.0).abs() < 0.02);
    }

    /// M_m and q̄_m of eight sub-envs in lanes are, on every path and in every lane, the bits of
    /// the `f64` atmosphere (every layer, the extrapolated ones below 0 and above 86 km included).
    #[test]
    fn mach_and_qbar_in_lanes_are_the_scalar_bits() {
        use crate::num::SimdPath;
        for k in 0..400 {
            let h: [f64; 8] = std::array::from_fn(|l| -2_000.0 + (k * 8 + l) as f64 * 311.7);
            let v: [f64; 8] = std::array::from_fn(|l| 1_500.0 + ((k + 3 * l) % 41) as f64 * 97.3);
            for path in SimdPath::ALL.into_iter().filter(|p| p.available()) {
                let (m, q) = mach_and_qbar8_with(path, v, h);
                for l in 0..8 {
                    let atm = atmosphere::ussa76(h[l]);
                    let (mw, qw) = dynamics::mach_and_dynamic_pressure(
                        v[l],
                        atm.speed_of_sound_m_s,
                        atm.density_kg_m3,
                    );
                    assert_eq!(
                        m[l].to_bits(),
                        mw.to_bits(),
                        "{path:?} Mach at h = {}",
                        h[l]
                    );
                    assert_eq!(q[l].to_bits(), qw.to_bits(), "{path:?} q̄ at h = {}", h[l]);
                }
            }
        }
    }

    #[test]
    fn validation() {
        assert!(SensorSpec::realistic().validate().is_ok());
        let mut s = Sensors {
            rate_noise_deg_s: -0.1,
            ..Default::default()
        };
        assert!(s.validate().is_err());
        s.rate_noise_deg_s = 0.0;
        s.rate_bias_deg_s = [0.0, f64::NAN, 0.0];
        assert!(s.validate().is_err());
    }
}
