//! Air data of a state (docs/model.md §1, §4): V = |V_b|, α = atan2(w, u),
//! β = atan2(v, √(u² + w²)) (= asin(v/V)), M = V/a(h), q̄ = ½ ρ V², with ρ the USSA-76 density
//! times the episode's factor; the sines and cosines of C_wb(α, β) from the velocity itself
//! (cos α = u/√(u² + w²), sin β = v/V, …).

use nalgebra::Vector3;

use super::*;
use crate::num::{Lhs, Real};
use crate::physics::atmosphere::{self, G0};

/// Air data of a state (docs/model.md §1, §4): `f64`, or one per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AirData<T = f64> {
    /// Altitude h = −z (m).
    pub altitude_m: T,
    /// Airspeed V = |V_b| (m/s).
    pub airspeed_m_s: T,
    /// α = atan2(w, u) (rad).
    pub alpha_rad: T,
    /// β = asin(v/V) (rad).
    pub beta_rad: T,
    /// Mach number (-).
    pub mach: T,
    /// Dynamic pressure q̄ (Pa).
    pub qbar_pa: T,
    /// Density ρ (kg/m³).
    pub density_kg_m3: T,
    /// Gravity g(h) (m/s²).
    pub gravity_m_s2: T,
}

impl<T: Real> AirData<T> {
    /// Lane `l` of the air data of several vehicles.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> AirData {
        AirData {
            altitude_m: self.altitude_m.lane(l),
            airspeed_m_s: self.airspeed_m_s.lane(l),
            alpha_rad: self.alpha_rad.lane(l),
            beta_rad: self.beta_rad.lane(l),
            mach: self.mach.lane(l),
            qbar_pa: self.qbar_pa.lane(l),
            density_kg_m3: self.density_kg_m3.lane(l),
            gravity_m_s2: self.gravity_m_s2.lane(l),
        }
    }
}

/// The air-data state of a vehicle as a flight computer reads it: α, β, μ, M, h, V, q̄ (SI).
/// One struct for the true values of a step's record, the measured state of the sensors
/// (docs/benchmark.md §2), the observation and `info`, whose keys are [`AirState::NAMES`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AirState {
    /// α (rad).
    pub alpha_rad: f64,
    /// β (rad).
    pub beta_rad: f64,
    /// Bank μ (rad).
    pub mu_rad: f64,
    /// Mach number (-).
    pub mach: f64,
    /// Altitude h (m).
    pub altitude_m: f64,
    /// Airspeed V (m/s).
    pub airspeed_m_s: f64,
    /// Dynamic pressure q̄ (Pa).
    pub qbar_pa: f64,
}

impl AirState {
    /// The keys of the fields in `info` (and `info["measured"]`), in the order of
    /// [`AirState::values`].
    pub const NAMES: [&'static str; 7] = [
        "alpha", "beta", "mu", "mach", "altitude", "airspeed", "qbar",
    ];

    /// The air data `air` of a state with bank angle `mu_rad` (rad).
    pub fn new(air: &AirData, mu_rad: f64) -> Self {
        Self {
            alpha_rad: air.alpha_rad,
            beta_rad: air.beta_rad,
            mu_rad,
            mach: air.mach,
            altitude_m: air.altitude_m,
            airspeed_m_s: air.airspeed_m_s,
            qbar_pa: air.qbar_pa,
        }
    }

    /// The values in the order of [`AirState::NAMES`].
    pub fn values(&self) -> [f64; 7] {
        [
            self.alpha_rad,
            self.beta_rad,
            self.mu_rad,
            self.mach,
            self.altitude_m,
            self.airspeed_m_s,
            self.qbar_pa,
        ]
    }
}

/// The wind frame of a velocity: the sines and cosines of C_wb(α, β) and 1/V.
#[derive(Clone, Copy, Debug)]
pub struct WindFrame<T> {
    /// cos α = u/√(u² + w²).
    pub cos_alpha: T,
    /// sin α = w/√(u² + w²).
    pub sin_alpha: T,
    /// cos β = √(u² + w²)/V.
    pub cos_beta: T,
    /// sin β = v/V.
    pub sin_beta: T,
    /// 1/V (s/m).
    pub inv_airspeed_s_m: T,
}

/// Air data and wind frame at altitude `altitude_m` (m) and body velocity `vel_b` (m/s), with a
/// density factor (docs/model.md §1, §4).
#[inline(always)]
pub fn air<T: Real>(altitude_m: T, vel_b: [T; 3], density_scale: T) -> (AirData<T>, WindFrame<T>)
where
    f64: Lhs<T>,
{
    let [u, v, w] = vel_b;
    let atm = atmosphere::ussa76(altitude_m);
    let vv = (u * u + v * v + w * w).sqrt();
    let rxz = (u * u + w * w).sqrt();
    let inv_rxz = 1.0 / rxz;
    let inv_v = 1.0 / vv;
    let rho = atm.density_kg_m3 * density_scale;
    let k = atmosphere::RE_GRAVITY_M / (atmosphere::RE_GRAVITY_M + altitude_m);
    let (mach, qbar_pa) = mach_and_dynamic_pressure(vv, atm.speed_of_sound_m_s, rho);
    (
        AirData {
            altitude_m,
            airspeed_m_s: vv,
            alpha_rad: w.atan2(u),
            beta_rad: v.atan2(rxz),
            mach,
            qbar_pa,
            density_kg_m3: rho,
            gravity_m_s2: G0 * k * k,
        },
        WindFrame {
            cos_alpha: u * inv_rxz,
            sin_alpha: w * inv_rxz,
            cos_beta: rxz * inv_v,
            sin_beta: v * inv_v,
            inv_airspeed_s_m: inv_v,
        },
    )
}

/// M = V/a and q̄ = ½ ρ V² (docs/model.md §1) of airspeed V (m/s), speed of sound a (m/s) and
/// density ρ (kg/m³).
#[inline(always)]
pub fn mach_and_dynamic_pressure<T: Real>(airspeed_m_s: T, speed_of_sound_m_s: T, rho: T) -> (T, T)
where
    f64: Lhs<T>,
{
    (
        airspeed_m_s / speed_of_sound_m_s,
        0.5 * rho * airspeed_m_s * airspeed_m_s,
    )
}

/// Air data and wind frame of a state (density factor `density_scale`).
#[inline(always)]
pub fn air_of_state<T: Real>(x: &State<T>, density_scale: T) -> (AirData<T>, WindFrame<T>)
where
    f64: Lhs<T>,
{
    air(-x[idx::POS + 2], [x[3], x[4], x[5]], density_scale)
}

/// Air data (`f64`) from altitude (m) and body velocity (m/s), with a density factor.
pub fn air_data(altitude_m: f64, vel_b: &Vector3<f64>, density_scale: f64) -> AirData {
    air(altitude_m, (*vel_b).into(), density_scale).0
}
