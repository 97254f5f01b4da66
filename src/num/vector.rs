//! The lane vector `V<W>`: W vehicles' values of one quantity, with element-wise IEEE
//! arithmetic. Every operation is a plain loop over the W lanes, marked
//! `#[inline(always)]` so that it is compiled inside the target-feature function chosen at run time
//! (see [`super::SimdPath`]), where LLVM turns it into one AVX-512, AVX2 or scalar instruction per
//! lane group. Lane i of any result depends only on lane i of the arguments, and every operation is
//! correctly rounded (`mul_add` is a fused multiply-add on every path), so a vehicle gets the same
//! bits whatever the width W and the instruction set.
//!
//! `V<W>` and `f64` both implement [`super::Real`], the arithmetic the physics is written in.

// Lane code indexes several arrays by the same lane or component index.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, Div, Mul, Neg, Sub};

/// W lanes of f64.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct V<const W: usize>(pub [f64; W]);

/// W lanes of a condition (the mask of a select).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(transparent)]
pub struct M<const W: usize>(pub [bool; W]);

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const W: usize> $tr for V<W> {
            type Output = V<W>;
            #[inline(always)]
            fn $f(self, b: V<W>) -> V<W> {
                let mut o = [0.0; W];
                for i in 0..W {
                    o[i] = self.0[i] $op b.0[i];
                }
                V(o)
            }
        }
        impl<const W: usize> $tr<f64> for V<W> {
            type Output = V<W>;
            #[inline(always)]
            fn $f(self, b: f64) -> V<W> {
                let mut o = [0.0; W];
                for i in 0..W {
                    o[i] = self.0[i] $op b;
                }
                V(o)
            }
        }
        impl<const W: usize> $tr<V<W>> for f64 {
            type Output = V<W>;
            #[inline(always)]
            fn $f(self, b: V<W>) -> V<W> {
                let mut o = [0.0; W];
                for i in 0..W {
                    o[i] = self $op b.0[i];
                }
                V(o)
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl<const W: usize> Neg for V<W> {
    type Output = V<W>;
    #[inline(always)]
    fn neg(self) -> V<W> {
        self.map(|x| -x)
    }
}

impl<const W: usize> V<W> {
    /// Every lane equal to `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        V([x; W])
    }
    /// Element-wise `f`.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut o = [0.0; W];
        for i in 0..W {
            o[i] = f(self.0[i]);
        }
        V(o)
    }
    /// Element-wise `f(a, b)`.
    #[inline(always)]
    pub fn zip(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut o = [0.0; W];
        for i in 0..W {
            o[i] = f(self.0[i], b.0[i]);
        }
        V(o)
    }
    /// √x (correctly rounded).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    /// |x|.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }
    /// self · b + c with one rounding.
    #[inline(always)]
    pub fn mul_add(self, b: Self, c: Self) -> Self {
        let mut o = [0.0; W];
        for i in 0..W {
            o[i] = self.0[i].mul_add(b.0[i], c.0[i]);
        }
        V(o)
    }
    /// Exactly `f64::clamp(x, lo, hi)` per lane (NaN stays NaN).
    #[inline(always)]
    pub fn clamp(self, lo: f64, hi: f64) -> Self {
        self.map(|x| {
            let y = if x < lo { lo } else { x };
            if y > hi {
                hi
            } else {
                y
            }
        })
    }
    /// [`V::clamp`] with bounds per lane.
    #[inline(always)]
    pub fn clamp_lanes(self, lo: Self, hi: Self) -> Self {
        let mut o = [0.0; W];
        for i in 0..W {
            let y = if self.0[i] < lo.0[i] {
                lo.0[i]
            } else {
                self.0[i]
            };
            o[i] = if y > hi.0[i] { hi.0[i] } else { y };
        }
        V(o)
    }
    /// Lanes where self < b.
    #[inline(always)]
    pub fn lt(self, b: Self) -> M<W> {
        let mut o = [false; W];
        for i in 0..W {
            o[i] = self.0[i] < b.0[i];
        }
        M(o)
    }
    /// Lanes where self ≥ b.
    #[inline(always)]
    pub fn ge(self, b: Self) -> M<W> {
        let mut o = [false; W];
        for i in 0..W {
            o[i] = self.0[i] >= b.0[i];
        }
        M(o)
    }
    /// Lanes where self > b.
    #[inline(always)]
    pub fn gt(self, b: Self) -> M<W> {
        b.lt(self)
    }
    /// Lanes where self == b.
    #[inline(always)]
    pub fn eq(self, b: Self) -> M<W> {
        let mut o = [false; W];
        for i in 0..W {
            o[i] = self.0[i] == b.0[i];
        }
        M(o)
    }
}

impl<const W: usize> M<W> {
    /// `if mask { a } else { b }` per lane: a branch become a select.
    #[inline(always)]
    pub fn select(self, a: V<W>, b: V<W>) -> V<W> {
        let mut o = [0.0; W];
        for i in 0..W {
            o[i] = if self.0[i] { a.0[i] } else { b.0[i] };
        }
        V(o)
    }
    /// Whether any lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().any(|&b| b)
    }
    /// Lane-wise or.
    #[inline(always)]
    pub fn or(self, b: Self) -> Self {
        let mut o = [false; W];
        for i in 0..W {
            o[i] = self.0[i] | b.0[i];
        }
        M(o)
    }
}
