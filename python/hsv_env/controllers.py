"""The model-based baselines, written in Rust (``src/controllers``): TSMC, TSMC + RBF neural
network, TSMC + sliding-mode disturbance observer, and incremental nonlinear dynamic inversion
(INDI).

Each is a policy with the interface of a trained one: ``reset()`` and ``__call__(obs) -> action``
(normalised [δa, δe, δr]/20° in [-1, 1]), plus ``batched(n)`` for the vector env. They decode the
observation (:func:`hsv_env.decode_observation`) and use only it and the nominal affine model
f(x), G(x) of docs/model.md §6.4 computed from the observed state; they never see the true shift or
inertia (a privileged observation's shift entries are ignored). Gains are keyword arguments;
``gains()`` lists them with their values; see the module docs of ``src/controllers/*.rs`` for
the laws and the derivation of the defaults.

``preset`` chooses the tuned gains: ``"realistic"`` (the default, tuned for the realistic
conditions of docs/benchmark.md §2: corridor, model error, sensor noise and bias) or
``"ideal"`` (the version-1 gains for perfect sensors at the paper's point, which reproduce the
ideal suite's results). Keyword gains override the preset's.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from . import _core
from .errors import InvalidInputError

#: Controller names, in the order of the Rust core's ``CONTROLLER_NAMES`` (the one source).
NAMES: tuple[str, ...] = tuple(_core.CONTROLLER_NAMES)
#: Gain presets (``realistic`` is the default), checked by the core.
PRESETS: tuple[str, ...] = tuple(_core.PRESETS)
DEFAULT_PRESET = PRESETS[0]


def _obs32(obs: Any, ndim: int) -> np.ndarray:
    o = np.ascontiguousarray(obs, dtype=np.float32)
    if o.ndim != ndim:
        raise InvalidInputError(f"obs: expected {ndim}-D observations, got shape {o.shape}")
    return o


class SlidingModeController:
    """A Rust sliding-mode controller by name (one of :data:`NAMES`)."""

    kind: str = ""

    def __init__(
        self, name: str | None = None, preset: str = DEFAULT_PRESET, **gains: float
    ) -> None:
        name = self.kind if name is None else name
        # the core checks the name, the preset and the gains
        self._core = _core.Controller(name, gains, preset)
        self.name = name
        self.preset = preset
        self._gains = dict(gains)

    def __copy__(self) -> SlidingModeController:
        """An independent copy with the same state (pickle and deepcopy are exact too)."""
        return copy.deepcopy(self)

    def reset(self) -> None:
        """Clears integrals, adaptive weights and observer states."""
        self._core.reset()

    def __call__(self, obs: Any) -> np.ndarray:
        """Action (3,) for one observation."""
        return self._core.act(_obs32(obs, 1))

    def gains(self) -> dict[str, float]:
        return self._core.gains()

    def diagnostics(self) -> dict[str, float]:
        return self._core.diagnostics()

    def batched(self, n: int) -> BatchController:
        """``n`` (1 ≤ n ≤ ``MAX_BATCH_SIZE``) fresh controllers with the same preset and gains,
        acting on (n, dim) observations."""
        return BatchController(self.name, n, preset=self.preset, **self._gains)

    def __repr__(self) -> str:
        args = [f"preset={self.preset!r}"] + [f"{k}={v}" for k, v in self._gains.items()]
        return f"{type(self).__name__}({', '.join(args)})"


class BatchController:
    """``n`` controllers of one kind, one per sub-env; the step releases the GIL."""

    def __init__(self, name: str, n: int, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        self._core = _core.ControllerBatch(name, n, gains, preset)
        self.name = name
        self.preset = preset

    def __copy__(self) -> BatchController:
        return copy.deepcopy(self)

    def reset(self) -> None:
        self._core.reset()

    def __call__(self, obs: Any) -> np.ndarray:
        return self._core.act(_obs32(obs, 2))

    def __len__(self) -> int:
        return len(self._core)


class TSMC(SlidingModeController):
    """Integral terminal sliding-mode control on the nominal model."""

    kind = "tsmc"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


class TSMCRBF(SlidingModeController):
    """TSMC with an RBF neural-network observer of the lumped disturbance (the paper's structure):
    online weights, centres and widths, an adaptive robust term for the approximation error and
    projection of every estimate (``src/controllers/rbf.rs``)."""

    kind = "tsmc_rbf"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


class TSMCRBFFixed(SlidingModeController):
    """The first TSMC + RBF: fixed centres on an (α, β) grid, weights driven by s alone
    (``src/controllers/rbf_fixed.rs``); kept to measure the paper's structure against."""

    kind = "tsmc_rbf_fixed"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


class TSMCSMDO(SlidingModeController):
    """TSMC with a super-twisting sliding-mode disturbance observer per channel."""

    kind = "tsmc_smdo"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


class INDI(SlidingModeController):
    """Incremental nonlinear dynamic inversion: u = u_f + G⁻¹(ω̇_ref − K e − ω̇_f), with the
    measured rates and surfaces through one second-order filter (``src/controllers/indi.rs``,
    docs/controllers.md). It inverts only the nominal effectiveness G and measures the rest."""

    kind = "indi"

    def __init__(self, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        super().__init__(None, preset, **gains)


#: Name of the oracle (not one of the ranked :data:`NAMES`).
ORACLE = _core.ORACLE_NAME


class Oracle:
    """The oracle floor of docs/benchmark.md §4: TSMC (the same law, preset and gains) whose
    nominal model is replaced by the TRUE one of the plant it flies (true shift and I_C, true
    aerodynamic and density factors), with the same sensors and observation as every entry.

    It is built with the env it flies, whose truth it reads through one accessor,
    ``env.truth()`` (never through the observation): an :class:`~hsv_env.envs.HSVCentroidEnv`
    (or a wrapper of it), an :class:`~hsv_env.vector.HSVCentroidVectorEnv` or a core
    ``EnvBatch``. Unbound (``Oracle()``), it is a recipe: :meth:`for_env` binds a copy, which is
    what the suite runners of :mod:`hsv_env.evaluation` do with the env they create.

    >>> from hsv_env import controllers
    >>> from hsv_env.envs import HSVCentroidEnv
    >>> env = HSVCentroidEnv(severity="severe")
    >>> obs, _ = env.reset(seed=3)
    >>> oracle = controllers.Oracle(env)
    >>> oracle(obs).shape
    (3,)
    """

    def __init__(self, env: Any = None, preset: str = DEFAULT_PRESET, **gains: float) -> None:
        _core.Controller(ORACLE, gains, preset)  # the core checks the preset and the gains
        self.name = ORACLE
        self.preset = preset
        self._gains = dict(gains)
        self._env = env
        self._truth: Any = None
        self._core: Any = None
        if env is not None:
            source = getattr(env, "unwrapped", env)
            truth = getattr(source, "truth", None)
            if not callable(truth):
                raise InvalidInputError(
                    f"env: {type(env).__name__} has no truth() accessor for the oracle"
                )
            self._truth = truth
            t = np.asarray(truth())
            if t.ndim == 2:
                self._core = _core.ControllerBatch(ORACLE, t.shape[0], gains, preset)
            else:
                self._core = _core.Controller(ORACLE, gains, preset)

    def for_env(self, env: Any) -> Oracle:
        """A fresh oracle with this preset and gains, bound to ``env``."""
        return Oracle(env, self.preset, **self._gains)

    def gains(self) -> dict[str, float]:
        return _core.Controller(ORACLE, self._gains, self.preset).gains()

    def reset(self) -> None:
        if self._core is not None:
            self._core.reset()

    def batched(self, n: int) -> Oracle:
        """Itself, when bound to an env of ``n`` sub-envs."""
        if (
            self._core is None
            or not isinstance(self._core, _core.ControllerBatch)
            or len(self._core) != n
        ):
            raise InvalidInputError(
                f"oracle: bind it to an env of {n} sub-envs first (Oracle(env) or for_env(env))"
            )
        return self

    def __call__(self, obs: Any) -> np.ndarray:
        if self._core is None:
            raise InvalidInputError(
                "oracle: it flies the truth of an env; build it with Oracle(env)"
            )
        o = np.ascontiguousarray(obs, dtype=np.float32)
        return self._core.act(o, np.ascontiguousarray(self._truth(), dtype=np.float64))

    def __repr__(self) -> str:
        args = [f"preset={self.preset!r}"] + [f"{k}={v}" for k, v in self._gains.items()]
        return f"Oracle({', '.join(args)})"


_CLASSES = {
    "tsmc": TSMC, "tsmc_rbf": TSMCRBF, "tsmc_rbf_fixed": TSMCRBFFixed, "tsmc_smdo": TSMCSMDO,
    "indi": INDI,
}  # fmt: skip


def make(name: str, preset: str = DEFAULT_PRESET, **gains: float) -> SlidingModeController:
    """A controller by name with a gain preset (``"realistic"`` or ``"ideal"``) and gain
    overrides (the keys of ``gains()``), e.g.

    >>> from hsv_env import controllers
    >>> ctrl = controllers.make("tsmc_smdo", l_p=50.0)
    >>> ctrl.gains()["l_p"], ctrl.gains()["eps0"]
    (50.0, 0.0084)
    >>> controllers.make("tsmc_smdo", preset="ideal").gains()["eps0"]
    0.0013
    """
    cls = _CLASSES.get(name) if isinstance(name, str) else None
    if cls is None:
        return SlidingModeController(
            name, preset, **gains
        )  # the core raises, naming the valid ones
    return cls(preset, **gains)


__all__ = [
    "INDI", "NAMES", "ORACLE", "Oracle", "PRESETS", "TSMC", "TSMCRBF", "TSMCRBFFixed", "TSMCSMDO",
    "BatchController", "SlidingModeController", "make",
]  # fmt: skip
