//! Equations of motion of a rigid body referenced to a point O that is not its centre of mass
//! (docs/model.md §1, §6).
//!
//! - §6.2, the form that is integrated (Newton about C + Varignon):
//!   M_C = M_O − r × F; ω̇ = I_C⁻¹ (M_C − ω × (I_C ω));
//!   V̇ = F/m + g_b − ω×V − ω̇×r − ω×(ω×r); ṗ_n = C_nb V; q̇ = ½ q ⊗ [0, ω].
//! - §6.1, the Bacon–Gregory 6×6 system about O, kept as a cross-check
//!   ([m E, −m r̃; m r̃, I_O] [V̇; ω̇] = [F + m g_b − m ω×V − m ω×(ω×r); M_O + r×m g_b − ω×(I_O ω) − m r×(ω×V)]).
//! - §6.3, the wind-axis rates V̇, α̇, β̇, μ̇, γ̇, χ̇.
//! - §6.4, the nominal affine rate model ω̇ = f(x) + G(x) u of the controllers (r = 0, I = J0).
//!
//! State (16): [x, y, z]_n, [u, v, w]_b, [q0, q1, q2, q3], [p, q, r]_b, [δR, δL, δr]. Forces are
//! F = F_aero,b + [T, 0, 0] applied at O; gravity g_b = C_nbᵀ [0, 0, g(h)] acts at C.

use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector6};

use crate::actuator;
use crate::aero::{self, AeroInput, AREA_M2, CHORD_M, SPAN_M};
use crate::atmosphere;
use crate::fault::SurfaceFactors;
use crate::vehicle::Vehicle;

/// Dimension of the state vector.
pub const STATE_DIM: usize = 16;
/// The state vector (docs/model.md §1).
pub type StateVector = SVector<f64, STATE_DIM>;

/// Offsets of the state's blocks.
pub mod idx {
    /// Position of O in NED (m).
    pub const POS: usize = 0;
    /// Velocity of O in body axes (m/s).
    pub const VEL: usize = 3;
    /// Attitude quaternion, scalar first.
    pub const QUAT: usize = 6;
    /// Body rates (rad/s).
    pub const OMEGA: usize = 10;
    /// Surface deflections [δR, δL, δr] (rad).
    pub const DELTA: usize = 13;
}

/// Multiplicative model errors of one episode: the true coefficients are the fits times these.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Uncertainty {
    /// Factors on [CL, CD, CY, Cl, Cm, Cn] (1 = nominal).
    pub aero_scale: [f64; 6],
    /// Factor on the USSA-76 density (1 = nominal).
    pub density_scale: f64,
}

impl Default for Uncertainty {
    fn default() -> Self {
        Self {
            aero_scale: [1.0; 6],
            density_scale: 1.0,
        }
    }
}

/// What is held constant over one control step (docs/model.md §5.3): the shift, the inertia about C and
/// its inverse, and the surface commands.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeldInputs {
    /// Shift r of C from O, body axes (m).
    pub shift_b: Vector3<f64>,
    /// Inertia about C, I_C (kg·m²).
    pub inertia_c: Matrix3<f64>,
    /// I_C⁻¹ (1/(kg·m²)).
    pub inertia_c_inv: Matrix3<f64>,
    /// Surface commands [δR, δL, δr] (rad), already clamped to ±20°, a stuck surface's held
    /// command in its place (docs/model.md §7.1).
    pub surface_cmd: Vector3<f64>,
    /// Each surface's fault factors over the step: effectiveness, time constant, rate limit
    /// (docs/model.md §7.1; intact: 1, τ, δ̇_max).
    pub surfaces: SurfaceFactors,
}

impl HeldInputs {
    /// Held inputs for the shift `shift_b` with mass fraction `kappa`.
    pub fn new(
        vehicle: &Vehicle,
        shift_b: Vector3<f64>,
        kappa: f64,
        surface_cmd: Vector3<f64>,
    ) -> Self {
        let inertia_c = vehicle.inertia_about_c(&shift_b, kappa);
        let inertia_c_inv = inertia_c
            .try_inverse()
            .expect("I_C is positive definite over the allowed shift box");
        Self {
            shift_b,
            inertia_c,
            inertia_c_inv,
            surface_cmd,
            surfaces: SurfaceFactors::intact(),
        }
    }
}

