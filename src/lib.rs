//! # hsv_env
//!
//! A 6-DOF simulation of the NASA winged-cone hypersonic vehicle whose centre of mass shifts while
//! it flies, after *"Modeling and control of hypersonic vehicle with centroid shift"* (Adv. Mech.
//! Eng. 2018) rebuilt from Bacon & Gregory (AIAA 2007-6306), the Keshmiri–Colgren–Mirmirani
//! coefficient fits and USSA-76. `docs/model.md` in the repository states the model as implemented
//! and `docs/benchmark.md` the task, conditions, metrics and speed protocol; every module cites
//! their sections.
//!
//! The modules form layers that the imports follow, bottom up; `tests/module_graph.rs` reads
//! this list and checks that every import of a module names its own layer or one below:
//! - [`error`]: the one error type [`SimError`];
//! - [`num`]: the real-number arithmetic [`num::Real`] (`f64` and the lane vectors), the lane
//!   transcendentals and the SIMD path chosen at run time; it imports nothing of the physics;
//! - [`physics`]: the model of docs/model.md, written once over `num::Real`, one module per
//!   concern (vehicle, atmosphere, aerodynamics, shift, actuators, faults, the command path,
//!   integrator, dynamics, envelope, trim; re-exported here: [`dynamics`], [`aero`], …);
//! - [`sensors`] (the measured state, docs/benchmark.md §2), [`truth`] (what the oracle reads of
//!   the plant), [`parallel`] (the thread pool), [`snapshot`] (exact bytes of an object);
//! - [`lanes`] (W vehicles per SIMD lane) and [`simulator`] (one configured vehicle with its
//!   command path, stepped through `lanes`, alone or in a parallel batch);
//! - [`observation`]; [`policy_net`] (the learned policies' network, on [`num`] alone);
//! - [`mod@env`] (the HSVCentroid-v0 task: config, reward, record, scenario, conditions, reference,
//!   batch, contract);
//! - [`planner`] (the receding-horizon planner on copies of an env's plant: the oracle floor of
//!   docs/benchmark.md §4) and [`controllers`] (the baselines, `mpc` among them, which plans on
//!   the nominal plant);
//! - the Python binding (feature `python`), which nothing imports.

pub mod controllers;
pub mod env;
pub mod error;
pub mod lanes;
pub mod num;
pub mod observation;
pub mod parallel;
pub mod physics;
pub mod planner;
pub mod policy_net;
#[cfg(feature = "python")]
mod python;
pub mod sensors;
pub mod simulator;
pub mod snapshot;
pub mod truth;

pub use error::SimError;
pub use physics::{
    actuator, aero, atmosphere, command, dynamics, envelope, fault, integrator, shift, trim,
    vehicle,
};

/// The version of the model of docs/model.md that this crate implements: results recorded under
/// another version (the oracle's results files) are not this physics's.
pub const PHYSICS_VERSION: u32 = 4;
pub use simulator::{InitialCondition, SimConfig, Simulator, SimulatorBatch};
