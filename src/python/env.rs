//! `_core.Env` and `_core.EnvBatch`: the HSVCentroid-v0 task (docs/benchmark.md §1) for the Gymnasium
//! env, the native vector env and the SB3 adapter.

use std::sync::Mutex;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBytes, PyDict, PyString};

use super::convert::{
    dict_arg, from_value, guard, guard_detached, integer, invalid, key_str, lock, matrix3,
    to_value, vector3,
};
use crate::controllers::TRUTH_DIM;
use crate::env::attitude::Task;
use crate::env::batch::{AutoresetMode, HsvEnvBatch};
use crate::env::conditions::ConditionsSpec;
use crate::env::contract::{self, InfoLevel, Kind, Value};
use crate::env::scenario::{Scenario, ScenarioOptions};
use crate::physics::dynamics::AirState;

/// The task of a batch's sub-envs (all share one configuration).
fn batch_task(b: &HsvEnvBatch) -> Task {
    b.slots().first().map_or(Task::Rate, |s| s.env.task())
}
use crate::env::{EnvConfig, HsvEnv, StepRecord, REWARD_TERM_NAMES};
use crate::observation::OBS_DIM_PRIVILEGED;

/// Reads the constructor keywords (a dict name -> value) through [`contract::ENV_PARAMS`].
pub fn env_config(d: Option<&Bound<'_, PyAny>>) -> PyResult<EnvConfig> {
    let mut c = EnvConfig::default();
    let Some(d) = d.filter(|d| !d.is_none()) else {
        return Ok(c);
    };
    let mut noise_len = None;
    for (k, v) in dict_arg("config", d)?.iter() {
        let name = key_str(&k)?;
        if let Some((_, why)) = contract::RETIRED_PARAMS.iter().find(|(n, _)| *n == name) {
            return Err(invalid(&name, *why));
        }
        let Some(p) = contract::env_param(&name) else {
            let valid: Vec<&str> = contract::ENV_PARAMS.iter().map(|p| p.name).collect();
            return Err(invalid(
                &name,
                format!("unknown argument; valid: {}", valid.join(", ")),
            ));
        };
        let value = to_value(p.name, &p.kind, &v)?;
        if let (Kind::Noise, Value::Floats(f)) = (&p.kind, &value) {
            noise_len = Some(f.len());
        }
        let optional = matches!(
            p.kind,
            Kind::OptInt { .. } | Kind::OptWeights(_) | Kind::OptFloat
        );
        if value != Value::None || optional {
            (p.set)(&mut c, &value);
        }
    }
    c.validate()?;
    // One std per observation entry: a list longer than the observation would be ignored in part.
    if let Some(n) = noise_len.filter(|n| *n != c.obs_dim()) {
        return Err(invalid(
            "obs_noise",
            format!(
                "{n} values given, but the observation has {} entries (observe_shift = {})",
                c.obs_dim(),
                c.observe_shift
            ),
        ));
    }
    Ok(c)
}

/// Reads the flat reset options of `task` through [`contract::reset_options_of`].
pub fn scenario_options_of(d: Option<&Bound<'_, PyAny>>, task: Task) -> PyResult<ScenarioOptions> {
    let mut o = ScenarioOptions::default();
    let Some(d) = d.filter(|d| !d.is_none()) else {
        return Ok(o);
    };
    for (k, v) in dict_arg("options", d)?.iter() {
        let key = key_str(&k)?;
        let Some(opt) = contract::reset_option_of(task, &key) else {
            return Err(unknown_option(&key, task));
        };
        set_reset_option(&mut o, opt, &v)?;
    }
    Ok(o)
}

/// Converts `v` to the kind of the reset option `opt` and stores it in `o` (`None` keeps what
/// `o` holds): the one reader of a reset option's value, the env's and the `Simulator`'s.
pub fn set_reset_option(
    o: &mut ScenarioOptions,
    opt: &contract::ResetOption,
    v: &Bound<'_, PyAny>,
) -> PyResult<()> {
    let value = to_value(&opt.display(), &opt.kind, v)?;
    if value != Value::None {
        (opt.set)(o, &value);
    }
    Ok(())
}

