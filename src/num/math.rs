//! Lane-wise transcendental functions from arithmetic, bit operations and selects only, so that
//! they vectorise on every instruction set and give the same bits on every path and at every
//! width, `f64` ([`super::Real`] for one lane) included. The algorithms are the Cephes ones as ported to vectors by Agner Fog's
//! vector class library (also the basis of the `wide` crate): atan by a rational minimax fit on
//! a reduced octant, ln by frexp and a rational fit of log(1 + x), exp by a Cody–Waite split of
//! x ln 2 and a degree-13 Taylor polynomial, tanh by Cephes' rational fit below 0.625 and
//! 1 − 2/(e^{2|x|} + 1) above (the activation of the learned policies' networks). Each is accurate to about one unit in the last
//! place over the ranges used here (α, β, μ, T/T_b ∈ [0.8, 1.4], exponents in [−5, 5]).

// The coefficients are quoted as published; lanes are indexed by one index across arrays.
#![allow(clippy::excessive_precision, clippy::needless_range_loop)]

use super::vector::{M, V};

const TWO52: f64 = 4_503_599_627_370_496.0;

#[inline(always)]
fn to_bits<const W: usize>(x: V<W>) -> [u64; W] {
    let mut o = [0u64; W];
    for i in 0..W {
        o[i] = x.0[i].to_bits();
    }
    o
}

#[inline(always)]
fn from_bits<const W: usize>(b: [u64; W]) -> V<W> {
    let mut o = [0.0; W];
    for i in 0..W {
        o[i] = f64::from_bits(b[i]);
    }
    V(o)
}

/// Horner evaluation c0 + x (c1 + x (c2 + …)) with fused multiply-adds (`c` lowest first).
#[inline(always)]
fn horner<const W: usize, const N: usize>(x: V<W>, c: [f64; N]) -> V<W> {
    let mut r = V::splat(c[N - 1]);
    for k in (0..N - 1).rev() {
        r = r.mul_add(x, V::splat(c[k]));
    }
    r
}

/// atan2(y, x) (rad), in (−π, π].
#[inline(always)]
pub fn atan2<const W: usize>(y: V<W>, x: V<W>) -> V<W> {
    const P: [f64; 5] = [
        -6.485021904942025371773E1,
        -1.228866684490136173410E2,
        -7.500855792314704667340E1,
        -1.615753718733365076637E1,
        -8.750608600031904122785E-1,
    ];
    const Q: [f64; 6] = [
        1.945506571482613964425E2,
        4.853903996359136964868E2,
        4.328810604912902668951E2,
        1.650270098316988542046E2,
        2.485846490142306297962E1,
        1.0,
    ];
    const MORE_BITS: f64 = 6.123233995736765886130E-17;
    let ax = x.abs();
    let ay = y.abs();
    // First octant: t = min/max ∈ [0, 1].
    let swap = ay.gt(ax);
    let num = swap.select(ax, ay);
    let den = swap.select(ay, ax);
    let both_zero = den.eq(V::splat(0.0));
    let t = both_zero.select(V::splat(0.0), num / both_zero.select(V::splat(1.0), den));
    // t > 0.66: atan t = π/4 + atan((t − 1)/(t + 1)).
    let mid = t.gt(V::splat(0.66));
    // The reduced argument costs a division: skip it when no lane needs it (same bits).
    let z = if mid.any() {
        mid.select((t - 1.0) / (t + 1.0), t)
    } else {
        t
    };
    let s = mid.select(
        V::splat(std::f64::consts::FRAC_PI_4 + 0.5 * MORE_BITS),
        V::splat(0.0),
    );
    let zz = z * z;
    let re = (horner(zz, P) / horner(zz, Q)).mul_add(z * zz, z) + s;
    let re = swap.select(V::splat(std::f64::consts::FRAC_PI_2) - re, re);
    let re = x
        .lt(V::splat(0.0))
        .select(V::splat(std::f64::consts::PI) - re, re);
    // The sign of y (atan2(±0, x) = ±0 as in libm).
    let sy = to_bits(y);
    let mut b = to_bits(re);
    for i in 0..W {
        b[i] |= sy[i] & (1u64 << 63);
    }
    from_bits(b)
}

/// e^x for |x| ≤ 700 (the arguments are clamped there).
#[inline(always)]
pub fn exp<const W: usize>(x: V<W>) -> V<W> {
    const LN2_HI: f64 = 0.693145751953125;
    const LN2_LO: f64 = 1.42860682030941723212E-6;
    let mut c = [0.0; 14];
    let mut f = 1.0;
    for (k, ck) in c.iter_mut().enumerate() {
        if k > 0 {
            f *= k as f64;
        }
        *ck = 1.0 / f;
    }
    let x = x.clamp(-700.0, 700.0);
    // r = round(x / ln 2), to nearest even, by the 1.5·2⁵² trick.
    let r = (x * std::f64::consts::LOG2_E + 1.5 * TWO52) - 1.5 * TWO52;
    let xr = (-r).mul_add(V::splat(LN2_HI), x);
    let xr = (-r).mul_add(V::splat(LN2_LO), xr);
    // e^xr − 1 − xr … by Horner on 1/2!, …, 1/13!, then 1 + xr + xr²(…).
    let mut p = V::splat(c[13]);
    for k in (2..13).rev() {
        p = p.mul_add(xr, V::splat(c[k]));
    }
    let z = p.mul_add(xr * xr, xr) + 1.0;
    // 2^r from its bits: the low bits of r + 1023 + 2⁵² hold the biased exponent.
    let mut b = to_bits(r + (1023.0 + TWO52));
    for bi in b.iter_mut() {
        *bi <<= 52;
    }
    z * from_bits(b)
}

