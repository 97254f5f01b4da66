//! Classic fourth-order Runge–Kutta with zero-order hold, and the control period
//! (docs/model.md §5.3, §7).
//!
//! x_{n+1} = x_n + h/6 (k1 + 2 k2 + 2 k3 + k4), k1 = f(x_n), k2 = f(x_n + h/2 k1),
//! k3 = f(x_n + h/2 k2), k4 = f(x_n + h k3), written once over [`Real`] for `f64` and the lane
//! vectors. The right-hand side is autonomous inside a control step because the command and the
//! shift are held (docs/model.md §5.3); time-varying callers pass a closure over t. A control
//! step of Δt = [`CONTROL_PERIOD_S`] takes `substeps` RK4 sub-steps (2 by default).

// One index runs over the state and the stages.
#![allow(clippy::needless_range_loop)]

use crate::num::Real;

/// Control period Δt (s) (docs/model.md §7).
pub const CONTROL_PERIOD_S: f64 = 0.01;

/// One RK4 step of size `h` for ẋ = f(x).
#[inline(always)]
pub fn rk4_step<T: Real, const N: usize>(
    x: &[T; N],
    h: f64,
    mut f: impl FnMut(&[T; N]) -> [T; N],
) -> [T; N] {
    // Plain loops, not `std::array::from_fn`: its helper is not always inlined, and out of line
    // it would run the lane vectors without the caller's target features.
    let stage = |k: &[T; N], s: f64| -> [T; N] {
        let mut o = *x;
        for i in 0..N {
            o[i] = x[i] + k[i] * s;
        }
        o
    };
    let k1 = f(x);
    let k2 = f(&stage(&k1, 0.5 * h));
    let k3 = f(&stage(&k2, 0.5 * h));
    let k4 = f(&stage(&k3, h));
    let mut o = *x;
    for i in 0..N {
        o[i] = x[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0);
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_fourth_order() {
        // ẍ = −x: error at t = 1 must fall by ≈ 2⁴ when h halves.
        let exact = [1.0_f64.cos(), -1.0_f64.sin()];
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = [1.0, 0.0];
            for _ in 0..n {
                x = rk4_step(&x, h, |s: &[f64; 2]| [s[1], -s[0]]);
            }
            ((x[0] - exact[0]).powi(2) + (x[1] - exact[1]).powi(2)).sqrt()
        };
        let ratio = err(20) / err(40);
        assert!((ratio.log2() - 4.0).abs() < 0.1, "order {}", ratio.log2());
    }
}
