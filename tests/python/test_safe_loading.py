"""Loading a policy executes nothing from its files: weights through ``torch.load(...,
weights_only=True)``, checked against the JSON sidecar's architecture before anything is built,
no pickle ever run. The packaged policies act through the Rust network (the crate's arithmetic):
bit for bit the recorded actions on every CPU, and SB3's torch ``predict`` to a tolerance (torch's
kernels round differently on different CPUs)."""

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

import torch  # noqa: E402

from hsv_env import policies  # noqa: E402
from hsv_env.errors import InvalidInputError  # noqa: E402
from hsv_env.policies import golden, weights  # noqa: E402

GOLDEN = Path(__file__).parent / "data" / "packaged_policy_actions.json"
#: |Rust − torch| bound of an action: torch's float32 sums carry ~1e-6 of relative error
TORCH_TOLERANCE = 1e-5


@pytest.mark.parametrize("name", sorted(policies.PACKAGED))
def test_packaged_policies_act_bit_for_bit_as_recorded(name):
    # recorded by python -m hsv_env.policies.golden (the Rust network: the same bits on every CPU)
    ref = json.loads(GOLDEN.read_text())[name]
    net = policies.load(name).model
    x = np.asarray(ref["inputs"], np.float32)
    assert np.array_equal(x, golden.inputs(net.spec["obs_dim"]))  # the command's inputs
    a, state = net.predict(x, deterministic=True)
    assert state is None and a.dtype == np.float32 and a.shape == (len(x), 3)
    assert [[float(v).hex() for v in row] for row in a] == ref["actions_hex"]
    # one row at a time: the same bits as in the batch
    for row, want in zip(x, a, strict=True):
        one, _ = net.predict(row)
        assert one.shape == (3,) and [float(v).hex() for v in one] == [float(v).hex() for v in want]


@pytest.mark.parametrize("name", sorted(policies.PACKAGED))
def test_packaged_policies_agree_with_sb3_to_a_tolerance(name):
    rust = policies.load(name).model
    ref = policies.load(name, reference=True).model
    assert type(ref).__name__ == "ActorCriticPolicy"  # SB3's own network, torch
    d = rust.spec["obs_dim"]
    x = np.random.default_rng(1).normal(0.0, 3.0, (300, d)).astype(np.float32)
    a, _ = rust.predict(x)
    b, _ = ref.predict(x, deterministic=True)
    assert np.abs(a - b).max() <= TORCH_TOLERANCE
    assert np.abs(a).max() <= 1.0


def _random_policy(kind: str, activation: str, obs_dim: int = 11, arch=(9, 7)):
    """An SB3 policy of ``kind`` with random weights (large enough to saturate some actions),
    with its model entry."""
    from gymnasium import spaces

    torch.manual_seed(3)
    spec = {"policy": "AsymmetricActorCriticPolicy" if kind == "asym" else "MlpPolicy",
            "obs_dim": obs_dim, "net_arch": list(arch), "activation": activation}  # fmt: skip
    algo = "SAC" if kind == "sac" else "PPO"
    obs = spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
    act = spaces.Box(-1.0, 1.0, (3,), np.float32)
    fn = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[activation]
    kw = {"net_arch": list(arch), "activation_fn": fn}
    if kind == "sac":
        from stable_baselines3.sac.policies import SACPolicy

        pol = SACPolicy(obs, act, lambda _: 0.0, **kw)
    elif kind == "asym":
        from hsv_env.policies.asymmetric import AsymmetricActorCriticPolicy

        mask = (np.arange(obs_dim) % 4 != 1).astype(np.float32)
        pol = AsymmetricActorCriticPolicy(obs, act, lambda _: 0.0, actor_mask=mask, **kw)
    else:
        from stable_baselines3.common.policies import ActorCriticPolicy

        pol = ActorCriticPolicy(obs, act, lambda _: 0.0, **kw)
    with torch.no_grad():
        for p in pol.parameters():
            p.normal_(0.0, 0.8)
    pol.set_training_mode(False)
    return algo, spec, pol