/// ln x for positive normal x.
#[inline(always)]
pub fn ln<const W: usize>(x: V<W>) -> V<W> {
    const P: [f64; 6] = [
        7.70838733755885391666E0,
        1.79368678507819816313E1,
        1.44989225341610930846E1,
        4.70579119878881725854E0,
        4.97494994976747001425E-1,
        1.01875663804580931796E-4,
    ];
    const Q: [f64; 6] = [
        2.31251620126765340583E1,
        7.11544750618563894466E1,
        8.29875266912776603211E1,
        4.52279145837532221105E1,
        1.12873587189167450590E1,
        1.0,
    ];
    const LN2_HI: f64 = 0.693359375;
    const LN2_LO: f64 = -2.121944400546905827679E-4;
    let bits = to_bits(x);
    // frexp: x = m 2^e with m ∈ [0.5, 1).
    let mut mb = [0u64; W];
    let mut eb = [0u64; W];
    for i in 0..W {
        mb[i] = (bits[i] & 0x000F_FFFF_FFFF_FFFF) | 0x3FE0_0000_0000_0000;
        eb[i] = (bits[i] >> 52) | 0x4330_0000_0000_0000;
    }
    let m = from_bits(mb);
    let e = from_bits(eb) - (TWO52 + 1022.0);
    let low: M<W> = m.lt(V::splat(std::f64::consts::FRAC_1_SQRT_2));
    let m = low.select(m + m, m) - 1.0;
    let e = low.select(e - 1.0, e);
    let m2 = m * m;
    let r = m2 * m * horner(m, P) / horner(m, Q);
    let r = e.mul_add(V::splat(LN2_LO), r);
    let r = r + (-0.5 * m2 + m);
    e.mul_add(V::splat(LN2_HI), r)
}

/// cos(2π u) for u ∈ [0, 1) (a fraction of a turn, as Box–Muller's angle), to about one unit
/// in the last place. Reduction by octants is exact: t = 8u, j = the even integer nearest
/// below or above t, r = t − j ∈ [−1, 1) (Sterbenz), x = r π/4 ∈ [−π/4, π/4); then the Cephes
/// sin/cos polynomials of x and the quadrant j/2 mod 4 pick ±sin x or ±cos x.
#[inline(always)]
pub fn cos_turns<const W: usize>(u: V<W>) -> V<W> {
    const SIN: [f64; 6] = [
        -1.66666666666666307295E-1,
        8.33333333332211858878E-3,
        -1.98412698295895385996E-4,
        2.75573136213857245213E-6,
        -2.50507477628578072866E-8,
        1.58962301576546568060E-10,
    ];
    const COS: [f64; 6] = [
        4.16666666666665929218E-2,
        -1.38888888888730564116E-3,
        2.48015872888517045348E-5,
        -2.75573141792967388112E-7,
        2.08757008419747316778E-9,
        -1.13585365213876817300E-11,
    ];
    let t = u * 8.0;
    let j = t.map(f64::floor);
    let odd = (j * 0.5)
        .map(f64::floor)
        .mul_add(V::splat(-2.0), j)
        .eq(V::splat(1.0));
    let j = odd.select(j + 1.0, j);
    let r = t - j;
    let x = r * std::f64::consts::FRAC_PI_4;
    let xx = x * x;
    let sin = (xx * x).mul_add(horner(xx, SIN), x);
    let cos = (xx * xx).mul_add(horner(xx, COS), xx.mul_add(V::splat(-0.5), V::splat(1.0)));
    // quadrant q = j/2 mod 4
    let half = j * 0.5;
    let q = (half * 0.25).map(f64::floor).mul_add(V::splat(-4.0), half);
    let use_sin = q.eq(V::splat(1.0)).or(q.eq(V::splat(3.0)));
    let negate = q.eq(V::splat(1.0)).or(q.eq(V::splat(2.0)));
    let v = use_sin.select(sin, cos);
    negate.select(-v, v)
}

