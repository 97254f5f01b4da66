//! `_core.Controller` and `_core.ControllerBatch`: the sliding-mode baselines
//! (`crate::controllers`) on float32 observations. The batch form releases the GIL.

use std::sync::Mutex;

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use super::convert::{dict_arg, guard, guard_detached, integer, invalid, lock, real};
use crate::controllers::{self, PlantTruth, RateController, TRUTH_DIM};
use crate::env::contract::MAX_BATCH_SIZE;
use crate::observation::{OBS_DIM, OBS_DIM_PRIVILEGED};

fn check_dim(dim: usize) -> PyResult<()> {
    if dim != OBS_DIM && dim != OBS_DIM_PRIVILEGED {
        return Err(invalid(
            "obs",
            format!("expected {OBS_DIM} or {OBS_DIM_PRIVILEGED} entries, got {dim}"),
        ));
    }
    Ok(())
}

/// The gain preset named by `preset` (`None`: the default, realistic).
fn preset_arg(preset: Option<&Bound<'_, PyAny>>) -> PyResult<controllers::Preset> {
    match preset.filter(|p| !p.is_none()) {
        None => Ok(controllers::Preset::default()),
        Some(p) => {
            let name: String = p.extract().map_err(|_| {
                invalid(
                    "preset",
                    format!("expected a str (realistic or ideal), got {p}"),
                )
            })?;
            guard(|| controllers::Preset::parse(&name))
        }
    }
}

fn build(
    name: &str,
    gains: Option<&Bound<'_, PyAny>>,
    preset: controllers::Preset,
) -> PyResult<Box<dyn RateController>> {
    let mut c = guard(|| controllers::make_preset(name, preset))?;
    if let Some(g) = gains.filter(|g| !g.is_none()) {
        for (k, v) in dict_arg("gains", g)?.iter() {
            let key: String = k.extract()?;
            let value = real(&key, &v)?;
            guard(|| c.set_gain(&key, value))?;
        }
    }
    Ok(c)
}

fn pairs<'py>(py: Python<'py>, v: Vec<(&'static str, f64)>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, x) in v {
        d.set_item(k, x)?;
    }
    Ok(d)
}

/// One sliding-mode controller. Not thread-safe: a call while another thread uses it raises
/// `HSVError`.
#[pyclass(name = "Controller", module = "hsv_env._core", frozen)]
pub struct PyController {
    pub(super) inner: Mutex<Box<dyn RateController>>,
}

impl PyController {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Box<dyn RateController>>> {
        lock(&self.inner, "controller")
    }
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (name, gains=None, preset=None))]
    fn new(
        name: &Bound<'_, PyAny>,
        gains: Option<&Bound<'_, PyAny>>,
        preset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let name = controller_name(name)?;
        let preset = preset_arg(preset)?;
        Ok(Self {
            inner: Mutex::new(build(&name, gains, preset)?),
        })
    }

    /// Pickling: the name and the exact state (gains, integrals, weights, observer) as bytes.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<super::convert::Reduced<'py>> {
        let c = self.lock()?;
        let state = (c.name(), PyBytes::new(py, &c.save()))
            .into_pyobject(py)?
            .into_any();
        Ok((super::restore_fn(py)?, ("Controller", state)))
    }

    fn __copy__(&self) -> PyResult<Self> {
        Ok(Self {
            inner: Mutex::new(self.lock()?.box_clone()),
        })
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.__copy__()
    }

    #[getter]
    fn name(&self) -> PyResult<&'static str> {
        Ok(self.lock()?.name())
    }

    fn reset(&self) -> PyResult<()> {
        self.lock()?.reset();
        Ok(())
    }

    /// Normalised action (3,) float64 for one float32 observation; the oracle also takes the
    /// plant's `truth` ((`TRUTH_DIM`,) float64, `Env.truth()`) for this step.
    #[pyo3(signature = (obs, truth=None))]
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
        truth: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let o = obs.as_slice()?;
        check_dim(o.len())?;
        let mut inner = self.lock()?;
        if let Some(t) = truth {
            let v = t.as_slice()?;
            let t = guard(|| PlantTruth::from_slice(v))?;
            guard(|| inner.set_truth(&t))?;
        }
        let u = guard(|| Ok(controllers::act_row(&mut **inner, o)))?;
        Ok(PyArray1::from_slice(py, u.as_slice()))
    }

    fn set_gain(&self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let value = real(key, value)?;
        let mut inner = self.lock()?;
        guard(|| inner.set_gain(key, value))
    }

    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        pairs(py, self.lock()?.gains())
    }

    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        pairs(py, self.lock()?.diagnostics())
    }
}

