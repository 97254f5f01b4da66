//! `_core.Simulator`: one vehicle (docs/model.md §1–§8) for open-loop studies.

use std::sync::Mutex;

use nalgebra::Vector3;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use super::convert::{
    dict_arg, guard, guard_detached, integer, invalid, key_str, lock, to_value, vector3,
};
use super::env::set_reset_option;
use crate::env::contract::{
    Kind, ResetOption, SimKey, Value, MAX_RUN_STEPS, RESET_OPTIONS, SIMULATOR_CONFIG,
    SIMULATOR_INITIAL,
};
use crate::env::scenario::{self, ScenarioOptions};
use crate::error::SimError;
use crate::physics::dynamics::{self, idx};
use crate::physics::fault::FaultSpec;
use crate::simulator::{InitialCondition, SimConfig, Simulator};

/// Reads `d` against the keys `keys` of `C` into `C::default()`: unknown keys are rejected with
/// the valid ones, `None` values keep the default.
fn read<C: Default>(
    what: &str,
    d: Option<&Bound<'_, PyAny>>,
    keys: &'static [SimKey<C>],
) -> PyResult<C> {
    let mut out = C::default();
    let Some(d) = d.filter(|d| !d.is_none()) else {
        return Ok(out);
    };
    for (k, v) in dict_arg(what, d)?.iter() {
        let name = key_str(&k)?;
        let Some(key) = keys.iter().find(|p| p.name == name) else {
            let valid: Vec<&str> = keys.iter().map(|p| p.name).collect();
            return Err(invalid(
                &name,
                format!("unknown key of {what}; valid: {}", valid.join(", ")),
            ));
        };
        let value = to_value(key.name, &key.kind, &v)?;
        if value != Value::None {
            (key.set)(&mut out, &value);
        }
    }
    Ok(out)
}

/// Reads the flat simulator configuration dict ([`SIMULATOR_CONFIG`]) with the fault and the
/// delay ([`fault_and_delay`]).
fn sim_config(
    d: Option<&Bound<'_, PyAny>>,
    fault: Option<&Bound<'_, PyAny>>,
    delay: Option<&Bound<'_, PyAny>>,
) -> PyResult<SimConfig> {
    let mut cfg: SimConfig = read("config", d, SIMULATOR_CONFIG)?;
    (cfg.fault, cfg.delay_steps) = fault_and_delay(fault, delay)?;
    cfg.validate()?;
    Ok(cfg)
}

/// The actuator fault and the transport delay of a `Simulator` in the form of the env's reset
/// options (docs/model.md §7.1): `fault` a dict of the keys of `options["fault"]`, `delay` the
/// value of `options["delay"]`, read by the same entries of [`RESET_OPTIONS`] and checked as an
/// episode's ([`scenario::given_fault`]); nothing is drawn (no fault and no delay by default).
fn fault_and_delay(
    fault: Option<&Bound<'_, PyAny>>,
    delay: Option<&Bound<'_, PyAny>>,
) -> PyResult<(FaultSpec, u32)> {
    let mut o = ScenarioOptions::default();
    if let Some(d) = fault.filter(|d| !d.is_none()) {
        let keys: Vec<&ResetOption> = RESET_OPTIONS
            .iter()
            .filter(|o| o.section == "fault")
            .collect();
        for (k, v) in dict_arg("fault", d)?.iter() {
            let name = key_str(&k)?;
            let Some(opt) = keys.iter().find(|o| o.key == name) else {
                let valid: Vec<&str> = keys.iter().map(|o| o.key).collect();
                return Err(invalid(
                    &format!("fault.{name}"),
                    format!("unknown key of fault; valid: {}", valid.join(", ")),
                ));
            };
            set_reset_option(&mut o, opt, &v)?;
        }
    }
    if let Some(v) = delay.filter(|d| !d.is_none()) {
        let opt = RESET_OPTIONS
            .iter()
            .find(|o| o.section.is_empty() && o.key == "delay")
            .ok_or_else(|| invalid("delay", "no such reset option"))?;
        set_reset_option(&mut o, opt, v)?;
    }
    Ok((scenario::given_fault(&o)?, o.delay_steps.unwrap_or(0)))
}

