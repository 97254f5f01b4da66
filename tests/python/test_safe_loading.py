"""Loading a policy executes nothing from its files: weights through ``torch.load(...,
weights_only=True)``, the network rebuilt from the JSON sidecar, no pickle ever run. The shipped
policies act bit for bit as they did when SB3's own loader read them."""

from __future__ import annotations

import base64
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from hsv_env import policies  # noqa: E402
from hsv_env.errors import InvalidInputError  # noqa: E402

GOLDEN = Path(__file__).parent / "data" / "packaged_policy_actions.json"


@pytest.mark.parametrize("name", sorted(policies.PACKAGED))
def test_packaged_policies_act_as_with_the_sb3_loader(name):
    # the network's actions on fixed inputs, recorded once with SB3's PPO.load on the original zips
    ref = json.loads(GOLDEN.read_text())[name]
    net = policies.load(name).model
    x = np.asarray(ref["inputs"], np.float32)
    a, _ = net.predict(x, deterministic=True)
    assert [[float(v).hex() for v in row] for row in a] == ref["actions_hex"]


def test_packaged_policies_ship_weights_only():
    files = sorted(
        p.name for p in policies._files().iterdir() if p.suffix in (".zip", ".pkl", ".pth")
    )
    assert files == sorted(f"{stem}.pth" for stem in policies.PACKAGED.values())


class _Payload:
    def __init__(self, target: Path) -> None:
        self.target = target

    def __reduce__(self):
        import os

        return (os.system, (f"touch {self.target}",))


def _malicious_run(tmp_path: Path, marker: Path) -> Path:
    """A run directory whose model zip carries an os.system payload in lr_schedule, beside real
    weights and a real sidecar."""
    run = tmp_path / "run"
    run.mkdir()
    stem = policies.PACKAGED["ppo"]
    meta = json.loads((policies._files() / f"{stem}.json").read_text())
    entry = dict(meta["policy"])
    entry.pop(
        "model", None
    )  # the loader falls back to the zip's data: it must still not unpickle it
    data = {
        "policy_kwargs": {":type:": "<class 'dict'>", "net_arch": [128, 128],
                          "activation_fn": "<class 'torch.nn.modules.activation.Tanh'>"},
        "observation_space": {":type:": "<class 'gymnasium.spaces.box.Box'>", "_shape": [124]},
        "policy_class": {":type:": "<class 'abc.ABCMeta'>", "__module__": "stable_baselines3.common.policies"},
        "lr_schedule": {":type:": "<class 'function'>",
                        ":serialized:": base64.b64encode(pickle.dumps(_Payload(marker))).decode()},
    }  # fmt: skip
    with zipfile.ZipFile(run / "best_model.zip", "w") as z:
        z.writestr("data", json.dumps(data))
        z.writestr("policy.pth", (policies._files() / f"{stem}.pth").read_bytes())
        z.writestr("_stable_baselines3_version", "2.0.0")
    (run / ("best_model" + policies.SIDECAR_SUFFIX)).write_text(json.dumps(entry))
    return run


def test_malicious_zip_does_not_execute(tmp_path):
    marker = tmp_path / "pwned"
    run = _malicious_run(tmp_path, marker)
    # the payload is live: SB3's loader would run it
    pickle.loads(base64.b64decode(json.loads(zipfile.ZipFile(run / "best_model.zip").read("data"))
                                  ["lr_schedule"][":serialized:"]))  # fmt: skip
    assert marker.exists()
    marker.unlink()
    pol = policies.load(run)
    assert pol(np.zeros(25, np.float32)).shape == (3,)
    assert not marker.exists()


@pytest.mark.filterwarnings("ignore:Detected pickle protocol")
def test_pickled_weights_are_refused(tmp_path):
    marker = tmp_path / "pwned"
    run = _malicious_run(tmp_path, marker)
    z = run / "best_model.zip"
    rebuilt = tmp_path / "x.zip"
    with zipfile.ZipFile(z) as src, zipfile.ZipFile(rebuilt, "w") as dst:
        for n in src.namelist():
            dst.writestr(n, pickle.dumps(_Payload(marker)) if n == "policy.pth" else src.read(n))
    shutil.move(rebuilt, z)
    with pytest.raises(InvalidInputError, match="weights"):
        policies.load(run)
    assert not marker.exists()


