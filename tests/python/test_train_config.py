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

    for name in ("ppo", "ppo_residual"):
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
