"""Training sweeps on Ray Tune (hsv_env.train.tune): a 2 configurations x 2 seeds sweep of a few thousand
steps on a local Ray with 2 CPUs."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("ray.tune")

ROOT = Path(__file__).resolve().parents[2]

from hsv_env.cli.tune import main as tune_main  # noqa: E402
from hsv_env.train import sweep as sweep_mod  # noqa: E402


def _tiny() -> dict:
    from hsv_env.train.ppo import load_config

    cfg = load_config(ROOT / "train" / "configs" / "archive" / "ppo_v0_baseline.yaml")
    cfg.update(total_timesteps=2048, num_envs=4, checkpoint_freq_steps=0)
    cfg["ppo"] = {**cfg["ppo"], "n_steps": 256, "batch_size": 256, "n_epochs": 1}
    cfg["eval"] = {"freq_steps": 0, "per_severity": 1}  # validated once, at the end
    return cfg


def test_two_by_two_sweep(local_ray, tmp_path):
    grid = {"ppo.learning_rate": [1e-3, 1e-4]}
    r = sweep_mod.sweep(_tiny(), json.dumps(grid), seeds=2, out=tmp_path)
    trials = r["trials"]
    assert sorted((t["overrides"]["ppo.learning_rate"], t["seed"]) for t in trials) == [
        (1e-4, 0), (1e-4, 1), (1e-3, 0), (1e-3, 1)
    ]  # fmt: skip
    for t in trials:
        run_dir = Path(t["run_dir"])
        meta = json.loads((run_dir / "metadata.json").read_text())  # written as a training run does
        assert meta["config"]["seed"] == t["seed"]
        assert meta["config"]["ppo"]["learning_rate"] == t["overrides"]["ppo.learning_rate"]
        assert meta["config"]["torch_threads"] == 1
        assert 2048 <= meta["timesteps"] <= 4096
        assert (run_dir / "best_model.zip").exists() and (run_dir / "final_model.zip").exists()
        assert t["score"] == pytest.approx(sweep_mod.validation_score(meta["best"]))
    assert len({t["run_dir"] for t in trials}) == 4
    # seeds pooled per configuration, sorted by the mean score
    summary = r["summary"]
    assert len(summary) == 2 and all(s["seeds"] == 2 for s in summary)
    assert summary[0]["score_mean"] >= summary[1]["score_mean"]
    for s in summary:
        lr = s["overrides"]["ppo.learning_rate"]
        mine = [t["score"] for t in trials if t["overrides"]["ppo.learning_rate"] == lr]
        assert s["score_mean"] == pytest.approx(sum(mine) / 2)
        assert sorted(s["scores"]) == sorted(mine)
    with (tmp_path / "summary.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [float(x["ppo.learning_rate"]) for x in rows] == [
        s["overrides"]["ppo.learning_rate"] for s in summary
    ]
    table = [ln for ln in (tmp_path / "summary.md").read_text().splitlines() if ln.startswith("|")]
    assert len(table) == 4  # header, rule and one row per configuration
    assert len(list(csv.DictReader((tmp_path / "trials.csv").open()))) == 4


def test_overrides_and_bad_grids():
    cfg = {"ppo": {"learning_rate": 1.0}, "seed": 0}
    out = sweep_mod.apply_overrides(cfg, {"ppo.learning_rate": 2.0, "policy.net_arch": [8]})
    assert out == {"ppo": {"learning_rate": 2.0}, "seed": 0, "policy": {"net_arch": [8]}}
    assert cfg["ppo"]["learning_rate"] == 1.0  # the base is not changed
    assert sweep_mod.combinations({"a": [1, 2], "b.c": [3]}) == [
        {"a": 1, "b.c": 3},
        {"a": 2, "b.c": 3},
    ]
    for bad, msg in [("{", "JSON"), ('{"ppo.learning_rate": []}', "non-empty"),
                     ('{"ppo..x": [1]}', "invalid key"), ("[1]", "object")]:  # fmt: skip
        with pytest.raises(ValueError, match=msg):
            sweep_mod.parse_grid(bad)
    with pytest.raises(ValueError, match="section"):
        sweep_mod.apply_overrides(cfg, {"seed.x": 1})
    with pytest.raises(ValueError, match="seeds"):
        sweep_mod.sweep(cfg, None, seeds=0)
    assert sweep_mod.validation_score({"success_rate": 0.5, "rms_mean": 0.25}) == 49.75
    assert (
        sweep_mod.validation_score({"success_rate": 1.0, "rms_mean": 9.0, "score_rms": 0.5}) == 99.5
    )


def test_cli_entry_and_bad_grid(tmp_path):
    import subprocess

    r = subprocess.run([sys.executable, "-m", "hsv_env.train.tune", "--help"], capture_output=True,
                       text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0 and "--grid" in r.stdout and "--seeds" in r.stdout
    # a bad grid is a user error like any other: one line, status 2, nothing written
    assert tune_main(["--grid", '{"ppo.learning_rate": 3}', "--out", str(tmp_path / "bad")]) == 2
    assert not (tmp_path / "bad").exists()
