//! What the plant truly is at a control step (docs/benchmark.md §4, the oracle floor): the held
//! shift r and inertia I_C of docs/model.md §5.2–§5.3, the episode's aerodynamic and density
//! factors, mass and thrust, and the actuator fault of docs/model.md §7.1 acting over the coming
//! step (each surface's effectiveness λ and whether it is stuck). The env fills it (`HsvEnv::truth`); the oracle
//! controller reads it through this one type, never through the observation.

use nalgebra::{Matrix3, Vector3};

use crate::error::SimError;
use crate::physics::dynamics::Uncertainty;

/// Number of values of a flattened [`PlantTruth`].
pub const TRUTH_DIM: usize = 27;

/// Names of the values of a flattened [`PlantTruth`], in order (units: m, kg·m², -, -, kg, N).
pub const TRUTH_FIELDS: [&str; TRUTH_DIM] = [
    "shift_x",
    "shift_y",
    "shift_z",
    "inertia_c_xx",
    "inertia_c_xy",
    "inertia_c_xz",
    "inertia_c_yx",
    "inertia_c_yy",
    "inertia_c_yz",
    "inertia_c_zx",
    "inertia_c_zy",
    "inertia_c_zz",
    "aero_lift",
    "aero_drag",
    "aero_side",
    "aero_roll",
    "aero_pitch",
    "aero_yaw",
    "density",
    "mass",
    "thrust",
    "effectiveness_right_elevon",
    "effectiveness_left_elevon",
    "effectiveness_rudder",
    "stuck_right_elevon",
    "stuck_left_elevon",
    "stuck_rudder",
];

/// What the plant truly is at the current control step: what the oracle's model is made of.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlantTruth {
    /// Shift r of the centre of mass from O, held over the coming step, body axes (m).
    pub shift_b: Vector3<f64>,
    /// Inertia about the actual centre of mass at that shift, I_C (kg·m²).
    pub inertia_c: Matrix3<f64>,
    /// The episode's true aerodynamic and density factors.
    pub uncertainty: Uncertainty,
    /// Mass m (kg).
    pub mass_kg: f64,
    /// Thrust along body x through O (N).
    pub thrust_n: f64,
    /// Effectiveness λ of each surface [δR, δL, δr] over the coming step (docs/model.md §7.1).
    pub effectiveness: [f64; 3],
    /// Whether each surface is stuck over the coming step (its command is ignored).
    pub stuck: [bool; 3],
}

impl PlantTruth {
    /// The flattened values, in the order of [`TRUTH_FIELDS`].
    pub fn to_array(&self) -> [f64; TRUTH_DIM] {
        let mut a = [0.0; TRUTH_DIM];
        a[..3].copy_from_slice(self.shift_b.as_slice());
        for i in 0..3 {
            for j in 0..3 {
                a[3 + 3 * i + j] = self.inertia_c[(i, j)];
            }
        }
        a[12..18].copy_from_slice(&self.uncertainty.aero_scale);
        a[18] = self.uncertainty.density_scale;
        a[19] = self.mass_kg;
        a[20] = self.thrust_n;
        a[21..24].copy_from_slice(&self.effectiveness);
        for j in 0..3 {
            a[24 + j] = if self.stuck[j] { 1.0 } else { 0.0 };
        }
        a
    }

    /// The truth from values in the order of [`TRUTH_FIELDS`]; they must be finite, with a
    /// positive mass and a regular I_C.
    pub fn from_slice(v: &[f64]) -> Result<Self, SimError> {
        if v.len() != TRUTH_DIM {
            return Err(SimError::invalid(
                "truth",
                format!("expected {TRUTH_DIM} values, got {}", v.len()),
            ));
        }
        if !v.iter().all(|x| x.is_finite()) || v[19] <= 0.0 {
            return Err(SimError::invalid(
                "truth",
                "values must be finite, the mass positive",
            ));
        }
        if !v[21..24].iter().all(|x| (0.0..=1.0).contains(x))
            || !v[24..27].iter().all(|x| *x == 0.0 || *x == 1.0)
        {
            return Err(SimError::invalid(
                "truth",
                "effectiveness must be in [0, 1], the stuck flags 0 or 1",
            ));
        }
        let inertia_c = Matrix3::from_fn(|i, j| v[3 + 3 * i + j]);
        if inertia_c.try_inverse().is_none() {
            return Err(SimError::invalid("truth", "I_C is singular"));
        }
        let mut aero_scale = [0.0; 6];
        aero_scale.copy_from_slice(&v[12..18]);
        Ok(Self {
            shift_b: Vector3::new(v[0], v[1], v[2]),
            inertia_c,
            uncertainty: Uncertainty {
                aero_scale,
                density_scale: v[18],
            },
            mass_kg: v[19],
            thrust_n: v[20],
            effectiveness: [v[21], v[22], v[23]],
            stuck: [v[24] == 1.0, v[25] == 1.0, v[26] == 1.0],
        })
    }
}