def test_weights_that_do_not_fit_the_model_entry(tmp_path):
    run = _malicious_run(tmp_path, tmp_path / "unused")
    side = run / ("best_model" + policies.SIDECAR_SUFFIX)
    entry = json.loads(side.read_text())
    entry["model"] = {"policy": "MlpPolicy", "obs_dim": 124, "net_arch": [64], "activation": "tanh"}
    side.write_text(json.dumps(entry))
    with pytest.raises(InvalidInputError, match="do not fit"):
        policies.load(run)


def test_vecnormalize_statistics_round_trip_as_json(tmp_path):
    from stable_baselines3.common.vec_env import VecNormalize

    from hsv_env.policies import vecnorm
    from hsv_env.sb3 import HSVVecEnv

    vn = VecNormalize(HSVVecEnv(2, seed=0, max_episode_steps=20), clip_obs=7.0, gamma=0.98)
    vn.reset()
    for _ in range(15):
        vn.step(np.full((2, 3), 0.1, np.float32))
    path = vecnorm.save(vn, tmp_path / ("m" + vecnorm.SUFFIX))
    assert path.read_text().startswith("{")  # JSON, not a pickle
    back = vecnorm.load(path, HSVVecEnv(2, seed=0, max_episode_steps=20))
    for name in ("obs_rms", "ret_rms"):
        a, b = getattr(vn, name), getattr(back, name)
        assert (
            np.array_equal(a.mean, b.mean) and np.array_equal(a.var, b.var) and a.count == b.count
        )
    assert (back.clip_obs, back.gamma, back.epsilon) == (7.0, 0.98, vn.epsilon)
    bad = json.loads(path.read_text())
    bad["obs_rms"]["var"][0] = -1.0
    path.write_text(json.dumps(bad))
    with pytest.raises(InvalidInputError, match="obs_rms"):
        vecnorm.read(path)


def _run_with_sidecar(tmp_path: Path, entry) -> Path:
    run = _malicious_run(tmp_path, tmp_path / "unused")
    (run / ("best_model" + policies.SIDECAR_SUFFIX)).write_text(
        entry if isinstance(entry, str) else json.dumps(entry)
    )
    return run


def _good_entry() -> dict:
    return json.loads((policies._files() / f"{policies.PACKAGED['ppo']}.json").read_text())[
        "policy"
    ]


def _set(d: dict, path: str, value):
    *head, last = path.split(".")
    for k in head:
        d = d[k]
    if value is KeyError:
        del d[last]
    else:
        d[last] = value


@pytest.mark.parametrize("path,value,field", [
    ("policy_config.features.fine_error", "no", "features.fine_error"),  # was taken as true
    ("policy_config.features.fine_error_scale", 0.0, "features.fine_error_scale"),
    ("policy_config.features.integral_scale", -0.1, "features.integral_scale"),
    ("policy_config.features.integral_tau", "2", "features.integral_tau"),
    ("obs_norm.clip_obs", -5.0, "obs_norm.clip_obs"),  # was scored silently
    ("obs_norm.epsilon", 0, "obs_norm.epsilon"),
    ("obs_norm.var", KeyError, "obs_norm.var"),  # a KeyError traceback
    ("obs_norm.mean", "abc", "obs_norm.mean"),
    ("obs_norm", [1, 2], "obs_norm"),  # an AttributeError
    ("policy_config", [], "policy_config"),
    ("policy_config.frame_stack", "4", "frame_stack"),
    ("policy_config.residual", {"base": "tsmc", "k": "big"}, "residual.k"),
    ("algorithm", 3, "algorithm"),
    ("model.net_arch", [128, -1], "model.net_arch"),
    ("model.activation", "sigmoid", "model.activation"),
    ("extra", 1, "extra"),
])  # fmt: skip
def test_malformed_sidecars_name_the_field(tmp_path, path, value, field):
    entry = _good_entry()
    _set(entry, path, value)
    with pytest.raises(InvalidInputError, match=field.replace(".", r"\.")) as e:
        policies.load(_run_with_sidecar(tmp_path, entry))
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("text,what", [("[]", "object"), ("null", "object"), ("[" * 100_000, "nested"),
                                       ("{", "JSON")])  # fmt: skip
def test_unreadable_sidecars_are_one_line_errors(tmp_path, text, what):
    with pytest.raises(InvalidInputError, match=what):
        policies.load(_run_with_sidecar(tmp_path, text))


def test_a_sac_sidecar_beside_ppo_weights_is_refused_without_a_buffer(tmp_path):
    entry = _good_entry()
    entry["algorithm"] = "SAC"
    with pytest.raises(InvalidInputError, match="do not fit"):
        policies.load(_run_with_sidecar(tmp_path, entry))