fn unknown_option(key: &str, task: Task) -> PyErr {
    let sections = contract::reset_sections();
    let keys_of = |sec: &str| -> Vec<&str> {
        contract::reset_options_of(task)
            .into_iter()
            .filter(|o| o.section == sec)
            .map(|o| o.key)
            .collect()
    };
    if sections.contains(&key) {
        return invalid(
            key,
            format!(
                "expected a dict with keys among {}",
                keys_of(key).join(", ")
            ),
        );
    }
    if let Some((sec, sub)) = key.split_once('.') {
        if sections.contains(&sec) {
            return invalid(
                key,
                format!(
                    "unknown key {sub:?} of options[{sec:?}]; valid: {}",
                    keys_of(sec).join(", ")
                ),
            );
        }
    }
    let mut top = keys_of("");
    top.extend(sections);
    invalid(
        key,
        format!("unknown option {key:?}; valid keys: {}", top.join(", ")),
    )
}

/// A resolved scenario as a flat dict (the Python layer nests it): the options of its task.
fn scenario_dict<'py>(py: Python<'py>, s: &Scenario) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let task = if s.attitude.is_some() {
        Task::Attitude
    } else {
        Task::Rate
    };
    for o in contract::reset_options_of(task) {
        d.set_item(o.flat, from_value(py, &(o.get)(s), false)?)?;
    }
    Ok(d)
}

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

/// The keys of [`AirState::NAMES`] and their masks as Python strings, made once.
fn air_keys(py: Python<'_>) -> &[(Py<PyString>, Py<PyString>); 7] {
    static KEYS: PyOnceLock<[(Py<PyString>, Py<PyString>); 7]> = PyOnceLock::new();
    KEYS.get_or_init(py, || {
        AirState::NAMES.map(|n| {
            (
                PyString::intern(py, n).unbind(),
                PyString::intern(py, &format!("_{n}")).unbind(),
            )
        })
    })
}

/// Puts the air-data scalars that the true record and the measured record share (the fields of
/// [`AirState`], keys [`AirState::NAMES`]): `value(k)` gives the k-th of [`AirState::values`],
/// a float or an array; `ones` the Gymnasium mask of a vector env.
fn put_air<'py, V: IntoPyObject<'py>>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    ones: Option<&[bool]>,
    value: impl Fn(usize) -> V,
) -> PyResult<()> {
    for (k, (key, mask)) in air_keys(py).iter().enumerate() {
        d.set_item(key.bind(py), value(k))?;
        if let Some(ones) = ones {
            d.set_item(mask.bind(py), PyArray1::<bool>::from_slice(py, ones))?;
        }
    }
    Ok(())
}

/// The reward-term names of [`REWARD_TERM_NAMES`] and their masks as Python strings, made once.
fn reward_term_keys(py: Python<'_>) -> &[(Py<PyString>, Py<PyString>); 5] {
    static KEYS: PyOnceLock<[(Py<PyString>, Py<PyString>); 5]> = PyOnceLock::new();
    KEYS.get_or_init(py, || {
        REWARD_TERM_NAMES.map(|n| {
            (
                PyString::intern(py, n).unbind(),
                PyString::intern(py, &format!("_{n}")).unbind(),
            )
        })
    })
}

