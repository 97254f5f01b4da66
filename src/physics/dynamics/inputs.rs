//! What a control step holds (docs/model.md §5.3, §7): the episode's multiplicative model errors
//! (coefficient and density factors), the shift r(t_k) with I_C and I_C⁻¹ (§5.2), and the
//! actuators' hold of the step (§7, §7.1), in `f64` ([`HeldInputs`]) and in the generic form of
//! the lanes ([`Held`]).

use nalgebra::{Matrix3, Vector3};

use crate::num::Real;
use crate::physics::actuator::ActuatorHold;
use crate::physics::vehicle::Vehicle;

/// Multiplicative model errors of one episode: the true coefficients are the fits times these.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Uncertainty {
    /// Factors on [CL, CD, CY, Cl, Cm, Cn] (1 = nominal).
    pub aero_scale: [f64; 6],
    /// Factor on the USSA-76 density (1 = nominal).
    pub density_scale: f64,
}

impl Default for Uncertainty {
    fn default() -> Self {
        Self {
            aero_scale: [1.0; 6],
            density_scale: 1.0,
        }
    }
}

/// What is held constant over one control step (docs/model.md §5.3): the shift, the inertia about C and
/// its inverse, the actuators (commands and, for the faults of §7.1, their parameters) and the
/// vehicle's mass and thrust.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeldInputs {
    /// Shift r of C from O, body axes (m).
    pub shift_b: Vector3<f64>,
    /// Inertia about C, I_C (kg·m²).
    pub inertia_c: Matrix3<f64>,
    /// I_C⁻¹ (1/(kg·m²)).
    pub inertia_c_inv: Matrix3<f64>,
    /// The actuators of [δR, δL, δr]: commands (rad, already clamped to ±20°), 1/τ, δ̇_max and
    /// effectiveness.
    pub actuators: ActuatorHold,
    /// Mass m (kg).
    pub mass_kg: f64,
    /// Thrust along body x (N).
    pub thrust_n: f64,
}

impl HeldInputs {
    /// Held inputs for the shift `shift_b` with mass fraction `kappa` and nominal actuators
    /// commanded to `surface_cmd` (rad).
    pub fn new(
        vehicle: &Vehicle,
        shift_b: Vector3<f64>,
        kappa: f64,
        surface_cmd: Vector3<f64>,
    ) -> Self {
        let inertia_c = vehicle.inertia_about_c(&shift_b, kappa);
        let inertia_c_inv = inertia_c
            .try_inverse()
            .expect("I_C is positive definite over the allowed shift box");
        Self {
            shift_b,
            inertia_c,
            inertia_c_inv,
            actuators: ActuatorHold::nominal(surface_cmd.into()),
            mass_kg: vehicle.mass_kg,
            thrust_n: vehicle.thrust_n,
        }
    }
}

/// The held inputs of the generic physics (docs/model.md §5.3): one vehicle's (`f64`) or one per
/// lane.
#[derive(Clone, Copy, Debug)]
pub struct Held<T> {
    /// Shift r (m).
    pub shift_b: [T; 3],
    /// I_C, row-major (kg·m²).
    pub inertia_c: [T; 9],
    /// I_C⁻¹, row-major (1/(kg·m²)).
    pub inertia_c_inv: [T; 9],
    /// The actuators (docs/model.md §7, §7.1).
    pub actuators: ActuatorHold<T>,
    /// Factors on [CL, CD, CY, Cl, Cm, Cn].
    pub aero_scale: [T; 6],
    /// Density factor.
    pub density_scale: T,
    /// 1/m (1/kg).
    pub inv_mass: T,
    /// Thrust (N).
    pub thrust_n: T,
}

impl<T: Real> Held<T> {
    /// Lane l holds the held inputs and model errors `lane(l)`.
    #[inline(always)]
    pub fn gather<'a>(lane: impl Fn(usize) -> (&'a HeldInputs, &'a Uncertainty)) -> Self {
        // Loops, not `std::array::from_fn` (see [`Real`]).
        let z = T::splat(0.0);
        let mut o = Self {
            shift_b: [z; 3],
            inertia_c: [z; 9],
            inertia_c_inv: [z; 9],
            actuators: ActuatorHold::gather(|l| &lane(l).0.actuators),
            aero_scale: [z; 6],
            density_scale: T::from_lanes(|l| lane(l).1.density_scale),
            inv_mass: T::from_lanes(|l| 1.0 / lane(l).0.mass_kg),
            thrust_n: T::from_lanes(|l| lane(l).0.thrust_n),
        };
        for i in 0..3 {
            o.shift_b[i] = T::from_lanes(|l| lane(l).0.shift_b[i]);
        }
        for i in 0..9 {
            let (r, c) = (i / 3, i % 3);
            o.inertia_c[i] = T::from_lanes(|l| lane(l).0.inertia_c[(r, c)]);
            o.inertia_c_inv[i] = T::from_lanes(|l| lane(l).0.inertia_c_inv[(r, c)]);
        }
        for i in 0..6 {
            o.aero_scale[i] = T::from_lanes(|l| lane(l).1.aero_scale[i]);
        }
        o
    }
}
