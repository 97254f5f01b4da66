//! Exceptions, the panic guard, the object lock and the value conversions shared by the bindings.
//!
//! The exception classes are created once, here (`HSVError` by pyo3's `create_exception!`, the
//! three subclasses with their second base `ValueError`/`RuntimeError`); `hsv_env.errors`
//! re-exports them. `impl From<SimError> for PyErr` lets the bindings use `?`. Every call into
//! the core goes through [`catch`]: a panic becomes `InternalError` by that one path, the batch
//! steps (which release the GIL) included.

use std::sync::{Mutex, MutexGuard, TryLockError};

use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyList, PyMapping, PyString, PyTuple, PyType};

use numpy::prelude::*;
use numpy::{PyArray1, PyArray2, PyArrayDescrMethods, PyUntypedArray};

use crate::env::conditions::{ConditionSet, Conditions};
use crate::env::contract::{self, Kind, Value};
use crate::error::SimError;

pyo3::create_exception!(
    hsv_env.errors,
    HSVError,
    PyException,
    "Base class of every hsv_env error."
);

/// (InvalidInputError, NumericalError, InternalError), created once.
static SUBCLASSES: PyOnceLock<[Py<PyType>; 3]> = PyOnceLock::new();

const SUBCLASS_SPECS: [(&str, &str); 3] = [
    (
        "InvalidInputError",
        "Bad input: out of range, wrong type or shape, unknown key. The state is unchanged.",
    ),
    (
        "NumericalError",
        "A numerical procedure (e.g. trim) failed, or an input would make the state non-finite.",
    ),
    (
        "InternalError",
        "A bug: an internal invariant failed (a caught Rust panic). Please report it.",
    ),
];

fn subclasses(py: Python<'_>) -> PyResult<&[Py<PyType>; 3]> {
    SUBCLASSES.get_or_try_init(py, || {
        let make = |i: usize, second: Bound<'_, PyType>| -> PyResult<Py<PyType>> {
            let (name, doc) = SUBCLASS_SPECS[i];
            let dict = PyDict::new(py);
            dict.set_item("__module__", "hsv_env.errors")?;
            dict.set_item("__doc__", doc)?;
            let bases = PyTuple::new(py, [py.get_type::<HSVError>(), second])?;
            Ok(py
                .get_type::<PyType>()
                .call1((name, bases, dict))?
                .cast_into::<PyType>()?
                .unbind())
        };
        Ok([
            make(0, py.get_type::<PyValueError>())?,
            make(1, py.get_type::<PyRuntimeError>())?,
            make(2, py.get_type::<PyRuntimeError>())?,
        ])
    })
}

/// Adds `HSVError` and its three subclasses to the module.
pub fn add_exceptions(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("HSVError", py.get_type::<HSVError>())?;
    for (cls, (name, _)) in subclasses(py)?.iter().zip(SUBCLASS_SPECS) {
        m.add(name, cls.bind(py))?;
    }
    Ok(())
}

fn raise(i: usize, msg: String) -> PyErr {
    Python::attach(|py| match subclasses(py) {
        Ok(c) => PyErr::from_type(c[i].bind(py).clone(), msg),
        Err(e) => e,
    })
}

impl From<SimError> for PyErr {
    fn from(e: SimError) -> PyErr {
        match &e {
            SimError::InvalidInput { .. } => raise(0, e.to_string()),
            SimError::Numerical { .. } => raise(1, e.to_string()),
        }
    }
}

/// An `InvalidInputError` for `field`.
pub fn invalid(field: &str, message: impl Into<String>) -> PyErr {
    SimError::invalid(field, message).into()
}

/// Runs `f`, turning a panic into its message.
pub fn catch<T>(f: impl FnOnce() -> Result<T, SimError>) -> Result<Result<T, SimError>, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|panic| {
        panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into())
    })
}

/// The result of [`catch`] as a Python result: `SimError` → its class, panic → `InternalError`.
pub fn finish<T>(r: Result<Result<T, SimError>, String>) -> PyResult<T> {
    match r {
        Ok(v) => v.map_err(PyErr::from),
        Err(msg) => Err(raise(2, format!("internal error (bug): {msg}"))),
    }
}

