//! The Bacon–Gregory 6×6 system about O (docs/model.md §6.1), kept as a cross-check of §6.2:
//! [m E, −m r̃; m r̃, I_O] [V̇; ω̇] = [F + m g_b − m ω×V − m ω×(ω×r);
//! M_O + r×m g_b − ω×(I_O ω) − m r×(ω×V)].

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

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
