//! The physics floor: the model of docs/model.md written once over [`crate::num::Real`], one
//! module per concern. They form layers that the imports follow, bottom up (`tests/module_graph.rs`
//! reads this list: a module imports its own layer or one below):
//! - [`vehicle`] (§2, §5.2: mass, inertia, geometry, the surface limit), [`atmosphere`] (§4),
//!   [`aero`] (§3: the coefficient fits), [`shift`] (§5.1: the centroid-shift processes);
//! - [`actuator`] (§2, §7: mixing, the first-order surfaces and what a step holds for them),
//!   [`fault`] (§7.1: the actuator faults), [`command`] (§7.1: the command path of delay line,
//!   mixing and a stuck surface's override), [`integrator`] (RK4 and the control period, §7);
//! - [`dynamics`] (§1, §6: state, held inputs, air data, frames, loads, the integrated §6.2 form
//!   and one control step; the §6.1, §6.3 and §6.4 forms), [`envelope`] (§8), [`trim`] (§7).
//!
//! The crate root re-exports every module (`hsv_env::dynamics`, …): their paths outside the
//! crate are those of a flat crate.

pub mod actuator;
pub mod aero;
pub mod atmosphere;
pub mod command;
pub mod dynamics;
pub mod envelope;
pub mod fault;
pub mod integrator;
pub mod shift;
pub mod trim;
pub mod vehicle;
