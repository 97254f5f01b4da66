//! Frames (docs/model.md §1): C_nb(q) (body → NED), C_wb(α, β), the elementary rotations of the
//! initial condition (§7) and the quaternion of a DCM; the bank μ = atan2(C_wn(1,2), C_wn(2,2))
//! and χ, γ of C_wn = C_wb C_nbᵀ; the 3-vector algebra of the generic physics (3×3 matrices
//! row-major as `[T; 9]`).

use nalgebra::Matrix3;

use super::*;
use crate::num::{Lhs, Real};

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

#[inline(always)]
pub(super) fn cross<T: Real>(a: &[T; 3], b: &[T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
pub(super) fn matvec<T: Real>(m: &[T; 9], v: &[T; 3]) -> [T; 3] {
    [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    ]
}
