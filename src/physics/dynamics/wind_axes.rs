//! The wind-axis variables and their rates (docs/model.md §6.3): V, α, β, μ, γ, χ of a state and
//! V̇, α̇, β̇, μ̇, γ̇, χ̇, by the wind-axis equations and by the chain rule through ẋ.

use nalgebra::{Matrix3, Vector3};

use super::*;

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
