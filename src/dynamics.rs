//! Equations of motion of a rigid body referenced to a point O that is not its centre of mass
//! (docs/model.md §1, §6), written once over [`Real`]: run as `f64` by the `Simulator`, trim and
//! the nominal model, and in lane vectors by the batch (see [`crate::lanes`]), with the same bits.
//!
//! - §1, frames and air data: C_nb(q); V = |V_b|, α = atan2(w, u), β = atan2(v, √(u² + w²))
//!   (= asin(v/V)), M = V/a(h), q̄ = ½ ρ V²; the sines and cosines of C_wb(α, β) from the velocity
//!   itself (cos α = u/√(u² + w²), sin β = v/V, …); the bank μ = atan2(C_wn(1,2), C_wn(2,2)) and
//!   χ, γ of C_wn = C_wb C_nbᵀ.
//! - §3.1, loads: F_aero,b = C_wbᵀ [−D, Y, −L], M_O = q̄ S [b Cl, c̄ Cm, b Cn] (times the episode's
//!   coefficient factors), F = F_aero,b + [T, 0, 0] applied at O; g_b = C_nbᵀ [0, 0, g(h)] at C.
//! - §6.2, the form that is integrated (Newton about C + Varignon):
//!   M_C = M_O − r × F; ω̇ = I_C⁻¹ (M_C − ω × (I_C ω));
//!   V̇ = F/m + g_b − ω×V − ω̇×r − ω×(ω×r); ṗ_n = C_nb V; q̇ = ½ q ⊗ [0, ω]; the actuators of §7.
//! - §7, one control step: `substeps` RK4 sub-steps with the inputs held (§5.3), the quaternion
//!   renormalised after each.
//! - §6.1, the Bacon–Gregory 6×6 system about O, kept as a cross-check
//!   ([m E, −m r̃; m r̃, I_O] [V̇; ω̇] = [F + m g_b − m ω×V − m ω×(ω×r); M_O + r×m g_b − ω×(I_O ω) − m r×(ω×V)]).
//! - §6.3, the wind-axis rates V̇, α̇, β̇, μ̇, γ̇, χ̇.
//! - §6.4, the nominal affine rate model ω̇ = f(x) + G(x) u of the controllers (r = 0, I = J0).
//!
//! State (16): [x, y, z]_n, [u, v, w]_b, [q0, q1, q2, q3], [p, q, r]_b, [δR, δL, δr]. The generic
//! functions take a state as `[T; 16]` and 3×3 matrices row-major as `[T; 9]`; nalgebra is used at
//! the edges (initial-condition rotations, §6.1, §6.3, §6.4).

use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector6};

use crate::actuator::{self, ActuatorHold};
use crate::aero::{self, AeroInput, AREA_M2, CHORD_M, SPAN_M};
use crate::atmosphere::{self, G0};
use crate::integrator::{rk4_step, CONTROL_PERIOD_S};
use crate::num::{Lhs, Real};
use crate::vehicle::Vehicle;

/// Dimension of the state vector.
pub const STATE_DIM: usize = 16;
/// The state vector (docs/model.md §1).
pub type StateVector = SVector<f64, STATE_DIM>;
/// A state of the generic physics: one vehicle (`f64`) or one per lane.
pub type State<T> = [T; STATE_DIM];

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
/// its inverse, the actuators (commands and, for the faults of §7.1, their parameters) and the
/// vehicle's mass and thrust.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeldInputs {
    /// Shift r of C from O, body axes (m).
    pub shift_b: Vector3<f64>,
    /// Inertia about C, I_C (kg·m²).
    pub inertia_c: Matrix3<f64>,
    /// I_C⁻¹ (1/(kg·m²)).
    pub inertia_c_inv: Matrix3<f64>,
    /// The actuators of [δR, δL, δr]: commands (rad, already clamped to ±20°), 1/τ, δ̇_max and
    /// effectiveness.
    pub actuators: ActuatorHold,
    /// Mass m (kg).
    pub mass_kg: f64,
    /// Thrust along body x (N).
    pub thrust_n: f64,
}