/// Air data of a state (docs/model.md §1, §4).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AirData {
    /// Altitude h = −z (m).
    pub altitude_m: f64,
    /// Airspeed V = |V_b| (m/s).
    pub airspeed_m_s: f64,
    /// α = atan2(w, u) (rad).
    pub alpha_rad: f64,
    /// β = asin(v/V) (rad).
    pub beta_rad: f64,
    /// Mach number (-).
    pub mach: f64,
    /// Dynamic pressure q̄ (Pa).
    pub qbar_pa: f64,
    /// Density ρ (kg/m³).
    pub density_kg_m3: f64,
    /// Gravity g(h) (m/s²).
    pub gravity_m_s2: f64,
}

/// Air data from altitude and body velocity, with a density factor.
#[inline]
pub fn air_data(altitude_m: f64, vel_b: &Vector3<f64>, density_scale: f64) -> AirData {
    let atm = atmosphere::ussa76(altitude_m);
    let v = vel_b.norm();
    let rho = atm.density_kg_m3 * density_scale;
    AirData {
        altitude_m,
        airspeed_m_s: v,
        alpha_rad: vel_b.z.atan2(vel_b.x),
        beta_rad: (vel_b.y / v).clamp(-1.0, 1.0).asin(),
        mach: v / atm.speed_of_sound_m_s,
        qbar_pa: 0.5 * rho * v * v,
        density_kg_m3: rho,
        gravity_m_s2: atmosphere::gravity(altitude_m),
    }
}

/// C_nb(q): body → NED (docs/model.md §1).
#[inline]
pub fn dcm_nb(q: &[f64; 4]) -> Matrix3<f64> {
    let [q0, q1, q2, q3] = *q;
    Matrix3::new(
        q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3,
        2.0 * (q1 * q2 - q0 * q3),
        2.0 * (q1 * q3 + q0 * q2),
        2.0 * (q1 * q2 + q0 * q3),
        q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
        2.0 * (q2 * q3 - q0 * q1),
        2.0 * (q1 * q3 - q0 * q2),
        2.0 * (q2 * q3 + q0 * q1),
        q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
    )
}

/// C_wb(α, β): body → wind (docs/model.md §1).
#[inline]
pub fn dcm_wb(alpha: f64, beta: f64) -> Matrix3<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    Matrix3::new(ca * cb, sb, sa * cb, -ca * sb, cb, -sa * sb, -sa, 0.0, ca)
}