/// [`catch`] then [`finish`]: the one guard of every call into the core.
pub fn guard<T>(f: impl FnOnce() -> Result<T, SimError>) -> PyResult<T> {
    finish(catch(f))
}

/// [`guard`] with the GIL released (batch steps).
pub fn guard_detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, SimError> + Send,
) -> PyResult<T> {
    finish(py.detach(|| catch(f)))
}

/// Locks the state of a binding object; another thread using it at the same time gets an
/// `HSVError` (objects are not thread-safe) instead of blocking or a borrow error.
pub fn lock<'a, T>(m: &'a Mutex<T>, what: &str) -> PyResult<MutexGuard<'a, T>> {
    match m.try_lock() {
        Ok(g) => Ok(g),
        Err(TryLockError::Poisoned(p)) => Ok(p.into_inner()),
        Err(TryLockError::WouldBlock) => Err(HSVError::new_err(format!(
            "this {what} is in use by another thread: an {what} is not thread-safe; give each \
             thread its own"
        ))),
    }
}

// -- values -----------------------------------------------------------------------------------

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

fn is_boolish(v: &Bound<'_, PyAny>) -> bool {
    v.is_instance_of::<PyBool>() || type_name(v) == "bool_" || type_name(v) == "bool"
}

/// A real number: int or float (numpy scalars included), not bool, str or complex.
pub fn real(name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    if let Ok(f) = v.cast_exact::<PyFloat>() {
        return Ok(f.value());
    }
    let bad = || {
        invalid(
            name,
            format!(
                "expected a real number, got {} {}",
                type_name(v),
                v.repr().map(|r| r.to_string()).unwrap_or_default()
            ),
        )
    };
    // A numpy array (0-d included) is not a number: np.array(True) or np.array("1.5") would
    // otherwise convert through __float__.
    if is_boolish(v)
        || v.is_instance_of::<PyString>()
        || type_name(v).contains("complex")
        || v.cast::<PyUntypedArray>().is_ok()
    {
        return Err(bad());
    }
    v.extract::<f64>().map_err(|_| bad())
}

/// An integer in [min, max]: int or numpy integer, not bool or float.
pub fn integer(name: &str, v: &Bound<'_, PyAny>, min: u64, max: u64) -> PyResult<u64> {
    let range = || format!("an integer in [{min}, {max}]");
    if is_boolish(v)
        || v.is_instance_of::<PyFloat>()
        || v.cast::<PyUntypedArray>().is_ok()
        || !v.hasattr("__index__")?
    {
        return Err(invalid(
            name,
            format!("expected {}, got {} {}", range(), type_name(v), v.repr()?),
        ));
    }
    let big: i128 = match v
        .call_method0("__index__")
        .and_then(|x| x.extract::<i128>())
    {
        Ok(n) => n,
        Err(_) => {
            return Err(invalid(
                name,
                format!("expected {}, got {}", range(), v.repr()?),
            ))
        }
    };
    if big < min as i128 || big > max as i128 {
        return Err(invalid(name, format!("expected {}, got {big}", range())));
    }
    Ok(big as u64)
}

/// The items of an ordered sequence (list, tuple or array), or an error saying `want`: a set has
/// no order; bytes, bytearray, str and range are not vectors.
fn sequence_items<'py>(
    name: &str,
    v: &Bound<'py, PyAny>,
    want: &str,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let is_array = v.cast::<PyUntypedArray>().is_ok();
    if !(v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() || is_array) {
        return Err(invalid(
            name,
            format!("expected {want}, got {} {}", type_name(v), v.repr()?),
        ));
    }
    v.try_iter()?
        .collect::<PyResult<_>>()
        .map_err(|_| invalid(name, format!("expected {want}")))
}