impl HeldInputs {
    /// Held inputs for the shift `shift_b` with mass fraction `kappa` and nominal actuators
    /// commanded to `surface_cmd` (rad).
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
            actuators: ActuatorHold::nominal(surface_cmd.into()),
            mass_kg: vehicle.mass_kg,
            thrust_n: vehicle.thrust_n,
        }
    }
}

/// The held inputs of the generic physics (docs/model.md §5.3): one vehicle's (`f64`) or one per
/// lane.
#[derive(Clone, Copy, Debug)]
pub struct Held<T> {
    /// Shift r (m).
    pub shift_b: [T; 3],
    /// I_C, row-major (kg·m²).
    pub inertia_c: [T; 9],
    /// I_C⁻¹, row-major (1/(kg·m²)).
    pub inertia_c_inv: [T; 9],
    /// The actuators (docs/model.md §7, §7.1).
    pub actuators: ActuatorHold<T>,
    /// Factors on [CL, CD, CY, Cl, Cm, Cn].
    pub aero_scale: [T; 6],
    /// Density factor.
    pub density_scale: T,
    /// 1/m (1/kg).
    pub inv_mass: T,
    /// Thrust (N).
    pub thrust_n: T,
}

impl<T: Real> Held<T> {
    /// Lane l holds the held inputs and model errors `lane(l)`.
    #[inline(always)]
    pub fn gather<'a>(lane: impl Fn(usize) -> (&'a HeldInputs, &'a Uncertainty)) -> Self {
        // Loops, not `std::array::from_fn` (see [`Real`]).
        let z = T::splat(0.0);
        let mut o = Self {
            shift_b: [z; 3],
            inertia_c: [z; 9],
            inertia_c_inv: [z; 9],
            actuators: ActuatorHold::gather(|l| &lane(l).0.actuators),
            aero_scale: [z; 6],
            density_scale: T::from_lanes(|l| lane(l).1.density_scale),
            inv_mass: T::from_lanes(|l| 1.0 / lane(l).0.mass_kg),
            thrust_n: T::from_lanes(|l| lane(l).0.thrust_n),
        };
        for i in 0..3 {
            o.shift_b[i] = T::from_lanes(|l| lane(l).0.shift_b[i]);
        }
        for i in 0..9 {
            let (r, c) = (i / 3, i % 3);
            o.inertia_c[i] = T::from_lanes(|l| lane(l).0.inertia_c[(r, c)]);
            o.inertia_c_inv[i] = T::from_lanes(|l| lane(l).0.inertia_c_inv[(r, c)]);
        }
        for i in 0..6 {
            o.aero_scale[i] = T::from_lanes(|l| lane(l).1.aero_scale[i]);
        }
        o
    }
}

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

/// C_nb(q), row-major: body → NED (docs/model.md §1).
#[inline(always)]
pub fn dcm_nb<T: Real>(q: &[T; 4]) -> [T; 9]
where
    f64: Lhs<T>,
{
    let [q0, q1, q2, q3] = *q;
    [
        q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3,
        2.0 * (q1 * q2 - q0 * q3),
        2.0 * (q1 * q3 + q0 * q2),
        2.0 * (q1 * q2 + q0 * q3),
        q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
        2.0 * (q2 * q3 - q0 * q1),
        2.0 * (q1 * q3 - q0 * q2),
        2.0 * (q2 * q3 + q0 * q1),
        q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
    ]
}

/// A row-major 3×3 as a matrix.
pub fn matrix(rows: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(rows)
}

/// A matrix row-major.
pub fn rows(m: &Matrix3<f64>) -> [f64; 9] {
    std::array::from_fn(|i| m[(i / 3, i % 3)])
}