/// tanh x for every finite x (±1 exactly for |x| ≥ 22, tanh(±0) = ±0): Cephes' rational fit
/// x + x³ P(x²)/Q(x²) for |x| < 0.625, 1 − 2/(e^{2|x|} + 1) with [`exp`] above, the sign of x
/// put back by its bit.
#[inline(always)]
pub fn tanh<const W: usize>(x: V<W>) -> V<W> {
    // P and Q lowest power first (Q is monic).
    const P: [f64; 3] = [
        -1.61468768441708447952E3,
        -9.92877231001918586564E1,
        -9.64399179425052238628E-1,
    ];
    const Q: [f64; 4] = [
        4.84406305325125486048E3,
        2.23548839060100448583E3,
        1.12811678491632931402E2,
        1.0,
    ];
    let a = x.abs();
    let z = a * a;
    let small = (horner(z, P) / horner(z, Q)).mul_add(a * z, a);
    // e^{2|x|} at most e^44: 2/(e^44 + 1) < 2⁻⁶³, so 1 − it rounds to 1 exactly.
    let large = 1.0 - 2.0 / (exp((a * 2.0).clamp(0.0, 44.0)) + 1.0);
    let t = a.lt(V::splat(0.625)).select(small, large);
    let sx = to_bits(x);
    let mut b = to_bits(t);
    for i in 0..W {
        b[i] |= sx[i] & (1u64 << 63);
    }
    from_bits(b)
}

/// Standard normal draws by Box–Muller, one per lane: √(−2 ln u₁) · cos(2π u₂), for
/// u₁ ∈ (0, 1] and u₂ ∈ [0, 1).
#[inline(always)]
pub fn box_muller<const W: usize>(u1: V<W>, u2: V<W>) -> V<W> {
    (ln(u1) * -2.0).sqrt() * cos_turns(u2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        ((a - b) / (b.abs() * f64::EPSILON).max(f64::MIN_POSITIVE)).abs()
    }

    #[test]
    fn atan2_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in -200..=200 {
            for j in -200..=200 {
                let (y, x) = (i as f64 * 0.037 + 1e-3, j as f64 * 0.021 - 1e-3);
                let got = atan2(V([y]), V([x])).0[0];
                worst = worst.max(ulps(got, y.atan2(x)));
            }
        }
        assert!(worst <= 4.0, "worst {worst} ulp");
        assert_eq!(atan2(V([0.0]), V([0.0])).0[0], 0.0);
        assert_eq!(
            atan2(V([-0.0]), V([1.0])).0[0].to_bits(),
            (-0.0f64).to_bits()
        );
    }

    #[test]
    fn exp_and_ln_match_libm() {
        let (mut we, mut wl): (f64, f64) = (0.0, 0.0);
        for i in 0..20_000 {
            let x = -30.0 + i as f64 * 3e-3;
            we = we.max(ulps(exp(V([x])).0[0], x.exp()));
            let y = 0.05 + i as f64 * 1.3e-4;
            wl = wl.max(ulps(ln(V([y])).0[0], y.ln()));
        }
        assert!(we <= 2.0, "exp worst {we} ulp");
        assert!(wl <= 2.0, "ln worst {wl} ulp");
    }
    #[test]
    fn tanh_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in -40_000..=40_000 {
            let x = i as f64 * 6.1e-4 + 1.3e-7;
            worst = worst.max(ulps(tanh(V([x])).0[0], x.tanh()));
        }
        assert!(worst <= 3.0, "worst {worst} ulp");
        for (x, want) in [
            (22.0, 1.0),
            (-400.0, -1.0),
            (1e300, 1.0),
            (0.625, 0.625f64.tanh()),
        ] {
            assert!(ulps(tanh(V([x])).0[0], want) <= 2.0, "x = {x}");
        }
        assert_eq!(tanh(V([-0.0])).0[0].to_bits(), (-0.0f64).to_bits());
        assert_eq!(tanh(V([1e-300])).0[0], 1e-300);
    }

    #[test]
    fn cos_turns_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..100_000 {
            let u = i as f64 / 100_000.0 + 3.3e-7;
            let got = cos_turns(V([u])).0[0];
            let want = (2.0 * std::f64::consts::PI * u).cos();
            // absolute: near the zeros of cos the reference itself carries the rounding of 2πu
            worst = worst.max((got - want).abs() / f64::EPSILON);
        }
        assert!(worst <= 4.0, "worst {worst} eps");
        for (u, want) in [(0.0, 1.0), (0.25, 0.0), (0.5, -1.0), (0.75, 0.0)] {
            assert!(
                (cos_turns(V([u])).0[0] - want).abs() <= f64::EPSILON,
                "u = {u}"
            );
        }
    }

    #[test]
    fn box_muller_matches_the_scalar_formula() {
        let mut worst: f64 = 0.0;
        for i in 1..20_000 {
            let (u1, u2) = (i as f64 / 20_000.0, (i as f64 * 0.618_033_988_75).fract());
            let got = box_muller(V([u1]), V([u2])).0[0];
            let want = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            worst = worst.max((got - want).abs() / (f64::EPSILON * want.abs().max(1.0)));
        }
        // the radius (up to ≈ 4.4 here) multiplies the absolute error of the cosine
        assert!(worst <= 16.0, "worst {worst}");
    }
}
