//! The integrated form (docs/model.md §6.2, Newton about C + Varignon): M_C = M_O − r × F;
//! ω̇ = I_C⁻¹ (M_C − ω × (I_C ω)); V̇ = F/m + g_b − ω×V − ω̇×r − ω×(ω×r); ṗ_n = C_nb V;
//! q̇ = ½ q ⊗ [0, ω]; the actuators of §7. One control step (§7): `substeps` RK4 sub-steps with
//! the inputs held (§5.3), the quaternion renormalised after each.

use super::frames::{cross, matvec};
use super::*;
use crate::num::{Lhs, Real};
use crate::physics::actuator::{self};
use crate::physics::integrator::{rk4_step, CONTROL_PERIOD_S};

/// Rigid-body accelerations (V̇, ω̇) by the centre-of-mass form (docs/model.md §6.2), with 1/m
/// (1/kg), I_C and I_C⁻¹ row-major.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rigid_body_cm<T: Real>(
    inv_mass: T,
    inertia_c: &[T; 9],
    inertia_c_inv: &[T; 9],
    shift_b: &[T; 3],
    vel_b: &[T; 3],
    omega_b: &[T; 3],
    force_b: &[T; 3],
    moment_o_b: &[T; 3],
    gravity_b: &[T; 3],
) -> ([T; 3], [T; 3]) {
    let (r, om) = (shift_b, omega_b);
    // M_C = M_O − r × F; ω̇ = I_C⁻¹ (M_C − ω × (I_C ω)); V̇ = F/m + g_b − ω×V − ω̇×r − ω×(ω×r).
    // Written out per axis (no loops over axes of lane vectors: see `actuator::deflection_rates`).
    let rxf = cross(r, force_b);
    let mc = [
        moment_o_b[0] - rxf[0],
        moment_o_b[1] - rxf[1],
        moment_o_b[2] - rxf[2],
    ];
    let iw = matvec(inertia_c, om);
    let wiw = cross(om, &iw);
    let od = matvec(
        inertia_c_inv,
        &[mc[0] - wiw[0], mc[1] - wiw[1], mc[2] - wiw[2]],
    );
    let wv = cross(om, vel_b);
    let odr = cross(&od, r);
    let wr = cross(om, r);
    let wwr = cross(om, &wr);
    let vd = [
        force_b[0] * inv_mass + gravity_b[0] - wv[0] - odr[0] - wwr[0],
        force_b[1] * inv_mass + gravity_b[1] - wv[1] - odr[1] - wwr[1],
        force_b[2] * inv_mass + gravity_b[2] - wv[2] - odr[2] - wwr[2],
    ];
    (vd, od)
}

/// q̇ = ½ q ⊗ [0, ω] (docs/model.md §1).
#[inline(always)]
pub fn quaternion_rate<T: Real>(q: &[T; 4], w: &[T; 3]) -> [T; 4]
where
    f64: Lhs<T>,
{
    let [q0, q1, q2, q3] = *q;
    let [wx, wy, wz] = *w;
    [
        0.5 * (-q1 * wx - q2 * wy - q3 * wz),
        0.5 * (q0 * wx + q2 * wz - q3 * wy),
        0.5 * (q0 * wy + q3 * wx - q1 * wz),
        0.5 * (q0 * wz + q1 * wy - q2 * wx),
    ]
}

/// ẋ: the §6.2 form with the loads of §3.1 and the actuators of §7 (docs/model.md), the inputs
/// `held` held.
#[inline(always)]
pub fn derivative<T: Real>(x: &State<T>, held: &Held<T>) -> State<T>
where
    f64: Lhs<T>,
{
    let vel = [x[3], x[4], x[5]];
    let om = [x[10], x[11], x[12]];
    let (air, wf) = air_of_state(x, held.density_scale);
    let c = coefficients(x, &air, &wf, held.actuators.effectiveness);
    let ld = loads(x, &air, &wf, c, &held.aero_scale, held.thrust_n);
    let (vd, od) = rigid_body_cm(
        held.inv_mass,
        &held.inertia_c,
        &held.inertia_c_inv,
        &held.shift_b,
        &vel,
        &om,
        &ld.force_b,
        &ld.moment_o_b,
        &ld.gravity_b,
    );
    let pd = matvec(&ld.c_nb, &vel);
    let qd = quaternion_rate(&[x[6], x[7], x[8], x[9]], &om);
    let dd = actuator::deflection_rates(&held.actuators, [x[13], x[14], x[15]]);
    [
        pd[0], pd[1], pd[2], vd[0], vd[1], vd[2], qd[0], qd[1], qd[2], qd[3], od[0], od[1], od[2],
        dd[0], dd[1], dd[2],
    ]
}

/// ẋ (`f64`) at a state with the held inputs `held` and model errors `unc`.
pub fn state_derivative(x: &StateVector, unc: &Uncertainty, held: &HeldInputs) -> StateVector {
    let d = derivative(&state_array(x), &Held::gather(|_| (held, unc)));
    StateVector::from(d)
}

/// A right-hand side ẋ = f(x, held) (in lanes: [`derivative`] compiled for an instruction set).
pub type Rhs<'f, T> = dyn Fn(&State<T>, &Held<T>) -> State<T> + 'f;

/// One control period Δt of docs/model.md §7 with the inputs `held` held (§5.3): `substeps`
/// RK4 sub-steps of ẋ = `f`(x, held), the quaternion renormalised after each. `f` is
/// [`derivative`], compiled for the instruction set of the caller's lanes.
#[inline(always)]
pub fn control_step<T: Real>(x: &mut State<T>, held: &Held<T>, substeps: u32, f: &Rhs<'_, T>) {
    let h = CONTROL_PERIOD_S / substeps as f64;
    for _ in 0..substeps {
        *x = rk4_step(x, h, |s| f(s, held));
        let qn = (x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt();
        for q in &mut x[6..10] {
            *q = *q / qn;
        }
    }
}