/// Reads an initial-condition dict ([`SIMULATOR_INITIAL`]; SI units, angles in rad).
fn initial_condition(d: Option<&Bound<'_, PyAny>>) -> PyResult<InitialCondition> {
    read("initial", d, SIMULATOR_INITIAL)
}

/// RK4 sub-steps between two signal checks of `step_n` (a few milliseconds of work).
pub const SIGNAL_CHECK_SUBSTEPS: u64 = 8192;

/// One simulated vehicle. Not thread-safe: a call while another thread uses it raises `HSVError`.
#[pyclass(name = "Simulator", module = "hsv_env._core", frozen)]
pub struct PySimulator {
    pub(super) sim: Mutex<Simulator>,
}

impl PySimulator {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Simulator>> {
        lock(&self.sim, "simulator")
    }
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (config=None, fault=None, delay=None))]
    fn new(
        config: Option<&Bound<'_, PyAny>>,
        fault: Option<&Bound<'_, PyAny>>,
        delay: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let cfg = sim_config(config, fault, delay)?;
        let sim = guard(|| Simulator::new(cfg))?;
        Ok(Self {
            sim: Mutex::new(sim),
        })
    }

    /// Pickling: the exact state as bytes.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<super::convert::Reduced<'py>> {
        let bytes = crate::snapshot::encode(&*self.lock()?);
        Ok((
            super::restore_fn(py)?,
            ("Simulator", PyBytes::new(py, &bytes).into_any()),
        ))
    }

    fn __copy__(&self) -> PyResult<Self> {
        Ok(Self {
            sim: Mutex::new(self.lock()?.clone()),
        })
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.__copy__()
    }

    /// Resets to `initial` (SI, rad); with `trim` the surfaces start at the unshifted trim.
    #[pyo3(signature = (initial=None, trim=None))]
    fn reset(
        &self,
        initial: Option<&Bound<'_, PyAny>>,
        trim: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let ic = initial_condition(initial)?;
        let trim = match trim {
            None => true,
            Some(t) => matches!(
                to_value("trim", &Kind::Bool, t)?,
                Value::Bool(true) | Value::None
            ),
        };
        let mut sim = self.lock()?;
        let mut next = sim.clone();
        guard(|| next.reset(&ic, trim))?;
        *sim = next;
        Ok(())
    }

    /// One control period with virtual deflections [δa, δe, δr] (rad), copied.
    fn step(&self, command: &Bound<'_, PyAny>) -> PyResult<()> {
        let c = vector3("command", command)?;
        let cmd = Vector3::from(c);
        let mut sim = self.lock()?;
        guard(|| sim.step(&cmd))
    }

    /// Steps `n` times (n ≤ `MAX_RUN_STEPS`) with the same command; releases the GIL. On error
    /// nothing changes. Signals are checked every [`SIGNAL_CHECK_SUBSTEPS`] RK4 sub-steps: an
    /// exception from a signal handler (Ctrl-C) keeps the steps done so far, so the state stays at
    /// a step boundary (`time` tells how far it got).
    fn step_n(
        &self,
        py: Python<'_>,
        command: &Bound<'_, PyAny>,
        n: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let c = vector3("command", command)?;
        let n = integer("steps", n, 0, MAX_RUN_STEPS)?;
        let cmd = Vector3::from(c);
        let mut sim = self.lock()?;
        let mut next = sim.clone();
        let chunk = (SIGNAL_CHECK_SUBSTEPS / u64::from(sim.config().substeps)).max(1);
        let mut done = 0;
        while done < n {
            let k = chunk.min(n - done);
            guard_detached(py, || {
                for _ in 0..k {
                    next.step(&cmd)?;
                }
                Ok::<(), SimError>(())
            })?;
            done += k;
            if done < n {
                if let Err(e) = py.check_signals() {
                    *sim = next;
                    return Err(e);
                }
            }
        }
        *sim = next;
        Ok(())
    }

    #[getter]
    fn time(&self) -> PyResult<f64> {
        Ok(self.lock()?.time())
    }

    #[getter]
    fn trim_elevator(&self) -> PyResult<f64> {
        Ok(self.lock()?.trim_elevator_rad())
    }

    #[getter]
    fn command<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(
            py,
            self.lock()?.command_rad().as_slice(),
        ))
    }

    /// The 16-element state vector (docs/model.md §1).
    fn state_vector<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, self.lock()?.state().as_slice()))
    }

    /// Overwrites the state vector.
    fn set_state_vector(&self, x: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = super::convert::reals("state", x, Some(dynamics::STATE_DIM))?;
        let sv = dynamics::StateVector::from_column_slice(&v);
        let mut sim = self.lock()?;
        guard(|| sim.set_state(sv))
    }

    /// ẋ at the current state (16 values).
    fn derivative<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(
            py,
            self.lock()?.derivative().as_slice(),
        ))
    }

    /// (f (3-vector), G (3×3)) of the nominal affine rate model (docs/model.md §6.4).
    fn nominal_model<'py>(&self, py: Python<'py>) -> PyResult<super::convert::AffineModel<'py>> {
        let (f, g) = self.lock()?.nominal_model();
        super::convert::affine_model(py, &f, &g)
    }

    /// Named physical quantities of the current state (SI, rad).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.lock()?;
        let x = sim.state();
        let d = PyDict::new(py);
        let air = sim.air_data();
        let (v, alpha, beta, mu, gamma, chi) = dynamics::wind_axis_angles(x);
        let dx = sim.derivative();
        let rates = dynamics::wind_axis_rates_chain_rule(x, &dx);
        d.set_item("t", sim.time())?;
        d.set_item(
            "position_n",
            x.fixed_rows::<3>(idx::POS)
                .iter()
                .copied()
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "velocity_b",
            x.fixed_rows::<3>(idx::VEL)
                .iter()
                .copied()
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "quaternion",
            x.fixed_rows::<4>(idx::QUAT)
                .iter()
                .copied()
                .collect::<Vec<_>>(),
        )?;
        for (i, n) in ["p", "q", "r"].iter().enumerate() {
            d.set_item(*n, x[idx::OMEGA + i])?;
            d.set_item(format!("{n}_dot"), dx[idx::OMEGA + i])?;
        }
        for (i, n) in ["delta_R", "delta_L", "delta_r"].iter().enumerate() {
            d.set_item(*n, x[idx::DELTA + i])?;
        }
        d.set_item("V", v)?;
        d.set_item("alpha", alpha)?;
        d.set_item("beta", beta)?;
        d.set_item("mu", mu)?;
        d.set_item("gamma", gamma)?;
        d.set_item("chi", chi)?;
        d.set_item("V_dot", rates.airspeed_dot)?;
        d.set_item("alpha_dot", rates.alpha_dot)?;
        d.set_item("beta_dot", rates.beta_dot)?;
        d.set_item("h", air.altitude_m)?;
        d.set_item("mach", air.mach)?;
        d.set_item("qbar", air.qbar_pa)?;
        d.set_item("shift", sim.shift_b().iter().copied().collect::<Vec<_>>())?;
        let ic = sim.inertia_c();
        let rows: Vec<Vec<f64>> = (0..3)
            .map(|i| (0..3).map(|j| ic[(i, j)]).collect())
            .collect();
        d.set_item("inertia_c", rows)?;
        d.set_item(
            "envelope_violation",
            sim.envelope_violation().map(|r| r.as_str()),
        )?;
        Ok(d)
    }
}