/// The per-step `info` dict of a single env at `level` (with [`InfoLevel::Minimal`] only
/// `termination_reason`, when the episode ended).
fn record_dict<'py>(
    py: Python<'py>,
    r: &StepRecord,
    level: InfoLevel,
    attitude: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let no: Option<&[bool]> = None;
    if level == InfoLevel::Minimal {
        if let Some(reason) = r.termination {
            put!(py, d, no, "termination_reason", reason.as_str());
        }
        return Ok(d);
    }
    put!(py, d, no, "t", r.t);
    put!(py, d, no, "rate", PyArray1::from_slice(py, &r.rate));
    put!(py, d, no, "rate_ref", PyArray1::from_slice(py, &r.rate_ref));
    put!(
        py,
        d,
        no,
        "rate_error",
        PyArray1::from_slice(py, &r.rate_error)
    );
    put!(py, d, no, "shift", PyArray1::from_slice(py, &r.shift));
    let air = r.air.values();
    put_air(py, &d, no, |k| air[k])?;
    put!(
        py,
        d,
        no,
        "deflection",
        PyArray1::from_slice(py, &r.deflection)
    );
    let fault = PyDict::new(py);
    put!(py, fault, no, "kind", r.fault_kind.name());
    put!(py, fault, no, "surface", r.fault_surface.name());
    put!(py, fault, no, "active", r.fault_active);
    put!(py, d, no, "fault", fault);
    put!(
        py,
        d,
        no,
        "measured",
        measured_dict(py, &r.measured, attitude)?
    );
    let terms = PyDict::new(py);
    for ((k, _), v) in reward_term_keys(py).iter().zip(r.reward_terms.iter()) {
        terms.set_item(k.bind(py), *v)?;
    }
    put!(py, d, no, "reward_terms", terms);
    if attitude {
        put!(
            py,
            d,
            no,
            "angle_ref",
            PyArray1::from_slice(py, &r.angle_ref)
        );
        put!(
            py,
            d,
            no,
            "angle_error",
            PyArray1::from_slice(py, &r.angle_error)
        );
    }
    if let Some(reason) = r.termination {
        put!(py, d, no, "termination_reason", reason.as_str());
    }
    Ok(d)
}

/// `info["measured"]` of a single env: the measured rate, rate error and air data (and the
/// measured angle error on the attitude task).
fn measured_dict<'py>(
    py: Python<'py>,
    m: &crate::env::MeasuredRecord,
    attitude: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let no: Option<&[bool]> = None;
    let measured = PyDict::new(py);
    put!(py, measured, no, "rate", PyArray1::from_slice(py, &m.rate));
    put!(
        py,
        measured,
        no,
        "rate_error",
        PyArray1::from_slice(py, &m.rate_error)
    );
    let air = m.air.values();
    put_air(py, &measured, no, |k| air[k])?;
    if attitude {
        put!(
            py,
            measured,
            no,
            "angle_error",
            PyArray1::from_slice(py, &m.angle_error)
        );
    }
    Ok(measured)
}

/// What `Env.step` returns: (obs, reward, terminated, truncated, info).
type Step<'py> = (
    Bound<'py, PyArray1<f32>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);
/// What `EnvBatch.step` returns: (obs (n, dim), rewards, terminated, truncated), each (n,).
type BatchStep<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

/// The condition set of a `set_conditions` call (a name or a dict, as the keyword).
fn conditions_arg(v: &Bound<'_, PyAny>) -> PyResult<ConditionsSpec> {
    let value = to_value("conditions", &Kind::Conditions, v)?;
    contract::conditions_spec(&value).ok_or_else(|| {
        invalid(
            "conditions",
            "expected one of realistic, ideal, or a dict of condition fields; got None",
        )
    })
}

/// The `conditions` of a configuration as the keyword takes it (a name or the custom dict).
fn conditions_object<'py>(py: Python<'py>, c: &EnvConfig) -> PyResult<Bound<'py, PyAny>> {
    let p = contract::env_param("conditions")
        .ok_or_else(|| invalid("conditions", "no such keyword"))?;
    from_value(py, &(p.get)(c), false)
}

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

