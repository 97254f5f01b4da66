//! Loads at a state (docs/model.md §3.1, §6): F_aero,b = C_wbᵀ [−D, Y, −L],
//! M_O = q̄ S [b Cl, c̄ Cm, b Cn] (times the episode's coefficient factors), F = F_aero,b + [T, 0, 0]
//! applied at O; gravity g_b = C_nbᵀ [0, 0, g(h)] at C.

use nalgebra::Vector3;

use super::*;
use crate::num::{Lhs, Real};
use crate::physics::aero::{self, AeroInput, AREA_M2, CHORD_M, SPAN_M};
use crate::physics::vehicle::Vehicle;

/// Non-gravity loads and gravity at a state (docs/model.md §3.1, §6).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loads<T = f64> {
    /// F = F_aero,b + [T, 0, 0], body axes, applied at O (N).
    pub force_b: [T; 3],
    /// Aerodynamic moment about O, body axes (N·m).
    pub moment_o_b: [T; 3],
    /// Gravity acceleration in body axes g_b (m/s²).
    pub gravity_b: [T; 3],
    /// C_nb of the state, row-major.
    pub c_nb: [T; 9],
}

/// Aerodynamic input of the fits for an air-data point, rates and deflections.
#[inline]
pub fn aero_input(air: &AirData, omega_b: &Vector3<f64>, delta: &Vector3<f64>) -> AeroInput {
    AeroInput {
        mach: air.mach,
        alpha_rad: air.alpha_rad,
        beta_rad: air.beta_rad,
        p: omega_b.x,
        q: omega_b.y,
        r: omega_b.z,
        airspeed: air.airspeed_m_s,
        delta_right: delta.x,
        delta_left: delta.y,
        delta_rudder: delta.z,
    }
}

/// The six total coefficients [CL, CD, CY, Cl, Cm, Cn] at a state with air data `air` and wind
/// frame `wf`, the surfaces at effectiveness `effectiveness` (docs/model.md §3.1, §7.1).
#[inline(always)]
pub fn coefficients<T: Real>(
    x: &State<T>,
    air: &AirData<T>,
    wf: &WindFrame<T>,
    effectiveness: [T; 3],
) -> [T; 6]
where
    f64: Lhs<T>,
{
    aero::assemble(
        air.mach,
        air.alpha_rad,
        air.beta_rad,
        [x[10], x[11], x[12]],
        air.airspeed_m_s,
        wf.inv_airspeed_s_m,
        [x[13], x[14], x[15]],
        effectiveness,
    )
}

/// The aerodynamic force plus thrust, F (N), and the aerodynamic moment about O, M_O (N·m), body
/// axes, from the total coefficients `c` at air data `air` and wind frame `wf`
/// (docs/model.md §3.1): the coefficients times the factors `aero_scale`, thrust `thrust_n` (N)
/// along body x.
#[inline(always)]
pub fn aero_loads<T: Real>(
    air: &AirData<T>,
    wf: &WindFrame<T>,
    c: [T; 6],
    aero_scale: &[T; 6],
    thrust_n: T,
) -> ([T; 3], [T; 3])
where
    f64: Lhs<T>,
{
    let k = aero_scale;
    let qs = air.qbar_pa * AREA_M2;
    let (drag, side, lift) = (qs * c[1] * k[1], qs * c[2] * k[2], qs * c[0] * k[0]);
    let (ca, sa, cb, sb) = (wf.cos_alpha, wf.sin_alpha, wf.cos_beta, wf.sin_beta);
    // F_aero,b = C_wbᵀ [−D, Y, −L] (docs/model.md §3.1); C_wb rows [ca cb, sb, sa cb],
    // [−ca sb, cb, −sa sb], [−sa, 0, ca].
    let (fd, fy, fl) = (-drag, side, -lift);
    let force_b = [
        ca * cb * fd + -ca * sb * fy + -sa * fl + thrust_n,
        sb * fd + cb * fy,
        sa * cb * fd + -sa * sb * fy + ca * fl,
    ];
    let moment_o_b = [
        qs * SPAN_M * c[3] * k[3],
        qs * CHORD_M * c[4] * k[4],
        qs * SPAN_M * c[5] * k[5],
    ];
    (force_b, moment_o_b)
}

/// Forces, moment about O and gravity at a state from its total coefficients `c`
/// (docs/model.md §3.1, §4, §6): [`aero_loads`] and g_b = C_nbᵀ [0, 0, g(h)].
#[inline(always)]
pub fn loads<T: Real>(
    x: &State<T>,
    air: &AirData<T>,
    wf: &WindFrame<T>,
    c: [T; 6],
    aero_scale: &[T; 6],
    thrust_n: T,
) -> Loads<T>
where
    f64: Lhs<T>,
{
    let (force_b, moment_o_b) = aero_loads(air, wf, c, aero_scale, thrust_n);
    let c_nb = dcm_nb(&[x[6], x[7], x[8], x[9]]);
    let g = air.gravity_m_s2;
    Loads {
        force_b,
        moment_o_b,
        gravity_b: [c_nb[6] * g, c_nb[7] * g, c_nb[8] * g],
        c_nb,
    }
}

/// Air data and loads (`f64`) at a state of `vehicle` with model errors `unc`, every surface at
/// full effectiveness.
pub fn loads_at(x: &StateVector, vehicle: &Vehicle, unc: &Uncertainty) -> (AirData, Loads) {
    loads_at_with_effectiveness(x, vehicle, unc, [1.0; 3])
}

/// [`loads_at`] with each surface's aerodynamic increments scaled by its effectiveness λ_j from
/// their undeflected value (docs/model.md §7.1, version 4).
pub fn loads_at_with_effectiveness(
    x: &StateVector,
    vehicle: &Vehicle,
    unc: &Uncertainty,
    effectiveness: [f64; 3],
) -> (AirData, Loads) {
    let xa = state_array(x);
    let (air, wf) = air_of_state(&xa, unc.density_scale);
    let c = coefficients(&xa, &air, &wf, effectiveness);
    (
        air,
        loads(&xa, &air, &wf, c, &unc.aero_scale, vehicle.thrust_n),
    )
}