@pytest.mark.parametrize("kind", ["ppo", "asym", "sac"])
@pytest.mark.parametrize("activation", ["tanh", "relu"])
def test_every_policy_kind_acts_as_sb3_predicts(kind, activation):
    algo, spec, pol = _random_policy(kind, activation)
    net = weights.PolicyNetwork(algo, spec, pol.state_dict())
    x = np.random.default_rng(2).normal(0.0, 2.0, (64, spec["obs_dim"])).astype(np.float32)
    a, _ = net.predict(x)
    b, _ = pol.predict(x, deterministic=True)
    assert np.abs(a - b).max() <= TORCH_TOLERANCE, np.abs(a - b).max()
    assert np.abs(a).max() > 0.5  # the weights are large enough to test the heads
    if kind != "sac":
        assert (np.abs(a) == 1.0).any()  # PPO's clip to the action space is in
    if kind == "asym":  # the masked inputs do not move the action
        y = x.copy()
        y[:, 1::4] = 1e6
        assert np.array_equal(net.predict(y)[0], a)
    ref = net.reference()
    # two torch paths: their kernels (and roundings) may follow the CPU kind, so to a tolerance
    assert np.abs(ref.predict(x, deterministic=True)[0] - b).max() <= TORCH_TOLERANCE


def test_sampling_is_refused_and_shapes_are_checked():
    net = policies.load("ppo").model
    with pytest.raises(InvalidInputError, match="deterministic"):
        net.predict(np.zeros(124, np.float32), deterministic=False)
    with pytest.raises(InvalidInputError, match=r"\(124,\) or \(n, 124\)"):
        net.predict(np.zeros((2, 3, 124), np.float32))
    with pytest.raises(InvalidInputError, match="finite"):
        net.predict(np.full(124, np.nan, np.float32))


def test_no_torch_network_is_built_to_act(monkeypatch):
    from stable_baselines3.common import policies as sb3_policies

    def refuse(*a, **k):
        raise AssertionError("a torch network was built")

    monkeypatch.setattr(sb3_policies.ActorCriticPolicy, "__init__", refuse)
    pol = policies.load("ppo_residual")
    assert pol(np.zeros(25, np.float32)).shape == (3,)


def _packaged_sd():
    return weights.read_weights(policies._files() / f"{policies.PACKAGED['ppo']}.pth")


def _spec():
    return dict(json.loads((policies._files() / f"{policies.PACKAGED['ppo']}.json").read_text())
                ["policy"]["model"])  # fmt: skip


@pytest.mark.parametrize("edit,match", [
    (lambda sd: sd["mlp_extractor.policy_net.2.weight"].__setitem__((3, 4), float("nan")),
     r"'mlp_extractor\.policy_net\.2\.weight' must be finite.*nan at index \(3, 4\)"),
    (lambda sd: sd["action_net.bias"].__setitem__(1, float("inf")), r"'action_net\.bias' must be finite"),
    (lambda sd: sd["value_net.bias"].__setitem__(0, float("-inf")), r"'value_net\.bias' must be finite"),
    (lambda sd: sd.__setitem__("log_std", torch.zeros(3, dtype=torch.int64)), "is torch.int64, expected a floating"),
    (lambda sd: sd.__setitem__("action_net.bias", torch.zeros(3, dtype=torch.bool)), "is torch.bool"),
    (lambda sd: sd.__setitem__("action_net.bias", torch.zeros(3, dtype=torch.complex64)), "is torch.complex64"),
    (lambda sd: sd.__setitem__("action_net.bias", torch.full((3,), 1e300, dtype=torch.float64)), "within float32"),
    (lambda sd: sd.__setitem__("mlp_extractor.policy_net.2.weight", torch.zeros(128, 127)),
     r"'mlp_extractor\.policy_net\.2\.weight' has shape \(128, 127\), the entry implies \(128, 128\)"),
    (lambda sd: sd.pop("action_net.weight"), "missing 'action_net.weight'"),
    (lambda sd: sd.__setitem__("extra.weight", torch.zeros(2)), "unexpected 'extra.weight'"),
])  # fmt: skip
def test_bad_weights_are_refused_before_anything_is_built(edit, match, monkeypatch):
    sd = {k: v.clone() for k, v in _packaged_sd().items()}
    edit(sd)
    built = []
    monkeypatch.setattr(weights._core, "PolicyNet", lambda *a, **k: built.append(a))
    for make in (weights.PolicyNetwork, weights.build):
        with pytest.raises(InvalidInputError, match=match) as e:
            make("PPO", _spec(), sd)
        assert "\n" not in str(e.value)
    assert built == []


