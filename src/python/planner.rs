//! `_core.Planner`: the receding-horizon planner of docs/benchmark.md §4 ([`crate::planner`]),
//! flying an `Env` (one planner) or every sub-env of an `EnvBatch` (one planner per sub-env, on
//! the thread pool). Planning releases the GIL.

use std::sync::Mutex;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;

use super::convert::{guard_detached, integer, invalid, lock, real, reals};
use super::env::{PyEnv, PyEnvBatch};
use crate::planner::{Planner, PlannerConfig, MAX_HORIZON};

/// The keys of a planner configuration dict.
pub const PLANNER_KEYS: [&str; 21] = [
    "blocks",
    "stuck_blocks",
    "weak_effectiveness",
    "iterations",
    "fd_step",
    "effort_weight",
    "variation_weight",
    "envelope_weight",
    "envelope_margin_deg",
    "damping",
    "tracking_horizon",
    "tail_weight",
    "feedback_gain",
    "feedforward",
    "tail_deadband_deg_s",
    "outer_gains",
    "outer_rate_limit_deg_s",
    "turn_rates",
    "angle_weight",
    "angle_blocks",
    "angle_feedback_gain",
];

/// The keys of [`PLANNER_KEYS`] that the planner reads on the attitude task only
/// (docs/attitude.md): on the rate task they change no action. They are the last six of
/// [`PLANNER_KEYS`], so each name is written once.
pub const PLANNER_ATTITUDE_KEYS: &[&str] = PLANNER_KEYS.split_at(PLANNER_KEYS.len() - 6).1;

/// A [`PlannerConfig`] from a dict of [`PLANNER_KEYS`] (missing keys keep their defaults).
fn planner_config(config: Option<&Bound<'_, PyAny>>) -> PyResult<PlannerConfig> {
    let mut c = PlannerConfig::default();
    let Some(v) = config.filter(|v| !v.is_none()) else {
        return Ok(c);
    };
    let d = v
        .cast::<PyDict>()
        .map_err(|_| invalid("planner", "expected a dict of settings"))?;
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| invalid("planner", "keys must be strings"))?;
        match key.as_str() {
            "blocks" => c.blocks = blocks("planner.blocks", &v)?,
            "stuck_blocks" => c.stuck_blocks = blocks("planner.stuck_blocks", &v)?,
            "weak_effectiveness" => c.weak_effectiveness = real("planner.weak_effectiveness", &v)?,
            "iterations" => c.iterations = integer("planner.iterations", &v, 1, 50)? as u32,
            "fd_step" => c.fd_step = real("planner.fd_step", &v)?,
            "effort_weight" => c.effort_weight = real("planner.effort_weight", &v)?,
            "variation_weight" => c.variation_weight = real("planner.variation_weight", &v)?,
            "envelope_weight" => c.envelope_weight = real("planner.envelope_weight", &v)?,
            "envelope_margin_deg" => {
                c.envelope_margin_deg = real("planner.envelope_margin_deg", &v)?
            }
            "damping" => c.damping = real("planner.damping", &v)?,
            "tracking_horizon" => {
                c.tracking_horizon =
                    integer("planner.tracking_horizon", &v, 0, MAX_HORIZON as u64)? as usize
            }
            "tail_weight" => c.tail_weight = real("planner.tail_weight", &v)?,
            "feedback_gain" => c.feedback_gain = real("planner.feedback_gain", &v)?,
            "tail_deadband_deg_s" => {
                c.tail_deadband_deg_s = real("planner.tail_deadband_deg_s", &v)?
            }
            "feedforward" => c.feedforward = boolean("planner.feedforward", &v)?,
            "turn_rates" => c.turn_rates = boolean("planner.turn_rates", &v)?,
            "angle_weight" => c.angle_weight = real("planner.angle_weight", &v)?,
            "angle_feedback_gain" => {
                c.angle_feedback_gain = real("planner.angle_feedback_gain", &v)?
            }
            "angle_blocks" => c.angle_blocks = angle_blocks(&v)?,
            "outer_gains" => c.outer_gains = three("planner.outer_gains", &v)?,
            "outer_rate_limit_deg_s" => {
                c.outer_rate_limit_deg_s = three("planner.outer_rate_limit_deg_s", &v)?
            }
            _ => {
                return Err(invalid(
                    &format!("planner.{key}"),
                    format!("unknown key (known: {})", PLANNER_KEYS.join(", ")),
                ))
            }
        }
    }
    c.validate()
        .map_err(|e| invalid("planner", e.to_string()))?;
    Ok(c)
}

/// A bool.
fn boolean(key: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    Ok(v.cast::<pyo3::types::PyBool>()
        .map_err(|_| invalid(key, "expected a bool"))?
        .is_true())
}

/// Three reals.
fn three(key: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    let r = reals(key, v, Some(3))?;
    Ok([r[0], r[1], r[2]])
}

/// The attitude task's blocks: empty (the blocks of `blocks`) or a list of block lengths.
fn angle_blocks(v: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    match v.cast::<PyList>() {
        Ok(l) if l.is_empty() => Ok(Vec::new()),
        _ => blocks("planner.angle_blocks", v),
    }
}

