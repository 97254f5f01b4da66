//! Mass properties, geometry and thrust of the winged-cone vehicle (docs/model.md §2), and the
//! parallel-axis inertia model of a centroid shift (docs/model.md §5.2).
//!
//! J0 = diag(637 234, 6 101 181, 6 101 181) kg·m² about the design point O, with an optional
//! product of inertia entering as `J0[0,2] = J0[2,0] = −Ixz`. With P(r) = (r·r) E − r rᵀ and the
//! shifted part of mass κ m moved by d = r/κ:
//! I_O = J0 + (m/κ) P(r),  I_C = I_O − m P(r) = J0 + m (1/κ − 1) P(r).

use nalgebra::{Matrix3, Vector3};

/// Vehicle mass m (kg) (docs/model.md §2).
pub const MASS_KG: f64 = 63_500.0;
/// Principal inertias of J0 (kg·m²) (docs/model.md §2).
pub const J0_DIAG_KG_M2: [f64; 3] = [637_234.0, 6_101_181.0, 6_101_181.0];
/// Surface position limit (rad) (±20°, docs/model.md §2).
pub const SURFACE_LIMIT_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0;

/// Mass properties and propulsion of the nominal vehicle.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Vehicle {
    /// Mass m (kg).
    pub mass_kg: f64,
    /// Nominal inertia about O, J0 (kg·m²).
    pub j0: Matrix3<f64>,
    /// Constant thrust along body x through O (N).
    pub thrust_n: f64,
}

impl Default for Vehicle {
    fn default() -> Self {
        Self::new(0.0, 0.0)
    }
}

impl Vehicle {
    /// The winged-cone vehicle with a product of inertia `ixz` (kg·m²) and thrust (N).
    pub fn new(ixz_kg_m2: f64, thrust_n: f64) -> Self {
        let mut j0 = Matrix3::from_diagonal(&Vector3::from(J0_DIAG_KG_M2));
        j0[(0, 2)] = -ixz_kg_m2;
        j0[(2, 0)] = -ixz_kg_m2;
        Self {
            mass_kg: MASS_KG,
            j0,
            thrust_n,
        }
    }

    /// Inertia about the design point O of the shifted vehicle, I_O (kg·m²) (docs/model.md §5.2).
    pub fn inertia_about_o(&self, shift_b: &Vector3<f64>, kappa: f64) -> Matrix3<f64> {
        self.j0 + parallel_axis(shift_b) * (self.mass_kg / kappa)
    }

    /// Inertia about the actual centre of mass C, I_C (kg·m²) (docs/model.md §5.2).
    pub fn inertia_about_c(&self, shift_b: &Vector3<f64>, kappa: f64) -> Matrix3<f64> {
        self.j0 + parallel_axis(shift_b) * (self.mass_kg * (1.0 / kappa - 1.0))
    }
}

/// P(r) = (r·r) E − r rᵀ, the parallel-axis matrix (docs/model.md §5.2).
#[inline]
pub fn parallel_axis(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * r.dot(r) - r * r.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_test_vector() {
        // docs/model.md §9: r = [0.3, 0.1, 0.05], κ = 0.05.
        let v = Vehicle::default();
        let ic = v.inertia_about_c(&Vector3::new(0.3, 0.1, 0.05), 0.05);
        let expect = Matrix3::new(
            652_315.25,
            -36_195.0,
            -18_097.5,
            -36_195.0,
            6_212_782.25,
            -6_032.5,
            -18_097.5,
            -6_032.5,
            6_221_831.0,
        );
        for i in 0..9 {
            assert!(
                (ic[i] - expect[i]).abs() <= 1e-6 * expect[i].abs().max(1.0),
                "{ic}"
            );
        }
    }

    #[test]
    fn kappa_one_keeps_j0() {
        let v = Vehicle::new(1.0e4, 0.0);
        let ic = v.inertia_about_c(&Vector3::new(1.0, 0.3, -0.2), 1.0);
        assert_eq!(ic, v.j0);
        assert_eq!(v.j0[(0, 2)], -1.0e4);
    }
}
