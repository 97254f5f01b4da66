//! The nominal affine rate model of the controllers (docs/model.md §6.4): ω̇ = f(x) + G(x) u with
//! r = 0, I = J0 and no fault, at the flight condition a controller reconstructs.

use nalgebra::{Matrix3, Vector3};

use super::*;
use crate::physics::actuator::{self};
use crate::physics::aero::{self, AREA_M2, CHORD_M, SPAN_M};
use crate::physics::vehicle::Vehicle;

/// The flight condition a controller can reconstruct from its observation (docs/model.md §6.4).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlightCondition {
    /// Altitude h (m).
    pub altitude_m: f64,
    /// Airspeed V (m/s).
    pub airspeed_m_s: f64,
    /// α (rad).
    pub alpha_rad: f64,
    /// β (rad).
    pub beta_rad: f64,
    /// Body rates (rad/s).
    pub omega_b: Vector3<f64>,
    /// Actual surface deflections [δR, δL, δr] (rad).
    pub delta: Vector3<f64>,
}

/// The nominal affine rate model ω̇ = f + G u of docs/model.md §6.4, u = [δa, δe, δr] (rad): nominal
/// vehicle (r = 0, I = J0, no uncertainty), linearised in u about the current deflection.
pub fn nominal_rate_model(
    vehicle: &Vehicle,
    j0_inv: &Matrix3<f64>,
    cond: &FlightCondition,
) -> (Vector3<f64>, Matrix3<f64>) {
    let (sa, ca) = cond.alpha_rad.sin_cos();
    let (sb, cb) = cond.beta_rad.sin_cos();
    let v = cond.airspeed_m_s;
    let vel_b = Vector3::new(v * ca * cb, v * sb, v * sa * cb);
    let (air, wf) = air(cond.altitude_m, vel_b.into(), 1.0);
    let inp = aero_input(&air, &cond.omega_b, &cond.delta);
    let c = aero::coefficients(&inp);
    let d = aero::control_derivatives(&inp);
    let qs = air.qbar_pa * AREA_M2;
    let w = &cond.omega_b;
    let coefficients = [c.c_lift, c.c_drag, c.c_side, c.c_roll, c.c_pitch, c.c_yaw];
    let (force, moment) = aero_loads(&air, &wf, coefficients, &[1.0; 6], 0.0);
    // ω̇ of the §6.2 form with r = 0 and I_C = J0: J0⁻¹ (M_O − ω × (J0 ω)).
    let (_, omega_dot) = rigid_body_cm(
        1.0 / vehicle.mass_kg,
        &rows(&vehicle.j0),
        &rows(j0_inv),
        &[0.0; 3],
        &vel_b.into(),
        &(*w).into(),
        &force,
        &moment,
        &[0.0; 3],
    );
    let omega_dot = Vector3::from(omega_dot);
    // ∂M/∂[δR, δL, δr], rows = moment axes
    let dm = Matrix3::from_rows(&[
        (qs * SPAN_M * Vector3::from(d.c_roll)).transpose(),
        (qs * CHORD_M * Vector3::from(d.c_pitch)).transpose(),
        (qs * SPAN_M * Vector3::from(d.c_yaw)).transpose(),
    ]);
    let g = j0_inv * dm * actuator::mixing_matrix();
    let u0 = actuator::virtual_from_surfaces(&cond.delta);
    (omega_dot - g * u0, g)
}