/// A seed: an integer in [0, 2⁶⁴ − 1], or `None`.
fn seed_arg(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    match v.filter(|v| !v.is_none()) {
        None => Ok(None),
        Some(v) => Ok(Some(integer("seed", v, 0, u64::MAX)?)),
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
        let cfg = env_config(config)?;
        let seed = seed_arg(seed)?.unwrap_or(0);
        let env = guard(|| HsvEnv::new(cfg, seed))?;
        Ok(Self {
            state: Mutex::new(EnvState {
                dim: cfg.obs_dim(),
                env,
                obs: [0.0; OBS_DIM_PRIVILEGED],
            }),
        })
    }

    /// Starts an episode: reseeds the generator if `seed` is given, resolves `options` (flat
    /// dict) and returns (obs, info) with info = record + `scenario` (flat).
    #[pyo3(signature = (seed=None, options=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        options: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let seed = seed_arg(seed)?;
        let mut st = self.lock()?;
        let opts = scenario_options_of(options, st.env.task())?;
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

    /// The resolved scenario (flat dict).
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

/// N environments stepped together in Rust. Not thread-safe (see [`PyEnv`]).
#[pyclass(name = "EnvBatch", module = "hsv_env._core", frozen)]
pub struct PyEnvBatch {
    batch: Mutex<HsvEnvBatch>,
}

fn matrix<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    n: usize,
    width: usize,
    mut fill: impl FnMut(usize, &mut [T]),
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let a = PyArray2::<T>::zeros(py, [n, width], false);
    // SAFETY: `a` was just created here and no other reference to it exists.
    let v = unsafe { a.as_slice_mut() }?;
    if width > 0 {
        for (i, row) in v.chunks_exact_mut(width).enumerate() {
            fill(i, row);
        }
    }
    Ok(a)
}

/// `info["termination_code"]` of a record: the index into `TERMINATION_REASONS`, or −1.
fn termination_code(r: &StepRecord) -> i8 {
    termination_code_of(r.termination)
}

/// The code of a termination reason: its index into `TERMINATION_REASONS`, or −1.
fn termination_code_of(t: Option<crate::physics::envelope::TerminationReason>) -> i8 {
    t.map_or(-1, |t| t.code() as i8)
}

/// The arrays of `EnvBatch.infos` (first axis = sub-env), filled in one pass over the records
/// (each record read once, whatever the number of keys). The float entries are rows of two fresh
/// blocks and the masks rows of a third: a row is a view (no allocation of its own), and no two
/// keys share an element, nor two calls a block.
struct InfoColumns<'py> {
    /// (20, n): t, the true air data ([`AirState::NAMES`] order), the measured air data, the
    /// reward terms.
    scalars: Bound<'py, PyArray2<f64>>,
    /// (7, n, 3): rate, rate_ref, rate_error, shift, deflection, measured rate, measured
    /// rate_error; (10, n, 3) on the attitude task, with the measured angle_error, angle_ref and
    /// angle_error.
    triples: Bound<'py, numpy::PyArray3<f64>>,
    /// Whether the records are the attitude task's (its three angle keys).
    attitude: bool,
    fault_kind: Vec<Py<PyAny>>,
    fault_surface: Vec<Py<PyAny>>,
    fault_active: Bound<'py, PyArray1<bool>>,
    termination_code: Bound<'py, PyArray1<i8>>,
}

/// Rows of [`InfoColumns::scalars`].
const INFO_T: usize = 0;
const INFO_AIR: usize = 1;
const INFO_MEASURED_AIR: usize = INFO_AIR + 7;
const INFO_TERMS: usize = INFO_MEASURED_AIR + 7;
const INFO_SCALARS: usize = INFO_TERMS + 5;
/// Keys of `EnvBatch.infos` with a Gymnasium mask: t, 5 triples, 7 air data, the fault's
/// kind, surface and active, fault, the measured rate, rate_error, 7 air data, measured, 5
/// reward terms, reward_terms, termination_code.
const INFO_MASKS: usize = 1 + 5 + 7 + 4 + 2 + 7 + 1 + 5 + 1 + 1;
/// The attitude task's keys beside them: angle_ref, angle_error, the measured angle_error.
const INFO_ATTITUDE_KEYS: usize = 3;

/// The fault kind and surface names as Python strings, made once (indexed by the enums).
type FaultNames = ([Py<PyString>; 4], [Py<PyString>; 3]);

