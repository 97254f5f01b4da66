//! The physics of W vehicles at once, one vehicle per lane (docs/model.md §1, §3, §4, §6.2, §7):
//! the same equations and, operation for operation, the same order as the scalar
//! reference of [`crate::dynamics`], [`crate::atmosphere`], [`crate::actuator`] and
//! [`crate::integrator`], with every branch turned into a select:
//! - USSA-76: the layer is chosen by a cascade of selects on H ≥ H_b, and both layer forms become
//!   one exponential, P = P_b exp(a) with a = −g0 (H − H_b)/(R T_b) (isothermal) or
//!   a = −g0/(R L) ln(T/T_b);
//! - air data: α = atan2(w, u), β = atan2(v, √(u² + w²)) (= asin(v/V)), and the sines and cosines
//!   of C_wb(α, β) from the velocity itself (cos α = u/√(u² + w²), sin β = v/V, …) instead of
//!   trigonometric calls;
//! - the fits of §3.2 through the generic polynomials of [`crate::aero`] (one source);
//! - loads, the §6.2 centre-of-mass form, q̇ = ½ q ⊗ [0, ω], the actuator lag with its limits,
//!   with each surface's fault factors of §7.1 (effectiveness, time constant, rate limit) held;
//! - RK4 with the quaternion renormalised after every sub-step (§7);
//! - at the end of the step, the air data and the bank μ = atan2(C_wn(1,2), C_wn(2,2)) that the
//!   envelope check and the observation use.

// Lane code indexes several arrays by the same lane or component index.
#![allow(clippy::needless_range_loop)]

use super::math::{atan2, exp, ln};
use super::vector::V;
use crate::aero::{self, AREA_M2, CHORD_M, SPAN_M};
use crate::atmosphere::{self, G0, GAMMA_AIR, R0_GEOPOTENTIAL_M, RE_GRAVITY_M, R_AIR};
use crate::vehicle::SURFACE_LIMIT_RAD;

/// The constant inputs of W lanes over one control step.
#[derive(Clone, Copy, Debug)]
pub struct Held<const W: usize> {
    /// Shift r (m).
    pub r: [V<W>; 3],
    /// I_C, row-major (kg·m²).
    pub ic: [V<W>; 9],
    /// I_C⁻¹, row-major (1/(kg·m²)).
    pub ici: [V<W>; 9],
    /// Surface commands (rad), a stuck surface's held command in its place (docs/model.md §7.1).
    pub cmd: [V<W>; 3],
    /// Effectiveness λ of each surface's aerodynamic increments (docs/model.md §7.1).
    pub eff: [V<W>; 3],
    /// 1/τ of each actuator (1/s) (docs/model.md §7, §7.1).
    pub inv_tau: [V<W>; 3],
    /// Rate limit of each actuator (rad/s) (docs/model.md §7, §7.1).
    pub rate: [V<W>; 3],
    /// Aerodynamic factors on [CL, CD, CY, Cl, Cm, Cn].
    pub k: [V<W>; 6],
    /// Density factor.
    pub density: V<W>,
    /// 1/m (1/kg).
    pub inv_mass: V<W>,
    /// Thrust (N).
    pub thrust: V<W>,
}

/// Air data of W lanes (the fields of [`crate::dynamics::AirData`]).
#[derive(Clone, Copy, Debug)]
pub struct Air<const W: usize> {
    pub altitude: V<W>,
    pub airspeed: V<W>,
    pub alpha: V<W>,
    pub beta: V<W>,
    pub mach: V<W>,
    pub qbar: V<W>,
    pub density: V<W>,
    pub gravity: V<W>,
    /// cos α, sin α, cos β, sin β of C_wb.
    pub trig: [V<W>; 4],
    /// 1/V (s/m).
    pub inv_airspeed: V<W>,
}

