//! The private Python module `hsv_env._core` (PyO3). This folder is the only place that touches
//! pyo3 and numpy; the public surface is the `hsv_env` Python package, which passes the nested
//! option dicts through as they are: every value is validated here, once, through the tables of
//! `crate::env::contract`, which this module also exports (`ENV_DEFAULTS`, `RESET_OPTIONS`,
//! `SIMULATOR_PARAMS`, `SIMULATOR_DEFAULTS`, `CONDITION_FIELDS`, `CONDITION_SETS`,
//! `OBSERVATION_LAYOUT`, the enum names and the
//! bounds). The exception classes are created here
//! (`InvalidInputError` ⊂ `ValueError`, `NumericalError` ⊂ `RuntimeError`, `InternalError` ⊂
//! `RuntimeError`, all under `HSVError`; re-exported by `hsv_env.errors`); a Rust panic is
//! caught and raised as `InternalError`. Batch steps release the GIL (`Python::detach`); a single
//! step does not. Objects are not thread-safe: a second thread gets `HSVError`, not a deadlock.

mod controllers;
mod convert;
mod env;
mod planner;
mod policy_net;
mod simulator;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::env::attitude::{self, Task};
use crate::env::contract;
use crate::observation::{
    OBS_BOUND, OBS_DIM, OBS_DIM_PRIVILEGED, OBS_LAYOUT, OBS_NAMES, OBS_SCALES,
};

/// `{name: default}` of every env constructor keyword (from `EnvConfig::default`).
fn env_defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let c = crate::env::EnvConfig::default();
    for p in contract::ENV_PARAMS {
        d.set_item(p.name, convert::from_value(py, &(p.get)(&c), true)?)?;
    }
    Ok(d)
}

/// `{name: value}` of the keywords of `HSVCentroidFaults-v0` that differ from the defaults
/// (docs/benchmark.md §3.2; `ScenarioDistribution::faults_benchmark`).
fn faults_env_kwargs<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let base = crate::env::EnvConfig::default();
    let c = crate::env::EnvConfig {
        distribution: crate::env::scenario::ScenarioDistribution::faults_benchmark(),
        ..base
    };
    for p in contract::ENV_PARAMS {
        let v = (p.get)(&c);
        if v != (p.get)(&base) {
            d.set_item(p.name, convert::from_value(py, &v, true)?)?;
        }
    }
    Ok(d)
}

/// `{name: (kind, unit, doc)}` of every env constructor keyword.
fn env_params<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for p in contract::ENV_PARAMS {
        d.set_item(p.name, (p.kind.describe(), p.unit, p.doc))?;
    }
    Ok(d)
}

/// `{name: (kind, unit, doc)}` and `{name: default}` of the keys of one `Simulator` dict.
fn simulator_keys<'py, C: Default>(
    py: Python<'py>,
    keys: &'static [contract::SimKey<C>],
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let (params, defaults) = (PyDict::new(py), PyDict::new(py));
    let c = C::default();
    for k in keys {
        params.set_item(k.name, (k.kind.describe(), k.unit, k.doc))?;
        defaults.set_item(k.name, convert::from_value(py, &(k.get)(&c), true)?)?;
    }
    Ok((params, defaults))
}

/// `SIMULATOR_PARAMS` and `SIMULATOR_DEFAULTS`: `{"config": …, "initial": …}` of the
/// `Simulator`'s two dicts.
fn simulator_tables<'py>(py: Python<'py>) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let (params, defaults) = (PyDict::new(py), PyDict::new(py));
    let (p, d) = simulator_keys(py, contract::SIMULATOR_CONFIG)?;
    params.set_item("config", p)?;
    defaults.set_item("config", d)?;
    let (p, d) = simulator_keys(py, contract::SIMULATOR_INITIAL)?;
    params.set_item("initial", p)?;
    defaults.set_item("initial", d)?;
    Ok((params, defaults))
}

