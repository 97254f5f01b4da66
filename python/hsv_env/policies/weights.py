"""Loading a learned policy without executing anything from the file.

SB3's ``PPO.load``/``SAC.load`` unpickle the ``:serialized:`` entries of a model zip's ``data``
(the schedules, the spaces, the policy class): a zip from someone else can run any code. This
module never does. It reads only

- the weights: ``policy.pth`` (inside a model zip, or a packaged ``<stem>.pth``) through
  ``torch.load(..., weights_only=True)``, which accepts tensors and plain containers only;
- the architecture: the ``"model"`` entry of the JSON sidecar ([`model_spec`][hsv_env.policies.weights.model_spec]), checked field
  by field; for a zip saved before sidecars had it, the plain-JSON fields of the zip's ``data``
  (``policy_kwargs.net_arch``, the activation's class name, the observation shape), read as text
  and never unpickled;

and checks the weights against the architecture before anything is built ([`check_weights`][hsv_env.policies.weights.check_weights]:
the exact key set and every shape the architecture implies, floating-point tensors only, every
value finite and within float32). Acting is [`PolicyNetwork`][hsv_env.policies.weights.PolicyNetwork]: the actor's layers in the
crate's own arithmetic (``hsv_env._core.PolicyNet``, ``src/policy_net.rs``), the same bits on
every CPU, with SB3's ``predict`` signature. [`build`][hsv_env.policies.weights.build] rebuilds SB3's own policy network
(``ActorCriticPolicy``, ``SACPolicy`` or
`AsymmetricActorCriticPolicy`) from the same checked weights:
the torch reference the Rust network is tested against (to a tolerance: torch's kernels round
differently on different CPUs). Neither can be trained further: resuming training is a job for
SB3 on files one trusts.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _core
from ..errors import InvalidInputError
from ..files import read_bytes, read_zip_member

if TYPE_CHECKING:
    from stable_baselines3.common.policies import BasePolicy

#: the weights member of an SB3 model zip
WEIGHTS_MEMBER = "policy.pth"
#: largest weights file read (bytes): far above any policy of this project, far below a zip bomb
MAX_WEIGHTS_BYTES = 256 * 1024 * 1024
#: largest ``data`` member read from a legacy zip (bytes)
MAX_DATA_BYTES = 16 * 1024 * 1024
ACTIVATIONS: tuple[str, ...] = tuple(_core.POLICY_ACTIVATIONS)
POLICY_CLASSES = ("MlpPolicy", "AsymmetricActorCriticPolicy")
ALGORITHMS = ("PPO", "SAC")
MODEL_KEYS = ("policy", "obs_dim", "net_arch", "activation")
#: entries of the action (the normalised virtual deflection)
ACTION_DIM = 3
#: the critics of SB3's SAC (its default ``n_critics``)
SAC_CRITICS = 2


def _err(key: str, msg: str) -> InvalidInputError:
    return InvalidInputError(f"model.{key}: {msg}")


def check_model_spec(spec: Any, algorithm: str) -> dict[str, Any]:
    """The ``"model"`` entry of a sidecar, checked: ``policy`` (one of `POLICY_CLASSES`),
    ``obs_dim`` (int in 1..``POLICY_MAX_INPUT_DIM``), ``net_arch`` (1 to
    ``POLICY_MAX_HIDDEN_LAYERS`` layer widths in 1..``POLICY_MAX_WIDTH``: the bounds of
    ``hsv_env._core``), ``activation`` (one of `ACTIVATIONS`)."""
    if not isinstance(spec, dict):
        raise InvalidInputError(f"model: expected an object, got {type(spec).__name__}")
    unknown = sorted(set(spec) - set(MODEL_KEYS))
    if unknown:
        raise _err(unknown[0], f"unknown key (known: {', '.join(MODEL_KEYS)})")
    missing = [k for k in MODEL_KEYS if k not in spec]
    if missing:
        raise _err(missing[0], "missing")
    pol = spec["policy"]
    if pol not in POLICY_CLASSES:
        raise _err("policy", f"{pol!r} is not one of {', '.join(POLICY_CLASSES)}")
    if pol == "AsymmetricActorCriticPolicy" and algorithm != "PPO":
        raise _err("policy", "the asymmetric actor-critic is a PPO policy")
    dim = spec["obs_dim"]
    max_dim, max_w, max_n = (_core.POLICY_MAX_INPUT_DIM, _core.POLICY_MAX_WIDTH,
                             _core.POLICY_MAX_HIDDEN_LAYERS)  # fmt: skip
    if isinstance(dim, bool) or not isinstance(dim, int) or not 1 <= dim <= max_dim:
        raise _err("obs_dim", f"expected an integer in [1, {max_dim}], got {dim!r}")
    arch = spec["net_arch"]
    if (
        not isinstance(arch, list)
        or not 1 <= len(arch) <= max_n
        or not all(isinstance(w, int) and not isinstance(w, bool) and 1 <= w <= max_w for w in arch)
    ):
        raise _err("net_arch", f"expected 1 to {max_n} layer widths in [1, {max_w}], got {arch!r}")
    act = spec["activation"]
    if act not in ACTIVATIONS:
        raise _err("activation", f"{act!r} is not one of {', '.join(ACTIVATIONS)}")
    return {"policy": pol, "obs_dim": dim, "net_arch": list(arch), "activation": act}


def model_spec(model: Any) -> dict[str, Any]:
    """The ``"model"`` sidecar entry of a live SB3 model: what rebuilding its network needs."""
    import torch

    kw = dict(getattr(model, "policy_kwargs", {}) or {})
    act = kw.get("activation_fn", torch.nn.Tanh)
    names = {torch.nn.Tanh: "tanh", torch.nn.ReLU: "relu"}
    if act not in names:
        raise ValueError(f"policy activation {act!r} is not one of {', '.join(ACTIVATIONS)}")
    arch = kw.get("net_arch", [64, 64])
    asym = type(model.policy).__name__ == "AsymmetricActorCriticPolicy"
    return {
        "policy": "AsymmetricActorCriticPolicy" if asym else "MlpPolicy",
        "obs_dim": int(np.prod(model.observation_space.shape)),
        "net_arch": [int(w) for w in arch],
        "activation": names[act],
    }


def legacy_model_spec(zpath: Path) -> dict[str, Any]:
    """The model entry of an SB3 zip whose sidecar predates it, from the plain-JSON text of its
    ``data`` member (nothing is unpickled)."""
    try:
        raw = read_zip_member(zpath, "data", "policy", MAX_DATA_BYTES)
        if raw is None:
            raise zipfile.BadZipFile("not a zip archive")
        data = json.loads(raw)
    except InvalidInputError:
        raise
    except (KeyError, ValueError, RecursionError, OSError, zipfile.BadZipFile) as e:
        raise InvalidInputError(
            f"policy: {zpath}: no readable 'data' to take the architecture from ({type(e).__name__}); "
            "add a 'model' entry to the sidecar"
        ) from None
    kw = data.get("policy_kwargs") if isinstance(data, dict) else None
    space = data.get("observation_space") if isinstance(data, dict) else None
    cls = data.get("policy_class") if isinstance(data, dict) else None
    if not isinstance(kw, dict) or not isinstance(space, dict) or not isinstance(cls, dict):
        raise InvalidInputError(
            f"policy: {zpath}: no readable policy_kwargs/observation_space in 'data'"
        )
    act = str(kw.get("activation_fn", "Tanh"))
    activation = "relu" if "ReLU" in act else "tanh" if "Tanh" in act else act
    shape = space.get("_shape")
    module = str(cls.get("__module__", ""))
    return {
        "policy": "AsymmetricActorCriticPolicy" if module.startswith("hsv_env") else "MlpPolicy",
        "obs_dim": int(np.prod(shape)) if isinstance(shape, list) and shape else shape,
        "net_arch": kw.get("net_arch", [64, 64]),
        "activation": activation,
    }


def read_weights(path: Path) -> dict[str, Any]:
    """The policy's state dict from a model zip (its ``policy.pth``) or a ``.pth`` file, loaded
    with ``weights_only=True`` (tensors only: no pickle of any object is executed)."""
    import torch

    path = Path(path)
    try:
        # a regular file only, read with a bound on the bytes actually read (hsv_env.files)
        member = None
        if path.suffix == ".zip":
            member = read_zip_member(path, WEIGHTS_MEMBER, "policy", MAX_WEIGHTS_BYTES)
        raw = read_bytes(path, "policy", MAX_WEIGHTS_BYTES) if member is None else member
        sd = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except InvalidInputError:
        raise
    except (OSError, zipfile.BadZipFile, RuntimeError, ValueError, EOFError) as e:
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InvalidInputError(
            f"policy: {path}: the weights cannot be read safely ({msg})"
        ) from None
    except Exception as e:  # torch.load's refusals (UnpicklingError) and the like
        raise InvalidInputError(
            f"policy: {path}: the weights are not plain tensors ({type(e).__name__}); nothing was run"
        ) from None
    if not isinstance(sd, dict) or not all(isinstance(v, torch.Tensor) for v in sd.values()):
        raise InvalidInputError(f"policy: {path}: {WEIGHTS_MEMBER} is not a state dict of tensors")
    return sd


def _algorithm(algorithm: str) -> str:
    algo = str(algorithm).upper()
    if algo not in ALGORITHMS:
        raise InvalidInputError(f"algorithm: {algorithm!r} is not one of {', '.join(ALGORITHMS)}")
    return algo


def _mlp(prefix: str, dims: list[int], out: dict[str, tuple[int, ...]]) -> None:
    """The shapes of an SB3 ``create_mlp`` Sequential (Linear at even indices) of ``dims``."""
    for i, (n_in, n_out) in enumerate(zip(dims, dims[1:], strict=False)):
        out[f"{prefix}.{2 * i}.weight"] = (n_out, n_in)
        out[f"{prefix}.{2 * i}.bias"] = (n_out,)


def expected_shapes(algorithm: str, spec: dict[str, Any]) -> dict[str, tuple[int, ...]]:
    """Every tensor of the state dict of ``spec``'s SB3 policy, by key, with its shape: what
    [`check_weights`][hsv_env.policies.weights.check_weights] holds the weights to (the keys of SB3's ``state_dict()``)."""
    algo = _algorithm(algorithm)
    spec = check_model_spec(spec, algo)
    d, arch, a = spec["obs_dim"], spec["net_arch"], ACTION_DIM
    out: dict[str, tuple[int, ...]] = {}
    if algo == "SAC":
        _mlp("actor.latent_pi", [d, *arch], out)
        for head in ("mu", "log_std"):
            out[f"actor.{head}.weight"] = (a, arch[-1])
            out[f"actor.{head}.bias"] = (a,)
        for net in ("critic", "critic_target"):
            for q in range(SAC_CRITICS):
                _mlp(f"{net}.qf{q}", [d + a, *arch, 1], out)
        return out
    out["log_std"] = (a,)
    if spec["policy"] == "AsymmetricActorCriticPolicy":
        out["features_extractor.mask"] = (d,)
        out["pi_features_extractor.mask"] = (d,)
    _mlp("mlp_extractor.policy_net", [d, *arch], out)
    _mlp("mlp_extractor.value_net", [d, *arch], out)
    out["action_net.weight"] = (a, arch[-1])
    out["action_net.bias"] = (a,)
    out["value_net.weight"] = (1, arch[-1])
    out["value_net.bias"] = (1,)
    return out


def check_weights(algorithm: str, spec: dict[str, Any], state_dict: dict[str, Any]) -> None:
    """``state_dict`` checked against ``spec`` before any network is built: exactly the keys of
    [`expected_shapes`][hsv_env.policies.weights.expected_shapes] with those shapes, floating-point tensors only (no int, bool or
    complex), every value finite and within float32 (what the networks compute in). A refusal
    is one ``InvalidInputError`` line naming the tensor."""
    import torch

    want = expected_shapes(algorithm, spec)
    got = set(state_dict)
    if got != set(want):
        missing, extra = sorted(set(want) - got), sorted(got - set(want))
        what = f"missing {missing[0]!r}" if missing else f"unexpected {extra[0]!r}"
        raise InvalidInputError(
            f"policy: the weights do not fit the model entry {spec} ({what}; "
            f"{len(missing)} missing, {len(extra)} unexpected)"
        )
    for key, shape in want.items():
        t = state_dict[key]
        if not isinstance(t, torch.Tensor) or not t.dtype.is_floating_point:
            kind = t.dtype if isinstance(t, torch.Tensor) else type(t).__name__
            raise InvalidInputError(
                f"policy: weights: {key!r} is {kind}, expected a floating-point tensor"
            )
        if tuple(t.shape) != shape:
            raise InvalidInputError(
                f"policy: the weights do not fit the model entry {spec} ({key!r} has shape "
                f"{tuple(t.shape)}, the entry implies {shape})"
            )
        v = t.detach().to(torch.float64)
        bad = ~torch.isfinite(v) | (v.abs() > float(np.finfo(np.float32).max))
        if bool(bad.any()):
            at = tuple(int(i) for i in torch.nonzero(bad)[0])
            raise InvalidInputError(
                f"policy: weights: {key!r} must be finite and within float32, got "
                f"{float(v[at])} at index {at}"
            )


def _f32(t: Any) -> np.ndarray:
    import torch

    return np.ascontiguousarray(t.detach().to(torch.float32).cpu().numpy())


class PolicyNetwork:
    """A policy's actor in the crate's arithmetic (``hsv_env._core.PolicyNet``) behind SB3's
    ``predict``: ``predict(obs, deterministic=True) -> (actions, None)`` on one row ((d,) ->
    (3,)) or a batch ((n, d) -> (n, 3)), float32, the same bits on every CPU.

    ``algorithm``, ``spec`` (the checked model entry), ``net`` (the ``_core.PolicyNet``),
    ``observation_space`` and ``action_space`` (Boxes like SB3's), [`state_dict`][hsv_env.policies.weights.PolicyNetwork.state_dict] (the
    tensors it was built from) and [`reference`][hsv_env.policies.weights.PolicyNetwork.reference] (SB3's own network on them, torch).
    """

    def __init__(self, algorithm: str, spec: dict[str, Any], state_dict: dict[str, Any]) -> None:
        from gymnasium import spaces

        self.algorithm = _algorithm(algorithm)
        self.spec = check_model_spec(spec, self.algorithm)
        check_weights(self.algorithm, self.spec, state_dict)
        self._state_dict = dict(state_dict)
        n = len(self.spec["net_arch"])
        if self.algorithm == "SAC":
            keys = [f"actor.latent_pi.{2 * i}" for i in range(n)] + ["actor.mu"]
            head, mask = "tanh_squash", None
        else:
            keys = [f"mlp_extractor.policy_net.{2 * i}" for i in range(n)] + ["action_net"]
            head = "clip"
            asym = self.spec["policy"] == "AsymmetricActorCriticPolicy"
            mask = _f32(state_dict["pi_features_extractor.mask"]) if asym else None
        layers = [(_f32(state_dict[f"{k}.weight"]), _f32(state_dict[f"{k}.bias"])) for k in keys]
        d = self.spec["obs_dim"]
        self.net = _core.PolicyNet(d, layers, mask, self.spec["activation"], head)
        self.observation_space = spaces.Box(-np.inf, np.inf, (d,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The deterministic actions of ``observation`` (float32; (d,) or (n, d)), as SB3's
        ``predict`` gives them: PPO's mean clipped to [-1, 1], SAC's tanh-squashed mean."""
        if not deterministic:
            raise InvalidInputError(
                "deterministic: the policy network acts deterministically only "
                "(sampling is SB3's: policies.load(..., reference=True))"
            )
        x = np.asarray(observation, dtype=np.float32)
        d = self.spec["obs_dim"]
        single = x.shape == (d,)
        if not single and (x.ndim != 2 or x.shape[1] != d):
            raise InvalidInputError(f"obs: expected shape ({d},) or (n, {d}), got {x.shape}")
        a = self.net.forward(np.ascontiguousarray(x.reshape(1, d) if single else x))
        return (a[0] if single else a), None

    def state_dict(self) -> dict[str, Any]:
        """The checked tensors the network was built from."""
        return dict(self._state_dict)

    def reference(self) -> Any:
        """SB3's own policy network on the same weights ([`build`][hsv_env.policies.weights.build]): the torch reference."""
        return build(self.algorithm, self.spec, self._state_dict)

    def __repr__(self) -> str:
        return f"PolicyNetwork({self.algorithm}, {self.spec['policy']}, {self.net!r})"


def build(algorithm: str, spec: dict[str, Any], state_dict: dict[str, Any]) -> Any:
    """The SB3 policy network of ``spec`` with ``state_dict`` loaded (strict), in eval mode,
    after [`check_weights`][hsv_env.policies.weights.check_weights]: SB3's own ``predict``, the reference of [`PolicyNetwork`][hsv_env.policies.weights.PolicyNetwork]."""
    import torch
    from gymnasium import spaces

    algorithm = _algorithm(algorithm)
    spec = check_model_spec(spec, algorithm)
    check_weights(algorithm, spec, state_dict)
    obs = spaces.Box(-np.inf, np.inf, (spec["obs_dim"],), np.float32)
    act = spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)
    kw: dict[str, Any] = {
        "net_arch": spec["net_arch"],
        "activation_fn": {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[spec["activation"]],
    }

    def lr(_: float) -> float:
        return 0.0

    if algorithm == "SAC":
        from stable_baselines3.sac.policies import SACPolicy

        policy: BasePolicy = SACPolicy(obs, act, lr, **kw)
    elif spec["policy"] == "AsymmetricActorCriticPolicy":
        from .asymmetric import AsymmetricActorCriticPolicy  # a torch module: with the extra only

        mask = state_dict["pi_features_extractor.mask"]
        policy = AsymmetricActorCriticPolicy(obs, act, lr, actor_mask=mask.numpy(), **kw)
    else:
        from stable_baselines3.common.policies import ActorCriticPolicy

        policy = ActorCriticPolicy(obs, act, lr, **kw)
    try:
        policy.load_state_dict(state_dict, strict=True)
    except (RuntimeError, ValueError) as e:
        first = str(e).strip().splitlines()
        raise InvalidInputError(
            f"policy: the weights do not fit the model entry {spec} ({first[0] if first else e})"
        ) from None
    policy.set_training_mode(False)
    return policy


__all__ = [
    "ACTION_DIM",
    "PolicyNetwork",
    "build",
    "check_model_spec",
    "check_weights",
    "expected_shapes",
    "legacy_model_spec",
    "model_spec",
    "read_weights",
]
