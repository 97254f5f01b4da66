//! `_core.Env` and `_core.EnvBatch`: the HSVCentroid-v0 task (docs/benchmark.md §1) for the Gymnasium
//! env, the native vector env and the SB3 adapter.
//!
//! One file per concern: `args.rs` (the keywords, reset options and condition sets), `info.rs`
//! (the `info` dicts of one env and of a batch), `batch.rs` (`EnvBatch`); this file holds
//! `Env` and its snapshot state.

use std::sync::Mutex;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBytes, PyDict, PyString};

use super::convert::{
    dict_arg, from_value, guard, guard_detached, integer, invalid, key_str, lock, mapping_items,
    matrix3, to_value, vector3,
};
use crate::controllers::TRUTH_DIM;
use crate::env::attitude::Task;
use crate::env::batch::{AutoresetMode, HsvEnvBatch};
use crate::env::conditions::ConditionsSpec;
use crate::env::contract::{self, InfoLevel, Kind, Value};
use crate::env::scenario::{Scenario, ScenarioOptions};
use crate::physics::dynamics::AirState;

use crate::env::{EnvConfig, HsvEnv, StepRecord, REWARD_TERM_NAMES};
use crate::observation::OBS_DIM_PRIVILEGED;

/// Sets `d[key] = value` with an interned key (no string is built per step) and, when `ones`
/// is given, Gymnasium's vector-env mask `d["_" + key]`: a fresh all-true array per key.
macro_rules! put {
    ($py:expr, $d:expr, $ones:expr, $key:literal, $value:expr) => {{
        $d.set_item(pyo3::intern!($py, $key), $value)?;
        if let Some(ones) = $ones {
            $d.set_item(
                pyo3::intern!($py, concat!("_", $key)),
                PyArray1::<bool>::from_slice($py, ones),
            )?;
        }
    }};
}

mod args;
mod batch;
mod info;

pub use args::set_reset_option;
use args::*;
pub use batch::{PyEnvBatch, AUTORESET_MODES};
use info::*;

/// What `Env.step` returns: (obs, reward, terminated, truncated, info).
type Step<'py> = (
    Bound<'py, PyArray1<f32>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// The state of one `_core.Env`.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct EnvState {
    pub(super) env: HsvEnv,
    obs: [f32; OBS_DIM_PRIVILEGED],
    dim: usize,
}

impl crate::snapshot::Consistent for EnvState {
    /// A consistent env, an observation length that its configuration gives, finite entries.
    fn check_consistent(&self) -> Result<(), crate::error::SimError> {
        use crate::error::SimError;
        self.env.check_consistent()?;
        if self.dim != self.env.config().obs_dim() {
            return Err(SimError::invalid(
                "dim",
                format!(
                    "{} observation entries, the configuration gives {}",
                    self.dim,
                    self.env.config().obs_dim()
                ),
            ));
        }
        let bound = crate::observation::OBS_BOUND;
        if !self.obs.iter().all(|o| o.is_finite() && o.abs() <= bound) {
            return Err(SimError::invalid(
                "obs",
                format!("entries must be finite, within ±{bound}"),
            ));
        }
        Ok(())
    }
}

/// One HSVCentroid-v0 environment. Not thread-safe: a call while another thread uses it raises
/// `HSVError`.
#[pyclass(name = "Env", module = "hsv_env._core", frozen)]
pub struct PyEnv {
    state: Mutex<EnvState>,
}

impl PyEnv {
    pub fn from_state(state: EnvState) -> Self {
        Self {
            state: Mutex::new(state),
        }
    }

    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, EnvState>> {
        lock(&self.state, "env")
    }

    /// The env's state, locked (for the planner of `planner.rs`).
    pub(super) fn lock_state(&self) -> PyResult<std::sync::MutexGuard<'_, EnvState>> {
        self.lock()
    }
}

#[pymethods]
impl PyEnv {
    #[new]
    #[pyo3(signature = (config=None, seed=None))]
    fn new(config: Option<&Bound<'_, PyAny>>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let (cfg, seed) = constructor_args(config, seed)?;
        let env = guard(|| HsvEnv::new(cfg, seed))?;
        Ok(Self {
            state: Mutex::new(EnvState {
                dim: cfg.obs_dim(),
                env,
                obs: [0.0; OBS_DIM_PRIVILEGED],
            }),
        })
    }

