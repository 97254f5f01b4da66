"""The typed training configuration: ``extends:`` resolution, checked keys, the config index."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hsv_env.train.config import TrainConfig, load_config, merge, resolve

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "train" / "configs"
ALL = sorted(CONFIGS.rglob("*.yaml"))


@pytest.mark.parametrize("path", ALL, ids=lambda p: p.relative_to(CONFIGS).as_posix())
def test_every_config_loads_and_round_trips(path: Path) -> None:
    cfg = load_config(path)
    assert cfg.total_timesteps > 0 and cfg.env.get("conditions") in ("realistic", "ideal")
    assert TrainConfig.from_dict(cfg.to_dict()) == cfg


def test_shipped_configs_carry_the_policies_names_and_trained_them() -> None:
    import json

    from hsv_env.policies import PACKAGED, _files

    for name in PACKAGED:
        cfg = load_config(CONFIGS / f"{name}.yaml")
        shipped = json.loads((_files() / f"{PACKAGED[name]}.json").read_text())["config"]
        # the policy's recorded training config is this file's (the keys the run read)
        for key in (
            "algorithm",
            "total_timesteps",
            "frame_stack",
            "features",
            "residual",
            "penalty",
            "env",
            "ppo",
        ):
            want, got = shipped.get(key), getattr(cfg, key)
            assert (got or None) == (want or None), (name, key, got, want)


#: Settings of a run that the command line gives and the file's defaults do not: the seed
#: (``--seed``: the shipped faults residual is seed 2) and how often checkpoints are written.
RUN_SETTINGS = ("seed", "checkpoint_freq_steps")


@pytest.mark.parametrize("name", ["ppo", "ppo_residual", "ppo_residual_faults"])
def test_a_shipped_config_resolves_to_the_config_its_policy_recorded(name: str) -> None:
    """Every key of the resolved file (through ``base.yaml``) is the one the packaged policy's
    training recorded, defaults filled on both sides, but the run settings."""
    import json

    from hsv_env.policies import PACKAGED, _files

    recorded = json.loads((_files() / f"{PACKAGED[name]}.json").read_text())["config"]
    want = TrainConfig.from_dict(recorded).to_dict()
    got = load_config(CONFIGS / f"{name}.yaml").to_dict()
    assert set(got) == set(want)
    assert {k: v for k, v in got.items() if k not in RUN_SETTINGS} == {
        k: v for k, v in want.items() if k not in RUN_SETTINGS
    }


def test_the_shipped_configs_share_one_base() -> None:
    import yaml

    for name in ("ppo", "ppo_residual"):
        raw = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())
        assert raw["extends"] == "base.yaml", name
        assert "env" not in raw and "vec_normalize" not in raw, name  # said once, in the base


def test_experiments_are_small_overrides_and_archives_pin_their_conditions() -> None:
    import yaml

    for path in sorted((CONFIGS / "experiments").glob("*.yaml")):
        raw = yaml.safe_load(path.read_text())
        assert "extends" in raw and len(raw) <= 8, path.name  # extends plus the keys that differ
    for path in sorted((CONFIGS / "archive").glob("*.yaml")):
        assert load_config(path).env["conditions"] in ("realistic", "ideal"), path.name
        text = path.read_text()
        # an archived file never extends a living configuration (it must keep reproducing)
        m = re.search(r"^extends: (.+)$", text, re.M)
        assert m is None or "/" not in m.group(1), path.name


def test_extends_merges_sections_replaces_values_and_null_removes(tmp_path: Path) -> None:
    (tmp_path / "base.yaml").write_text(
        "total_timesteps: 100\nseed: 3\nppo: {learning_rate: 0.1, n_epochs: 5}\nsac: {tau: 0.1}\n"
    )
    (tmp_path / "child.yaml").write_text(
        "extends: base.yaml\nseed: 4\nppo: {n_epochs: 2}\nsac: null\n"
    )
    cfg = load_config(tmp_path / "child.yaml")
    assert cfg.seed == 4 and cfg.total_timesteps == 100
    assert cfg.ppo == {"learning_rate": 0.1, "n_epochs": 2} and cfg.sac == {}
    assert merge({"a": {"b": 1, "c": 2}}, {"a": {"c": None}}) == {"a": {"b": 1}}


def test_bad_configs_name_the_key(tmp_path: Path) -> None:
    def bad(text: str, match: str) -> None:
        p = tmp_path / "bad.yaml"
        p.write_text(text)
        with pytest.raises(ValueError, match=match):
            load_config(p)

    bad("total_timesteps: 10\nlearnin_rate: 3\n", "unknown key 'learnin_rate'")
    bad("total_timesteps: 10\neval: {freq: 3}\n", r"eval: unknown key 'freq'")
    bad("total_timesteps: 10\npolicy: {activation: gelu}\n", "policy.activation")
    bad("total_timesteps: -1\n", "total_timesteps")
    bad("seed: 1\n", "total_timesteps: required")
    bad("total_timesteps: 10\nalgorithm: a2c\n", "algorithm")
    bad(
        "total_timesteps: 10\noversample: {altitude: [4, 3], fraction: 0.5}\n",
        "oversample.altitude",
    )
    bad("extends: nowhere.yaml\ntotal_timesteps: 10\n", "extends: no configuration")
    (tmp_path / "a.yaml").write_text("extends: b.yaml\n")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\n")
    with pytest.raises(ValueError, match="cycle"):
        resolve(tmp_path / "a.yaml")


def test_train_readme_lists_every_config_in_one_line() -> None:
    text = (ROOT / "train" / "README.md").read_text()
    for path in ALL:
        rel = path.relative_to(CONFIGS).as_posix()
        lines = [ln for ln in text.splitlines() if ln.startswith(f"- `{rel}`: ")]
        assert len(lines) == 1, (rel, lines)


def test_sweep_summary_says_when_the_kept_model_is_the_untrained_one(tmp_path: Path) -> None:
    from hsv_env.train.sweep import kept_model, summarize, write_tables

    def trial(combo: int, seed: int, best: int) -> dict:
        return {"combo": combo, "seed": seed, "score": 99.0 - combo, "success_rate": 1.0, "rms": 0.05,
                "best_timesteps": best, "timesteps": 1000, "wall_time_s": 1.0, "env_steps_per_s": 1.0,
                "run_dir": f"r{combo}{seed}", "overrides": {"ppo.n_epochs": combo}}  # fmt: skip

    trials = [trial(0, 0, 500), trial(0, 1, 1000), trial(1, 0, 0), trial(1, 1, 500), trial(2, 0, 0)]
    combos = [{"ppo.n_epochs": 0}, {"ppo.n_epochs": 1}, {"ppo.n_epochs": 2}]
    summary = summarize(trials, combos)
    by = {r["config"]: r for r in summary}
    assert [by[c]["untrained_kept"] for c in ("c00", "c01", "c02")] == [0, 1, 1]
    write_tables(tmp_path, trials, summary, {"ppo.n_epochs": [0, 1, 2]})
    md = (tmp_path / "summary.md").read_text()
    assert "untrained in 1 of 2 seeds" in md and "**untrained** (best_timesteps = 0)" in md
    assert (
        "Untrained: the kept model of c01, c02" in md
        or "Untrained: the kept model of c02, c01" in md
    )
    assert kept_model(0, 3) == "trained"
    assert "untrained_kept" in (tmp_path / "summary.csv").read_text().splitlines()[0]


def test_report_curves_take_packaged_names(tmp_path: Path) -> None:
    from hsv_env.cli.report import curves, training_metadata

    assert training_metadata("ppo")["learning_curve"]  # the metadata shipped with the policy
    with pytest.raises(SystemExit, match="neither a packaged policy nor a run"):
        training_metadata(str(tmp_path / "nothing"))
    out = tmp_path / "curves.png"
    curves({"PPO": ["ppo"], "PPO residual": ["ppo_residual"]}, out)
    assert out.stat().st_size > 10_000


TINY_CURRICULUM = """
total_timesteps: 64
num_envs: 2
seed: 3
env:
  conditions: {altitude: [26000, 43000], altitude_weights: [[38000, 43000, 1]]}
