//! The state of one vehicle (docs/model.md §1): 16 values [x, y, z]_n (position of O in NED, m),
//! [u, v, w]_b (velocity of O in body axes, m/s), [q0, q1, q2, q3] (attitude quaternion, scalar
//! first), [p, q, r]_b (body rates, rad/s), [δR, δL, δr] (surface deflections, rad); the generic
//! physics takes it as `[T; 16]`, the edges as a nalgebra vector.

use nalgebra::{SVector, Vector3};

/// Dimension of the state vector.
pub const STATE_DIM: usize = 16;
/// The state vector (docs/model.md §1).
pub type StateVector = SVector<f64, STATE_DIM>;
/// A state of the generic physics: one vehicle (`f64`) or one per lane.
pub type State<T> = [T; STATE_DIM];

/// Offsets of the state's blocks.
pub mod idx {
    /// Position of O in NED (m).
    pub const POS: usize = 0;
    /// Velocity of O in body axes (m/s).
    pub const VEL: usize = 3;
    /// Attitude quaternion, scalar first.
    pub const QUAT: usize = 6;
    /// Body rates (rad/s).
    pub const OMEGA: usize = 10;
    /// Surface deflections [δR, δL, δr] (rad).
    pub const DELTA: usize = 13;
}

/// Quaternion of a state.
#[inline]
pub fn quaternion(x: &StateVector) -> [f64; 4] {
    [
        x[idx::QUAT],
        x[idx::QUAT + 1],
        x[idx::QUAT + 2],
        x[idx::QUAT + 3],
    ]
}

/// Block `at..at+3` of a state as a vector.
#[inline]
pub fn block3(x: &StateVector, at: usize) -> Vector3<f64> {
    Vector3::new(x[at], x[at + 1], x[at + 2])
}

/// A state as the generic physics takes it.
#[inline]
pub fn state_array(x: &StateVector) -> State<f64> {
    std::array::from_fn(|i| x[i])
}