fn fault_names(py: Python<'_>) -> &FaultNames {
    static NAMES: PyOnceLock<FaultNames> = PyOnceLock::new();
    NAMES.get_or_init(py, || {
        (
            crate::physics::fault::FaultKind::NAMES.map(|n| PyString::intern(py, n).unbind()),
            crate::physics::fault::Surface::NAMES.map(|n| PyString::intern(py, n).unbind()),
        )
    })
}

/// Hands out the rows of a fresh block, in order, as views.
struct Rows<'py> {
    block: Bound<'py, PyAny>,
    next: usize,
}

impl<'py> Rows<'py> {
    fn new<A>(block: Bound<'py, A>) -> Self {
        Self {
            block: block.into_any(),
            next: 0,
        }
    }

    fn take(&mut self) -> PyResult<Bound<'py, PyAny>> {
        self.next += 1;
        self.block.get_item(self.next - 1)
    }
}

impl<'py> InfoColumns<'py> {
    fn new(py: Python<'py>, n: usize, attitude: bool) -> Self {
        let rows = if attitude { 7 + INFO_ATTITUDE_KEYS } else { 7 };
        Self {
            scalars: PyArray2::<f64>::zeros(py, [INFO_SCALARS, n], false),
            triples: numpy::PyArray3::<f64>::zeros(py, [rows, n, 3], false),
            attitude,
            fault_kind: Vec::with_capacity(n),
            fault_surface: Vec::with_capacity(n),
            fault_active: PyArray1::<bool>::zeros(py, n, false),
            termination_code: PyArray1::<i8>::zeros(py, n, false),
        }
    }

    fn fill(&mut self, py: Python<'py>, records: &[&StepRecord]) -> PyResult<()> {
        let n = records.len();
        // SAFETY: every array was just created by `new` and nothing else refers to it yet.
        let (scalars, triples, active, code) = unsafe {
            (
                self.scalars.as_slice_mut()?,
                self.triples.as_slice_mut()?,
                self.fault_active.as_slice_mut()?,
                self.termination_code.as_slice_mut()?,
            )
        };
        let (kinds, surfaces) = fault_names(py);
        for (i, r) in records.iter().enumerate() {
            let m = &r.measured;
            let three = [
                r.rate,
                r.rate_ref,
                r.rate_error,
                r.shift,
                r.deflection,
                m.rate,
                m.rate_error,
            ];
            for (k, v) in three.iter().enumerate() {
                triples[(k * n + i) * 3..(k * n + i) * 3 + 3].copy_from_slice(v);
            }
            if self.attitude {
                for (j, v) in [m.angle_error, r.angle_ref, r.angle_error]
                    .iter()
                    .enumerate()
                {
                    let k = 7 + j;
                    triples[(k * n + i) * 3..(k * n + i) * 3 + 3].copy_from_slice(v);
                }
            }
            scalars[INFO_T * n + i] = r.t;
            for (k, v) in r.air.values().into_iter().enumerate() {
                scalars[(INFO_AIR + k) * n + i] = v;
            }
            for (k, v) in m.air.values().into_iter().enumerate() {
                scalars[(INFO_MEASURED_AIR + k) * n + i] = v;
            }
            for (k, v) in r.reward_terms.into_iter().enumerate() {
                scalars[(INFO_TERMS + k) * n + i] = v;
            }
            self.fault_kind
                .push(kinds[r.fault_kind as usize].clone_ref(py).into_any());
            self.fault_surface
                .push(surfaces[r.fault_surface as usize].clone_ref(py).into_any());
            active[i] = r.fault_active;
            code[i] = termination_code(r);
        }
        Ok(())
    }