/// Frame rotations R1, R2, R3 of docs/model.md §7.
pub fn rot1(x: f64) -> Matrix3<f64> {
    let (s, c) = x.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)
}
/// R2(x) of docs/model.md §7.
pub fn rot2(x: f64) -> Matrix3<f64> {
    let (s, c) = x.sin_cos();
    Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
}
/// R3(x) of docs/model.md §7.
pub fn rot3(x: f64) -> Matrix3<f64> {
    let (s, c) = x.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Unit quaternion (scalar first) of a rotation matrix C_nb (Shepperd's method).
pub fn quaternion_from_dcm(c: &Matrix3<f64>) -> [f64; 4] {
    let tr = c.trace();
    let q = if tr > 0.0 {
        let s = 2.0 * (1.0 + tr).sqrt();
        [
            0.25 * s,
            (c[(2, 1)] - c[(1, 2)]) / s,
            (c[(0, 2)] - c[(2, 0)]) / s,
            (c[(1, 0)] - c[(0, 1)]) / s,
        ]
    } else if c[(0, 0)] > c[(1, 1)] && c[(0, 0)] > c[(2, 2)] {
        let s = 2.0 * (1.0 + c[(0, 0)] - c[(1, 1)] - c[(2, 2)]).sqrt();
        [
            (c[(2, 1)] - c[(1, 2)]) / s,
            0.25 * s,
            (c[(0, 1)] + c[(1, 0)]) / s,
            (c[(0, 2)] + c[(2, 0)]) / s,
        ]
    } else if c[(1, 1)] > c[(2, 2)] {
        let s = 2.0 * (1.0 + c[(1, 1)] - c[(0, 0)] - c[(2, 2)]).sqrt();
        [
            (c[(0, 2)] - c[(2, 0)]) / s,
            (c[(0, 1)] + c[(1, 0)]) / s,
            0.25 * s,
            (c[(1, 2)] + c[(2, 1)]) / s,
        ]
    } else {
        let s = 2.0 * (1.0 + c[(2, 2)] - c[(0, 0)] - c[(1, 1)]).sqrt();
        [
            (c[(1, 0)] - c[(0, 1)]) / s,
            (c[(0, 2)] + c[(2, 0)]) / s,
            (c[(1, 2)] + c[(2, 1)]) / s,
            0.25 * s,
        ]
    };
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let sign = if q[0] < 0.0 { -1.0 } else { 1.0 };
    q.map(|x| sign * x / n)
}

/// Heading χ, flight-path angle γ and bank μ (rad) from C_wn = C_wb C_nbᵀ (docs/model.md §1).
#[inline]
pub fn flight_angles(c_wn: &Matrix3<f64>) -> (f64, f64, f64) {
    let chi = c_wn[(0, 1)].atan2(c_wn[(0, 0)]);
    let gamma = -c_wn[(0, 2)].clamp(-1.0, 1.0).asin();
    let mu = c_wn[(1, 2)].atan2(c_wn[(2, 2)]);
    (chi, gamma, mu)
}

/// Quaternion of a state.
#[inline]
pub fn quaternion(x: &StateVector) -> [f64; 4] {
    [
        x[idx::QUAT],
        x[idx::QUAT + 1],
        x[idx::QUAT + 2],
        x[idx::QUAT + 3],
    ]
}

/// Block `at..at+3` of a state as a vector.
#[inline]
pub fn block3(x: &StateVector, at: usize) -> Vector3<f64> {
    Vector3::new(x[at], x[at + 1], x[at + 2])
}

/// Non-gravity loads at a state (docs/model.md §3.1, §6).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loads {
    /// Air data used.
    pub air: AirData,
    /// F = F_aero,b + [T, 0, 0], body axes, applied at O (N).
    pub force_b: Vector3<f64>,
    /// Aerodynamic moment about O, body axes (N·m).
    pub moment_o_b: Vector3<f64>,
    /// Gravity acceleration in body axes g_b (m/s²).
    pub gravity_b: Vector3<f64>,
    /// C_nb of the state.
    pub c_nb: Matrix3<f64>,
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

/// Forces and moments at a state (docs/model.md §3.1, §4, §6), every surface intact.
#[inline]
pub fn loads(x: &StateVector, vehicle: &Vehicle, unc: &Uncertainty) -> Loads {
    loads_with_effectiveness(x, vehicle, unc, [1.0; 3])
}

/// [`loads`] with each surface's aerodynamic increments times its effectiveness λ_j
/// (docs/model.md §7.1).
#[inline]
pub fn loads_with_effectiveness(
    x: &StateVector,
    vehicle: &Vehicle,
    unc: &Uncertainty,
    lam: [f64; 3],
) -> Loads {
    let vel_b = block3(x, idx::VEL);
    let omega_b = block3(x, idx::OMEGA);
    let delta = block3(x, idx::DELTA);
    let air = air_data(-x[idx::POS + 2], &vel_b, unc.density_scale);
    let c = aero::coefficients_with_effectiveness(&aero_input(&air, &omega_b, &delta), lam);
    let k = &unc.aero_scale;
    let qs = air.qbar_pa * AREA_M2;
    let (drag, side, lift) = (
        qs * c.c_drag * k[1],
        qs * c.c_side * k[2],
        qs * c.c_lift * k[0],
    );
    // F_aero,b = C_wbᵀ [−D, Y, −L] (docs/model.md §3.1)
    let f_aero = dcm_wb(air.alpha_rad, air.beta_rad).transpose() * Vector3::new(-drag, side, -lift);
    let force_b = f_aero + Vector3::new(vehicle.thrust_n, 0.0, 0.0);
    let moment_o_b = Vector3::new(
        qs * SPAN_M * c.c_roll * k[3],
        qs * CHORD_M * c.c_pitch * k[4],
        qs * SPAN_M * c.c_yaw * k[5],
    );
    let c_nb = dcm_nb(&quaternion(x));
    let gravity_b = c_nb.transpose() * Vector3::new(0.0, 0.0, air.gravity_m_s2);
    Loads {
        air,
        force_b,
        moment_o_b,
        gravity_b,
        c_nb,
    }
}

/// Rigid-body accelerations (V̇, ω̇) by the centre-of-mass form (docs/model.md §6.2).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn rigid_body_cm(
    mass_kg: f64,
    inertia_c: &Matrix3<f64>,
    inertia_c_inv: &Matrix3<f64>,
    shift_b: &Vector3<f64>,
    vel_b: &Vector3<f64>,
    omega_b: &Vector3<f64>,
    force_b: &Vector3<f64>,
    moment_o_b: &Vector3<f64>,
    gravity_b: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let r = shift_b;
    let w = omega_b;
    let moment_c = moment_o_b - r.cross(force_b);
    let omega_dot = inertia_c_inv * (moment_c - w.cross(&(inertia_c * w)));
    let vel_dot =
        force_b / mass_kg + gravity_b - w.cross(vel_b) - omega_dot.cross(r) - w.cross(&w.cross(r));
    (vel_dot, omega_dot)
}

/// Rigid-body accelerations (V̇, ω̇) by the Bacon–Gregory 6×6 system about O (docs/model.md §6.1).
#[allow(clippy::too_many_arguments)]
pub fn rigid_body_bacon_gregory(
    mass_kg: f64,
    inertia_o: &Matrix3<f64>,
    shift_b: &Vector3<f64>,
    vel_b: &Vector3<f64>,
    omega_b: &Vector3<f64>,
    force_b: &Vector3<f64>,
    moment_o_b: &Vector3<f64>,
    gravity_b: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let m = mass_kg;
    let r = shift_b;
    let w = omega_b;
    let r_tilde = r.cross_matrix();
    let mut a = Matrix6::<f64>::zeros();
    a.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * m));
    a.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-m * r_tilde));
    a.fixed_view_mut::<3, 3>(3, 0).copy_from(&(m * r_tilde));
    a.fixed_view_mut::<3, 3>(3, 3).copy_from(inertia_o);
    let top = force_b + m * gravity_b - m * w.cross(vel_b) - m * w.cross(&w.cross(r));
    let bottom = moment_o_b + r.cross(&(m * gravity_b))
        - w.cross(&(inertia_o * w))
        - m * r.cross(&w.cross(vel_b));
    let rhs = Vector6::new(top.x, top.y, top.z, bottom.x, bottom.y, bottom.z);
    let sol = a.lu().solve(&rhs).expect("the 6×6 mass matrix is regular");
    (
        Vector3::new(sol[0], sol[1], sol[2]),
        Vector3::new(sol[3], sol[4], sol[5]),
    )
}