/// A flat sequence of reals (list, tuple or 1-D array), of length `n` if given.
pub fn reals(name: &str, v: &Bound<'_, PyAny>, n: Option<usize>) -> PyResult<Vec<f64>> {
    let want = || match n {
        Some(n) => format!("a flat sequence of {n} real numbers"),
        None => "a flat sequence of real numbers".into(),
    };
    if let Ok(arr) = v.cast::<PyUntypedArray>() {
        if arr.ndim() != 1 {
            return Err(invalid(
                name,
                format!(
                    "expected {}, got an array of shape {:?}",
                    want(),
                    arr.shape()
                ),
            ));
        }
    }
    let items = sequence_items(name, v, &want())?;
    if let Some(n) = n {
        if items.len() != n {
            return Err(invalid(
                name,
                format!("expected {n} values, got {}", items.len()),
            ));
        }
    }
    items
        .iter()
        .enumerate()
        .map(|(i, x)| real(&format!("{name}[{i}]"), x))
        .collect()
}

/// A Python value as a [`Value`] of `kind` (`None` → [`Value::None`] for every kind).
pub fn to_value(name: &str, kind: &Kind, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::None);
    }
    Ok(match kind {
        Kind::Bool => Value::Bool(boolean(name, v)?),
        Kind::Float | Kind::OptFloat => Value::Float(real(name, v)?),
        Kind::Int { min, max } | Kind::OptInt { min, max } => {
            Value::Int(integer(name, v, *min, *max)?)
        }
        Kind::Choice(names) => Value::Str(choice(name, v, names)?),
        Kind::Floats(n) => Value::Floats(reals(name, v, Some(*n))?),
        Kind::IntRange { min, max } => int_range(name, v, *min, *max)?,
        Kind::Weights(names) | Kind::OptWeights(names) => weights(name, v, names)?,
        Kind::Noise => noise(name, v)?,
        Kind::Map(keys) => named_reals(name, v, keys)?,
        Kind::Bins { max } => Value::Bins(bins(name, v, *max)?),
        Kind::Conditions => conditions(name, v)?,
    })
}

/// A bool (`True`/`False` or a NumPy bool) of [`Kind::Bool`].
fn boolean(name: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    if !is_boolish(v) {
        return Err(invalid(
            name,
            format!("expected a bool, got {} {}", type_name(v), v.repr()?),
        ));
    }
    v.is_truthy()
}

/// One of `names` ([`Kind::Choice`]).
fn choice(name: &str, v: &Bound<'_, PyAny>, names: &[&str]) -> PyResult<String> {
    let s: Option<String> = v.extract().ok();
    match s {
        Some(s) if names.contains(&s.as_str()) => Ok(s),
        _ => Err(invalid(
            name,
            format!("{} is not one of {}", v.repr()?, names.join(", ")),
        )),
    }
}

/// An ordered pair (low, high) of integers in [min, max], low ≤ high ([`Kind::IntRange`]).
fn int_range(name: &str, v: &Bound<'_, PyAny>, min: u64, max: u64) -> PyResult<Value> {
    let bad = || {
        invalid(
            name,
            format!(
                "expected (low, high) integers with {min} <= low <= high <= {max}, got {}",
                v.repr().map(|r| r.to_string()).unwrap_or_default()
            ),
        )
    };
    // an ordered pair only: a set ({5, 3}) has no order to take (low, high) from
    let items = sequence_items(name, v, "(low, high)").map_err(|_| bad())?;
    if items.len() != 2 {
        return Err(bad());
    }
    let lo = integer(&format!("{name}[0]"), &items[0], min, max)?;
    let hi = integer(&format!("{name}[1]"), &items[1], min, max)?;
    if lo > hi {
        return Err(bad());
    }
    Ok(Value::Ints(vec![lo, hi]))
}