/// A list of block lengths in [1, `MAX_HORIZON`].
fn blocks(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    let list = v
        .cast::<PyList>()
        .map_err(|_| invalid(key, "expected a list of block lengths"))?;
    if list.len() > MAX_HORIZON {
        return Err(invalid(key, "too many blocks"));
    }
    list.iter()
        .map(|b| integer(key, &b, 1, MAX_HORIZON as u64).map(|n| n as usize))
        .collect()
}

fn config_dict<'py>(py: Python<'py>, c: &PlannerConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("blocks", c.blocks.clone())?;
    d.set_item("stuck_blocks", c.stuck_blocks.clone())?;
    d.set_item("weak_effectiveness", c.weak_effectiveness)?;
    d.set_item("iterations", c.iterations)?;
    d.set_item("fd_step", c.fd_step)?;
    d.set_item("effort_weight", c.effort_weight)?;
    d.set_item("variation_weight", c.variation_weight)?;
    d.set_item("envelope_weight", c.envelope_weight)?;
    d.set_item("envelope_margin_deg", c.envelope_margin_deg)?;
    d.set_item("damping", c.damping)?;
    d.set_item("tracking_horizon", c.tracking_horizon)?;
    d.set_item("tail_weight", c.tail_weight)?;
    d.set_item("feedback_gain", c.feedback_gain)?;
    d.set_item("feedforward", c.feedforward)?;
    d.set_item("tail_deadband_deg_s", c.tail_deadband_deg_s)?;
    d.set_item("outer_gains", c.outer_gains.to_vec())?;
    d.set_item("outer_rate_limit_deg_s", c.outer_rate_limit_deg_s.to_vec())?;
    d.set_item("turn_rates", c.turn_rates)?;
    d.set_item("angle_weight", c.angle_weight)?;
    d.set_item("angle_blocks", c.angle_blocks.clone())?;
    d.set_item("angle_feedback_gain", c.angle_feedback_gain)?;
    Ok(d)
}

/// Receding-horizon planners on the whole truth of the envs they fly (docs/benchmark.md §4):
/// `n` of them (default 1), one per episode. Not thread-safe.
#[pyclass(name = "Planner", module = "hsv_env._core", frozen)]
pub struct PyPlanner {
    inner: Mutex<Vec<Planner>>,
}

impl PyPlanner {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Vec<Planner>>> {
        lock(&self.inner, "planner")
    }
}

#[pymethods]
impl PyPlanner {
    #[new]
    #[pyo3(signature = (config=None, n=None))]
    fn new(config: Option<&Bound<'_, PyAny>>, n: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let c = planner_config(config)?;
        let n = match n.filter(|v| !v.is_none()) {
            Some(v) => integer("n", v, 1, crate::env::contract::MAX_BATCH_SIZE)? as usize,
            None => 1,
        };
        let p = Planner::new(c).map_err(|e| invalid("planner", e.to_string()))?;
        Ok(Self {
            inner: Mutex::new(vec![p; n]),
        })
    }

    fn __len__(&self) -> PyResult<usize> {
        Ok(self.lock()?.len())
    }

    /// The settings, as a dict of `PLANNER_KEYS`.
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.lock()?;
        config_dict(py, p[0].config())
    }

    /// Starts new episodes: every planner forgets its plan.
    fn reset(&self) -> PyResult<()> {
        self.lock()?.iter_mut().for_each(Planner::reset);
        Ok(())
    }

    /// (planning steps, rollouts) summed over the planners since their last reset.
    fn stats(&self) -> PyResult<(u64, u64)> {
        let p = self.lock()?;
        Ok(p.iter().fold((0, 0), |(s, r), q| {
            let st = q.stats();
            (s + st.steps, r + st.rollouts)
        }))
    }

    /// The next normalised action (3,) float64 for `env` (an `Env`; the planner of a batch of
    /// one). The env is not changed.
    fn act<'py>(&self, py: Python<'py>, env: &PyEnv) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut planners = self.lock()?;
        if planners.len() != 1 {
            return Err(invalid(
                "env",
                format!("this planner flies {} envs: use act_batch", planners.len()),
            ));
        }
        let state = env.lock_state()?;
        let e: &crate::env::HsvEnv = &state.env;
        let p: &mut Planner = &mut planners[0];
        let a = guard_detached(py, || Ok(p.act(e)))?;
        Ok(PyArray1::from_slice(py, &a))
    }

    /// The next normalised actions (n, 3) float64 for every sub-env of `batch` (an `EnvBatch`
    /// of n sub-envs), planned in parallel with the GIL released. The envs are not changed.
    fn act_batch<'py>(
        &self,
        py: Python<'py>,
        batch: &PyEnvBatch,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut planners = self.lock()?;
        let b = batch.lock_batch()?;
        let slots: &[crate::env::batch::Slot] = b.slots();
        if slots.len() != planners.len() {
            return Err(invalid(
                "batch",
                format!(
                    "{} sub-envs, the planner flies {}",
                    slots.len(),
                    planners.len()
                ),
            ));
        }
        let ps: &mut [Planner] = &mut planners;
        let actions = guard_detached(py, || {
            Ok(ps
                .par_iter_mut()
                .zip(slots.par_iter())
                .map(|(p, s)| p.act(&s.env))
                .collect::<Vec<[f64; 3]>>())
        })?;
        let flat: Vec<f64> = actions.iter().flatten().copied().collect();
        let arr = PyArray1::from_vec(py, flat);
        arr.reshape([actions.len(), 3])
    }
}