/// q̇ = ½ q ⊗ [0, ω] (docs/model.md §1).
#[inline]
pub fn quaternion_rate(q: &[f64; 4], w: &Vector3<f64>) -> [f64; 4] {
    let [q0, q1, q2, q3] = *q;
    [
        0.5 * (-q1 * w.x - q2 * w.y - q3 * w.z),
        0.5 * (q0 * w.x + q2 * w.z - q3 * w.y),
        0.5 * (q0 * w.y + q3 * w.x - q1 * w.z),
        0.5 * (q0 * w.z + q1 * w.y - q2 * w.x),
    ]
}

/// Full state derivative by the §6.2 form with the actuators of §7 and the held fault factors of
/// §7.1; also returns the loads used.
#[inline]
pub fn derivative(
    x: &StateVector,
    vehicle: &Vehicle,
    unc: &Uncertainty,
    held: &HeldInputs,
) -> (StateVector, Loads) {
    let ld = loads_with_effectiveness(x, vehicle, unc, held.surfaces.effectiveness.into());
    let vel_b = block3(x, idx::VEL);
    let omega_b = block3(x, idx::OMEGA);
    let (vel_dot, omega_dot) = rigid_body_cm(
        vehicle.mass_kg,
        &held.inertia_c,
        &held.inertia_c_inv,
        &held.shift_b,
        &vel_b,
        &omega_b,
        &ld.force_b,
        &ld.moment_o_b,
        &ld.gravity_b,
    );
    let pos_dot = ld.c_nb * vel_b;
    let q_dot = quaternion_rate(&quaternion(x), &omega_b);
    let delta_dot = actuator::deflection_rates_with(
        &held.surface_cmd,
        &block3(x, idx::DELTA),
        &held.surfaces.tau_s,
        &held.surfaces.rate_limit_rad_s,
    );
    let mut dx = StateVector::zeros();
    dx.fixed_rows_mut::<3>(idx::POS).copy_from(&pos_dot);
    dx.fixed_rows_mut::<3>(idx::VEL).copy_from(&vel_dot);
    for i in 0..4 {
        dx[idx::QUAT + i] = q_dot[i];
    }
    dx.fixed_rows_mut::<3>(idx::OMEGA).copy_from(&omega_dot);
    dx.fixed_rows_mut::<3>(idx::DELTA).copy_from(&delta_dot);
    (dx, ld)
}