/// Weights over `names` ([`Kind::Weights`]): a dict `{name: w}` (missing names weigh 0) or a
/// sequence in order.
fn weights(name: &str, v: &Bound<'_, PyAny>, names: &'static [&'static str]) -> PyResult<Value> {
    let w = if let Ok(d) = v.cast::<PyDict>() {
        let mut w = vec![0.0; names.len()];
        for (k, x) in d.iter() {
            let key: String = k.extract().unwrap_or_default();
            let Some(i) = names.iter().position(|n| *n == key) else {
                return Err(invalid(
                    name,
                    format!("unknown key {}; valid: {}", k.repr()?, names.join(", ")),
                ));
            };
            w[i] = real(&format!("{name}[{key:?}]"), &x)?;
        }
        w
    } else {
        reals(name, v, Some(names.len()))?
    };
    Ok(Value::Map(names.iter().copied().zip(w).collect()))
}

/// The observation noise ([`Kind::Noise`]): one std, or one per observation entry.
fn noise(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if !v.hasattr("__len__")? || v.is_instance_of::<PyString>() {
        return Ok(Value::Float(real(name, v)?));
    }
    let r = reals(name, v, None)?;
    if r.len() != crate::observation::OBS_DIM && r.len() != crate::observation::OBS_DIM_PRIVILEGED {
        return Err(invalid(
            name,
            format!(
                "expected one std or {} or {} values, got {}",
                crate::observation::OBS_DIM,
                crate::observation::OBS_DIM_PRIVILEGED,
                r.len()
            ),
        ));
    }
    Ok(Value::Floats(r))
}

/// A dict of reals whose keys are among `keys` ([`Kind::Map`]; `None` values are left out).
fn named_reals(name: &str, v: &Bound<'_, PyAny>, keys: &'static [&'static str]) -> PyResult<Value> {
    let d = v.cast::<PyDict>().map_err(|_| {
        invalid(
            name,
            format!("expected a dict with keys among {}", keys.join(", ")),
        )
    })?;
    let mut out = Vec::new();
    for (k, x) in d.iter() {
        let key: String = k.extract().unwrap_or_default();
        let Some(known) = keys.iter().find(|n| **n == key) else {
            return Err(invalid(
                name,
                format!("unknown key {}; valid: {}", k.repr()?, keys.join(", ")),
            ));
        };
        if !x.is_none() {
            out.push((*known, real(&format!("{name}[{key:?}]"), &x)?));
        }
    }
    Ok(Value::Map(out))
}

/// A condition set ([`Kind::Conditions`]): a named set, or a dict of condition fields.
fn conditions(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(Value::Conditions(Box::new(custom_conditions(d)?)));
    }
    let s: Option<String> = v.extract().ok();
    match s {
        Some(s) if ConditionSet::NAMES.contains(&s.as_str()) => Ok(Value::Str(s)),
        _ => Err(invalid(
            name,
            format!(
                "{} is not one of {}, or a dict of condition fields",
                v.repr()?,
                ConditionSet::NAMES.join(", ")
            ),
        )),
    }
}

/// A sequence (list, tuple or (n, 3) array) of at most `max` bins (lo, hi, weight).
fn bins(name: &str, v: &Bound<'_, PyAny>, max: usize) -> PyResult<Vec<[f64; 3]>> {
    let want = format!("a list of at most {max} (lo, hi, weight) bins");
    let items = sequence_items(name, v, &want)?;
    if items.len() > max {
        return Err(invalid(
            name,
            format!("expected {want}, got {}", items.len()),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let r = reals(&format!("{name}[{i}]"), x, Some(3))?;
            Ok([r[0], r[1], r[2]])
        })
        .collect()
}

/// A custom condition set from a `conditions` dict ([`contract::custom_conditions`]): every key
/// converted to its kind, errors naming `conditions.<key>`.
fn custom_conditions(d: &Bound<'_, PyDict>) -> PyResult<Conditions> {
    let mut entries: Vec<(&'static str, Value)> = Vec::new();
    for (k, x) in d.iter() {
        let key = dict_key("conditions", &k)?;
        if key == contract::CONDITIONS_BASE_KEY {
            let name = format!("conditions.{key}");
            let v = to_value(&name, &Kind::Choice(&ConditionSet::NAMES), &x)?;
            entries.push((contract::CONDITIONS_BASE_KEY, v));
            continue;
        }
        let Some(field) = contract::condition_field(&key) else {
            let mut valid = vec![contract::CONDITIONS_BASE_KEY];
            valid.extend(contract::CONDITION_FIELDS.iter().map(|f| f.name));
            return Err(invalid(
                &format!("conditions.{key}"),
                format!("unknown key; valid: {}", valid.join(", ")),
            ));
        };
        let v = to_value(&format!("conditions.{key}"), &field.kind, &x)?;
        entries.push((field.name, v));
    }
    Ok(contract::custom_conditions(&entries)?)
}

/// A custom condition set as the dict that [`custom_conditions`] reads back (every field; a
/// speed range of the other kind left out).
fn conditions_dict<'py>(
    py: Python<'py>,
    c: &Conditions,
    tuples: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in contract::CONDITION_FIELDS {
        let v = (f.get)(c);
        if v != Value::None {
            d.set_item(f.name, from_value(py, &v, tuples)?)?;
        }
    }
    Ok(d)
}

/// A [`Value`] as a Python object (sequences as tuples or lists, maps as dicts).
pub fn from_value<'py>(py: Python<'py>, v: &Value, tuples: bool) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::None => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Int(n) => n.into_pyobject(py)?.into_any(),
        Value::Float(x) => PyFloat::new(py, *x).into_any(),
        Value::Str(s) => PyString::new(py, s).into_any(),
        Value::Floats(f) if tuples => PyTuple::new(py, f)?.into_any(),
        Value::Floats(f) => PyList::new(py, f)?.into_any(),
        Value::Ints(n) if tuples => PyTuple::new(py, n)?.into_any(),
        Value::Ints(n) => PyList::new(py, n)?.into_any(),
        Value::Map(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(*k, *x)?;
            }
            d.into_any()
        }
        Value::Bins(b) if tuples => {
            PyTuple::new(py, b.iter().map(|r| (r[0], r[1], r[2])))?.into_any()
        }
        Value::Bins(b) => PyList::new(py, b.iter().map(|r| vec![r[0], r[1], r[2]]))?.into_any(),
        Value::Conditions(c) => conditions_dict(py, c, tuples)?.into_any(),
    })
}