/// `CONDITION_FIELDS` (`{key: (kind, unit, doc)}` of a custom `conditions` dict, `base`
/// first) and `CONDITION_SETS` (`{set name: {key: value}}` of the named sets; the speed range of the
/// other kind left out).
fn condition_tables<'py>(py: Python<'py>) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    use crate::env::conditions::ConditionSet;
    let (fields, sets) = (PyDict::new(py), PyDict::new(py));
    let base = contract::Kind::Choice(&ConditionSet::NAMES).describe();
    fields.set_item(
        contract::CONDITIONS_BASE_KEY,
        (base, "", contract::CONDITIONS_BASE_DOC),
    )?;
    for k in contract::CONDITION_FIELDS {
        fields.set_item(k.name, (k.kind.describe(), k.unit, k.doc))?;
    }
    for set in ConditionSet::ALL {
        let c = set.conditions();
        let d = PyDict::new(py);
        for k in contract::CONDITION_FIELDS {
            let v = (k.get)(&c);
            if v != contract::Value::None {
                d.set_item(k.name, convert::from_value(py, &v, true)?)?;
            }
        }
        sets.set_item(set.name(), d)?;
    }
    Ok((fields, sets))
}

/// `{section: {key: (kind, unit, doc)}}`, top-level keys under `""`, of `task`.
fn reset_options<'py>(
    py: Python<'py>,
    task: crate::env::attitude::Task,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for o in contract::reset_options_of(task) {
        let sec = match d.get_item(o.section)? {
            Some(s) => s.cast_into::<PyDict>()?,
            None => {
                let s = PyDict::new(py);
                d.set_item(o.section, &s)?;
                s
            }
        };
        sec.set_item(o.key, (o.kind.describe(), o.unit, o.doc))?;
    }
    Ok(d)
}

/// The observation groups as a tuple of dicts (name, start, stop, unit, scale, scale_text,
/// entries).
fn observation_layout<'py>(
    py: Python<'py>,
    layout: &[crate::observation::ObsGroup],
    names: &[&str],
    scales: &[f64],
) -> PyResult<Bound<'py, PyTuple>> {
    let mut out = Vec::new();
    for g in layout {
        let d = PyDict::new(py);
        d.set_item("name", g.name)?;
        d.set_item("start", g.start)?;
        d.set_item("stop", g.stop)?;
        d.set_item("unit", g.unit)?;
        d.set_item("scale", PyTuple::new(py, &scales[g.start..g.stop])?)?;
        d.set_item("scale_text", g.scale)?;
        d.set_item("entries", PyTuple::new(py, &names[g.start..g.stop])?)?;
        out.push(d);
    }
    PyTuple::new(py, out)
}

/// `_core._restore`, the reconstructor of pickled objects.
pub fn restore_fn<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    py.import("hsv_env._core")?.getattr("_restore")
}

