//! Error mapping, panic guard and dict helpers shared by the bindings.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};

use numpy::{PyArray1, PyArray2};

use crate::error::SimError;

/// (f, G) of the nominal affine rate model as numpy arrays.
pub type AffineModel<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);
/// A boolean numpy vector.
pub type BoolArray<'py> = Bound<'py, PyArray1<bool>>;

fn error_class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyType>> {
    let module = py.import("hsv_env.errors")?;
    Ok(module.getattr(name)?.cast_into::<PyType>()?)
}

/// A `SimError` as the matching `hsv_env.errors` exception.
pub fn to_pyerr(py: Python<'_>, e: SimError) -> PyErr {
    let (class, msg) = match &e {
        SimError::InvalidInput { .. } => ("InvalidInputError", e.to_string()),
        SimError::Numerical { .. } => ("NumericalError", e.to_string()),
    };
    match error_class(py, class) {
        Ok(cls) => PyErr::from_type(cls, msg),
        Err(err) => err,
    }
}

/// Runs `f`, turning a `SimError` into its exception and a panic into `InternalError`.
pub fn guard<T>(py: Python<'_>, f: impl FnOnce() -> Result<T, SimError>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_pyerr(py, e)),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(match error_class(py, "InternalError") {
                Ok(cls) => PyErr::from_type(cls, format!("internal error (bug): {msg}")),
                Err(_) => PyRuntimeError::new_err(msg),
            })
        }
    }
}

/// Strict reader of a flat options dict: every key must be consumed.
pub struct Keys<'a, 'py> {
    dict: &'a Bound<'py, PyDict>,
    seen: Vec<String>,
}

impl<'a, 'py> Keys<'a, 'py> {
    pub fn new(dict: &'a Bound<'py, PyDict>) -> Self {
        Self {
            dict,
            seen: Vec::new(),
        }
    }

    fn item(&mut self, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.seen.push(key.to_string());
        Ok(self.dict.get_item(key)?.filter(|v| !v.is_none()))
    }

    fn wrong(&self, key: &str, what: &str, e: PyErr) -> PyErr {
        let py = self.dict.py();
        to_pyerr(py, SimError::invalid(key, format!("expected {what}: {e}")))
    }

    pub fn f64(&mut self, key: &str) -> PyResult<Option<f64>> {
        match self.item(key)? {
            None => Ok(None),
            Some(v) => v
                .extract::<f64>()
                .map(Some)
                .map_err(|e| self.wrong(key, "a float", e)),
        }
    }

    pub fn u64(&mut self, key: &str) -> PyResult<Option<u64>> {
        match self.item(key)? {
            None => Ok(None),
            Some(v) => v
                .extract::<u64>()
                .map(Some)
                .map_err(|e| self.wrong(key, "a non-negative int", e)),
        }
    }

    pub fn bool(&mut self, key: &str) -> PyResult<Option<bool>> {
        match self.item(key)? {
            None => Ok(None),
            Some(v) => v
                .extract::<bool>()
                .map(Some)
                .map_err(|e| self.wrong(key, "a bool", e)),
        }
    }

    pub fn string(&mut self, key: &str) -> PyResult<Option<String>> {
        match self.item(key)? {
            None => Ok(None),
            Some(v) => v
                .extract::<String>()
                .map(Some)
                .map_err(|e| self.wrong(key, "a str", e)),
        }
    }

    pub fn array<const N: usize>(&mut self, key: &str) -> PyResult<Option<[f64; N]>> {
        match self.item(key)? {
            None => Ok(None),
            Some(v) => {
                let vals: Vec<f64> = v
                    .extract()
                    .map_err(|e| self.wrong(key, "a sequence of floats", e))?;
                let arr: [f64; N] = vals.try_into().map_err(|v: Vec<f64>| {
                    to_pyerr(
                        self.dict.py(),
                        SimError::invalid(key, format!("expected {N} values, got {}", v.len())),
                    )
                })?;
                Ok(Some(arr))
            }
        }
    }

    pub fn finish(self) -> PyResult<()> {
        for k in self.dict.keys() {
            let k: String = k.extract()?;
            if !self.seen.contains(&k) {
                return Err(to_pyerr(
                    self.dict.py(),
                    SimError::invalid(k.clone(), format!("unknown key {k:?} (core)")),
                ));
            }
        }
        Ok(())
    }
}

/// (f, G) as numpy arrays.
pub fn affine_model<'py>(
    py: Python<'py>,
    f: &nalgebra::Vector3<f64>,
    g: &nalgebra::Matrix3<f64>,
) -> PyResult<AffineModel<'py>> {
    let rows: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| g[(i, j)]).collect())
        .collect();
    Ok((
        PyArray1::from_slice(py, f.as_slice()),
        PyArray2::from_vec2(py, &rows)?,
    ))
}