fn controller_name(name: &Bound<'_, PyAny>) -> PyResult<String> {
    match name.extract::<String>() {
        Ok(s) => Ok(s),
        Err(_) => Err(invalid(
            "controller",
            format!(
                "expected one of {}, got {}",
                controllers::CONTROLLER_NAMES.join(", "),
                name.repr()?
            ),
        )),
    }
}

/// n controllers of one kind, one per sub-env (n ≤ `MAX_BATCH_SIZE`). Not thread-safe.
#[pyclass(name = "ControllerBatch", module = "hsv_env._core", frozen)]
pub struct PyControllerBatch {
    pub(super) inner: Mutex<Vec<Box<dyn RateController>>>,
}

impl PyControllerBatch {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Vec<Box<dyn RateController>>>> {
        lock(&self.inner, "controller batch")
    }
}

#[pymethods]
impl PyControllerBatch {
    #[new]
    #[pyo3(signature = (name, n, gains=None, preset=None))]
    fn new(
        name: &Bound<'_, PyAny>,
        n: &Bound<'_, PyAny>,
        gains: Option<&Bound<'_, PyAny>>,
        preset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let name = controller_name(name)?;
        let preset = preset_arg(preset)?;
        let n = integer("n", n, 1, MAX_BATCH_SIZE)? as usize;
        let mut inner = Vec::with_capacity(n);
        for _ in 0..n {
            inner.push(build(&name, gains, preset)?);
        }
        Ok(Self {
            inner: Mutex::new(inner),
        })
    }

    /// Pickling: the name and the exact state of every controller as bytes.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<super::convert::Reduced<'py>> {
        let c = self.lock()?;
        let name = c.first().map(|c| c.name()).unwrap_or("tsmc");
        let states: Vec<Bound<'py, PyBytes>> =
            c.iter().map(|c| PyBytes::new(py, &c.save())).collect();
        let state = (name, states).into_pyobject(py)?.into_any();
        Ok((super::restore_fn(py)?, ("ControllerBatch", state)))
    }

    fn __copy__(&self) -> PyResult<Self> {
        Ok(Self {
            inner: Mutex::new(self.lock()?.iter().map(|c| c.box_clone()).collect()),
        })
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.__copy__()
    }

    fn __len__(&self) -> PyResult<usize> {
        Ok(self.lock()?.len())
    }

    fn reset(&self) -> PyResult<()> {
        self.lock()?.iter_mut().for_each(|c| c.reset());
        Ok(())
    }

    /// Actions (n, 3) float64 for observations (n, dim) float32; the oracle also takes the
    /// plants' `truth` ((n, `TRUTH_DIM`) float64, `EnvBatch.truth()`) for this step. Releases
    /// the GIL.
    #[pyo3(signature = (obs, truth=None))]
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
        truth: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let shape = obs.shape().to_vec();
        let mut ctrls = self.lock()?;
        let n = ctrls.len();
        if shape[0] != n {
            return Err(invalid(
                "obs",
                format!("expected {n} rows, got shape {shape:?}"),
            ));
        }
        check_dim(shape[1])?;
        if let Some(t) = truth {
            if t.shape() != [n, TRUTH_DIM] {
                return Err(invalid(
                    "truth",
                    format!("expected shape ({n}, {TRUTH_DIM}), got {:?}", t.shape()),
                ));
            }
            let rows = t.as_slice()?;
            let truths = rows
                .chunks(TRUTH_DIM)
                .map(|r| guard(|| PlantTruth::from_slice(r)))
                .collect::<PyResult<Vec<_>>>()?;
            for (c, t) in ctrls.iter_mut().zip(&truths) {
                guard(|| c.set_truth(t))?;
            }
        }
        let o = obs.as_slice()?;
        let mut out = vec![0.0f64; n * 3];
        let c = &mut *ctrls;
        let dim = shape[1];
        guard_detached(py, || controllers::act_batch(c, o, dim, &mut out))?;
        PyArray1::from_vec(py, out).reshape([n, 3])
    }

    fn diagnostics<'py>(
        &self,
        py: Python<'py>,
        i: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let ctrls = self.lock()?;
        let last = ctrls.len().saturating_sub(1) as u64;
        let i = integer("i", i, 0, last)? as usize;
        let d = ctrls
            .get(i)
            .ok_or_else(|| invalid("i", "the batch is empty"))?
            .diagnostics();
        pairs(py, d)
    }
}

