//! `_core.PolicyNet`: the learned policies' network (`crate::policy_net`) on float32 rows. The
//! weights arrive as float32 arrays (torch's layout, one (weight, bias) pair per layer) and are
//! checked by `PolicyNet::new` before anything is built; `forward` releases the GIL.

use numpy::PyUntypedArrayMethods;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use super::convert::{guard, guard_detached, invalid};
use crate::policy_net::{Activation, Head, LayerWeights, PolicyNet};

/// An immutable network: several threads may call `forward` at once.
#[pyclass(name = "PolicyNet", module = "hsv_env._core", frozen)]
pub struct PyPolicyNet {
    inner: PolicyNet,
}

fn vec1(what: String, a: &PyReadonlyArray1<'_, f32>) -> PyResult<Vec<f32>> {
    a.as_slice()
        .map(|s| s.to_vec())
        .map_err(|_| invalid(&what, "expected a contiguous float32 vector"))
}

#[pymethods]
impl PyPolicyNet {
    /// The network of `layers` ([(weight (n_out, n_in) float32, bias (n_out,) float32), ...]:
    /// the hidden layers then the output layer) on rows of `obs_dim` inputs, with the actor's
    /// 0/1 input `mask` if any, the hidden `activation` ("tanh", "relu") and the `head`
    /// ("clip": PPO, "tanh_squash": SAC).
    #[new]
    #[pyo3(signature = (obs_dim, layers, mask, activation, head))]
    fn new(
        obs_dim: usize,
        layers: Vec<(PyReadonlyArray2<'_, f32>, PyReadonlyArray1<'_, f32>)>,
        mask: Option<PyReadonlyArray1<'_, f32>>,
        activation: &str,
        head: &str,
    ) -> PyResult<Self> {
        let mut ls = Vec::with_capacity(layers.len());
        for (i, (w, b)) in layers.iter().enumerate() {
            let (n_out, n_in) = (w.shape()[0], w.shape()[1]);
            let weight = w.as_slice().map(|s| s.to_vec()).map_err(|_| {
                invalid(
                    &format!("layers[{i}].weight"),
                    "expected a C-contiguous float32 matrix",
                )
            })?;
            ls.push(LayerWeights {
                n_in,
                n_out,
                weight,
                bias: vec1(format!("layers[{i}].bias"), b)?,
            });
        }
        let mask = mask.map(|m| vec1("mask".into(), &m)).transpose()?;
        let inner = guard(|| {
            PolicyNet::new(
                obs_dim,
                ls,
                mask,
                Activation::parse(activation)?,
                Head::parse(head)?,
            )
        })?;
        Ok(PyPolicyNet { inner })
    }

    /// The actions (n, action_dim) float32 of the rows `obs` ((n, obs_dim) float32, finite).
    fn forward<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (n, d) = (obs.shape()[0], obs.shape()[1]);
        if d != self.inner.obs_dim() {
            return Err(invalid(
                "obs",
                format!("expected (n, {}), got ({n}, {d})", self.inner.obs_dim()),
            ));
        }
        let o = obs
            .as_slice()
            .map_err(|_| invalid("obs", "expected a C-contiguous float32 array"))?;
        let a = self.inner.action_dim();
        let mut out = vec![0.0f32; n * a];
        let net = &self.inner;
        guard_detached(py, || net.forward(o, &mut out))?;
        PyArray1::from_vec(py, out).reshape([n, a])
    }

    /// Inputs per row.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    /// Actions per row.
    #[getter]
    fn action_dim(&self) -> usize {
        self.inner.action_dim()
    }

    /// The hidden layers' widths.
    #[getter]
    fn hidden(&self) -> Vec<usize> {
        self.inner.hidden()
    }

    /// The hidden layers' activation.
    #[getter]
    fn activation(&self) -> &'static str {
        self.inner.activation().name()
    }

    /// The head ("clip" or "tanh_squash").
    #[getter]
    fn head(&self) -> &'static str {
        self.inner.head().name()
    }

    /// Whether the input is masked (the asymmetric actor-critic's actor).
    #[getter]
    fn masked(&self) -> bool {
        self.inner.masked()
    }

    fn __repr__(&self) -> String {
        format!(
            "PolicyNet(obs_dim={}, hidden={:?}, action_dim={}, activation={:?}, head={:?}{})",
            self.inner.obs_dim(),
            self.inner.hidden(),
            self.inner.action_dim(),
            self.inner.activation().name(),
            self.inner.head().name(),
            if self.inner.masked() { ", masked" } else { "" }
        )
    }
}
