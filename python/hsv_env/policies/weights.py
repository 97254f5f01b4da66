"""Loading a learned policy without executing anything from the file.

SB3's ``PPO.load``/``SAC.load`` unpickle the ``:serialized:`` entries of a model zip's ``data``
(the schedules, the spaces, the policy class): a zip from someone else can run any code. This
module never does. It reads only

- the weights: ``policy.pth`` (inside a model zip, or a packaged ``<stem>.pth``) through
  ``torch.load(..., weights_only=True)``, which accepts tensors and plain containers only;
- the architecture: the ``"model"`` entry of the JSON sidecar (:func:`model_spec`), checked field
  by field; for a zip saved before sidecars had it, the plain-JSON fields of the zip's ``data``
  (``policy_kwargs.net_arch``, the activation's class name, the observation shape), read as text
  and never unpickled;

and rebuilds the SB3 policy network (``ActorCriticPolicy``, ``SACPolicy`` or
:class:`~hsv_env.policies.asymmetric.AsymmetricActorCriticPolicy`) from them. The result acts
exactly like the model SB3 would load (same weights, same ``predict``), but cannot be trained
further: resuming training is a job for SB3 on files one trusts.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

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
ACTIVATIONS = ("tanh", "relu")
POLICY_CLASSES = ("MlpPolicy", "AsymmetricActorCriticPolicy")
ALGORITHMS = ("PPO", "SAC")
MODEL_KEYS = ("policy", "obs_dim", "net_arch", "activation")


def _err(key: str, msg: str) -> InvalidInputError:
    return InvalidInputError(f"model.{key}: {msg}")


def check_model_spec(spec: Any, algorithm: str) -> dict[str, Any]:
    """The ``"model"`` entry of a sidecar, checked: ``policy`` (one of :data:`POLICY_CLASSES`),
    ``obs_dim`` (int ≥ 1), ``net_arch`` (1 to 8 layer widths in 1..4096), ``activation`` (one of
    :data:`ACTIVATIONS`)."""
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
    if isinstance(dim, bool) or not isinstance(dim, int) or not 1 <= dim <= 1 << 16:
        raise _err("obs_dim", f"expected an integer in [1, 65536], got {dim!r}")
    arch = spec["net_arch"]
    if (
        not isinstance(arch, list)
        or not 1 <= len(arch) <= 8
        or not all(isinstance(w, int) and not isinstance(w, bool) and 1 <= w <= 4096 for w in arch)
    ):
        raise _err("net_arch", f"expected 1 to 8 layer widths in [1, 4096], got {arch!r}")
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


def build(algorithm: str, spec: dict[str, Any], state_dict: dict[str, Any]) -> Any:
    """The SB3 policy network of ``spec`` with ``state_dict`` loaded (strict), in eval mode."""
    import torch
    from gymnasium import spaces

    algorithm = algorithm.upper()
    if algorithm not in ALGORITHMS:
        raise InvalidInputError(f"algorithm: {algorithm!r} is not one of {', '.join(ALGORITHMS)}")
    spec = check_model_spec(spec, algorithm)
    obs = spaces.Box(-np.inf, np.inf, (spec["obs_dim"],), np.float32)
    act = spaces.Box(-1.0, 1.0, (3,), np.float32)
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
        from .asymmetric import AsymmetricActorCriticPolicy

        mask = state_dict.get("pi_features_extractor.mask")
        if mask is None or tuple(mask.shape) != (spec["obs_dim"],):
            raise InvalidInputError(
                "policy: the asymmetric policy's weights have no actor mask of the right size"
            )
        policy = AsymmetricActorCriticPolicy(obs, act, lr, actor_mask=mask.numpy(), **kw)
    else:
        from stable_baselines3.common.policies import ActorCriticPolicy

        policy = ActorCriticPolicy(obs, act, lr, **kw)
    try:
        policy.load_state_dict(state_dict, strict=True)
    except RuntimeError as e:
        first = str(e).strip().splitlines()
        raise InvalidInputError(
            f"policy: the weights do not fit the model entry {spec} ({first[0] if first else e})"
        ) from None
    policy.set_training_mode(False)
    return policy


__all__ = ["build", "check_model_spec", "legacy_model_spec", "model_spec", "read_weights"]