/// A controller of kind `name` restored from `state` (bytes of `RateController::save`).
/// The restored controller is checked as [`controllers::check_consistent`] does.
pub fn restore_controller(name: &str, state: &[u8]) -> PyResult<Box<dyn RateController>> {
    guard(|| {
        let mut c = controllers::make(name)?;
        c.load(state)?;
        controllers::check_consistent(&*c).map_err(|e| {
            crate::error::SimError::invalid("state", format!("inconsistent snapshot: {e}"))
        })?;
        Ok(c)
    })
}

/// Normalised actions (n, 3) float64 that realise the angular-acceleration commands `nu`
/// ((n, 3) float64, rad/s²) through the nominal model at the observations `obs` ((n, dim)
/// float32): clip(G⁻¹ (ν − f) / 20°, −1, 1) (docs/controllers.md, "Angular-acceleration
/// actions"). Releases the GIL.
#[pyfunction]
pub fn nominal_inversion<'py>(
    py: Python<'py>,
    obs: PyReadonlyArray2<'py, f32>,
    nu: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (n, dim) = (obs.shape()[0], obs.shape()[1]);
    check_dim(dim)?;
    if nu.shape() != [n, 3] {
        return Err(invalid(
            "nu",
            format!("expected shape ({n}, 3), got {:?}", nu.shape()),
        ));
    }
    let o = obs.as_slice()?;
    let v = nu.as_slice()?;
    let mut out = vec![0.0f64; n * 3];
    guard_detached(py, || controllers::invert_batch(o, dim, v, &mut out))?;
    PyArray1::from_vec(py, out).reshape([n, 3])
}

/// f (n, 3) and G (n, 3, 3) of the nominal model at n observations.
type ModelBatch<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, numpy::PyArray3<f64>>);

/// (f (n, 3) rad/s², G (n, 3, 3) rad/s² per rad) of the nominal model at the observations
/// `obs` ((n, dim) float32), as the baselines evaluate it; NaN rows where it is not finite.
#[pyfunction]
pub fn nominal_model_batch<'py>(
    py: Python<'py>,
    obs: PyReadonlyArray2<'py, f32>,
) -> PyResult<ModelBatch<'py>> {
    let (n, dim) = (obs.shape()[0], obs.shape()[1]);
    check_dim(dim)?;
    let o = obs.as_slice()?;
    let mut f = vec![0.0f64; n * 3];
    let mut g = vec![0.0f64; n * 9];
    guard_detached(py, || controllers::model_batch(o, dim, &mut f, &mut g))?;
    Ok((
        PyArray1::from_vec(py, f).reshape([n, 3])?,
        PyArray1::from_vec(py, g).reshape([n, 3, 3])?,
    ))
}