@pytest.mark.parametrize("field,value,match", [
    ("obs_dim", 125, r"'mlp_extractor\.policy_net\.0\.weight' has shape \(128, 124\), the entry implies \(128, 125\)"),
    ("net_arch", [128, 64], r"has shape \(128, 128\), the entry implies \(64, 128\)"),
    ("net_arch", [128], "unexpected 'mlp_extractor.policy_net.2.bias'"),
])  # fmt: skip
def test_weights_that_do_not_match_the_declared_architecture(field, value, match):
    spec = {**_spec(), field: value}
    with pytest.raises(InvalidInputError, match=match):
        weights.PolicyNetwork("PPO", spec, _packaged_sd())


def test_the_rust_network_refuses_what_does_not_chain():
    from hsv_env import _core

    w = np.zeros((4, 3), np.float32)
    with pytest.raises(InvalidInputError, match="takes 5 inputs, the layer before gives 4"):
        _core.PolicyNet(3, [(w, np.zeros(4, np.float32)), (np.zeros((3, 5), np.float32),
                        np.zeros(3, np.float32))], None, "tanh", "clip")  # fmt: skip
    with pytest.raises(InvalidInputError, match="activation"):
        _core.PolicyNet(3, [(w, np.zeros(4, np.float32))], None, "sigmoid", "clip")
    bad = w.copy()
    bad[1, 2] = np.nan
    with pytest.raises(InvalidInputError, match=r"layers\[0\]\.weight: must be finite"):
        _core.PolicyNet(3, [(bad, np.zeros(4, np.float32))], None, "tanh", "clip")


@pytest.mark.parametrize("key,value,match", [
    ("mean", 1e308, "obs_norm.mean: must fit float32"),
    ("var", 1e39, "obs_norm.var: must fit float32"),
    ("clip_obs", 1e300, "obs_norm.clip_obs: must fit float32"),
    ("epsilon", 1e-60, r"sqrt\(var \+ epsilon\) must be finite and > 0"),
])  # fmt: skip
def test_obs_norm_that_overflows_float32_is_refused(key, value, match):
    norm = dict(json.loads((policies._files() / f"{policies.PACKAGED['ppo']}.json").read_text())
                ["policy"]["obs_norm"])  # fmt: skip
    if key in ("mean", "var"):
        norm[key] = list(norm[key])
        norm[key][5] = value
    else:
        norm[key] = value
    if key == "epsilon":  # var 0: the float32 sqrt(0 + 1e-60) is 0
        norm["var"] = [0.0] * len(norm["var"])
    with pytest.raises(InvalidInputError, match=match):
        policies.check_obs_norm(norm)


def test_threads_share_one_network():
    import threading

    net = policies.load("ppo").model
    x = np.random.default_rng(5).normal(0.0, 1.0, (512, 124)).astype(np.float32)
    want, _ = net.predict(x)
    got: list = []
    ts = [threading.Thread(target=lambda: got.append(net.predict(x)[0])) for _ in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert len(got) == 4 and all(np.array_equal(g, want) for g in got)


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
