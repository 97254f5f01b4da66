//! The numeric layer under the physics: the real-number arithmetic [`Real`] that every equation
//! of docs/model.md §1, §3–§7 is written in, its lane vectors [`V`] and masks [`M`], the
//! lane-wise transcendentals of [`math`], and the instruction set chosen at run time
//! ([`SimdPath`], [`simd_path`]). It imports nothing of the physics.
//!
//! A scalar is a one-lane vector: `f64` implements [`Real`] with `LANES = 1` and `bool` masks,
//! and its `atan2`, `exp` and `ln` are the lane algorithms of [`math`] run on one lane, not
//! libm's. So an equation written once over `T: Real` gives the same bits for a vehicle whether
//! it runs as `f64` (the `Simulator`, trim) or in any lane of a `V<W>` (the env batch), on every
//! instruction set: every operation is an IEEE operation of its own lane, `mul_add` is fused on
//! every path, and nothing reassociates.
//!
//! Dispatch: the instruction sets are detected at run time through `pulp`; kernels compiled
//! inside `#[target_feature]` functions for x86-64-v3 (AVX2, FMA; 4 lanes) and x86-64-v4
//! (AVX-512; 8 lanes) run on the path of [`simd_path`], so that one build runs on any x86-64.
//! The path is the fastest available one, not the widest (the first simulator times the lane
//! kernel on each: [`choose_simd_path`]); `HSV_ENV_SIMD=scalar|avx2|avx512` names one instead
//! (for measurements), and any other value is refused.

pub mod math;
pub mod vector;

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};
use std::sync::OnceLock;

pub use vector::{M, V};

/// A lane mask: the condition of a [`Real::select`] (`bool` for `f64`, [`M`] for [`V`]).
pub trait Mask: Copy {
    /// Whether any lane is set.
    fn any(self) -> bool;
    /// Lane-wise or.
    fn or(self, b: Self) -> Self;
}

impl Mask for bool {
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn or(self, b: bool) -> bool {
        self | b
    }
}

impl<const W: usize> Mask for M<W> {
    #[inline(always)]
    fn any(self) -> bool {
        M::any(self)
    }
    #[inline(always)]
    fn or(self, b: Self) -> Self {
        M::or(self, b)
    }
}

/// The arithmetic of a real number, implemented by `f64` (one lane) and by the lane vectors
/// `V<W>` (after simba's `SimdValue`, "implemented by Simd types as well as scalar types").
/// Every method acts lane by lane and is correctly rounded or, for the transcendentals, the same
/// algorithm on every lane (see [`math`]). Code generic over `Real` that runs in lanes must be
/// inlined into the caller's `#[target_feature]` function: mark it `#[inline(always)]`, and avoid
/// closures and `std::array::from_fn` in it (either may stay out of line).
pub trait Real:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The mask of a comparison.
    type Mask: Mask;
    /// Number of lanes.
    const LANES: usize;
    /// Every lane equal to `x`.
    fn splat(x: f64) -> Self;
    /// Lane l equal to `f(l)`.
    fn from_lanes(f: impl FnMut(usize) -> f64) -> Self;
    /// The value of lane `l`.
    fn lane(self, l: usize) -> f64;
    /// √x (correctly rounded).
    fn sqrt(self) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// self · b + c with one rounding.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// Exactly `f64::clamp(x, lo, hi)` per lane (NaN stays NaN).
    fn clamp(self, lo: f64, hi: f64) -> Self;
    /// [`Real::clamp`] with bounds per lane (lo ≤ hi in every lane).
    fn clamp_lanes(self, lo: Self, hi: Self) -> Self;
    /// Lanes where self < b.
    fn lt(self, b: Self) -> Self::Mask;
    /// Lanes where self ≥ b.
    fn ge(self, b: Self) -> Self::Mask;
    /// Lanes where self > b.
    fn gt(self, b: Self) -> Self::Mask;
    /// Lanes where self == b.
    fn eq(self, b: Self) -> Self::Mask;
    /// `if mask { a } else { b }` per lane: a branch become a select.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// atan2(self, x) (rad), in (−π, π] ([`math::atan2`]).
    fn atan2(self, x: Self) -> Self;
    /// e^x for |x| ≤ 700 ([`math::exp`]).
    fn exp(self) -> Self;
    /// ln x for positive normal x ([`math::ln`]).
    fn ln(self) -> Self;
}

/// `f64 op T` for a [`Real`] T (a literal coefficient on the left).
pub trait Lhs<T>:
    Add<T, Output = T> + Sub<T, Output = T> + Mul<T, Output = T> + Div<T, Output = T>
{
}

