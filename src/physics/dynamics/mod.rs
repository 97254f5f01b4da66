//! Equations of motion of a rigid body referenced to a point O that is not its centre of mass
//! (docs/model.md §1, §6), written once over [`crate::num::Real`]: run as `f64` by the `Simulator`, trim and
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
//!
//! One file per concern: `state.rs` (§1), `inputs.rs` (the held inputs, §5.3, §7), `air.rs`
//! (§1, §4), `frames.rs` (§1), `loads.rs` (§3.1), `motion.rs` (§6.2, §7), `about_o.rs` (§6.1),
//! `wind_axes.rs` (§6.3), `rate_model.rs` (§6.4); this module re-exports them all.

mod about_o;
mod air;
mod frames;
mod inputs;
mod loads;
mod motion;
mod rate_model;
mod state;
mod wind_axes;

pub use about_o::*;
pub use air::*;
pub use frames::*;
pub use inputs::*;
pub use loads::*;
pub use motion::*;
pub use rate_model::*;
pub use state::*;
pub use wind_axes::*;

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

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
        let io = ic + crate::physics::vehicle::parallel_axis(&r) * m;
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
