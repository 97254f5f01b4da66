//! # hsv_env
//!
//! A 6-DOF simulation of the NASA winged-cone hypersonic vehicle whose centre of mass shifts while
//! it flies, after *"Modeling and control of hypersonic vehicle with centroid shift"* (Adv. Mech.
//! Eng. 2018) rebuilt from Bacon & Gregory (AIAA 2007-6306), the Keshmiri–Colgren–Mirmirani
//! coefficient fits and USSA-76. `docs/model.md` in the repository states the model as implemented
//! and `docs/benchmark.md` the task, conditions, metrics and speed protocol; every module cites
//! their sections.
//!
//! The modules form layers that the imports follow (checked by `tests/module_graph.rs`), bottom
//! up:
//! - [`num`]: the real-number arithmetic [`num::Real`] (`f64` and the lane vectors), the lane
//!   transcendentals and the SIMD path chosen at run time; it imports nothing of the physics;
//! - the model, written once over `num::Real`: [`atmosphere`] (§4), [`aero`] (§3), [`vehicle`]
//!   (§2, §5.2), [`shift`] (§5.1), [`actuator`] (§7, with the inputs of the faults), [`fault`] and
//!   [`command`] (§7.1: the faults, and the command path of delay line, mixing and override),
//!   [`integrator`]
//!   (RK4 and the control period, §7), [`sensors`] (the measured state, docs/benchmark.md §2);
//! - the physics: [`dynamics`] (§1, §6: state, air data, frames, loads, the integrated §6.2
//!   form, one control step; the §6.1, §6.3 and §6.4 forms), [`envelope`] (§8), [`trim`] (§7);
//! - [`lanes`] (W vehicles per SIMD lane) and [`simulator`] (one configured vehicle, stepped
//!   through `lanes`, alone or in a parallel batch), [`parallel`];
//! - [`observation`]; [`policy_net`] (the learned policies' network, on [`num`] alone);
//! - [`mod@env`] (the HSVCentroid-v0 task: config, reward, record, scenario, conditions, reference,
//!   batch, contract), [`snapshot`];
//! - [`planner`] (the receding-horizon planner on copies of an env's plant: the oracle floor of
//!   docs/benchmark.md §4) and [`controllers`] (the baselines, `mpc` among them, which plans on
//!   the nominal plant);
//! - the Python binding (feature `python`).

pub mod actuator;
pub mod aero;
pub mod atmosphere;
pub mod command;
pub mod controllers;
pub mod dynamics;
pub mod env;
pub mod envelope;
pub mod error;
pub mod fault;
pub mod integrator;
pub mod lanes;
pub mod num;
pub mod observation;
pub mod parallel;
pub mod planner;
pub mod policy_net;
#[cfg(feature = "python")]
mod python;
pub mod sensors;
pub mod shift;
pub mod simulator;
pub mod snapshot;
pub mod trim;
pub mod truth;
pub mod vehicle;

pub use error::SimError;

/// The version of the model of docs/model.md that this crate implements: results recorded under
/// another version (the oracle's results files) are not this physics's.
pub const PHYSICS_VERSION: u32 = 4;
pub use simulator::{InitialCondition, SimConfig, Simulator, SimulatorBatch};