/// A dict key of the options as a str, or an `InvalidInputError`.
pub fn key_str(k: &Bound<'_, PyAny>) -> PyResult<String> {
    dict_key("options", k)
}

/// A key of the dict `name` as a str, or an `InvalidInputError` naming `name`.
fn dict_key(name: &str, k: &Bound<'_, PyAny>) -> PyResult<String> {
    k.extract::<String>().map_err(|_| {
        invalid(
            name,
            format!(
                "keys must be str, got {}",
                k.repr().map(|r| r.to_string()).unwrap_or_default()
            ),
        )
    })
}

/// A dict argument, or an `InvalidInputError` naming `name`.
pub fn dict_arg<'a, 'py>(name: &str, v: &'a Bound<'py, PyAny>) -> PyResult<&'a Bound<'py, PyDict>> {
    v.cast::<PyDict>().map_err(|_| not_a_dict(name, v))
}

/// The `InvalidInputError` of a value `v` of `name` that is no dict.
fn not_a_dict(name: &str, v: &Bound<'_, PyAny>) -> PyErr {
    invalid(
        name,
        format!(
            "expected a dict, got {} {}",
            type_name(v),
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        ),
    )
}

/// The (key, value) pairs of a dict or any other mapping, or an `InvalidInputError` naming
/// `name`.
pub fn mapping_items<'py>(
    name: &str,
    v: &Bound<'py, PyAny>,
) -> PyResult<Vec<(Bound<'py, PyAny>, Bound<'py, PyAny>)>> {
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(d.iter().collect());
    }
    let Ok(m) = v.cast::<PyMapping>() else {
        return Err(not_a_dict(name, v));
    };
    m.items()?
        .iter()
        .map(|kv| kv.extract::<(Bound<'py, PyAny>, Bound<'py, PyAny>)>())
        .collect()
}

fn check_real_dtype(name: &str, arr: &Bound<'_, PyUntypedArray>) -> PyResult<()> {
    if !matches!(arr.dtype().kind(), b'f' | b'i' | b'u') {
        return Err(invalid(
            name,
            format!(
                "expected a real-valued array, got dtype {}",
                arr.dtype().str()?
            ),
        ));
    }
    Ok(())
}