    /// The dict of `EnvBatch.infos` (with Gymnasium's masks if `masks`).
    fn into_dict(self, py: Python<'py>, masks: bool) -> PyResult<Bound<'py, PyDict>> {
        let n = self.fault_kind.len();
        let extra = if self.attitude { INFO_ATTITUDE_KEYS } else { 0 };
        let mut ones = if masks {
            let block = PyArray2::<bool>::zeros(py, [INFO_MASKS + extra, n], false);
            // SAFETY: just created; nothing else refers to it.
            unsafe { block.as_slice_mut() }?.fill(true);
            Some(Rows::new(block))
        } else {
            None
        };
        // d[key] = value and, with masks, d["_" + key] = the next row of the mask block
        macro_rules! set {
            ($d:expr, $key:expr, $mask:expr, $value:expr) => {{
                $d.set_item($key, $value)?;
                if let Some(ones) = ones.as_mut() {
                    $d.set_item($mask, ones.take()?)?;
                }
            }};
        }
        macro_rules! put {
            ($d:expr, $key:literal, $value:expr) => {
                set!(
                    $d,
                    pyo3::intern!(py, $key),
                    pyo3::intern!(py, concat!("_", $key)),
                    $value
                )
            };
        }
        let mut scalars = Rows::new(self.scalars);
        let mut triples = Rows::new(self.triples);
        let d = PyDict::new(py);
        put!(d, "t", scalars.take()?);
        put!(d, "rate", triples.take()?);
        put!(d, "rate_ref", triples.take()?);
        put!(d, "rate_error", triples.take()?);
        put!(d, "shift", triples.take()?);
        put!(d, "deflection", triples.take()?);
        for (key, mask) in air_keys(py) {
            set!(d, key.bind(py), mask.bind(py), scalars.take()?);
        }
        let fault = PyDict::new(py);
        put!(fault, "kind", PyArray1::from_vec(py, self.fault_kind));
        put!(fault, "surface", PyArray1::from_vec(py, self.fault_surface));
        put!(fault, "active", self.fault_active);
        put!(d, "fault", fault);
        // the measured state (what the observation is built from), as a dict of arrays
        let measured = PyDict::new(py);
        put!(measured, "rate", triples.take()?);
        put!(measured, "rate_error", triples.take()?);
        for (key, mask) in air_keys(py) {
            set!(measured, key.bind(py), mask.bind(py), scalars.take()?);
        }
        if self.attitude {
            put!(measured, "angle_error", triples.take()?);
        }
        put!(d, "measured", measured);
        let terms = PyDict::new(py);
        for (key, mask) in reward_term_keys(py) {
            set!(terms, key.bind(py), mask.bind(py), scalars.take()?);
        }
        put!(d, "reward_terms", terms);
        if self.attitude {
            put!(d, "angle_ref", triples.take()?);
            put!(d, "angle_error", triples.take()?);
        }
        put!(d, "termination_code", self.termination_code);
        debug_assert_eq!(scalars.next, INFO_SCALARS);
        debug_assert!(ones.is_none_or(|o| o.next == INFO_MASKS + extra));
        Ok(d)
    }
}

/// Names of the autoreset modes the batch supports (Gymnasium `AutoresetMode` values).
pub const AUTORESET_MODES: [&str; 2] = ["NextStep", "SameStep"];

impl PyEnvBatch {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, HsvEnvBatch>> {
        lock(&self.batch, "env")
    }

    /// The batch, locked (for the planner of `planner.rs`).
    pub(super) fn lock_batch(&self) -> PyResult<std::sync::MutexGuard<'_, HsvEnvBatch>> {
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
        let cfg = env_config(config)?;
        let n = match num_envs.filter(|v| !v.is_none()) {
            Some(v) => integer("num_envs", v, 1, contract::MAX_BATCH_SIZE)? as usize,
            None => 1,
        };
        let seed = seed_arg(seed)?.unwrap_or(0);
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

    /// Resets every sub-env (sub-env i seeded with seed + i) with the same flat options.
    #[pyo3(signature = (seed=None, options=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        options: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let seed = seed_arg(seed)?;
        let mut b = self.lock()?;
        let opts = scenario_options_of(options, batch_task(&b))?;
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

    /// Resets sub-env i with the flat options `options[i]` (one dict per sub-env).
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
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, super::convert::BoolArray<'py>)> {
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

    /// The resolved scenario of sub-env i (flat dict).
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
