//! Longitudinal trim at reset (docs/model.md §7): the symmetric elevon δe (δ_R = δ_L = δe,
//! δa = δr = 0) that makes q̇ = 0 at the initial state of the **unshifted** vehicle (r = 0,
//! I_C = J0), found by a bracketed root search (Illinois regula falsi) on [−20°, 20°]. q̇ is the
//! one right-hand side of [`crate::physics::dynamics`], run as `f64`.

use nalgebra::Vector3;

use crate::error::SimError;
use crate::physics::dynamics::{self, idx, HeldInputs, StateVector, Uncertainty};
use crate::physics::vehicle::{Vehicle, SURFACE_LIMIT_RAD};

/// q̇ (rad/s²) of the unshifted vehicle at `x` with both elevons at `de` and the rudder at 0.
pub fn pitch_acceleration(x: &StateVector, vehicle: &Vehicle, unc: &Uncertainty, de: f64) -> f64 {
    let surfaces = Vector3::new(de, de, 0.0);
    let mut xs = *x;
    xs.fixed_rows_mut::<3>(idx::DELTA).copy_from(&surfaces);
    let held = HeldInputs::new(vehicle, Vector3::zeros(), 1.0, surfaces);
    dynamics::state_derivative(&xs, unc, &held)[idx::OMEGA + 1]
}

/// The trim elevon δe (rad) at state `x` (its deflections are ignored).
pub fn trim_elevator(
    x: &StateVector,
    vehicle: &Vehicle,
    unc: &Uncertainty,
) -> Result<f64, SimError> {
    let f = |de: f64| pitch_acceleration(x, vehicle, unc, de);
    let (mut a, mut b) = (-SURFACE_LIMIT_RAD, SURFACE_LIMIT_RAD);
    let (mut fa, mut fb) = (f(a), f(b));
    if !(fa.is_finite() && fb.is_finite()) || fa * fb > 0.0 {
        return Err(SimError::numerical(
            "trim",
            format!("q̇ does not change sign on [−20°, 20°] (q̇ = {fa:e}, {fb:e} rad/s²)"),
        ));
    }
    let mut side = 0;
    for _ in 0..200 {
        let c = (a * fb - b * fa) / (fb - fa);
        let fc = f(c);
        if fc == 0.0 || (b - a).abs() < 1e-15 {
            return Ok(c);
        }
        if fc * fb > 0.0 {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
        if fc.abs() < 1e-15 {
            return Ok(c);
        }
    }
    Ok(0.5 * (a + b))
}
