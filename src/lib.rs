//! # hsv_env
//!
//! A 6-DOF simulation of the NASA winged-cone hypersonic vehicle whose centre of mass shifts while
//! it flies, after *"Modeling and control of hypersonic vehicle with centroid shift"* (Adv. Mech.
//! Eng. 2018) rebuilt from Bacon & Gregory (AIAA 2007-6306), the Keshmiri–Colgren–Mirmirani
//! coefficient fits and USSA-76. `docs/model.md` in the repository states the model as implemented
//! and `docs/benchmark.md` the task, conditions, metrics and speed protocol; every module cites
//! their sections.
//!
//! The physics modules are named after what they model: [`atmosphere`] (§4), [`aero`] (§3),
//! [`vehicle`] (§2, §5.2), [`shift`] (§5.1), [`dynamics`] (§1, §6), [`actuator`] (§7),
//! [`integrator`] (§7), [`trim`] (§7), [`envelope`] (§8); [`simulator`] owns a configured state and
//! advances it one control period at a time, alone or in a parallel batch.

pub mod actuator;
pub mod aero;
pub mod atmosphere;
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
pub use simulator::{InitialCondition, SimConfig, Simulator, SimulatorBatch};