/// `v` read-only if it is a numpy array of element type `T` and exactly this `shape` (the fast
/// paths of [`vector3`] and [`matrix3`]; `None` sends the caller to the general conversion).
fn typed<'py, T: numpy::Element>(
    v: &Bound<'py, PyAny>,
    shape: &[usize],
) -> Option<numpy::PyReadonlyArrayDyn<'py, T>> {
    let ro = v.cast::<numpy::PyArrayDyn<T>>().ok()?.try_readonly().ok()?;
    // a masked array (a subclass) takes the checked path, which refuses its masked entries
    let masked = v.hasattr(pyo3::intern!(v.py(), "mask")).unwrap_or(true);
    (ro.shape() == shape && !masked).then_some(ro)
}

/// An error if `v` is a numpy masked array with a masked entry (its data there is no value).
fn refuse_masked(name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
    if v.hasattr(pyo3::intern!(v.py(), "mask"))? {
        let ma = v.py().import("numpy.ma")?;
        if ma.call_method1("is_masked", (v,))?.is_truthy()? {
            return Err(invalid(name, "has masked entries: give real numbers"));
        }
    }
    Ok(())
}

/// A contiguous array of 3 `T` as f64.
fn fast3<T: numpy::Element + Copy + Into<f64>>(v: &Bound<'_, PyAny>) -> Option<[f64; 3]> {
    let ro = typed::<T>(v, &[3])?;
    let x = ro.as_slice().ok()?;
    Some([x[0].into(), x[1].into(), x[2].into()])
}

/// A C-contiguous (n, 3) array of `T` as a flat row-major f64 vector.
fn fast_rows<T: numpy::Element + Copy + Into<f64>>(
    v: &Bound<'_, PyAny>,
    n: usize,
) -> Option<Vec<f64>> {
    let ro = typed::<T>(v, &[n, 3])?;
    Some(ro.as_slice().ok()?.iter().map(|&x| x.into()).collect())
}

/// A command or action: a flat sequence of exactly 3 reals, copied (never kept).
pub fn vector3(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    // Fast paths: a contiguous float64 or float32 (the action space's dtype) array of 3.
    if let Some(x) = fast3::<f64>(v).or_else(|| fast3::<f32>(v)) {
        return Ok(x);
    }
    if v.is_none() {
        return Err(invalid(
            name,
            "expected 3 real numbers (shape (3,)), got None",
        ));
    }
    refuse_masked(name, v)?;
    if let Ok(arr) = v.cast::<PyUntypedArray>() {
        check_real_dtype(name, arr)?;
        if arr.shape() != [3] {
            return Err(invalid(
                name,
                format!("expected shape (3,), got {:?}", arr.shape()),
            ));
        }
    }
    let r = reals(name, v, Some(3))?;
    Ok([r[0], r[1], r[2]])
}

/// A batch of actions (n, 3) of reals, copied into a flat row-major vector (never kept).
pub fn matrix3(name: &str, v: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    // Fast paths: a C-contiguous (n, 3) float64 or float32 (the action space's dtype) array.
    if let Some(x) = fast_rows::<f64>(v, n).or_else(|| fast_rows::<f32>(v, n)) {
        return Ok(x);
    }
    refuse_masked(name, v)?;
    let np = v.py().import("numpy")?;
    let not_real = || invalid(name, format!("expected an ({n}, 3) array of real numbers"));
    let arr = match v.cast::<PyUntypedArray>() {
        Ok(a) => a.clone(),
        Err(_) => np
            .call_method1("asarray", (v,))
            .map_err(|_| not_real())?
            .cast_into::<PyUntypedArray>()
            .map_err(|_| not_real())?,
    };
    check_real_dtype(name, &arr)?;
    if arr.shape() != [n, 3] {
        return Err(invalid(
            name,
            format!("expected shape ({n}, 3), got {:?}", arr.shape()),
        ));
    }
    let f = np.call_method1("ascontiguousarray", (arr, "float64"))?;
    let a = f.cast_into::<PyArray2<f64>>()?;
    let ro = a.readonly();
    Ok(ro.as_slice()?.to_vec())
}

/// (f, G) of the nominal affine rate model as numpy arrays.
pub type AffineModel<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);
/// What `__reduce__` returns: (`_core._restore`, (kind, state)).
pub type Reduced<'py> = (Bound<'py, PyAny>, (&'static str, Bound<'py, PyAny>));
/// A boolean numpy vector.
pub type BoolArray<'py> = Bound<'py, PyArray1<bool>>;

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
