//! The `info` dicts: a single env's per-step dict (`record_dict`) and the arrays of
//! `EnvBatch.infos` (`InfoColumns`), with their interned keys and Gymnasium masks.

use super::*;

/// The keys of [`AirState::NAMES`] and their masks as Python strings, made once.
pub(super) fn air_keys(py: Python<'_>) -> &[(Py<PyString>, Py<PyString>); 7] {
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
pub(super) fn put_air<'py, V: IntoPyObject<'py>>(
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
pub(super) fn reward_term_keys(py: Python<'_>) -> &[(Py<PyString>, Py<PyString>); 5] {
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
pub(super) fn record_dict<'py>(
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
pub(super) fn measured_dict<'py>(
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

pub(super) fn matrix<'py, T: numpy::Element + Copy>(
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
pub(super) fn termination_code(r: &StepRecord) -> i8 {
    termination_code_of(r.termination)
}

/// The code of a termination reason: its index into `TERMINATION_REASONS`, or −1.
pub(super) fn termination_code_of(t: Option<crate::physics::envelope::TerminationReason>) -> i8 {
    t.map_or(-1, |t| t.code() as i8)
}

/// The arrays of `EnvBatch.infos` (first axis = sub-env), filled in one pass over the records
/// (each record read once, whatever the number of keys). The float entries are rows of two fresh
/// blocks and the masks rows of a third: a row is a view (no allocation of its own), and no two
/// keys share an element, nor two calls a block.
pub(super) struct InfoColumns<'py> {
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
pub(super) const INFO_T: usize = 0;
pub(super) const INFO_AIR: usize = 1;
pub(super) const INFO_MEASURED_AIR: usize = INFO_AIR + 7;
pub(super) const INFO_TERMS: usize = INFO_MEASURED_AIR + 7;
pub(super) const INFO_SCALARS: usize = INFO_TERMS + 5;
/// Keys of `EnvBatch.infos` with a Gymnasium mask: t, 5 triples, 7 air data, the fault's
/// kind, surface and active, fault, the measured rate, rate_error, 7 air data, measured, 5
/// reward terms, reward_terms, termination_code.
pub(super) const INFO_MASKS: usize = 1 + 5 + 7 + 4 + 2 + 7 + 1 + 5 + 1 + 1;
/// The attitude task's keys beside them: angle_ref, angle_error, the measured angle_error.
pub(super) const INFO_ATTITUDE_KEYS: usize = 3;

/// The fault kind and surface names as Python strings, made once (indexed by the enums).
pub(super) type FaultNames = ([Py<PyString>; 4], [Py<PyString>; 3]);

pub(super) fn fault_names(py: Python<'_>) -> &FaultNames {
    static NAMES: PyOnceLock<FaultNames> = PyOnceLock::new();
    NAMES.get_or_init(py, || {
        (
            crate::physics::fault::FaultKind::NAMES.map(|n| PyString::intern(py, n).unbind()),
            crate::physics::fault::Surface::NAMES.map(|n| PyString::intern(py, n).unbind()),
        )
    })
}

/// Hands out the rows of a fresh block, in order, as views.
pub(super) struct Rows<'py> {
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
    pub(super) fn new(py: Python<'py>, n: usize, attitude: bool) -> Self {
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

    pub(super) fn fill(&mut self, py: Python<'py>, records: &[&StepRecord]) -> PyResult<()> {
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
    pub(super) fn into_dict(self, py: Python<'py>, masks: bool) -> PyResult<Bound<'py, PyDict>> {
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