/// Rates of the wind-axis variables.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindAxisRates {
    /// V̇ (m/s²).
    pub airspeed_dot: f64,
    /// α̇ (rad/s).
    pub alpha_dot: f64,
    /// β̇ (rad/s).
    pub beta_dot: f64,
    /// μ̇ (rad/s).
    pub mu_dot: f64,
    /// γ̇ (rad/s).
    pub gamma_dot: f64,
    /// χ̇ (rad/s).
    pub chi_dot: f64,
}

/// Wind-axis angles of a state: (V, α, β, μ, γ, χ).
pub fn wind_axis_angles(x: &StateVector) -> (f64, f64, f64, f64, f64, f64) {
    let vel_b = block3(x, idx::VEL);
    let v = vel_b.norm();
    let alpha = vel_b.z.atan2(vel_b.x);
    let beta = (vel_b.y / v).clamp(-1.0, 1.0).asin();
    let c_wn = dcm_wb(alpha, beta) * dcm_nb(&quaternion(x)).transpose();
    let (chi, gamma, mu) = flight_angles(&c_wn);
    (v, alpha, beta, mu, gamma, chi)
}

/// The wind-axis form of docs/model.md §6.3. `force_w` holds every non-gravity force in wind axes
/// (including the inertial coupling force −m(ω̇×r + ω×(ω×r)) when r ≠ 0) (N).
#[allow(clippy::too_many_arguments)]
pub fn wind_axis_rates(
    mass_kg: f64,
    gravity_m_s2: f64,
    airspeed_m_s: f64,
    alpha: f64,
    beta: f64,
    mu: f64,
    gamma: f64,
    omega_b: &Vector3<f64>,
    force_w: &Vector3<f64>,
) -> WindAxisRates {
    let (p, q, r) = (omega_b.x, omega_b.y, omega_b.z);
    let (sa, ca) = alpha.sin_cos();
    let (sm, cm) = mu.sin_cos();
    let g = gravity_m_s2;
    let v = airspeed_m_s;
    let q_w = -(force_w.z / mass_kg + g * gamma.cos() * cm) / v;
    let r_w = (force_w.y / mass_kg + g * gamma.cos() * sm) / v;
    WindAxisRates {
        airspeed_dot: force_w.x / mass_kg - g * gamma.sin(),
        alpha_dot: q - beta.tan() * (p * ca + r * sa) - q_w / beta.cos(),
        beta_dot: p * sa - r * ca + r_w,
        mu_dot: (p * ca + r * sa) / beta.cos()
            + q_w * (beta.tan() + gamma.tan() * sm)
            + r_w * gamma.tan() * cm,
        gamma_dot: q_w * cm - r_w * sm,
        chi_dot: (q_w * sm + r_w * cm) / gamma.cos(),
    }
}