curriculum:
  - {timestep: 0, conditions: {base: ideal, rate_noise: 0.01}}
  - [40, {altitude: [26000, 43000], altitude_weights: [[38000, 43000, 1]]}]
"""


def test_a_curriculum_parses_and_switches_the_rust_batch(tmp_path: Path) -> None:
    import numpy as np

    from hsv_env.train.ppo import Curriculum, make_training_venv

    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_CURRICULUM)
    cfg = load_config(path)
    assert TrainConfig.from_dict(cfg.to_dict()) == cfg
    assert [s.timestep for s in cfg.curriculum] == [0, 40]
    assert cfg.curriculum[0].conditions["airspeed"] == [4590.0, 4590.0]  # the core's full form
    venv = make_training_venv(cfg)
    assert venv.get_attr("conditions")[0]["altitude_weights"] == [[38000.0, 43000.0, 1.0]]
    curriculum = Curriculum(venv, cfg.curriculum)
    assert curriculum.update(0) and not curriculum.update(39)
    venv.reset()
    assert venv.scenario(0)["initial"]["altitude"] == 33000.0
    assert venv.scenario(1)["sensors"]["rate_noise"] == 0.01
    assert curriculum.update(40) and curriculum.current == 1
    actions = np.zeros((2, 3), dtype=np.float32)
    for _ in range(1000):  # up to the time limit: the autoresets draw from the second stage
        venv.step_async(actions)
        _, _, dones, _ = venv.step_wait()
        if dones.all():
            break
    for i in range(2):
        h = venv.reset_infos[i]["scenario"]["initial"]["altitude"]
        assert 38000.0 <= h <= 43000.0


@pytest.mark.parametrize(
    ("curriculum", "message"),
    [
        ("ideal", "curriculum: expected a list"),
        ([{"timestep": 0}], r"curriculum\[0\]\.conditions: required"),
        ([{"timestep": -1, "conditions": "ideal"}], r"curriculum\[0\]\.timestep"),
        ([{"timestep": 0, "conditions": {"altitude": [1, 2]}}], "conditions.altitude"),
        ([{"timestep": 0, "conditions": 3}], r"curriculum\[0\]\.conditions: expected"),
        ([[5, "ideal"], [5, "realistic"]], "increase strictly"),
        ([{"timestep": 0, "conditions": "ideal", "when": 1}], "unknown key 'when'"),
    ],
)
def test_bad_curricula_name_the_stage(curriculum, message) -> None:
    with pytest.raises(ValueError, match=message):
        TrainConfig.from_dict({"total_timesteps": 10, "curriculum": curriculum})
    with pytest.raises(ValueError, match="curriculum: switches the distribution"):
        TrainConfig.from_dict(
            {"total_timesteps": 10, "curriculum": [[0, "ideal"]],
             "oversample": {"altitude": [38000, 42000], "fraction": 0.5}}
        )  # fmt: skip


def test_a_faults_config_trains_and_validates_on_the_faults_env() -> None:
    from hsv_env import _core
    from hsv_env.train.ppo import make_training_venv, policy_config, validation_suite

    cfg = load_config(CONFIGS / "experiments" / "ppo_residual_faults_delay04.yaml")
    assert cfg.env_id == "HSVCentroidFaults-v0"
    assert TrainConfig.from_dict(cfg.to_dict()) == cfg
    kw = cfg.env_kwargs()
    faults = dict(_core.FAULTS_ENV_KWARGS)
    # the faults env's keywords, the configuration's on top (its delays, the base's conditions)
    assert kw["fault_weights"] == faults["fault_weights"]
    assert kw["severity_weights"] == faults["severity_weights"]
    assert kw["delay_steps"] == [0, 4] and kw["conditions"] == "realistic"
    assert policy_config(cfg)["env_kwargs"] == kw
    # the plain env's configuration has none of them
    assert "fault_weights" not in cfg.replace(env_id="HSVCentroid-v0").env_kwargs()

    venv = make_training_venv(cfg.replace(num_envs=64))  # the Rust batch of the faults env
    venv.reset()
    scen = [venv.scenario(i) for i in range(64)]
    kinds = {s["fault"]["kind"] for s in scen}
    assert kinds <= set(_core.FAULT_KINDS) and len(kinds) >= 3, kinds
    assert {s["severity"] for s in scen} <= {"mild", "moderate", "severe"}
    delays = {s["delay"] for s in scen}
    assert delays <= set(range(5)) and max(delays) >= 2, delays
    assert all(s["sensors"]["rate_noise"] > 0 for s in scen)  # the realistic sensors

    val = validation_suite(kw, 6)  # tuning seeds, drawn from the same distribution
    eps = val["episodes"]
    assert len(eps) == 18 and {e["severity"] for e in eps} == {"mild", "moderate", "severe"}
    assert all(e["seed"] >= 900_000 for e in eps)
    assert {e["options"]["fault"]["kind"] for e in eps} - {"none"}
    assert any(e["options"]["delay"] >= 2 for e in eps)
    # a plain configuration's validation keeps every severity and draws no fault
    plain = validation_suite(load_config(CONFIGS / "ppo_residual.yaml").env_kwargs(), 2)
    assert len(plain["episodes"]) == 8
    assert {e["options"]["fault"]["kind"] for e in plain["episodes"]} == {"none"}


def test_an_unknown_env_id_names_the_key() -> None:
    with pytest.raises(ValueError, match="env_id: 'HSVCentroid-v9' is not one of"):
        TrainConfig.from_dict({"total_timesteps": 10, "env_id": "HSVCentroid-v9"})


def test_the_faults_report_scores_each_kind_where_the_oracle_flies(tmp_path: Path) -> None:
    import csv
    import importlib.util

    from hsv_env.evaluation import load_suite

    spec = importlib.util.spec_from_file_location(
        "faults_report", ROOT / "train" / "faults_report.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    eps = load_suite("faults")["episodes"]
    first = {e["options"]["fault"]["kind"]: e["id"] for e in reversed(eps)}  # each kind's first
    rows = []
    for e in eps:
        oracle_fails = e["id"] == first["effectiveness"]
        for name, rms in (("mine", 0.06), ("tsmc_smdo", 0.1), ("indi", 0.2), ("oracle", 0.08)):
            # mine fails the episode the oracle fails (not counted) and one of rate_limit (counted)
            fails = (name in ("mine", "oracle") and oracle_fails) or (
                name == "mine" and e["id"] == first["rate_limit"]
            )
            rows.append({"controller": name, "id": e["id"], "success": str(not fails),
                         "rms_after_onset": "nan" if fails else str(rms)})  # fmt: skip
    path = tmp_path / "episodes.csv"
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["controller", "id", "success", "rms_after_onset"])
        w.writeheader()
        w.writerows(rows)
    fig = mod.report(path, "mine", ["tsmc_smdo", "indi"])
    assert set(fig) == {"none", "effectiveness", "stuck", "rate_limit"}
    eff, rate = fig["effectiveness"], fig["rate_limit"]
    assert eff["oracle_flies"] == eff["episodes"] - 1
    assert eff["rows"]["mine"]["success_pct"] == 100.0
    assert rate["rows"]["mine"]["success_where_oracle_flies"] == [249, 250]
    d = eff["rows"]["mine"]["vs_tsmc_smdo"]
    assert d["n"] == 249 and abs(d["mean"] + 0.04) < 1e-12 and abs(d["relative_pct"] + 40) < 1e-9
    assert eff["best_baseline"] == "tsmc_smdo"
    assert abs(eff["gap_closed"] - 2.0) < 1e-9  # 0.04 closed of a 0.02 gap
    assert "closes 200 %" in mod.markdown(fig, "mine", ["tsmc_smdo", "indi"])
    # a uniform 40 % gain: every tenth, every delay, every kind shows it, better on every episode
    table = mod.split(path, "mine", "tsmc_smdo")
    kind_rows = [ln for ln in table.splitlines()
                 if ln.startswith(("| none", "| eff", "| stuck", "| rate"))]  # fmt: skip
    assert len(kind_rows) == 4
    for ln in kind_rows:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        assert cells[2] == cells[3] == "-40.0%", ln
        assert "0: -0.0400 (-40.0%), 1.00" in cells[6] and "1: -0.0400 (-40.0%), 1.00" in cells[6]


def test_the_median_seed_ships_and_commands_read_as_typed(tmp_path: Path) -> None:
    import json

    from hsv_env.train.ppo import median_seed, run_command

    runs = []
    for seed, score in ((0, 0.3), (1, 0.1), (2, 0.2)):
        run = tmp_path / f"s{seed}"
        run.mkdir()
        meta = {
            "best": {"score_rms": score},
            "config": {"seed": seed},
            "validation": {"episodes": 24},
        }
        (run / "metadata.json").write_text(json.dumps(meta))
        runs.append(run)
    chosen, record = median_seed(runs)
    assert chosen == runs[2] and record["shipped"] == "seed 2"
    assert record["validation_score_rms_after_onset_deg_s"] == {
        "seed 0": 0.3,
        "seed 1": 0.1,
        "seed 2": 0.2,
    }
    assert "24 validation episodes" in record["rule"]
    with pytest.raises(ValueError, match="odd number"):
        median_seed(runs[:2])
    assert (
        run_command(["/x/hsv_env/train/__main__.py", "--seed", "1"])
        == "python -m hsv_env.train --seed 1"
    )
    assert run_command(["train.py", "--seed", "1"]) == "train.py --seed 1"