/// Rebuilds an object pickled by its `__reduce__`: `kind` is its class name, `state` its bytes
/// (or (name, bytes) for controllers). A corrupt state raises `InvalidInputError`.
#[pyfunction]
fn _restore<'py>(
    py: Python<'py>,
    kind: &str,
    state: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    use std::sync::Mutex;
    let bytes_of = |v: &Bound<'py, PyAny>| -> PyResult<Vec<u8>> {
        v.cast::<pyo3::types::PyBytes>()
            .map(|b| b.as_bytes().to_vec())
            .map_err(|_| convert::invalid("state", "expected bytes"))
    };
    match kind {
        "Env" => {
            let bytes = bytes_of(state)?;
            let st: env::EnvState = convert::guard(|| crate::snapshot::restore(&bytes))?;
            Ok(Bound::new(py, env::PyEnv::from_state(st))?.into_any())
        }
        "Simulator" => {
            let bytes = bytes_of(state)?;
            let sim: crate::simulator::Simulator =
                convert::guard(|| crate::snapshot::restore(&bytes))?;
            Ok(Bound::new(
                py,
                simulator::PySimulator {
                    sim: Mutex::new(sim),
                },
            )?
            .into_any())
        }
        "Controller" => {
            let (name, b): (String, Bound<'py, PyAny>) = state
                .extract()
                .map_err(|_| convert::invalid("state", "expected (name, bytes)"))?;
            let c = controllers::restore_controller(&name, &bytes_of(&b)?)?;
            Ok(Bound::new(
                py,
                controllers::PyController {
                    inner: Mutex::new(c),
                },
            )?
            .into_any())
        }
        "ControllerBatch" => {
            let (name, states): (String, Vec<Bound<'py, PyAny>>) = state
                .extract()
                .map_err(|_| convert::invalid("state", "expected (name, [bytes, ...])"))?;
            let max = contract::MAX_BATCH_SIZE as usize;
            if states.is_empty() || states.len() > max {
                return Err(convert::invalid(
                    "state",
                    format!(
                        "a controller batch holds 1 to {max} controllers, got {}",
                        states.len()
                    ),
                ));
            }
            let inner = states
                .iter()
                .map(|b| controllers::restore_controller(&name, &bytes_of(b)?))
                .collect::<PyResult<Vec<_>>>()?;
            Ok(Bound::new(
                py,
                controllers::PyControllerBatch {
                    inner: Mutex::new(inner),
                },
            )?
            .into_any())
        }
        _ => Err(convert::invalid("kind", format!("unknown kind {kind:?}"))),
    }
}

/// `value` if it is an integer in [min, max] (not a bool or float), else `InvalidInputError`
/// naming `name`: the Python layer's sizes (e.g. a policy's `batched(n)`) use the core's check.
#[pyfunction]
fn check_int(name: &str, value: &Bound<'_, PyAny>, min: u64, max: u64) -> PyResult<u64> {
    convert::integer(name, value, min, max)
}

/// `seed` if it is a valid seed (an integer in [0, 2⁶⁴ − 1]), else `InvalidInputError`.
#[pyfunction]
fn check_seed(seed: &Bound<'_, PyAny>) -> PyResult<u64> {
    convert::integer("seed", seed, 0, u64::MAX)
}

/// The functions, the classes and the exceptions of the module, with the controllers' and
/// the policy network's names and bounds.
fn add_classes(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    convert::add_exceptions(m)?;
    m.add_function(wrap_pyfunction!(check_seed, m)?)?;
    m.add_function(wrap_pyfunction!(_restore, m)?)?;
    m.add_function(wrap_pyfunction!(check_int, m)?)?;
    m.add_function(wrap_pyfunction!(controllers::nominal_inversion, m)?)?;
    m.add_function(wrap_pyfunction!(controllers::nominal_model_batch, m)?)?;
    m.add(
        "NU_MAX_RAD_S2",
        PyTuple::new(py, crate::controllers::NU_MAX_RAD_S2)?,
    )?;
    m.add_class::<simulator::PySimulator>()?;
    m.add_class::<env::PyEnv>()?;
    m.add_class::<env::PyEnvBatch>()?;
    m.add_class::<controllers::PyController>()?;
    m.add_class::<controllers::PyControllerBatch>()?;
    m.add_class::<policy_net::PyPolicyNet>()?;
    m.add(
        "POLICY_ACTIVATIONS",
        PyTuple::new(py, crate::policy_net::Activation::NAMES)?,
    )?;
    m.add(
        "POLICY_HEADS",
        PyTuple::new(py, crate::policy_net::Head::NAMES)?,
    )?;
    m.add("POLICY_SIMD_PATH", crate::policy_net::net_path().name())?;
    m.add("POLICY_MAX_INPUT_DIM", crate::policy_net::MAX_INPUT_DIM)?;
    m.add("POLICY_MAX_WIDTH", crate::policy_net::MAX_WIDTH)?;
    m.add(
        "POLICY_MAX_HIDDEN_LAYERS",
        crate::policy_net::MAX_HIDDEN_LAYERS,
    )?;
    m.add_class::<planner::PyPlanner>()?;
    m.add("PLANNER_KEYS", PyTuple::new(py, planner::PLANNER_KEYS)?)?;
    m.add(
        "PLANNER_ATTITUDE_KEYS",
        PyTuple::new(py, planner::PLANNER_ATTITUDE_KEYS)?,
    )?;
    m.add(
        "CONTROLLER_NAMES",
        PyTuple::new(py, crate::controllers::CONTROLLER_NAMES)?,
    )?;
    m.add(
        "TWO_LOOP_NAMES",
        PyTuple::new(py, crate::controllers::TWO_LOOP_NAMES)?,
    )?;
    m.add("TSMC_ORACLE_NAME", crate::controllers::TSMC_ORACLE_NAME)?;
    m.add("ORACLE_NAME", crate::planner::ORACLE_NAME)?;
    m.add("PHYSICS_VERSION", crate::PHYSICS_VERSION)?;
    m.add("TRUTH_DIM", crate::controllers::TRUTH_DIM)?;
    m.add(
        "TRUTH_FIELDS",
        PyTuple::new(py, crate::controllers::TRUTH_FIELDS)?,
    )?;
    Ok(())
}

/// The names and tables of the env: severities, shift profiles, references, condition sets,
/// faults, presets, reward keys and the keyword and reset-option tables of the contract.
fn add_env_names(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add(
        "SEVERITIES",
        PyTuple::new(py, crate::env::scenario::Severity::NAMES)?,
    )?;
    m.add(
        "SHIFT_PROFILES",
        PyTuple::new(py, crate::physics::shift::ShiftProfileKind::NAMES)?,
    )?;
    m.add(
        "REFERENCE_KINDS",
        PyTuple::new(py, crate::env::reference::ReferenceKind::NAMES)?,
    )?;
    let conditions: Vec<&str> = crate::env::conditions::ConditionSet::ALL
        .iter()
        .map(|c| c.name())
        .collect();
    m.add("CONDITIONS", PyTuple::new(py, conditions)?)?;
    m.add(
        "FAULT_KINDS",
        PyTuple::new(py, crate::physics::fault::FaultKind::NAMES)?,
    )?;
    m.add(
        "SURFACES",
        PyTuple::new(py, crate::physics::fault::Surface::NAMES)?,
    )?;
    m.add("MAX_DELAY_STEPS", crate::physics::fault::MAX_DELAY_STEPS)?;
    let presets: Vec<&str> = crate::controllers::Preset::ALL
        .iter()
        .map(|p| p.name())
        .collect();
    m.add("PRESETS", PyTuple::new(py, presets)?)?;
    m.add(
        "PROFILE_WEIGHT_NAMES",
        PyTuple::new(py, contract::PROFILE_WEIGHT_NAMES)?,
    )?;
    m.add("REWARD_KEYS", PyTuple::new(py, contract::REWARD_KEYS)?)?;
    m.add("AUTORESET_MODES", PyTuple::new(py, env::AUTORESET_MODES)?)?;
    m.add("ENV_DEFAULTS", env_defaults(py)?)?;
    m.add("ENV_PARAMS", env_params(py)?)?;
    m.add("FAULTS_ENV_KWARGS", faults_env_kwargs(py)?)?;
    m.add("RESET_OPTIONS", reset_options(py, Task::Rate)?)?;
    m.add("ATTITUDE_RESET_OPTIONS", reset_options(py, Task::Attitude)?)?;
    Ok(())
}

/// The attitude task's names, weights and observation layout (docs/attitude.md).
fn add_attitude_names(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TASKS", PyTuple::new(py, Task::NAMES)?)?;
    m.add(
        "ATTITUDE_KINDS",
        PyTuple::new(py, attitude::AttitudeKind::NAMES)?,
    )?;
    m.add("ATTITUDE_EPISODE_STEPS", attitude::ATTITUDE_EPISODE_STEPS)?;
    m.add(
        "ANGLE_ERROR_WEIGHTS",
        PyTuple::new(py, attitude::ANGLE_ERROR_WEIGHTS)?,
    )?;
    m.add(
        "ATTITUDE_OBSERVATION_LAYOUT",
        observation_layout(
            py,
            &attitude::ATTITUDE_OBS_LAYOUT,
            &attitude::ATTITUDE_OBS_NAMES,
            &attitude::ATTITUDE_OBS_SCALES,
        )?,
    )?;
    m.add(
        "ATTITUDE_OBS_NAMES",
        PyTuple::new(py, attitude::ATTITUDE_OBS_NAMES)?,
    )?;
    m.add(
        "ATTITUDE_OBS_SCALES",
        PyTuple::new(py, attitude::ATTITUDE_OBS_SCALES)?,
    )?;
    Ok(())
}

/// The condition and simulator tables, the observation layout, and the size and time bounds.
fn add_layouts_and_bounds(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let (condition_fields, condition_sets) = condition_tables(py)?;
    m.add("CONDITION_FIELDS", condition_fields)?;
    m.add("CONDITION_SETS", condition_sets)?;
    m.add(
        "MAX_ALTITUDE_BINS",
        crate::env::conditions::MAX_ALTITUDE_BINS,
    )?;
    let (sim_params, sim_defaults) = simulator_tables(py)?;
    m.add("SIMULATOR_PARAMS", sim_params)?;
    m.add("SIMULATOR_DEFAULTS", sim_defaults)?;
    m.add(
        "OBSERVATION_LAYOUT",
        observation_layout(py, &OBS_LAYOUT, &OBS_NAMES, &OBS_SCALES)?,
    )?;
    m.add("MAX_EPISODE_STEPS", crate::env::MAX_EPISODE_STEPS)?;
    m.add("MAX_EPISODE_STEPS_LIMIT", contract::MAX_EPISODE_STEPS_LIMIT)?;
    m.add("MAX_BATCH_SIZE", contract::MAX_BATCH_SIZE)?;
    m.add("MAX_SUBSTEPS", contract::MAX_SUBSTEPS)?;
    m.add("MAX_HISTORY", contract::MAX_HISTORY)?;
    m.add("MAX_RUN_STEPS", contract::MAX_RUN_STEPS)?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("OBS_DIM_PRIVILEGED", OBS_DIM_PRIVILEGED)?;
    m.add("OBS_BOUND", OBS_BOUND)?;
    m.add("OBS_NAMES", PyTuple::new(py, OBS_NAMES)?)?;
    m.add("OBS_SCALES", PyTuple::new(py, OBS_SCALES)?)?;
    m.add(
        "REWARD_TERM_NAMES",
        PyTuple::new(py, crate::env::REWARD_TERM_NAMES)?,
    )?;
    m.add(
        "TERMINATION_REASONS",
        PyTuple::new(
            py,
            crate::physics::envelope::TerminationReason::ALL
                .iter()
                .map(|r| r.as_str()),
        )?,
    )?;
    Ok(())
}

/// The control period and what this process runs on: the lane kernels' instruction set (fixed
/// here: an unknown HSV_ENV_SIMD fails the import with InvalidInputError) and the batch threads.
fn add_runtime(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("CONTROL_PERIOD_S", crate::simulator::CONTROL_PERIOD_S)?;
    // The lane kernels' instruction set, fixed here (an unknown HSV_ENV_SIMD fails the import
    // with InvalidInputError).
    let path = crate::simulator::lane_path()?;
    m.add("SIMD_PATH", path.name())?;
    let simd_names: Vec<&str> = crate::num::SimdPath::ALL.iter().map(|p| p.name()).collect();
    m.add("SIMD_PATH_NAMES", PyTuple::new(py, simd_names)?)?;
    m.add("SIMD_LANES", path.lanes())?;
    m.add(
        "BATCH_THREADS",
        crate::parallel::SpinPool::configured_threads(),
    )?;
    Ok(())
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    add_classes(m)?;
    add_env_names(m)?;
    add_attitude_names(m)?;
    add_layouts_and_bounds(m)?;
    add_runtime(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
