//! `_core.EnvBatch`: N environments stepped together in Rust (the native vector env and the SB3
//! adapter), with Gymnasium's autoreset modes.

use super::*;

/// The task of a batch's sub-envs (all share one configuration).
pub(super) fn batch_task(b: &HsvEnvBatch) -> Task {
    b.slots().first().map_or(Task::Rate, |s| s.env.task())
}

/// What `EnvBatch.step` returns: (obs (n, dim), rewards, terminated, truncated), each (n,).
pub(super) type BatchStep<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// N environments stepped together in Rust. Not thread-safe (see [`PyEnv`]).
#[pyclass(name = "EnvBatch", module = "hsv_env._core", frozen)]
pub struct PyEnvBatch {
    batch: Mutex<HsvEnvBatch>,
}

/// Names of the autoreset modes the batch supports (Gymnasium `AutoresetMode` values).
pub const AUTORESET_MODES: [&str; 2] = ["NextStep", "SameStep"];

impl PyEnvBatch {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, HsvEnvBatch>> {
        lock(&self.batch, "env")
    }

    /// The batch, locked (for the planner of `planner.rs`).
    pub(crate) fn lock_batch(&self) -> PyResult<std::sync::MutexGuard<'_, HsvEnvBatch>> {
        self.lock()
    }

    fn observations_of<'py>(
        py: Python<'py>,
        batch: &HsvEnvBatch,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let d = batch.obs_dim();
        let outs = batch.outputs();
        matrix(py, outs.len(), d, |i, row| {
            row.copy_from_slice(&outs[i].obs[..d])
        })
    }
}

#[pymethods]
impl PyEnvBatch {
    #[new]
    #[pyo3(signature = (config=None, num_envs=None, seed=None, max_episode_steps=None, autoreset_mode=None))]
    fn new(
        config: Option<&Bound<'_, PyAny>>,
        num_envs: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        max_episode_steps: Option<&Bound<'_, PyAny>>,
        autoreset_mode: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (cfg, seed) = constructor_args(config, seed)?;
        let n = match num_envs.filter(|v| !v.is_none()) {
            Some(v) => integer("num_envs", v, 1, contract::MAX_BATCH_SIZE)? as usize,
            None => 1,
        };
        let steps = match max_episode_steps.filter(|v| !v.is_none()) {
            Some(v) => {
                integer("max_episode_steps", v, 1, contract::MAX_EPISODE_STEPS_LIMIT)? as u32
            }
            None => crate::env::MAX_EPISODE_STEPS,
        };
        let mode = match autoreset_mode.filter(|v| !v.is_none()) {
            None => AutoresetMode::NextStep,
            Some(v) => match to_value("autoreset_mode", &Kind::Choice(&AUTORESET_MODES), v)? {
                Value::Str(s) if s == "SameStep" => AutoresetMode::SameStep,
                _ => AutoresetMode::NextStep,
            },
        };
        let batch = guard(|| HsvEnvBatch::new(cfg, n, seed, steps, mode))?;
        Ok(Self {
            batch: Mutex::new(batch),
        })
    }

    #[getter]
    fn num_envs(&self) -> PyResult<usize> {
        Ok(self.lock()?.len())
    }

    #[getter]
    fn obs_dim(&self) -> PyResult<usize> {
        Ok(self.lock()?.obs_dim())
    }

