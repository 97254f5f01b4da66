//! Aerodynamic coefficients of the winged-cone hypersonic vehicle (docs/model.md §2, §3.1, §3.2, §9).
//!
//! Implements the Keshmiri–Colgren–Mirmirani polynomial fits of docs/model.md §3.2, which take
//! a = α in degrees, d = surface deflection in degrees, M = Mach (β in rad, rates in rad/s), and
//! their assembly into the six total coefficients of docs/model.md §3.1, evaluated with M clamped to
//! [4, 24] and α clamped to [−4°, 12°]:
//!
//! ```text
//! CL = CLa + CL_δ(δR) + CL_δ(δL)
//! CD = CDa + CD_δ(δR) + CD_δ(δL) + CD_δr(δr)
//! CY = CYβ β + CY_δ(δR) − CY_δ(δL) + CY_δr(δr)
//! Cl = Clβ β + Cl_δ(δR) − Cl_δ(δL) + Cl_δr(δr) + Clp p b/(2V) + Clr r b/(2V)
//! Cm = Cma + Cm_δ(δR) + Cm_δ(δL) + Cm_δr(δr) + Cmq q c̄/(2V)
//! Cn = Cnβ β + Cn_δ(δR) − Cn_δ(δL) + Cn_δr(δr) + Cnp p b/(2V) + Cnr r b/(2V)
//! ```
//!
//! The left elevon uses the right-elevon fit evaluated at δL, with a minus sign in the lateral
//! coefficients (CY, Cl, Cn). The reference geometry b, c̄, S is that of docs/model.md §2.
//! [`control_derivatives`] gives the analytic partial derivatives of the six totals with respect
//! to [δR, δL, δr] (per rad, by the chain rule d/dδ = 180/π · d/dd). The individual fits are
//! public (`cl_alpha`, `cd_delta`, …); they do **not** clamp their arguments, only the assembly
//! does. The test vectors are those of docs/model.md §9.
//!
//! Written once over [`Real`]: the fits and their assembly serve `f64` ([`coefficients`], the
//! nominal model) and the lane vectors of the batch alike. Each surface's increments (its CL,
//! CD, CY, Cl, Cm and Cn terms) are scaled by that surface's effectiveness λ from their
//! undeflected value (docs/model.md §7.1, version 4; the actuator faults' input, held in
//! [`crate::physics::actuator::ActuatorHold`]):
//!
//! ```text
//! C_j(α, M, δ_j) → C_j(α, M, 0) + λ_j (C_j(α, M, δ_j) − C_j(α, M, 0))
//! ```
//!
//! evaluated, lane by lane, only where λ_j ≠ 1: a lane at λ_j = 1 keeps C_j(α, M, δ_j) itself
//! (a select), so that an intact surface is the unfaulted assembly bit for bit, and the
//! undeflected increments are computed only when some lane has a fault. The powers of a and M
//! are computed once per evaluation (private `Pw`), with no allocation and no `powi`. Most fits
//! share one of three polynomial forms (13 terms in a and M; bilinear in d; quadratic in d), each
//! evaluated by one function over a coefficient table; CYβ, Cm_δr and Cnβ have forms of their own.

use crate::num::{Lhs, Mask, Real};

/// Reference span b (m), chord c̄ (m), area S (m²) (docs/model.md §2)
pub const SPAN_M: f64 = 18.288;
/// Mean aerodynamic chord c̄ (m) (docs/model.md §2).
pub const CHORD_M: f64 = 24.384;
/// Reference area S (m²) (docs/model.md §2).
pub const AREA_M2: f64 = 334.73;

/// Validity range of the fits in Mach (docs/model.md §3.1).
pub const MACH_MIN: f64 = 4.0;
/// Validity range of the fits in Mach (docs/model.md §3.1).
pub const MACH_MAX: f64 = 24.0;
/// Validity range of the fits in α (deg) (docs/model.md §3.1).
pub const ALPHA_MIN_DEG: f64 = -4.0;
/// Validity range of the fits in α (deg) (docs/model.md §3.1).
pub const ALPHA_MAX_DEG: f64 = 12.0;

/// d(deg)/d(rad): the chain-rule factor turning a per-degree slope into a per-radian one.
const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// Inputs of the fits, SI (rad, rad/s, m/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AeroInput {
    /// Mach number M (clamped to [4, 24] by the assembly).
    pub mach: f64,
    /// Angle of attack α (rad) (clamped to [−4°, 12°] by the assembly).
    pub alpha_rad: f64,
    /// Sideslip β (rad).
    pub beta_rad: f64,
    /// Body roll rate (rad/s).
    pub p: f64,
    /// Body pitch rate (rad/s).
    pub q: f64,
    /// Body yaw rate (rad/s).
    pub r: f64,
    /// Airspeed V (m/s) (used only in the damping terms b/(2V), c̄/(2V)).
    pub airspeed: f64,
    /// δR right elevon (rad).
    pub delta_right: f64,
    /// δL left elevon (rad).
    pub delta_left: f64,
    /// δr rudder (rad).
    pub delta_rudder: f64,
}

/// Total coefficients (docs/model.md §3.1), dimensionless.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AeroCoefficients {
    /// Lift coefficient CL (wind axes).
    pub c_lift: f64,
    /// Drag coefficient CD (wind axes).
    pub c_drag: f64,
    /// Side-force coefficient CY (wind axes).
    pub c_side: f64,
    /// Rolling-moment coefficient Cl (body axes, reference length b).
    pub c_roll: f64,
    /// Pitching-moment coefficient Cm (body axes, reference length c̄).
    pub c_pitch: f64,
    /// Yawing-moment coefficient Cn (body axes, reference length b).
    pub c_yaw: f64,
}

/// Partial derivatives of each total coefficient with respect to the three surface
/// deflections [δR, δL, δr] in rad (per rad), at the same clamped (M, α) as `coefficients`.
/// Row order of the returned arrays: [∂/∂δR, ∂/∂δL, ∂/∂δr].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AeroControlDerivatives {
    /// ∂CL/∂[δR, δL, δr] (1/rad).
    pub c_lift: [f64; 3],
    /// ∂CD/∂[δR, δL, δr] (1/rad).
    pub c_drag: [f64; 3],
    /// ∂CY/∂[δR, δL, δr] (1/rad).
    pub c_side: [f64; 3],
    /// ∂Cl/∂[δR, δL, δr] (1/rad).
    pub c_roll: [f64; 3],
    /// ∂Cm/∂[δR, δL, δr] (1/rad).
    pub c_pitch: [f64; 3],
    /// ∂Cn/∂[δR, δL, δr] (1/rad).
    pub c_yaw: [f64; 3],
}

// ---------------------------------------------------------------------------------------------
// Precomputed powers (computed once per call of the assembly).
// ---------------------------------------------------------------------------------------------