impl Lhs<f64> for f64 {}
impl<const W: usize> Lhs<V<W>> for f64 {}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn from_lanes(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _l: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        f64::mul_add(self, b, c)
    }
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        V([self]).clamp(lo, hi).0[0]
    }
    #[inline(always)]
    fn clamp_lanes(self, lo: Self, hi: Self) -> Self {
        V([self]).clamp_lanes(V([lo]), V([hi])).0[0]
    }
    #[inline(always)]
    fn lt(self, b: Self) -> bool {
        self < b
    }
    #[inline(always)]
    fn ge(self, b: Self) -> bool {
        self >= b
    }
    #[inline(always)]
    fn gt(self, b: Self) -> bool {
        self > b
    }
    #[inline(always)]
    fn eq(self, b: Self) -> bool {
        self == b
    }
    #[inline(always)]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        math::atan2(V([self]), V([x])).0[0]
    }
    #[inline(always)]
    fn exp(self) -> Self {
        math::exp(V([self])).0[0]
    }
    #[inline(always)]
    fn ln(self) -> Self {
        math::ln(V([self])).0[0]
    }
}

impl<const W: usize> Real for V<W> {
    type Mask = M<W>;
    const LANES: usize = W;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        V::splat(x)
    }
    #[inline(always)]
    fn from_lanes(mut f: impl FnMut(usize) -> f64) -> Self {
        // A loop, not `std::array::from_fn` (whose helper may stay out of line, without the
        // caller's target features).
        let mut o = [0.0; W];
        for (l, v) in o.iter_mut().enumerate() {
            *v = f(l);
        }
        V(o)
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        V::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        V::abs(self)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        V::mul_add(self, b, c)
    }
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        V::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn clamp_lanes(self, lo: Self, hi: Self) -> Self {
        V::clamp_lanes(self, lo, hi)
    }
    #[inline(always)]
    fn lt(self, b: Self) -> M<W> {
        V::lt(self, b)
    }
    #[inline(always)]
    fn ge(self, b: Self) -> M<W> {
        V::ge(self, b)
    }
    #[inline(always)]
    fn gt(self, b: Self) -> M<W> {
        V::gt(self, b)
    }
    #[inline(always)]
    fn eq(self, b: Self) -> M<W> {
        V::eq(self, b)
    }
    #[inline(always)]
    fn select(mask: M<W>, a: Self, b: Self) -> Self {
        mask.select(a, b)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        math::atan2(self, x)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        math::exp(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        math::ln(self)
    }
}

/// The instruction set a lane kernel runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdPath {
    /// One lane, baseline instructions.
    Scalar,
    /// Four lanes, x86-64-v3 (AVX2 + FMA).
    Avx2,
    /// Eight lanes, x86-64-v4 (AVX-512 F/DQ/BW/CD/VL).
    Avx512,
}

impl SimdPath {
    /// Every path, lowest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512];

    /// Its name (`"scalar"`, `"avx2"`, `"avx512"`).
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Scalar => "scalar",
            SimdPath::Avx2 => "avx2",
            SimdPath::Avx512 => "avx512",
        }
    }

    /// Lanes per group.
    pub fn lanes(self) -> usize {
        match self {
            SimdPath::Scalar => 1,
            SimdPath::Avx2 => 4,
            SimdPath::Avx512 => 8,
        }
    }

    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            SimdPath::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => pulp::x86::V3::try_new().is_some(),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => pulp::x86::V4::try_new().is_some(),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The best path this CPU can run at or below this one (what a kernel asked for this path
    /// runs on).
    pub fn at_most(self) -> SimdPath {
        SimdPath::ALL
            .into_iter()
            .rev()
            .find(|p| *p <= self && p.available())
            .unwrap_or(SimdPath::Scalar)
    }
}

/// The environment variable that names the path (for measurements).
pub const SIMD_ENV_VAR: &str = "HSV_ENV_SIMD";

/// The path `value` of [`SIMD_ENV_VAR`] names (`None`: unset or empty), or the message that
/// refuses an unknown name ("unknown instruction set …; valid: scalar, avx2, avx512").
pub fn parse_simd_request(value: Option<&str>) -> Result<Option<SimdPath>, String> {
    match value.filter(|v| !v.is_empty()) {
        None => Ok(None),
        Some(v) => SimdPath::ALL
            .into_iter()
            .find(|p| p.name() == v)
            .map(Some)
            .ok_or_else(|| {
                let names: Vec<&str> = SimdPath::ALL.iter().map(|p| p.name()).collect();
                format!("unknown instruction set {v:?}; valid: {}", names.join(", "))
            }),
    }
}

/// The path [`SIMD_ENV_VAR`] asks for, read now.
pub fn simd_request() -> Result<Option<SimdPath>, String> {
    parse_simd_request(std::env::var(SIMD_ENV_VAR).ok().as_deref())
}

static PATH: OnceLock<SimdPath> = OnceLock::new();

/// The path every lane kernel of this process takes, fixed once so that the single env and
/// the batches always agree: the one [`choose_simd_path`] chose (the first simulator, env or
/// batch chooses it: `crate::simulator::lane_path`, the fastest on this CPU), or, for a kernel
/// run before any was built, the path `HSV_ENV_SIMD` names (the best available at or below it)
/// or else the widest available. Every path gives the same bits: the choice is one of speed.
pub fn simd_path() -> SimdPath {
    *PATH.get_or_init(|| match simd_request() {
        Ok(Some(p)) => p.at_most(),
        _ => SimdPath::Avx512.at_most(),
    })
}