    /// The `info` keyword of the batch's configuration (`"full"` or `"minimal"`).
    #[getter]
    fn info_level(&self) -> PyResult<&'static str> {
        let b = self.lock()?;
        Ok(b.slots()
            .first()
            .map_or(InfoLevel::default(), |s| s.env.config().info)
            .name())
    }

    /// Resets every sub-env (sub-env i seeded with seed + i) with the same (nested) options.
    #[pyo3(signature = (seed=None, options=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        options: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let mut b = self.lock()?;
        let (seed, opts) = reset_args(seed, options, batch_task(&b))?;
        guard(|| b.reset(seed, &opts))?;
        Self::observations_of(py, &b)
    }

    /// Sets the condition set every sub-env draws from at its next reset (autoresets included;
    /// a name or a custom dict, as the `conditions` keyword). A bad value raises and changes
    /// nothing.
    fn set_conditions(&self, conditions: &Bound<'_, PyAny>) -> PyResult<()> {
        let spec = conditions_arg(conditions)?;
        let mut b = self.lock()?;
        guard(|| b.set_conditions(spec))
    }

    /// The condition set of the later resets (a name, or the custom dict).
    fn conditions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let b = self.lock()?;
        match b.slots().first() {
            Some(s) => conditions_object(py, s.env.config()),
            None => Err(invalid("conditions", "empty batch")),
        }
    }

    /// Resets sub-env i with the (nested) options `options[i]` (one dict per sub-env).
    fn reset_each<'py>(
        &self,
        py: Python<'py>,
        options: Vec<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let mut b = self.lock()?;
        let task = batch_task(&b);
        let opts = options
            .iter()
            .map(|d| scenario_options_of(Some(d), task))
            .collect::<PyResult<Vec<_>>>()?;
        guard(|| b.reset_each(&opts))?;
        Self::observations_of(py, &b)
    }

    /// Steps all sub-envs with actions (n, 3) (copied); releases the GIL. Returns
    /// (obs (n, dim) float32, rewards (n,), terminated (n,), truncated (n,)).
    fn step<'py>(&self, py: Python<'py>, actions: &Bound<'py, PyAny>) -> PyResult<BatchStep<'py>> {
        let mut b = self.lock()?;
        let a = matrix3("actions", actions, b.len())?;
        let batch = &mut *b;
        guard_detached(py, || batch.step(&a))?;
        let outs = b.outputs();
        Ok((
            Self::observations_of(py, &b)?,
            PyArray1::from_iter(py, outs.iter().map(|o| o.reward)),
            PyArray1::from_iter(py, outs.iter().map(|o| o.terminated)),
            PyArray1::from_iter(py, outs.iter().map(|o| o.truncated)),
        ))
    }

    /// Current observations (n, dim).
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        Self::observations_of(py, &*self.lock()?)
    }

    /// Final observations of sub-envs that autoreset in this step (SAME_STEP), and the mask.
    fn final_observations<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        crate::python::convert::BoolArray<'py>,
    )> {
        let b = self.lock()?;
        let d = b.obs_dim();
        let slots = b.slots();
        Ok((
            matrix(py, slots.len(), d, |i, row| {
                row.copy_from_slice(&slots[i].final_obs[..d])
            })?,
            PyArray1::from_iter(py, b.outputs().iter().map(|o| o.has_final)),
        ))
    }

    /// Mask of sub-envs that were reset in the last call.
    fn reset_mask<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        Ok(PyArray1::from_iter(
            py,
            self.lock()?.outputs().iter().map(|o| o.was_reset),
        ))
    }

    /// ω − ω_ref of every sub-env (n, 3), rad/s: the one `info` entry a metric needs every
    /// step, without building the whole dict.
    fn rate_errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let b = self.lock()?;
        let slots = b.slots();
        matrix(py, slots.len(), 3, |i, row| {
            row.copy_from_slice(&slots[i].rate_error())
        })
    }

    /// The true angle error [α − α_ref, β − β_ref, wrap(μ − μ_ref)] of every sub-env (n, 3),
    /// rad (the attitude task's metric input; zeros on the rate task).
    fn angle_errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let b = self.lock()?;
        let slots = b.slots();
        matrix(py, slots.len(), 3, |i, row| {
            row.copy_from_slice(&slots[i].angle_error())
        })
    }

    /// The truth of every sub-env's plant for the coming step, (n, `TRUTH_DIM`) float64 in the
    /// order of `TRUTH_FIELDS` (the oracle's one accessor, docs/benchmark.md §4).
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let b = self.lock()?;
        let slots = b.slots();
        matrix(py, slots.len(), TRUTH_DIM, |i, row| {
            row.copy_from_slice(&slots[i].env.truth().to_array())
        })
    }

    /// `info["termination_code"]` alone: the index into `TERMINATION_REASONS`, or −1 (n,).
    fn termination_codes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i8>>> {
        let b = self.lock()?;
        Ok(PyArray1::from_iter(
            py,
            b.slots()
                .iter()
                .map(|s| termination_code_of(s.termination())),
        ))
    }

    /// The step records as a dict of arrays (first axis = sub-env); `termination_code` is the
    /// index into `TERMINATION_REASONS` or −1. With `masks`, every key `k` (nested ones
    /// included) has Gymnasium's vector-env mask `_k`, all true. Every array is fresh: its own
    /// or a row of a block made for this call alone, so no two keys or calls share an element.
    #[pyo3(signature = (masks=false))]
    fn infos<'py>(&self, py: Python<'py>, masks: bool) -> PyResult<Bound<'py, PyDict>> {
        let mut b = self.lock()?;
        let attitude = batch_task(&b) == Task::Attitude;
        let records = b.records();
        let mut c = InfoColumns::new(py, records.len(), attitude);
        c.fill(py, &records)?;
        c.into_dict(py, masks)
    }

    /// The resolved scenario of sub-env i (the nested dict of `info["scenario"]`).
    fn scenario<'py>(
        &self,
        py: Python<'py>,
        i: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let b = self.lock()?;
        let i = integer("i", i, 0, b.len().saturating_sub(1) as u64)? as usize;
        match b.scenario(i) {
            Some(s) => scenario_dict(py, s),
            None => Err(invalid("i", format!("no sub-env {i}"))),
        }
    }
}