    /// Starts an episode: reseeds the generator if `seed` is given, resolves `options` (the
    /// nested dict) and returns (obs, info) with info = record + `scenario` (nested).
    #[pyo3(signature = (seed=None, options=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        options: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let mut st = self.lock()?;
        let (seed, opts) = reset_args(seed, options, st.env.task())?;
        let mut next = st.env.clone();
        if let Some(s) = seed {
            next.seed(s);
        }
        guard(|| next.reset(&opts))?;
        let st = &mut *st;
        st.env = next;
        st.env.write_observation(&mut st.obs);
        let attitude = st.env.task() == Task::Attitude;
        let info = record_dict(py, &st.env.record(), InfoLevel::Full, attitude)?;
        info.set_item("scenario", scenario_dict(py, st.env.scenario())?)?;
        Ok((PyArray1::from_slice(py, &st.obs[..st.dim]), info))
    }

    /// One step: (obs, reward, terminated, truncated, info). The action is copied.
    fn step<'py>(&self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<Step<'py>> {
        let a = vector3("action", action)?;
        let mut st = self.lock()?;
        let st = &mut *st;
        guard(|| st.env.step(&a))?;
        st.env.write_observation(&mut st.obs);
        let attitude = st.env.task() == Task::Attitude;
        let info = record_dict(py, &st.env.record(), st.env.config().info, attitude)?;
        Ok((
            PyArray1::from_slice(py, &st.obs[..st.dim]),
            st.env.reward(),
            st.env.termination().is_some(),
            st.env.truncated(),
            info,
        ))
    }

    /// Pickling: the exact state (generators, simulator, reference, counters) as bytes.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<super::convert::Reduced<'py>> {
        let bytes = crate::snapshot::encode(&*self.lock()?);
        Ok((
            super::restore_fn(py)?,
            ("Env", PyBytes::new(py, &bytes).into_any()),
        ))
    }

    fn __copy__(&self) -> PyResult<Self> {
        Ok(Self::from_state(self.lock()?.clone()))
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.__copy__()
    }

    /// Sets the condition set of the later resets whose options name none (a name or a custom
    /// dict, as the `conditions` keyword); the current episode is unchanged. A bad value
    /// raises and changes nothing.
    fn set_conditions(&self, conditions: &Bound<'_, PyAny>) -> PyResult<()> {
        let spec = conditions_arg(conditions)?;
        let mut st = self.lock()?;
        guard(|| st.env.set_conditions(spec))
    }

    /// The condition set of the later resets (a name, or the custom dict).
    fn conditions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let st = self.lock()?;
        conditions_object(py, st.env.config())
    }

    /// The last observation returned.
    fn last_observation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let st = self.lock()?;
        Ok(PyArray1::from_slice(py, &st.obs[..st.dim]))
    }

    /// The resolved scenario (the nested dict of `info["scenario"]`).
    fn scenario<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        scenario_dict(py, self.lock()?.env.scenario())
    }

    /// Whether `other` has this env's configuration, its condition set aside (`set_conditions`
    /// changes that after construction): what a restored core is checked against, the
    /// keywords it was pickled with.
    fn same_config(&self, other: &Bound<'_, PyEnv>) -> PyResult<bool> {
        let mut a = *self.lock()?.env.config();
        let b = *other.get().lock()?.env.config();
        a.distribution.conditions = b.distribution.conditions;
        Ok(a == b)
    }

    /// (seed, resets drawn since seeding) of the env generator.
    fn rng_position(&self) -> PyResult<(u64, u64)> {
        Ok(self.lock()?.env.rng_position())
    }

    fn set_rng_position(&self, seed: &Bound<'_, PyAny>, resets: &Bound<'_, PyAny>) -> PyResult<()> {
        let seed = integer("seed", seed, 0, u64::MAX)?;
        let resets = integer("resets", resets, 0, crate::env::MAX_RNG_REPLAY)?;
        let mut st = self.lock()?;
        guard(|| st.env.set_rng_position(seed, resets))
    }

    #[getter]
    fn obs_dim(&self) -> PyResult<usize> {
        Ok(self.lock()?.dim)
    }

    #[getter]
    fn elapsed_steps(&self) -> PyResult<u32> {
        Ok(self.lock()?.env.elapsed_steps())
    }

    #[getter]
    fn time(&self) -> PyResult<f64> {
        Ok(self.lock()?.env.time())
    }

    /// (f, G) of the nominal rate model at the true current state (docs/model.md §6.4).
    fn nominal_model<'py>(&self, py: Python<'py>) -> PyResult<super::convert::AffineModel<'py>> {
        let (f, g) = self.lock()?.env.simulator().nominal_model();
        super::convert::affine_model(py, &f, &g)
    }

    /// The truth of the plant for the coming step, (`TRUTH_DIM`,) float64 in the order of
    /// `TRUTH_FIELDS`: what the oracle's model is made of (docs/benchmark.md §4).
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = self.lock()?.env.truth().to_array();
        Ok(PyArray1::from_slice(py, &t))
    }
}