#[inline(always)]
fn cross<const W: usize>(a: &[V<W>; 3], b: &[V<W>; 3]) -> [V<W>; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn matvec<const W: usize>(m: &[V<W>; 9], v: &[V<W>; 3]) -> [V<W>; 3] {
    [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    ]
}

/// USSA-76 (docs/model.md §4): (ρ, a) at geometric altitude h, lane-wise.
#[inline(always)]
fn atmosphere<const W: usize>(h: V<W>) -> (V<W>, V<W>) {
    const LAYERS: [(f64, f64, f64); 7] = atmosphere::LAYERS;
    let pb_table = atmosphere::base_pressures();
    let hg = h * R0_GEOPOTENTIAL_M / (R0_GEOPOTENTIAL_M + h);
    // Per-layer constants, reciprocals included (a multiplication instead of a division).
    let expo_of = |lapse: f64| {
        if lapse == 0.0 {
            0.0
        } else {
            -G0 / (R_AIR * lapse)
        }
    };
    let mut hb = V::splat(LAYERS[0].0);
    let mut tb = V::splat(LAYERS[0].1);
    let mut inv_tb = V::splat(1.0 / LAYERS[0].1);
    let mut lapse = V::splat(LAYERS[0].2);
    let mut pb = V::splat(pb_table[0]);
    let mut expo = V::splat(expo_of(LAYERS[0].2));
    for i in 1..LAYERS.len() {
        let m = hg.ge(V::splat(LAYERS[i].0));
        hb = m.select(V::splat(LAYERS[i].0), hb);
        tb = m.select(V::splat(LAYERS[i].1), tb);
        inv_tb = m.select(V::splat(1.0 / LAYERS[i].1), inv_tb);
        lapse = m.select(V::splat(LAYERS[i].2), lapse);
        pb = m.select(V::splat(pb_table[i]), pb);
        expo = m.select(V::splat(expo_of(LAYERS[i].2)), expo);
    }
    let dh = hg - hb;
    let t = tb + lapse * dh;
    let iso = lapse.eq(V::splat(0.0));
    let arg = iso.select(-G0 * dh * inv_tb * (1.0 / R_AIR), expo * ln(t * inv_tb));
    let p = pb * exp(arg);
    (p / (R_AIR * t), (GAMMA_AIR * R_AIR * t).sqrt())
}

/// Air data (docs/model.md §1, §4) of a lane state.
#[inline(always)]
pub fn air_data<const W: usize>(x: &[V<W>; 16], density_scale: V<W>) -> Air<W> {
    let (u, v, w) = (x[3], x[4], x[5]);
    let h = -x[2];
    let (rho0, a) = atmosphere(h);
    let vv = (u * u + v * v + w * w).sqrt();
    let rxz = (u * u + w * w).sqrt();
    let inv_rxz = 1.0 / rxz;
    let inv_v = 1.0 / vv;
    let rho = rho0 * density_scale;
    let k = RE_GRAVITY_M / (RE_GRAVITY_M + h);
    Air {
        altitude: h,
        airspeed: vv,
        alpha: atan2(w, u),
        beta: atan2(v, rxz),
        mach: vv / a,
        qbar: 0.5 * rho * vv * vv,
        density: rho,
        gravity: G0 * k * k,
        trig: [u * inv_rxz, w * inv_rxz, rxz * inv_v, v * inv_v],
        inv_airspeed: inv_v,
    }
}

/// C_nb(q), row-major (docs/model.md §1).
#[inline(always)]
fn dcm_nb<const W: usize>(x: &[V<W>; 16]) -> [V<W>; 9] {
    let (q0, q1, q2, q3) = (x[6], x[7], x[8], x[9]);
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

/// ẋ of W lanes (docs/model.md §6.2 with the actuators of §7).
#[inline(always)]
pub fn derivative<const W: usize>(x: &[V<W>; 16], hd: &Held<W>) -> [V<W>; 16] {
    let vel = [x[3], x[4], x[5]];
    let om = [x[10], x[11], x[12]];
    let air = air_data(x, hd.density);
    // Aerodynamic coefficients (docs/model.md §3.1), M and α clamped as in `aero::coefficients`.
    let m = air.mach.clamp(aero::MACH_MIN, aero::MACH_MAX);
    let deg = 1.0_f64.to_degrees();
    let a = (air.alpha * deg).clamp(aero::ALPHA_MIN_DEG, aero::ALPHA_MAX_DEG);
    let pw = aero::Pw::new(a, m);
    let zero = air.airspeed.eq(V::splat(0.0));
    let half_inv_v = zero.select(V::splat(0.0), 0.5 * air.inv_airspeed);
    let kb = SPAN_M * half_inv_v;
    let kc = CHORD_M * half_inv_v;
    let c = aero::totals(
        &pw,
        [x[13] * deg, x[14] * deg, x[15] * deg],
        air.beta,
        om,
        kb,
        kc,
        hd.eff,
    );
    let k = &hd.k;
    let qs = air.qbar * AREA_M2;
    let (drag, side, lift) = (qs * c[1] * k[1], qs * c[2] * k[2], qs * c[0] * k[0]);
    let [ca, sa, cb, sb] = air.trig;
    // F_aero,b = C_wbᵀ [−D, Y, −L] (docs/model.md §3.1); C_wb rows [ca cb, sb, sa cb],
    // [−ca sb, cb, −sa sb], [−sa, 0, ca].
    let (fd, fy, fl) = (-drag, side, -lift);
    let f = [
        ca * cb * fd + -ca * sb * fy + -sa * fl + hd.thrust,
        sb * fd + cb * fy,
        sa * cb * fd + -sa * sb * fy + ca * fl,
    ];
    let mo = [
        qs * SPAN_M * c[3] * k[3],
        qs * CHORD_M * c[4] * k[4],
        qs * SPAN_M * c[5] * k[5],
    ];
    let cnb = dcm_nb(x);
    let g = air.gravity;
    let gb = [cnb[6] * g, cnb[7] * g, cnb[8] * g];
    // §6.2: M_C = M_O − r × F; ω̇ = I_C⁻¹ (M_C − ω × (I_C ω));
    // V̇ = F/m + g_b − ω×V − ω̇×r − ω×(ω×r).
    let r = &hd.r;
    let rxf = cross(r, &f);
    let mc = [mo[0] - rxf[0], mo[1] - rxf[1], mo[2] - rxf[2]];
    let iw = matvec(&hd.ic, &om);
    let wiw = cross(&om, &iw);
    let od = matvec(&hd.ici, &[mc[0] - wiw[0], mc[1] - wiw[1], mc[2] - wiw[2]]);
    let wv = cross(&om, &vel);
    let odr = cross(&od, r);
    let wr = cross(&om, r);
    let wwr = cross(&om, &wr);
    let mut dx = [V::splat(0.0); 16];
    for i in 0..3 {
        dx[3 + i] = f[i] * hd.inv_mass + gb[i] - wv[i] - odr[i] - wwr[i];
        dx[10 + i] = od[i];
    }
    let pd = matvec(&cnb, &vel);
    dx[0] = pd[0];
    dx[1] = pd[1];
    dx[2] = pd[2];
    let (q0, q1, q2, q3) = (x[6], x[7], x[8], x[9]);
    let (wx, wy, wz) = (om[0], om[1], om[2]);
    dx[6] = 0.5 * (-q1 * wx - q2 * wy - q3 * wz);
    dx[7] = 0.5 * (q0 * wx + q2 * wz - q3 * wy);
    dx[8] = 0.5 * (q0 * wy + q3 * wx - q1 * wz);
    dx[9] = 0.5 * (q0 * wz + q1 * wy - q2 * wx);
    for i in 0..3 {
        let target = hd.cmd[i].clamp(-SURFACE_LIMIT_RAD, SURFACE_LIMIT_RAD);
        dx[13 + i] = ((target - x[13 + i]) * hd.inv_tau[i]).clamp_lanes(-hd.rate[i], hd.rate[i]);
    }
    dx
}

/// One RK4 step of size h (docs/model.md §7), then the quaternion renormalised.
#[inline(always)]
pub fn rk4<const W: usize>(
    x: &mut [V<W>; 16],
    h: f64,
    hd: &Held<W>,
    derivative: &dyn Fn(&[V<W>; 16], &Held<W>) -> [V<W>; 16],
) {
    let stage = |base: &[V<W>; 16], k: &[V<W>; 16], s: f64| {
        let mut o = *base;
        for i in 0..16 {
            o[i] = base[i] + k[i] * s;
        }
        o
    };
    let k1 = derivative(x, hd);
    let k2 = derivative(&stage(x, &k1, 0.5 * h), hd);
    let k3 = derivative(&stage(x, &k2, 0.5 * h), hd);
    let k4 = derivative(&stage(x, &k3, h), hd);
    for i in 0..16 {
        x[i] = x[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0);
    }
    let qn = (x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt();
    for i in 6..10 {
        x[i] = x[i] / qn;
    }
}

/// The bank angle μ (rad) of a lane state whose air data is `air` (docs/model.md §1).
#[inline(always)]
pub fn bank<const W: usize>(x: &[V<W>; 16], air: &Air<W>) -> V<W> {
    let cnb = dcm_nb(x);
    let [ca, sa, cb, sb] = air.trig;
    // C_wn = C_wb C_nbᵀ: [1,2] = row 1 of C_wb · row 2 of C_nb, [2,2] = row 2 · row 2.
    let c12 = -ca * sb * cnb[6] + cb * cnb[7] + -sa * sb * cnb[8];
    let c22 = -sa * cnb[6] + ca * cnb[8];
    atan2(c12, c22)
}