/// The same rates obtained by differentiating α, β, V, μ, γ, χ through the state derivative
/// (analytic chain rule on the §1 definitions), for cross-checks and logging.
pub fn wind_axis_rates_chain_rule(x: &StateVector, dx: &StateVector) -> WindAxisRates {
    let vb = block3(x, idx::VEL);
    let vd = block3(dx, idx::VEL);
    let v = vb.norm();
    let v_dot = vb.dot(&vd) / v;
    let (u, vv, w) = (vb.x, vb.y, vb.z);
    let alpha = w.atan2(u);
    let alpha_dot = (u * vd.z - w * vd.x) / (u * u + w * w);
    let beta = (vv / v).asin();
    let beta_dot = (vd.y * v - vv * v_dot) / (v * v * beta.cos());
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let dwb_da = Matrix3::new(
        -sa * cb,
        0.0,
        ca * cb,
        sa * sb,
        0.0,
        -ca * sb,
        -ca,
        0.0,
        -sa,
    );
    let dwb_db = Matrix3::new(
        -ca * sb,
        cb,
        -sa * sb,
        -ca * cb,
        -sb,
        -sa * cb,
        0.0,
        0.0,
        0.0,
    );
    let c_nb = dcm_nb(&quaternion(x));
    let omega = block3(x, idx::OMEGA);
    let c_wb = dcm_wb(alpha, beta);
    // Ċ_nb = C_nb ω̃ ⇒ d(C_nbᵀ)/dt = −ω̃ C_nbᵀ
    let c_bn_dot = -omega.cross_matrix() * c_nb.transpose();
    let c = c_wb * c_nb.transpose();
    let cd = (dwb_da * alpha_dot + dwb_db * beta_dot) * c_nb.transpose() + c_wb * c_bn_dot;
    let chi_dot =
        (c[(0, 0)] * cd[(0, 1)] - c[(0, 1)] * cd[(0, 0)]) / (c[(0, 0)].powi(2) + c[(0, 1)].powi(2));
    let gamma_dot = -cd[(0, 2)] / (1.0 - c[(0, 2)].powi(2)).sqrt();
    let mu_dot =
        (c[(2, 2)] * cd[(1, 2)] - c[(1, 2)] * cd[(2, 2)]) / (c[(2, 2)].powi(2) + c[(1, 2)].powi(2));
    WindAxisRates {
        airspeed_dot: v_dot,
        alpha_dot,
        beta_dot,
        mu_dot,
        gamma_dot,
        chi_dot,
    }
}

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
    let air = air_data(cond.altitude_m, &vel_b, 1.0);
    let inp = aero_input(&air, &cond.omega_b, &cond.delta);
    let c = aero::coefficients(&inp);
    let d = aero::control_derivatives(&inp);
    let qs = air.qbar_pa * AREA_M2;
    let w = &cond.omega_b;
    let moment = Vector3::new(
        qs * SPAN_M * c.c_roll,
        qs * CHORD_M * c.c_pitch,
        qs * SPAN_M * c.c_yaw,
    );
    let omega_dot = j0_inv * (moment - w.cross(&(vehicle.j0 * w)));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_dcm_round_trip() {
        let c = rot1(0.3) * rot2(-0.2) * rot3(1.1);
        let q = quaternion_from_dcm(&c.transpose());
        let back = dcm_nb(&q);
        assert!((back - c.transpose()).norm() < 1e-14);
    }

    #[test]
    fn rigid_body_test_vector() {
        // docs/model.md §9 rigid-body vector, both forms.
        let m = 63_500.0;
        let ic = Matrix3::new(
            1.355818e6, 0.0, -2e5, 0.0, 1.355818e7, 0.0, -2e5, 0.0, 1.355818e7,
        );
        let r = Vector3::new(0.5, 0.1, -0.2);
        let v = Vector3::new(4500.0, 10.0, 50.0);
        let f = Vector3::new(-1e5, 2e4, -8e5);
        let mo = Vector3::new(1e5, 3e5, -2e5);
        let w = Vector3::new(0.1, -0.2, 0.3);
        let g = Vector3::zeros();
        let (vd, wd) = rigid_body_cm(m, &ic, &ic.try_inverse().unwrap(), &r, &v, &w, &f, &mo, &g);
        let wd_ref = Vector3::new(0.12753038, 0.01932935, 0.00453994);
        let vd_ref = Vector3::new(11.50251672, -1344.70481542, -913.62051356);
        for i in 0..3 {
            assert!(((wd[i] - wd_ref[i]) / wd_ref[i]).abs() < 1e-6, "{wd}");
            assert!(((vd[i] - vd_ref[i]) / vd_ref[i]).abs() < 1e-6, "{vd}");
        }
        let io = ic + crate::vehicle::parallel_axis(&r) * m;
        let (vd2, wd2) = rigid_body_bacon_gregory(m, &io, &r, &v, &w, &f, &mo, &g);
        assert!((vd2 - vd).norm() < 1e-9 * vd.norm());
        assert!((wd2 - wd).norm() < 1e-12 * wd.norm().max(1.0));
    }

    #[test]
    fn forward_shift_is_nose_down() {
        // docs/model.md §6.2: pure Δx, β = 0: ΔM = [0, −Δx (D sinα + L cosα), −Δx Y].
        let alpha: f64 = 0.05;
        let (drag, lift) = (1.0e5, 2.0e6);
        let f = dcm_wb(alpha, 0.0).transpose() * Vector3::new(-drag, 0.0, -lift);
        let r = Vector3::new(0.4, 0.0, 0.0);
        let dm = -r.cross(&f);
        assert!(dm.x.abs() < 1e-9);
        let expect = -0.4 * (drag * alpha.sin() + lift * alpha.cos());
        assert!((dm.y - expect).abs() < 1e-6 * expect.abs());
        assert!(dm.y < 0.0);
    }
}
