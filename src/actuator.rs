//! Surface mixing and first-order actuators with rate and position limits (docs/model.md §2, §7).
//!
//! Virtual controls u = [δa, δe, δr] mix into surfaces δ_R = δe + δa, δ_L = δe − δa, rudder δr,
//! each clamped to ±20°. Each surface follows δ̇ = clamp((clamp(δ_cmd, ±20°) − δ)/τ, ±δ̇_max) with
//! τ = 0.02 s and δ̇_max = 100°/s; a `rate_limit` fault (docs/model.md §7.1) gives one surface
//! τ/ρ and ρ δ̇_max ([`deflection_rates_with`]).

use nalgebra::{Matrix3, Vector3};

use crate::vehicle::SURFACE_LIMIT_RAD;

/// Actuator time constant τ (s) (docs/model.md §7).
pub const TAU_S: f64 = 0.02;
/// Actuator rate limit δ̇_max (rad/s) (100°/s, docs/model.md §7).
pub const RATE_LIMIT_RAD_S: f64 = 100.0 * std::f64::consts::PI / 180.0;

/// ∂[δR, δL, δr]/∂[δa, δe, δr] (docs/model.md §2).
pub fn mixing_matrix() -> Matrix3<f64> {
    Matrix3::new(1.0, 1.0, 0.0, -1.0, 1.0, 0.0, 0.0, 0.0, 1.0)
}

/// Surface commands [δR, δL, δr] (rad), clamped to ±20°, from virtual deflections
/// [δa, δe, δr] (rad) (docs/model.md §2).
#[inline]
pub fn surface_commands(virtual_rad: &Vector3<f64>) -> Vector3<f64> {
    let (da, de, dr) = (virtual_rad.x, virtual_rad.y, virtual_rad.z);
    Vector3::new(de + da, de - da, dr).map(|d| d.clamp(-SURFACE_LIMIT_RAD, SURFACE_LIMIT_RAD))
}

/// Virtual deflections [δa, δe, δr] (rad) equivalent to surfaces [δR, δL, δr] (rad).
#[inline]
pub fn virtual_from_surfaces(surfaces_rad: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (surfaces_rad.x - surfaces_rad.y),
        0.5 * (surfaces_rad.x + surfaces_rad.y),
        surfaces_rad.z,
    )
}

/// Deflection rates δ̇ (rad/s) of the three surfaces (docs/model.md §7).
#[inline]
pub fn deflection_rates(command_rad: &Vector3<f64>, delta_rad: &Vector3<f64>) -> Vector3<f64> {
    deflection_rates_with(
        command_rad,
        delta_rad,
        &Vector3::repeat(TAU_S),
        &Vector3::repeat(RATE_LIMIT_RAD_S),
    )
}

/// Deflection rates δ̇_j = clamp((clamp(δ_cmd,j, ±20°) − δ_j)/τ_j, ±δ̇_max,j) (rad/s) with a
/// time constant `tau_s` (s) and a rate limit `rate_limit_rad_s` (rad/s) per surface (a
/// `rate_limit` fault scales them, docs/model.md §7.1).
#[inline]
pub fn deflection_rates_with(
    command_rad: &Vector3<f64>,
    delta_rad: &Vector3<f64>,
    tau_s: &Vector3<f64>,
    rate_limit_rad_s: &Vector3<f64>,
) -> Vector3<f64> {
    Vector3::from_fn(|i, _| {
        let target = command_rad[i].clamp(-SURFACE_LIMIT_RAD, SURFACE_LIMIT_RAD);
        ((target - delta_rad[i]) / tau_s[i]).clamp(-rate_limit_rad_s[i], rate_limit_rad_s[i])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixing_and_limits() {
        let d = 1.0_f64.to_radians();
        let s = surface_commands(&Vector3::new(2.0 * d, 3.0 * d, -d));
        assert!((s - Vector3::new(5.0 * d, d, -d)).norm() < 1e-15);
        let sat = surface_commands(&Vector3::new(0.3, 0.3, 1.0));
        assert_eq!(sat, Vector3::new(SURFACE_LIMIT_RAD, 0.0, SURFACE_LIMIT_RAD));
        let back = virtual_from_surfaces(&s);
        assert!((back - Vector3::new(2.0 * d, 3.0 * d, -d)).norm() < 1e-15);
        assert_eq!(
            mixing_matrix() * Vector3::new(2.0, 3.0, -1.0),
            Vector3::new(5.0, 1.0, -1.0)
        );
    }

    #[test]
    fn lag_and_rate_limit() {
        let small = deflection_rates(&Vector3::new(0.01, 0.0, 0.0), &Vector3::zeros());
        assert!((small.x - 0.5).abs() < 1e-12); // 0.01 rad / 0.02 s, below 1.745 rad/s
        let big = deflection_rates(&Vector3::new(1.0, -1.0, 0.0), &Vector3::zeros());
        assert_eq!(big.x, RATE_LIMIT_RAD_S);
        assert_eq!(big.y, -RATE_LIMIT_RAD_S);
        assert_eq!(big.z, 0.0);
    }
}