/// Fixes [`simd_path`] if it is not fixed yet: the path `HSV_ENV_SIMD` names (the best available
/// at or below it), else `pick` of the available paths (lowest first). An unknown name is
/// refused (the message of [`parse_simd_request`]) and fixes nothing.
pub fn choose_simd_path(pick: impl FnOnce(&[SimdPath]) -> SimdPath) -> Result<SimdPath, String> {
    let request = simd_request()?;
    if let Some(p) = PATH.get() {
        return Ok(*p);
    }
    let chosen = match request {
        Some(p) => p.at_most(),
        None => {
            let available: Vec<SimdPath> = SimdPath::ALL
                .into_iter()
                .filter(|p| p.available())
                .collect();
            pick(&available).at_most()
        }
    };
    Ok(*PATH.get_or_init(|| chosen))
}

/// Eight standard normal draws from eight pairs (u₁ ∈ (0, 1], u₂ ∈ [0, 1)): [`math::box_muller`]
/// in one 8-lane vector on [`simd_path`]. The same bits on every path.
pub fn normals8(u1: [f64; 8], u2: [f64; 8]) -> [f64; 8] {
    normals8_with(simd_path(), u1, u2)
}

/// [`normals8`] on a given path (the best available one at or below it).
pub fn normals8_with(path: SimdPath, u1: [f64; 8], u2: [f64; 8]) -> [f64; 8] {
    match path.at_most() {
        // SAFETY (both arms): `at_most` returns only a path whose features pulp found on this CPU.
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx512 => unsafe { isa::normals8_v4(u1, u2) },
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 => unsafe { isa::normals8_v3(u1, u2) },
        _ => math::box_muller(V(u1), V(u2)).0,
    }
}

/// [`math::box_muller`] compiled for x86-64-v3 and x86-64-v4 (pulp's `V3` and `V4` feature sets).
#[cfg(target_arch = "x86_64")]
mod isa {
    use super::{math, V};

    #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c")]
    pub(super) fn normals8_v3(u1: [f64; 8], u2: [f64; 8]) -> [f64; 8] {
        math::box_muller(V(u1), V(u2)).0
    }

    #[target_feature(
        enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,avx512f,avx512dq,avx512bw,avx512cd,avx512vl"
    )]
    pub(super) fn normals8_v4(u1: [f64; 8], u2: [f64; 8]) -> [f64; 8] {
        math::box_muller(V(u1), V(u2)).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_simd_request_is_a_known_name_or_refused() {
        assert_eq!(parse_simd_request(None), Ok(None));
        assert_eq!(parse_simd_request(Some("")), Ok(None));
        for p in SimdPath::ALL {
            assert_eq!(parse_simd_request(Some(p.name())), Ok(Some(p)));
        }
        let e = parse_simd_request(Some("avx9000")).unwrap_err();
        assert_eq!(
            e,
            "unknown instruction set \"avx9000\"; valid: scalar, avx2, avx512"
        );
        assert!(parse_simd_request(Some("AVX2")).is_err());
    }

    /// `f64` is the one-lane vector: every operation, transcendentals included, gives the bits
    /// of lane 0 of a `V<1>` and of every lane of a `V<8>`.
    #[test]
    fn a_scalar_is_a_one_lane_vector() {
        let xs = [0.3, -1.7, 2.5e-3, 4590.0, -0.0, 1e-300, 0.7];
        for &a in &xs {
            for &b in &xs {
                let va = V::<8>::splat(a);
                let vb = V::<8>::splat(b);
                let pairs: [(f64, V<8>); 8] = [
                    (Real::atan2(a, b), Real::atan2(va, vb)),
                    (
                        Real::exp(a.clamp(-5.0, 5.0)),
                        Real::exp(va.clamp(-5.0, 5.0)),
                    ),
                    (Real::ln(a.abs() + 0.5), Real::ln(va.abs() + 0.5)),
                    (
                        Real::mul_add(a, b, 0.25),
                        Real::mul_add(va, vb, V::splat(0.25)),
                    ),
                    (Real::sqrt(a.abs()), Real::sqrt(va.abs())),
                    (Real::clamp(a, -1.0, 1.0), Real::clamp(va, -1.0, 1.0)),
                    (
                        Real::select(Real::lt(a, b), a, b),
                        Real::select(Real::lt(va, vb), va, vb),
                    ),
                    (a / b, va / vb),
                ];
                for (k, (s, v)) in pairs.iter().enumerate() {
                    for l in 0..8 {
                        assert_eq!(s.to_bits(), v.lane(l).to_bits(), "op {k} at ({a}, {b})");
                    }
                }
            }
        }
        assert_eq!(<f64 as Real>::LANES, 1);
        assert_eq!(<V<4> as Real>::LANES, 4);
        assert_eq!(V::<4>::from_lanes(|l| l as f64).0, [0.0, 1.0, 2.0, 3.0]);
    }
}