/// C_wb(α, β): body → wind (docs/model.md §1), from the angles (initial conditions, checks).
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

/// The bank angle μ = atan2(C_wn(1,2), C_wn(2,2)) (rad) of a state whose wind frame is `wf`
/// (docs/model.md §1).
#[inline(always)]
pub fn bank<T: Real>(x: &State<T>, wf: &WindFrame<T>) -> T
where
    f64: Lhs<T>,
{
    let cnb = dcm_nb(&[x[6], x[7], x[8], x[9]]);
    let (ca, sa, cb, sb) = (wf.cos_alpha, wf.sin_alpha, wf.cos_beta, wf.sin_beta);
    // C_wn = C_wb C_nbᵀ: [1,2] = row 1 of C_wb · row 2 of C_nb, [2,2] = row 2 · row 2.
    let c12 = -ca * sb * cnb[6] + cb * cnb[7] + -sa * sb * cnb[8];
    let c22 = -sa * cnb[6] + ca * cnb[8];
    c12.atan2(c22)
}

/// Heading χ, flight-path angle γ and bank μ (rad) of a state whose wind frame is `wf`, from
/// C_wn = C_wb C_nbᵀ (docs/model.md §1): χ = atan2(C_wn(0,1), C_wn(0,0)),
/// γ = −asin(C_wn(0,2)) = −atan2(C_wn(0,2), √(C_wn(0,0)² + C_wn(0,1)²)), μ as [`bank`].
#[inline(always)]
pub fn flight_angles<T: Real>(x: &State<T>, wf: &WindFrame<T>) -> [T; 3]
where
    f64: Lhs<T>,
{
    let cnb = dcm_nb(&[x[6], x[7], x[8], x[9]]);
    let row0 = [
        wf.cos_alpha * wf.cos_beta,
        wf.sin_beta,
        wf.sin_alpha * wf.cos_beta,
    ];
    let c0 = |j: usize| row0[0] * cnb[3 * j] + row0[1] * cnb[3 * j + 1] + row0[2] * cnb[3 * j + 2];
    let (c00, c01, c02) = (c0(0), c0(1), c0(2));
    [
        c01.atan2(c00),
        -(c02.atan2((c00 * c00 + c01 * c01).sqrt())),
        bank(x, wf),
    ]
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

/// A state as the generic physics takes it.
#[inline]
pub fn state_array(x: &StateVector) -> State<f64> {
    std::array::from_fn(|i| x[i])
}

#[inline(always)]
fn cross<T: Real>(a: &[T; 3], b: &[T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn matvec<T: Real>(m: &[T; 9], v: &[T; 3]) -> [T; 3] {
    [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    ]
}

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

/// Wind-axis angles of a state: (V, α, β, μ, γ, χ) (m/s, rad), from the air data and
/// [`flight_angles`].
pub fn wind_axis_angles(x: &StateVector) -> (f64, f64, f64, f64, f64, f64) {
    let xa = state_array(x);
    let (air, wf) = air_of_state(&xa, 1.0);
    let [chi, gamma, mu] = flight_angles(&xa, &wf);
    (
        air.airspeed_m_s,
        air.alpha_rad,
        air.beta_rad,
        mu,
        gamma,
        chi,
    )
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
    let c_nb = matrix(&dcm_nb(&quaternion(x)));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_dcm_round_trip() {
        let c = rot1(0.3) * rot2(-0.2) * rot3(1.1);
        let q = quaternion_from_dcm(&c.transpose());
        let back = matrix(&dcm_nb(&q));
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
        let (vd, wd) = rigid_body_cm(
            1.0 / m,
            &rows(&ic),
            &rows(&ic.try_inverse().unwrap()),
            &r.into(),
            &v.into(),
            &w.into(),
            &f.into(),
            &mo.into(),
            &g.into(),
        );
        let (vd, wd) = (Vector3::from(vd), Vector3::from(wd));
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
