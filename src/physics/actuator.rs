//! Surface mixing and first-order actuators with rate and position limits (docs/model.md §2, §7).
//!
//! Virtual controls u = [δa, δe, δr] mix into surfaces δ_R = δe + δa, δ_L = δe − δa, rudder δr,
//! each clamped to ±20°. Each surface follows δ̇ = clamp((clamp(δ_cmd, ±20°) − δ)/τ, ±δ̇_max) with
//! τ = 0.02 s and δ̇_max = 100°/s.
//!
//! This is the one place of the actuator model, written over [`Real`] for `f64` and the lane
//! vectors alike. What a control step holds for the three physical surfaces [δR, δL, δr] is an
//! [`ActuatorHold`]: the command, 1/τ and δ̇_max of each surface, and the aerodynamic
//! effectiveness λ of each (the actuator faults: a factor on that surface's increments, measured
//! from its undeflected value, in every coefficient of §3.1, applied in [`crate::physics::aero`]). The nominal hold is λ = 1, 1/τ, δ̇_max; the
//! actuator faults are other values of the same fields, held lane by lane: a
//! `rate_limit` fault scales 1/τ and δ̇_max by ρ, an `effectiveness` fault sets λ, a `stuck`
//! surface holds a frozen command. The transport delay acts on the virtual command before
//! [`surface_commands`].

use nalgebra::{Matrix3, Vector3};

use crate::num::Real;
use crate::physics::vehicle::SURFACE_LIMIT_RAD;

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

/// What the actuators of the three surfaces [δR, δL, δr] hold over one control step
/// (docs/model.md §5.3, §7; the faults' inputs), for one vehicle (`f64`) or one per lane.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActuatorHold<T = f64> {
    /// Surface commands [δR, δL, δr] (rad); clamped to ±20° by [`deflection_rates`].
    pub command_rad: [T; 3],
    /// 1/τ of each surface (1/s).
    pub inv_tau_per_s: [T; 3],
    /// Rate limit δ̇_max of each surface (rad/s).
    pub rate_limit_rad_s: [T; 3],
    /// Aerodynamic effectiveness λ of each surface (1 = intact).
    pub effectiveness: [T; 3],
}

impl ActuatorHold {
    /// The nominal actuators (docs/model.md §7) holding the surface commands `command_rad` (rad).
    pub fn nominal(command_rad: [f64; 3]) -> Self {
        Self {
            command_rad,
            inv_tau_per_s: [1.0 / TAU_S; 3],
            rate_limit_rad_s: [RATE_LIMIT_RAD_S; 3],
            effectiveness: [1.0; 3],
        }
    }
}

impl<T: Real> ActuatorHold<T> {
    /// Lane l holds `lane(l)`.
    #[inline(always)]
    pub fn gather<'a>(lane: impl Fn(usize) -> &'a ActuatorHold) -> Self {
        let z = T::splat(0.0);
        let mut o = Self {
            command_rad: [z; 3],
            inv_tau_per_s: [z; 3],
            rate_limit_rad_s: [z; 3],
            effectiveness: [z; 3],
        };
        for i in 0..3 {
            o.command_rad[i] = T::from_lanes(|l| lane(l).command_rad[i]);
            o.inv_tau_per_s[i] = T::from_lanes(|l| lane(l).inv_tau_per_s[i]);
            o.rate_limit_rad_s[i] = T::from_lanes(|l| lane(l).rate_limit_rad_s[i]);
            o.effectiveness[i] = T::from_lanes(|l| lane(l).effectiveness[i]);
        }
        o
    }
}

/// Deflection rates δ̇ (rad/s) of the three surfaces at deflections `delta_rad` (rad)
/// (docs/model.md §7): δ̇ = clamp((clamp(δ_cmd, ±20°) − δ)/τ, ±δ̇_max), per surface.
#[inline(always)]
pub fn deflection_rates<T: Real>(hold: &ActuatorHold<T>, delta_rad: [T; 3]) -> [T; 3] {
    // Written out per surface, not as a loop: a loop over the three surfaces of lane vectors
    // invites the vectoriser to run across surfaces with gathers.
    [
        surface_rate(hold, &delta_rad, 0),
        surface_rate(hold, &delta_rad, 1),
        surface_rate(hold, &delta_rad, 2),
    ]
}

/// δ̇ of surface `i` (rad/s).
#[inline(always)]
fn surface_rate<T: Real>(hold: &ActuatorHold<T>, delta_rad: &[T; 3], i: usize) -> T {
    let target = hold.command_rad[i].clamp(-SURFACE_LIMIT_RAD, SURFACE_LIMIT_RAD);
    let limit = hold.rate_limit_rad_s[i];
    ((target - delta_rad[i]) * hold.inv_tau_per_s[i]).clamp_lanes(-limit, limit)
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
        let rates = |cmd: [f64; 3]| deflection_rates(&ActuatorHold::nominal(cmd), [0.0; 3]);
        let small = rates([0.01, 0.0, 0.0]);
        assert!((small[0] - 0.5).abs() < 1e-12); // 0.01 rad / 0.02 s, below 1.745 rad/s
        let big = rates([1.0, -1.0, 0.0]);
        assert_eq!(big, [RATE_LIMIT_RAD_S, -RATE_LIMIT_RAD_S, 0.0]);
        // A command beyond ±20° moves the surface only to the limit.
        let held = deflection_rates(&ActuatorHold::nominal([1.0; 3]), [SURFACE_LIMIT_RAD; 3]);
        assert_eq!(held, [0.0; 3]);
    }

    #[test]
    fn a_slower_surface_is_one_held_value() {
        // A rate-limit fault of the rudder: ρ = 0.25 scales 1/τ and
        // δ̇_max of that surface only.
        let rho = 0.25;
        let mut hold = ActuatorHold::nominal([1.0, 0.001, 0.001]);
        hold.inv_tau_per_s[2] *= rho;
        hold.rate_limit_rad_s[2] *= rho;
        let r = deflection_rates(&hold, [0.0; 3]);
        assert_eq!(r[0], RATE_LIMIT_RAD_S);
        assert!((r[1] - 0.001 / TAU_S).abs() < 1e-15);
        assert!((r[2] - rho * 0.001 / TAU_S).abs() < 1e-15);
        hold.command_rad[2] = 1.0;
        assert_eq!(deflection_rates(&hold, [0.0; 3])[2], rho * RATE_LIMIT_RAD_S);
    }
}