/// Powers of a (deg) and M used by the fits of docs/model.md §3.2.
#[derive(Clone, Copy, Debug)]
struct Pw<T> {
    a: T,
    a2: T,
    a3: T,
    a4: T,
    a5: T,
    a6: T,
    a7: T,
    m: T,
    m2: T,
    m3: T,
    m4: T,
    m5: T,
    m6: T,
    m7: T,
    /// aM
    am: T,
    /// (aM)²
    am2: T,
    /// (aM)³
    am3: T,
    /// (aM)⁴
    am4: T,
    /// (aM)⁵
    am5: T,
}

impl<T: Real> Pw<T> {
    #[inline(always)]
    fn new(a: T, m: T) -> Self {
        let a2 = a * a;
        let a3 = a2 * a;
        let a4 = a2 * a2;
        let a5 = a4 * a;
        let a6 = a3 * a3;
        let a7 = a6 * a;
        let m2 = m * m;
        let m3 = m2 * m;
        let m4 = m2 * m2;
        let m5 = m4 * m;
        let m6 = m3 * m3;
        let m7 = m6 * m;
        let am = a * m;
        let am2 = am * am;
        let am3 = am2 * am;
        let am4 = am2 * am2;
        let am5 = am4 * am;
        Pw {
            a,
            a2,
            a3,
            a4,
            a5,
            a6,
            a7,
            m,
            m2,
            m3,
            m4,
            m5,
            m6,
            m7,
            am,
            am2,
            am3,
            am4,
            am5,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// docs/model.md §3.2: the fits, on precomputed powers. Most fits of §3.2 share one of three
// polynomial forms and differ only in their coefficients; each form is evaluated by one function
// below, its terms summed in the order §3.2 writes them (floating-point sums depend on the order,
// and this one is what the test vectors of docs/model.md §9 were made with). CYβ, Cm_δr and Cnβ
// have forms of their own.
// ---------------------------------------------------------------------------------------------

/// A fit of docs/model.md §3.2 in a = α (deg) and M of the form
/// `c0 + c1·M + c2·a + c3·aM + c4·M² + c5·a² + c6·a²M² + c7·M³ + c8·a³ + c9·M⁴ + c10·a⁴ + c11·M⁵
/// + c12·a⁵` (CLa, CDa, Clβ, Clp, Clr, Cma, Cmq, Cnp with c3 = c6 = 0, Cnr).
#[derive(Clone, Copy, Debug)]
struct AlphaMachFit([f64; 13]);

impl AlphaMachFit {
    #[inline(always)]
    fn at<T: Real>(&self, p: &Pw<T>) -> T
    where
        f64: Lhs<T>,
    {
        let c = &self.0;
        c[0] + c[1] * p.m
            + c[2] * p.a
            + c[3] * p.am
            + c[4] * p.m2
            + c[5] * p.a2
            + c[6] * p.am2
            + c[7] * p.m3
            + c[8] * p.a3
            + c[9] * p.m4
            + c[10] * p.a4
            + c[11] * p.m5
            + c[12] * p.a5
    }
}

/// A control-surface fit of docs/model.md §3.2, bilinear in d (deg):
/// `c0 + c1·a + c2·M + c3·d + c4·ad + c5·aM + c6·Md + c7·aMd` (CL_δ, CY_δr with c5 = 0, Cl_δr,
/// Cm_δ, Cn_δr).
#[derive(Clone, Copy, Debug)]
struct BilinearFit([f64; 8]);

impl BilinearFit {
    #[inline(always)]
    fn at<T: Real>(&self, p: &Pw<T>, d: T) -> T
    where
        f64: Lhs<T>,
    {
        let c = &self.0;
        c[0] + c[1] * p.a
            + c[2] * p.m
            + c[3] * d
            + c[4] * p.a * d
            + c[5] * p.am
            + c[6] * p.m * d
            + c[7] * p.am * d
    }

    /// ∂/∂d (1/deg), analytic.
    #[inline]
    fn dd(&self, p: &Pw<f64>) -> f64 {
        let c = &self.0;
        c[3] + c[4] * p.a + c[6] * p.m + c[7] * p.am
    }
}

/// Where a [`QuadraticFit`] writes its d and aMd terms: after a², M² (CD_δ, CD_δr) or before
/// them (CY_δ, Cl_δ, Cn_δ), as in docs/model.md §3.2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TermOrder {
    PowersFirst,
    DeflectionFirst,
}

/// A control-surface fit of docs/model.md §3.2, quadratic in d (deg): `c0 + c1·a + c2·M + c3·a²
/// + c4·M² + c5·d + c6·aMd + c7·d² + c8·a²M²d²` (CD_δ, CD_δr, CY_δ, Cl_δ, Cn_δ), summed in the
/// [`TermOrder`] of its line of §3.2.
#[derive(Clone, Copy, Debug)]
struct QuadraticFit([f64; 9], TermOrder);

impl QuadraticFit {
    #[inline(always)]
    fn at<T: Real>(&self, p: &Pw<T>, d: T) -> T
    where
        f64: Lhs<T>,
    {
        let QuadraticFit(c, order) = self;
        let amd = p.am * d;
        let s = c[0] + c[1] * p.a + c[2] * p.m;
        let s = match order {
            TermOrder::PowersFirst => s + c[3] * p.a2 + c[4] * p.m2 + c[5] * d + c[6] * amd,
            TermOrder::DeflectionFirst => s + c[5] * d + c[6] * amd + c[3] * p.a2 + c[4] * p.m2,
        };
        s + c[7] * d * d + c[8] * amd * amd
    }

    /// ∂/∂d (1/deg), analytic.
    #[inline]
    fn dd(&self, p: &Pw<f64>, d: f64) -> f64 {
        let c = &self.0;
        c[5] + c[6] * p.am + 2.0 * c[7] * d + 2.0 * c[8] * p.am2 * d
    }
}

/// docs/model.md §3.2 CLa.
const CL_ALPHA: AlphaMachFit = AlphaMachFit([
    -8.19e-2, 4.70e-2, 1.86e-2, -4.73e-4, -9.19e-3, -1.52e-4, 5.99e-7, 7.74e-4, 4.08e-6, -2.93e-5,
    -3.91e-7, 4.12e-7, 1.30e-8,
]);
/// docs/model.md §3.2 CDa.
const CD_ALPHA: AlphaMachFit = AlphaMachFit([
    8.717e-2, -3.307e-2, 3.179e-3, -1.250e-4, 5.036e-3, -1.100e-3, 1.405e-7, -3.658e-4, 3.175e-4,
    1.274e-5, -2.985e-5, -1.705e-7, 9.766e-7,
]);
/// docs/model.md §3.2 Clβ (per rad).
const CROLL_BETA: AlphaMachFit = AlphaMachFit([
    -1.402e-1, 3.326e-2, -7.590e-4, 8.596e-6, -3.794e-3, 2.354e-6, -1.044e-8, 2.219e-4, -8.964e-18,
    -6.462e-6, 3.803e-19, 7.419e-8, -3.353e-21,
]);
/// docs/model.md §3.2 Clp.
const CROLL_P: AlphaMachFit = AlphaMachFit([
    -2.99e-1, 7.47e-2, 1.38e-3, -8.78e-5, -9.13e-3, -2.04e-4, -1.52e-7, 5.73e-4, -3.86e-5,
    -1.79e-5, 4.21e-6, 2.20e-7, -1.15e-7,
]);
/// docs/model.md §3.2 Clr.
const CROLL_R: AlphaMachFit = AlphaMachFit([
    3.82e-1, -1.06e-1, 1.94e-3, -8.15e-5, 1.45e-2, -9.76e-6, 4.49e-8, -1.02e-3, -2.70e-7, 3.56e-5,
    3.19e-8, -4.81e-7, -1.06e-9,
]);
/// docs/model.md §3.2 Cma.
const CM_ALPHA: AlphaMachFit = AlphaMachFit([
    -2.192e-2, 7.739e-3, -2.260e-3, 1.808e-4, -8.849e-4, 2.616e-4, -2.880e-7, 4.617e-5, -7.887e-5,
    -1.143e-6, 8.288e-6, 1.082e-8, -2.789e-7,
]);
/// docs/model.md §3.2 Cmq.
const CM_Q: AlphaMachFit = AlphaMachFit([
    -1.36, 3.86e-1, 7.85e-4, 1.40e-4, -5.42e-2, 2.36e-3, -1.95e-6, 3.80e-3, -1.48e-3, -1.30e-4,
    1.69e-4, 1.71e-6, -5.93e-6,
]);
/// docs/model.md §3.2 Cnp (no aM, a²M² terms).
const CN_P: AlphaMachFit = AlphaMachFit([
    3.68e-1, -9.79e-2, 7.61e-16, 0.0, 1.24e-2, -4.64e-16, 0.0, -8.05e-4, 1.01e-16, 2.57e-5,
    -9.18e-18, -3.20e-7, 2.96e-19,
]);
/// docs/model.md §3.2 Cnr.
const CN_R: AlphaMachFit = AlphaMachFit([
    -2.41, 5.96e-1, -2.74e-3, 2.09e-4, -7.57e-2, 1.15e-3, -6.53e-8, 4.90e-3, -3.87e-4, -1.57e-4,
    3.60e-5, 1.96e-6, -1.18e-6,
]);

/// docs/model.md §3.2 CL_δ.
const CL_DELTA: BilinearFit = BilinearFit([
    -1.45e-5, 1.01e-4, 7.10e-6, -4.14e-4, -3.51e-6, 4.70e-6, 8.72e-6, -1.70e-7,
]);
/// docs/model.md §3.2 CY_δr (no aM term).
const CY_RUDDER: BilinearFit = BilinearFit([
    -1.43e-18, 4.86e-20, 1.86e-19, 3.84e-4, -1.17e-5, 0.0, -1.07e-5, 2.60e-7,
]);
/// docs/model.md §3.2 Cl_δr.
const CROLL_RUDDER: BilinearFit = BilinearFit([
    -5.0103e-19,
    6.2723e-20,
    2.3418e-20,
    1.1441e-4,
    -2.6824e-6,
    -3.4201e-21,
    -3.5496e-6,
    5.5547e-8,
]);
/// docs/model.md §3.2 Cm_δ.
const CM_DELTA: BilinearFit = BilinearFit([
    -5.67e-5, -6.59e-5, -1.51e-6, 2.89e-4, 4.48e-6, -4.46e-6, -5.87e-6, 9.72e-8,
]);
/// docs/model.md §3.2 Cn_δr.
const CN_RUDDER: BilinearFit = BilinearFit([
    2.85e-18, -3.59e-19, -1.26e-19, -5.28e-4, 1.39e-5, 1.57e-20, 1.65e-5, -3.13e-7,
]);

/// docs/model.md §3.2 CD_δ.
const CD_DELTA: QuadraticFit = QuadraticFit(
    [
        4.5548e-4, 2.5411e-5, -1.1436e-4, 3.2187e-6, 3.0140e-6, -3.6417e-5, -5.3015e-7, 6.9629e-6,
        2.1026e-12,
    ],
    TermOrder::PowersFirst,
);
/// docs/model.md §3.2 CD_δr.
const CD_RUDDER: QuadraticFit = QuadraticFit(
    [
        7.50e-4, -2.29e-5, -9.69e-5, 8.76e-7, 2.70e-6, -1.83e-6, 9.13e-9, 1.97e-6, -1.77e-11,
    ],
    TermOrder::PowersFirst,
);
/// docs/model.md §3.2 CY_δ.
const CY_DELTA: QuadraticFit = QuadraticFit(
    [
        -1.02e-6, -1.12e-7, 4.48e-7, 2.82e-9, -2.36e-8, 2.27e-7, 4.11e-9, -5.04e-8, 4.50e-14,
    ],
    TermOrder::DeflectionFirst,
);
/// docs/model.md §3.2 Cl_δ.
const CROLL_DELTA: QuadraticFit = QuadraticFit(
    [
        3.570e-4, -9.569e-5, -3.598e-5, 4.950e-6, 1.411e-6, 1.170e-4, 2.794e-8, -1.160e-6,
        -4.641e-11,
    ],
    TermOrder::DeflectionFirst,
);
/// docs/model.md §3.2 Cn_δ.
const CN_DELTA: QuadraticFit = QuadraticFit(
    [
        2.10e-4, 1.83e-5, -3.56e-5, -6.39e-7, 8.16e-7, -1.30e-5, -8.93e-8, 1.97e-6, 1.41e-11,
    ],
    TermOrder::DeflectionFirst,
);

// docs/model.md §3.2 CYβ (per rad)
#[inline(always)]
fn cy_beta_pw<T: Real>(p: &Pw<T>) -> T
where
    f64: Lhs<T>,
{
    let a_m2_sq = p.a2 * p.m4; // (aM²)²
    let a2_m_sq = p.a4 * p.m2; // (a²M)²
    let a2_m2_sq = p.a4 * p.m4; // (a²M²)²
    -2.9253e-1 * p.m + 2.8803e-3 * p.a - 2.8943e-4 * p.am + 5.4822e-2 * p.m2 + 7.3535e-4 * p.a2
        - 4.6490e-9 * a_m2_sq
        - 2.0675e-8 * a2_m_sq
        + 4.6205e-6 * p.am2
        + 2.6144e-11 * a2_m2_sq
        - 4.3203e-3 * p.m3
        - 3.7405e-4 * p.a3
        + 1.5495e-4 * p.m4
        + 2.8183e-5 * p.a4
        - 2.0829e-6 * p.m5
        - 5.2083e-7 * p.a5
}

// docs/model.md §3.2 Cm_δr. Every term of §3.2 is kept; they are grouped as a-terms, M-terms and
// d-terms (same terms, reordered) so that the O(1) Mach terms, which cancel to O(1e-3), do not
// swamp the small d-terms in the partial sums (keeps the d-dependence accurate to round-off).
#[inline(always)]
fn cm_rudder_pw<T: Real>(p: &Pw<T>, d: T) -> T
where
    f64: Lhs<T>,
{
    let a_terms = -2.79e-5 * p.a - 5.89e-8 * p.a2 + 6.42e-8 * p.a3 - 2.10e-8 * p.a4
        + 3.14e-9 * p.a5
        - 2.18e-10 * p.a6
        + 5.74e-12 * p.a7;
    let m_terms = 1.58e-3 * p.m2 - 6.69e-4 * p.m3 + 1.05e-4 * p.m4 - 7.74e-6 * p.m5
        + 2.70e-7 * p.m6
        - 3.58e-9 * p.m7;
    let d2 = d * d;
    let d4 = d2 * d2;
    let d5 = d4 * d;
    let d6 = d4 * d2;
    let d7 = d6 * d;
    let d_terms = 1.43e-7 * d4 - 4.77e-22 * d5 - 3.38e-10 * d6 + 2.63e-24 * d7;
    a_terms + m_terms + d_terms
}

/// ∂Cm_δr/∂d (1/deg).
#[inline]
fn cm_rudder_dd(_p: &Pw<f64>, d: f64) -> f64 {
    let d2 = d * d;
    let d3 = d2 * d;
    let d4 = d2 * d2;
    let d5 = d4 * d;
    let d6 = d3 * d3;
    4.0 * 1.43e-7 * d3 - 5.0 * 4.77e-22 * d4 - 6.0 * 3.38e-10 * d5 + 7.0 * 2.63e-24 * d6
}

// docs/model.md §3.2 Cnβ (per rad)
#[inline(always)]
fn cn_beta_pw<T: Real>(p: &Pw<T>) -> T
where
    f64: Lhs<T>,
{
    6.998e-4 * p.a + 5.9115e-2 * p.m - 7.525e-5 * p.am + 2.516e-4 * p.a2
        - 1.4824e-2 * p.m2
        - 2.1924e-7 * p.am2
        - 1.0777e-4 * p.a3
        + 1.2692e-3 * p.m3
        + 1.0707e-8 * p.am3
        + 9.4989e-6 * p.a4
        - 4.7098e-5 * p.m4
        - 5.5472e-11 * p.am4
        - 2.5953e-7 * p.a5
        + 6.4284e-7 * p.m5
        + 8.5863e-14 * p.am5
}

// ---------------------------------------------------------------------------------------------
// Public individual fits (docs/model.md §3.2): a = α (deg), m = Mach, d = deflection (deg).
// No clamping here; the assembly clamps (docs/model.md §3.1).
// ---------------------------------------------------------------------------------------------

macro_rules! pub_fit_am {
    ($(#[$doc:meta] $name:ident => $fit:expr;)*) => {$(
        #[$doc]
        #[inline]
        pub fn $name(a: f64, m: f64) -> f64 {
            ($fit)(&Pw::new(a, m))
        }
    )*};
}

macro_rules! pub_fit_amd {
    ($(#[$doc:meta] $name:ident => $fit:expr;)*) => {$(
        #[$doc]
        #[inline]
        pub fn $name(a: f64, m: f64, d: f64) -> f64 {
            ($fit)(&Pw::new(a, m), d)
        }
    )*};
}

pub_fit_am! {
    /// CLa(a°, M), docs/model.md §3.2.
    cl_alpha => |p: &Pw<f64>| CL_ALPHA.at(p);
    /// CDa(a°, M), docs/model.md §3.2.
    cd_alpha => |p: &Pw<f64>| CD_ALPHA.at(p);
    /// CYβ(a°, M) (per rad of β), docs/model.md §3.2.
    cy_beta => cy_beta_pw;
    /// Clβ(a°, M) (per rad of β), docs/model.md §3.2.
    croll_beta => |p: &Pw<f64>| CROLL_BETA.at(p);
    /// Clp(a°, M) (multiplies p b/(2V)), docs/model.md §3.2.
    croll_p => |p: &Pw<f64>| CROLL_P.at(p);
    /// Clr(a°, M) (multiplies r b/(2V)), docs/model.md §3.2.
    croll_r => |p: &Pw<f64>| CROLL_R.at(p);
    /// Cma(a°, M), docs/model.md §3.2.
    cm_alpha => |p: &Pw<f64>| CM_ALPHA.at(p);
    /// Cmq(a°, M) (multiplies q c̄/(2V)), docs/model.md §3.2.
    cm_q => |p: &Pw<f64>| CM_Q.at(p);
    /// Cnβ(a°, M) (per rad of β), docs/model.md §3.2.
    cn_beta => cn_beta_pw;
    /// Cnp(a°, M) (multiplies p b/(2V)), docs/model.md §3.2.
    cn_p => |p: &Pw<f64>| CN_P.at(p);
    /// Cnr(a°, M) (multiplies r b/(2V)), docs/model.md §3.2.
    cn_r => |p: &Pw<f64>| CN_R.at(p);
}

pub_fit_amd! {
    /// CL_δ(a°, M, d°) (elevon), docs/model.md §3.2.
    cl_delta => |p: &Pw<f64>, d| CL_DELTA.at(p, d);
    /// CD_δ(a°, M, d°) (elevon), docs/model.md §3.2.
    cd_delta => |p: &Pw<f64>, d| CD_DELTA.at(p, d);
    /// CD_δr(a°, M, d°) (rudder), docs/model.md §3.2.
    cd_rudder => |p: &Pw<f64>, d| CD_RUDDER.at(p, d);
    /// CY_δ(a°, M, d°) (elevon), docs/model.md §3.2.
    cy_delta => |p: &Pw<f64>, d| CY_DELTA.at(p, d);
    /// CY_δr(a°, M, d°) (rudder), docs/model.md §3.2.
    cy_rudder => |p: &Pw<f64>, d| CY_RUDDER.at(p, d);
    /// Cl_δ(a°, M, d°) (elevon), docs/model.md §3.2.
    croll_delta => |p: &Pw<f64>, d| CROLL_DELTA.at(p, d);
    /// Cl_δr(a°, M, d°) (rudder), docs/model.md §3.2.
    croll_rudder => |p: &Pw<f64>, d| CROLL_RUDDER.at(p, d);
    /// Cm_δ(a°, M, d°) (elevon), docs/model.md §3.2.
    cm_delta => |p: &Pw<f64>, d| CM_DELTA.at(p, d);
    /// Cm_δr(a°, M, d°) (rudder), docs/model.md §3.2.
    cm_rudder => cm_rudder_pw;
    /// Cn_δ(a°, M, d°) (elevon), docs/model.md §3.2.
    cn_delta => |p: &Pw<f64>, d| CN_DELTA.at(p, d);
    /// Cn_δr(a°, M, d°) (rudder), docs/model.md §3.2.
    cn_rudder => |p: &Pw<f64>, d| CN_RUDDER.at(p, d);
}

// ---------------------------------------------------------------------------------------------
// docs/model.md §3.1: assembly.
// ---------------------------------------------------------------------------------------------

/// Clamped fit arguments (docs/model.md §3.1): powers of a = α (deg) ∈ [−4, 12] and M ∈ [4, 24].
#[inline]
fn clamped_powers(inp: &AeroInput) -> Pw<f64> {
    let m = inp.mach.clamp(MACH_MIN, MACH_MAX);
    let a = inp
        .alpha_rad
        .to_degrees()
        .clamp(ALPHA_MIN_DEG, ALPHA_MAX_DEG);
    Pw::new(a, m)
}

/// Total aerodynamic coefficients (docs/model.md §3.1) from the fits of docs/model.md §3.2.
///
/// M is clamped to [4, 24] and α to [−4°, 12°]; deflections are used as given (converted to
/// degrees). The damping factors are b/(2V) and c̄/(2V); at exactly V = 0 they are taken as 0
/// (the formula is undefined there; the envelope of docs/model.md §8 ends an episode long before).
/// Every surface at full effectiveness.
pub fn coefficients(inp: &AeroInput) -> AeroCoefficients {
    let [c_lift, c_drag, c_side, c_roll, c_pitch, c_yaw] = assemble(
        inp.mach,
        inp.alpha_rad,
        inp.beta_rad,
        [inp.p, inp.q, inp.r],
        inp.airspeed,
        1.0 / inp.airspeed,
        [inp.delta_right, inp.delta_left, inp.delta_rudder],
        [1.0; 3],
    );
    AeroCoefficients {
        c_lift,
        c_drag,
        c_side,
        c_roll,
        c_pitch,
        c_yaw,
    }
}

/// The six totals [CL, CD, CY, Cl, Cm, Cn] of docs/model.md §3.1 at Mach `mach`, α and β (rad),
/// body rates `omega_b` (rad/s), airspeed V (m/s) and its reciprocal (s/m), the deflections
/// [δR, δL, δr] (rad) and the surfaces' effectiveness λ: M and α clamped, α and the deflections
/// converted to degrees, the damping factors b/(2V), c̄/(2V) (0 at V = 0).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn assemble<T: Real>(
    mach: T,
    alpha_rad: T,
    beta_rad: T,
    omega_b: [T; 3],
    airspeed_m_s: T,
    inv_airspeed_s_m: T,
    delta_rad: [T; 3],
    effectiveness: [T; 3],
) -> [T; 6]
where
    f64: Lhs<T>,
{
    let m = mach.clamp(MACH_MIN, MACH_MAX);
    let a = (alpha_rad * DEG_PER_RAD).clamp(ALPHA_MIN_DEG, ALPHA_MAX_DEG);
    let pw = Pw::new(a, m);
    let zero = airspeed_m_s.eq(T::splat(0.0));
    let half_inv_v = T::select(zero, T::splat(0.0), 0.5 * inv_airspeed_s_m);
    let kb = SPAN_M * half_inv_v; // b/(2V)
    let kc = CHORD_M * half_inv_v; // c̄/(2V)
    totals(
        &pw,
        [
            delta_rad[0] * DEG_PER_RAD,
            delta_rad[1] * DEG_PER_RAD,
            delta_rad[2] * DEG_PER_RAD,
        ],
        beta_rad,
        omega_b,
        kb,
        kc,
        effectiveness,
    )
}

/// The increments [CL, CD, CY, Cl, Cm, Cn] of one elevon at deflection d (deg), as fitted
/// (docs/model.md §3.2), before the left elevon's lateral sign.
#[inline(always)]
fn elevon_increments<T: Real>(p: &Pw<T>, d: T) -> [T; 6]
where
    f64: Lhs<T>,
{
    [
        CL_DELTA.at(p, d),
        CD_DELTA.at(p, d),
        CY_DELTA.at(p, d),
        CROLL_DELTA.at(p, d),
        CM_DELTA.at(p, d),
        CN_DELTA.at(p, d),
    ]
}

/// The increments [CL, CD, CY, Cl, Cm, Cn] of the rudder at deflection d (deg), as fitted
/// (docs/model.md §3.2); the rudder has no lift term (0).
#[inline(always)]
fn rudder_increments<T: Real>(p: &Pw<T>, d: T) -> [T; 6]
where
    f64: Lhs<T>,
{
    [
        T::splat(0.0),
        CD_RUDDER.at(p, d),
        CY_RUDDER.at(p, d),
        CROLL_RUDDER.at(p, d),
        cm_rudder_pw(p, d),
        CN_RUDDER.at(p, d),
    ]
}

/// Lanes whose effectiveness λ is not exactly 1 (a NaN λ counts as intact; the fault's
/// validation rejects it before it reaches a hold).
#[inline(always)]
fn faulted_lanes<T: Real>(lambda: T) -> T::Mask {
    let one = T::splat(1.0);
    lambda.lt(one).or(lambda.gt(one))
}

/// docs/model.md §7.1 (version 4): the increments `inc` of a surface at effectiveness λ,
/// C(0) + λ (C(δ) − C(0)) with `at_zero` = C(0), in the lanes of `hit`; the other lanes keep
/// `inc` itself, so that λ = 1 is the unfaulted assembly bit for bit (C(0) + 1·(C(δ) − C(0)) is
/// not C(δ) in floating point).
#[inline(always)]
fn scaled_from_zero<T: Real>(inc: [T; 6], at_zero: [T; 6], lambda: T, hit: T::Mask) -> [T; 6] {
    let mut out = inc;
    for i in 0..6 {
        out[i] = T::select(hit, at_zero[i] + lambda * (inc[i] - at_zero[i]), inc[i]);
    }
    out
}

/// The six totals of docs/model.md §3.1 [CL, CD, CY, Cl, Cm, Cn] from the clamped powers, the
/// deflections [δR, δL, δr] (deg), β (rad), the rates [p, q, r] (rad/s), the damping factors
/// b/(2V), c̄/(2V) (s) and the effectiveness λ of each surface (docs/model.md §7.1, version 4:
/// each increment is scaled from its undeflected value). The undeflected increments are
/// evaluated only when some lane has a λ ≠ 1, so that an unfaulted batch pays two comparisons
/// per surface and nothing else.
#[inline(always)]
fn totals<T: Real>(
    p: &Pw<T>,
    d: [T; 3],
    beta: T,
    w: [T; 3],
    kb: T,
    kc: T,
    effectiveness: [T; 3],
) -> [T; 6]
where
    f64: Lhs<T>,
{
    let [d_r, d_l, d_rud] = d;
    let [k_r, k_l, k_rud] = effectiveness;
    let mut inc_r = elevon_increments(p, d_r);
    let mut inc_l = elevon_increments(p, d_l);
    let mut inc_rud = rudder_increments(p, d_rud);
    let (hit_r, hit_l, hit_rud) = (faulted_lanes(k_r), faulted_lanes(k_l), faulted_lanes(k_rud));
    if hit_r.or(hit_l).any() {
        // both elevons use the same fits: one set of undeflected increments
        let at_zero = elevon_increments(p, T::splat(0.0));
        inc_r = scaled_from_zero(inc_r, at_zero, k_r, hit_r);
        inc_l = scaled_from_zero(inc_l, at_zero, k_l, hit_l);
    }
    if hit_rud.any() {
        let at_zero = rudder_increments(p, T::splat(0.0));
        inc_rud = scaled_from_zero(inc_rud, at_zero, k_rud, hit_rud);
    }
    let [cl_r, cd_r, cy_r, croll_r, cm_r, cn_r] = inc_r;
    let [cl_l, cd_l, cy_l, croll_l, cm_l, cn_l] = inc_l;
    let [_, cd_rud, cy_rud, croll_rud, cm_rud, cn_rud] = inc_rud;
    // docs/model.md §3.1: left-elevon increments are the right-elevon fits at δL, with a minus sign
    // in the lateral coefficients CY, Cl, Cn (summed in the order §3.1 writes them).
    let c_lift = CL_ALPHA.at(p) + cl_r + cl_l;
    let c_drag = CD_ALPHA.at(p) + cd_r + cd_l + cd_rud;
    let c_side = cy_beta_pw(p) * beta + cy_r - cy_l + cy_rud;
    let c_roll = CROLL_BETA.at(p) * beta + croll_r - croll_l
        + croll_rud
        + CROLL_P.at(p) * w[0] * kb
        + CROLL_R.at(p) * w[2] * kb;
    let c_pitch = CM_ALPHA.at(p) + cm_r + cm_l + cm_rud + CM_Q.at(p) * w[1] * kc;
    let c_yaw = cn_beta_pw(p) * beta + cn_r - cn_l
        + cn_rud
        + CN_P.at(p) * w[0] * kb
        + CN_R.at(p) * w[2] * kb;
    [c_lift, c_drag, c_side, c_roll, c_pitch, c_yaw]
}

/// Analytic ∂(total coefficient)/∂[δR, δL, δr] in 1/rad (docs/model.md §3.1, §3.2), at the same
/// clamped (M, α) as [`coefficients`]. Each fit is differentiated in d by hand and multiplied by
/// 180/π (d = δ in degrees). The left-elevon column carries the minus sign of the lateral
/// coefficients.
pub fn control_derivatives(inp: &AeroInput) -> AeroControlDerivatives {
    let p = clamped_powers(inp);
    let d_r = inp.delta_right.to_degrees();
    let d_l = inp.delta_left.to_degrees();
    let d_rud = inp.delta_rudder.to_degrees();
    let k = DEG_PER_RAD;

    AeroControlDerivatives {
        c_lift: [k * CL_DELTA.dd(&p), k * CL_DELTA.dd(&p), 0.0],
        c_drag: [
            k * CD_DELTA.dd(&p, d_r),
            k * CD_DELTA.dd(&p, d_l),
            k * CD_RUDDER.dd(&p, d_rud),
        ],
        c_side: [
            k * CY_DELTA.dd(&p, d_r),
            -k * CY_DELTA.dd(&p, d_l),
            k * CY_RUDDER.dd(&p),
        ],
        c_roll: [
            k * CROLL_DELTA.dd(&p, d_r),
            -k * CROLL_DELTA.dd(&p, d_l),
            k * CROLL_RUDDER.dd(&p),
        ],
        c_pitch: [
            k * CM_DELTA.dd(&p),
            k * CM_DELTA.dd(&p),
            k * cm_rudder_dd(&p, d_rud),
        ],
        c_yaw: [
            k * CN_DELTA.dd(&p, d_r),
            -k * CN_DELTA.dd(&p, d_l),
            k * CN_RUDDER.dd(&p),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn as_array(c: &AeroCoefficients) -> [f64; 6] {
        [c.c_lift, c.c_drag, c.c_side, c.c_roll, c.c_pitch, c.c_yaw]
    }

    fn deriv_rows(d: &AeroControlDerivatives) -> [[f64; 3]; 6] {
        [d.c_lift, d.c_drag, d.c_side, d.c_roll, d.c_pitch, d.c_yaw]
    }

    /// The §9 full point (docs/model.md §9).
    fn full_point() -> AeroInput {
        AeroInput {
            mach: 15.0,
            alpha_rad: 2.0_f64.to_radians(),
            beta_rad: 0.01,
            p: 0.01,
            q: 0.01,
            r: 0.01,
            airspeed: 4590.0,
            delta_right: 1.0_f64.to_radians(),
            delta_left: (-1.0_f64).to_radians(),
            delta_rudder: 0.5_f64.to_radians(),
        }
    }

    /// docs/model.md §9, first paragraph: tolerance is half a unit of the last quoted digit.
    #[test]
    fn section9_coefficient_vector() {
        let (a, m) = (2.0, 15.0);
        // (name, computed, quoted, half unit of the last quoted digit)
        let cases = [
            ("CLa", cl_alpha(a, m), 0.020118, 0.5e-6),
            ("CDa", cd_alpha(a, m), 0.005562, 0.5e-6),
            ("Cma", cm_alpha(a, m), 0.002422, 0.5e-6),
            ("Cmq", cm_q(a, m), -0.2186, 0.5e-4),
            ("CYb", cy_beta(a, m), -0.37075, 0.5e-5),
            ("Clb", croll_beta(a, m), -0.018098, 0.5e-6),
            ("Cnb", cn_beta(a, m), -0.061826, 0.5e-6),
            ("Clp", croll_p(a, m), -0.0391, 0.5e-4),
            ("Clr", croll_r(a, m), 0.0504, 0.5e-4),
            ("Cnp", cn_p(a, m), 0.0307, 0.5e-4),
            ("Cnr", cn_r(a, m), -0.4220, 0.5e-4),
        ];
        for (name, got, want, tol) in cases {
            assert!(
                (got - want).abs() <= tol,
                "{name}: got {got:e}, want {want:e} ± {tol:e}"
            );
        }
    }

    /// docs/model.md §9, second paragraph: relative tolerance 1e-6.
    #[test]
    fn section9_full_point() {
        let got = as_array(&coefficients(&full_point()));
        let want = [
            0.02098790,
            0.00440136,
            -3.60281142e-3,
            8.36531949e-5,
            1.15045520e-3,
            -7.88454895e-4,
        ];
        let names = ["CL", "CD", "CY", "Cl", "Cm", "Cn"];
        for i in 0..6 {
            let rel = ((got[i] - want[i]) / want[i]).abs();
            assert!(
                rel <= 1e-6,
                "{}: got {:e}, want {:e}, rel {rel:e}",
                names[i],
                got[i],
                want[i]
            );
        }
    }

    /// docs/model.md §3.1: M clamped to [4, 24], α to [−4°, 12°].
    #[test]
    fn clamping() {
        let base = full_point();
        let with = |mach: f64, alpha_deg: f64| {
            coefficients(&AeroInput {
                mach,
                alpha_rad: alpha_deg.to_radians(),
                ..base
            })
        };
        let with_d = |mach: f64, alpha_deg: f64| {
            control_derivatives(&AeroInput {
                mach,
                alpha_rad: alpha_deg.to_radians(),
                ..base
            })
        };
        assert_eq!(with(30.0, 2.0), with(24.0, 2.0));
        assert_eq!(with(15.0, 20.0), with(15.0, 12.0));
        assert_eq!(with(1.0, 2.0), with(4.0, 2.0));
        assert_eq!(with(15.0, -10.0), with(15.0, -4.0));
        assert_eq!(with(30.0, 20.0), with(24.0, 12.0));
        assert_eq!(with_d(30.0, 2.0), with_d(24.0, 2.0));
        assert_eq!(with_d(15.0, 20.0), with_d(15.0, 12.0));
        assert_eq!(with_d(1.0, -10.0), with_d(4.0, -4.0));
        // Inside the range the clamp is inactive.
        assert_ne!(with(23.0, 2.0), with(24.0, 2.0));
        assert_ne!(with(15.0, 11.0), with(15.0, 12.0));
    }

    /// Analytic control derivatives equal central differences (step 1e-6 rad).
    #[test]
    fn control_derivatives_match_central_differences() {
        let h = 1e-6;
        let machs: [f64; 5] = [4.0, 8.0, 15.0, 24.0, 30.0];
        let alphas: [f64; 6] = [-6.0, -4.0, 0.0, 2.0, 7.5, 12.0];
        let defl: [f64; 7] = [-20.0, -7.0, -1.0, 0.0, 0.5, 3.0, 20.0];
        for &mach in &machs {
            for &alpha_deg in &alphas {
                for (i, &dr) in defl.iter().enumerate() {
                    let inp = AeroInput {
                        mach,
                        alpha_rad: alpha_deg.to_radians(),
                        delta_right: dr.to_radians(),
                        delta_left: defl[(i + 2) % defl.len()].to_radians(),
                        delta_rudder: defl[(i + 5) % defl.len()].to_radians(),
                        ..full_point()
                    };
                    let an = deriv_rows(&control_derivatives(&inp));
                    let bumps = [[h, 0.0, 0.0], [0.0, h, 0.0], [0.0, 0.0, h]];
                    for (j, bump) in bumps.iter().enumerate() {
                        let shifted = |s: f64| AeroInput {
                            delta_right: inp.delta_right + s * bump[0],
                            delta_left: inp.delta_left + s * bump[1],
                            delta_rudder: inp.delta_rudder + s * bump[2],
                            ..inp
                        };
                        let cp = as_array(&coefficients(&shifted(1.0)));
                        let cm = as_array(&coefficients(&shifted(-1.0)));
                        for (k, row) in an.iter().enumerate() {
                            let num = (cp[k] - cm[k]) / (2.0 * h);
                            let ana = row[j];
                            let err = (ana - num).abs();
                            assert!(
                                err <= 1e-10 || err <= 1e-6 * ana.abs(),
                                "M={mach} a={alpha_deg} coef {k} surface {j}: \
                                 analytic {ana:e} numeric {num:e}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// docs/model.md §2 sign conventions, over a grid of the validity range.
    #[test]
    fn control_sign_conventions() {
        for mach in [4.0_f64, 10.0, 15.0, 24.0] {
            for alpha_deg in [-4.0_f64, 0.0, 2.0, 12.0] {
                let base = AeroInput {
                    mach,
                    alpha_rad: alpha_deg.to_radians(),
                    airspeed: 4590.0,
                    ..Default::default()
                };
                let c0 = coefficients(&base);
                for x_deg in [1.0_f64, 5.0] {
                    let x = x_deg.to_radians();
                    // Positive δe (δR = δL = +x) increases Cm.
                    let ce = coefficients(&AeroInput {
                        delta_right: x,
                        delta_left: x,
                        ..base
                    });
                    assert!(ce.c_pitch > c0.c_pitch, "δe sign at M={mach} a={alpha_deg}");
                    // Positive δa (δR = +x, δL = −x) increases Cl.
                    let ca = coefficients(&AeroInput {
                        delta_right: x,
                        delta_left: -x,
                        ..base
                    });
                    assert!(ca.c_roll > c0.c_roll, "δa sign at M={mach} a={alpha_deg}");
                    // Positive δr decreases Cn.
                    let cr = coefficients(&AeroInput {
                        delta_rudder: x,
                        ..base
                    });
                    assert!(cr.c_yaw < c0.c_yaw, "δr sign at M={mach} a={alpha_deg}");
                }
                // The same signs hold for the analytic slopes at zero deflection.
                let d = control_derivatives(&base);
                assert!(d.c_pitch[0] + d.c_pitch[1] > 0.0);
                assert!(d.c_roll[0] - d.c_roll[1] > 0.0);
                assert!(d.c_yaw[2] < 0.0);
            }
        }
    }

    /// Left-elevon increments are the right-elevon fits at δL, minus in CY, Cl, Cn
    /// (docs/model.md §3.1); the public fits are the ones the assembly uses.
    #[test]
    fn assembly_matches_individual_fits() {
        let inp = full_point();
        let (a, m) = (2.0, 15.0);
        let (dr, dl, drud) = (1.0, -1.0, 0.5);
        let kb = SPAN_M / (2.0 * inp.airspeed);
        let kc = CHORD_M / (2.0 * inp.airspeed);
        let (b, p, q, r) = (inp.beta_rad, inp.p, inp.q, inp.r);
        let want = [
            cl_alpha(a, m) + cl_delta(a, m, dr) + cl_delta(a, m, dl),
            cd_alpha(a, m) + cd_delta(a, m, dr) + cd_delta(a, m, dl) + cd_rudder(a, m, drud),
            cy_beta(a, m) * b + cy_delta(a, m, dr) - cy_delta(a, m, dl) + cy_rudder(a, m, drud),
            croll_beta(a, m) * b + croll_delta(a, m, dr) - croll_delta(a, m, dl)
                + croll_rudder(a, m, drud)
                + croll_p(a, m) * p * kb
                + croll_r(a, m) * r * kb,
            cm_alpha(a, m)
                + cm_delta(a, m, dr)
                + cm_delta(a, m, dl)
                + cm_rudder(a, m, drud)
                + cm_q(a, m) * q * kc,
            cn_beta(a, m) * b + cn_delta(a, m, dr) - cn_delta(a, m, dl)
                + cn_rudder(a, m, drud)
                + cn_p(a, m) * p * kb
                + cn_r(a, m) * r * kb,
        ];
        let got = as_array(&coefficients(&inp));
        for k in 0..6 {
            assert!(
                (got[k] - want[k]).abs() <= 1e-12 * want[k].abs().max(1e-6),
                "coef {k}: {:e} vs {:e}",
                got[k],
                want[k]
            );
        }
        // docs/model.md §3.1 remark: CD_δ(0) ≈ −5e-4 at M15 (increments kept as fitted).
        let cd0 = cd_delta(2.0, 15.0, 0.0);
        assert!((cd0 + 5e-4).abs() < 1e-4, "CD_δ(0) = {cd0:e}");
    }

    /// The assembly at `inp` with the effectiveness `lambda` of [δR, δL, δr].
    fn assembled(inp: &AeroInput, lambda: [f64; 3]) -> [f64; 6] {
        assemble(
            inp.mach,
            inp.alpha_rad,
            inp.beta_rad,
            [inp.p, inp.q, inp.r],
            inp.airspeed,
            1.0 / inp.airspeed,
            [inp.delta_right, inp.delta_left, inp.delta_rudder],
            lambda,
        )
    }

    /// The increments [CL, CD, CY, Cl, Cm, Cn] of surface `j` (0 right elevon, 1 left elevon,
    /// 2 rudder) at d (deg), by the public fits, the left elevon's lateral sign applied.
    fn increments_by_hand(j: usize, a: f64, m: f64, d: f64) -> [f64; 6] {
        match j {
            0 | 1 => {
                let s = if j == 0 { 1.0 } else { -1.0 };
                [
                    cl_delta(a, m, d),
                    cd_delta(a, m, d),
                    s * cy_delta(a, m, d),
                    s * croll_delta(a, m, d),
                    cm_delta(a, m, d),
                    s * cn_delta(a, m, d),
                ]
            }
            _ => [
                0.0,
                cd_rudder(a, m, d),
                cy_rudder(a, m, d),
                croll_rudder(a, m, d),
                cm_rudder(a, m, d),
                cn_rudder(a, m, d),
            ],
        }
    }

    /// docs/model.md §7.1 (version 4): surface j at effectiveness λ changes each total by
    /// (λ − 1)(C_j(δ_j) − C_j(0)), computed by hand from the public fits at δ_j and at 0, for
    /// each surface over a grid of α, M, δ and λ (λ = 0 included); the other surfaces stay as
    /// they are.
    #[test]
    fn effectiveness_scales_increments_from_the_undeflected_surface() {
        let mut checked = 0;
        for (mach, alpha_deg) in [
            (5.0, -2.0),
            (10.0, 0.0),
            (15.0, 2.0),
            (19.0, 5.0),
            (23.0, 10.0),
        ] {
            for (dr, dl, drud) in [(1.0, -1.0, 0.5), (-7.0, 3.0, -4.0), (12.0, 12.0, 15.0)] {
                let inp = AeroInput {
                    mach,
                    alpha_rad: f64::to_radians(alpha_deg),
                    delta_right: f64::to_radians(dr),
                    delta_left: f64::to_radians(dl),
                    delta_rudder: f64::to_radians(drud),
                    ..full_point()
                };
                // the fits' arguments as the assembly forms them (deg, through the radians)
                let a = inp.alpha_rad * DEG_PER_RAD;
                let defl = [
                    inp.delta_right * DEG_PER_RAD,
                    inp.delta_left * DEG_PER_RAD,
                    inp.delta_rudder * DEG_PER_RAD,
                ];
                let full = assembled(&inp, [1.0; 3]);
                for j in 0..3 {
                    let at_d = increments_by_hand(j, a, mach, defl[j]);
                    let at_0 = increments_by_hand(j, a, mach, 0.0);
                    for lambda in [0.0, 0.3, 0.55, 0.8, 0.999] {
                        let mut l = [1.0; 3];
                        l[j] = lambda;
                        let got = assembled(&inp, l);
                        for k in 0..6 {
                            let faulty = at_0[k] + lambda * (at_d[k] - at_0[k]);
                            let want = full[k] - at_d[k] + faulty;
                            let tol = 1e-14 * (full[k].abs() + at_d[k].abs() + at_0[k].abs());
                            assert!(
                                (got[k] - want).abs() <= tol,
                                "M={mach} a={alpha_deg} surface {j} λ={lambda} coef {k}: \
                                 {:e} vs {:e}",
                                got[k],
                                want
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 5 * 3 * 3 * 5 * 6);
    }

    /// λ = 1 on every surface is the nominal assembly bit for bit, at any deflection; and a λ
    /// below 1 on one surface leaves the other surfaces' lanes of a batch bit-identical.
    #[test]
    fn unit_effectiveness_is_the_nominal_assembly_bit_for_bit() {
        for (mach, alpha_deg) in [(4.0, -4.0), (15.0, 2.0), (19.0, 2.0), (24.0, 12.0)] {
            for (dr, dl, drud) in [(0.0, 0.0, 0.0), (1.0, -1.0, 0.5), (-20.0, 20.0, -13.0)] {
                let inp = AeroInput {
                    mach,
                    alpha_rad: f64::to_radians(alpha_deg),
                    delta_right: f64::to_radians(dr),
                    delta_left: f64::to_radians(dl),
                    delta_rudder: f64::to_radians(drud),
                    ..full_point()
                };
                let nominal = as_array(&coefficients(&inp));
                let got = assembled(&inp, [1.0; 3]);
                assert_eq!(got.map(f64::to_bits), nominal.map(f64::to_bits));
                // A 4-lane batch: lane 0 intact, lanes 1-3 with a fault on one surface each.
                use crate::num::V;
                let splat = |x: f64| V::<4>([x; 4]);
                let lam =
                    |j: usize| V::<4>(std::array::from_fn(|l| if l == j + 1 { 0.4 } else { 1.0 }));
                let lanes = assemble(
                    splat(inp.mach),
                    splat(inp.alpha_rad),
                    splat(inp.beta_rad),
                    [splat(inp.p), splat(inp.q), splat(inp.r)],
                    splat(inp.airspeed),
                    splat(1.0 / inp.airspeed),
                    [
                        splat(inp.delta_right),
                        splat(inp.delta_left),
                        splat(inp.delta_rudder),
                    ],
                    [lam(0), lam(1), lam(2)],
                );
                for k in 0..6 {
                    assert_eq!(lanes[k].0[0].to_bits(), nominal[k].to_bits(), "coef {k}");
                    for j in 0..3 {
                        let mut l = [1.0; 3];
                        l[j] = 0.4;
                        let one = assembled(&inp, l);
                        assert_eq!(lanes[k].0[j + 1].to_bits(), one[k].to_bits(), "coef {k}");
                    }
                }
            }
        }
    }

    /// docs/model.md §7.1: at Mach 19, α = 2°, every surface at zero, the rudder gone (λ = 0)
    /// changes nothing at its onset (version 3 dropped Cm from 0.00457 to 0.00189, the rudder's
    /// Cm_δr(2°, 19, 0)); the moving surface then keeps only λ of its increment.
    #[test]
    fn a_fault_at_zero_deflection_changes_nothing() {
        let inp = AeroInput {
            mach: 19.0,
            alpha_rad: 2.0_f64.to_radians(),
            airspeed: 5800.0,
            ..Default::default()
        };
        let intact = assembled(&inp, [1.0; 3]);
        assert!((intact[4] - 0.00457).abs() < 5e-6, "Cm = {:e}", intact[4]);
        // what version 3 did: Cm less the rudder's whole increment at zero deflection
        let v3 = intact[4] - cm_rudder(2.0, 19.0, 0.0);
        assert!((v3 - 0.00189).abs() < 5e-6, "v3 Cm = {v3:e}");
        for lambda in [[1.0, 1.0, 0.0], [0.0, 1.0, 1.0], [1.0, 0.3, 1.0], [0.0; 3]] {
            let got = assembled(&inp, lambda);
            // C(0) + λ (C(0) − C(0)) is C(0) exactly
            assert_eq!(
                got.map(f64::to_bits),
                intact.map(f64::to_bits),
                "λ {lambda:?}"
            );
        }
    }

    #[test]
    fn zero_airspeed_is_finite() {
        let c = coefficients(&AeroInput {
            mach: 15.0,
            ..Default::default()
        });
        assert!(as_array(&c).iter().all(|x| x.is_finite()));
    }
}
