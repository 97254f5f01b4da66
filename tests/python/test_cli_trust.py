"""Commands check their inputs before any work and write only where they should: sizes bounded,
outputs written through symbolic links (never replacing them) and never onto a FIFO or a device,
deeply nested JSON a one-line error. Each test failed before its fix."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DEEP = "[" * 100_000


def _cli(
    module: str, *args: str, cwd: Path = ROOT, timeout: float = 300
) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)  # fmt: skip


def _one_line_error(r: subprocess.CompletedProcess, key: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in r.stderr, r.stderr[-2000:]


@pytest.mark.parametrize("module,args,key", [
    ("hsv_env.evaluate", ["ppo", "--unseen", str(10**12)], "--unseen"),  # SIGABRT before
    ("hsv_env.suites.generate", ["--per-severity", str(10**12)], "--per-severity"),  # MemoryError
    ("hsv_env.perf", ["--vector-steps", str(10**12)], "--vector-steps"),  # ran until killed
    ("hsv_env.perf", ["--single-steps", "0"], "--single-steps"),  # ZeroDivisionError
    ("hsv_env.perf", ["--repeats", "0"], "--repeats"),
])  # fmt: skip
def test_sizes_are_bounded_before_any_work(tmp_path, module, args, key):
    _one_line_error(_cli(module, *args, cwd=tmp_path, timeout=120), key)


@pytest.mark.parametrize("module,args,key", [
    ("hsv_env.scenario", ["--options", DEEP], "--options"),
    ("hsv_env.bench", ["--env-kwargs", DEEP], "--env-kwargs"),
    ("hsv_env.evaluate", ["ppo", "--env-kwargs", DEEP], "--env-kwargs"),
])  # fmt: skip
def test_deeply_nested_json_is_a_one_line_error(tmp_path, module, args, key):
    _one_line_error(_cli(module, *args, cwd=tmp_path, timeout=120), key)


def test_deeply_nested_files_are_one_line_errors(tmp_path):
    deep = tmp_path / "deep.json"
    deep.write_text(DEEP)
    _one_line_error(_cli("hsv_env.scenario", "--options", str(deep), cwd=tmp_path), "nested")
    _one_line_error(_cli("hsv_env.bench", "--suite", str(deep), "--out", str(tmp_path / "b"),
                         cwd=tmp_path), "nested")  # fmt: skip


def _zero_input(csv: Path, cwd: Path) -> subprocess.CompletedProcess:
    return _cli("hsv_env.zero_input", "--duration", "0.5", "--csv", str(csv), cwd=cwd)


def test_outputs_are_written_through_symlinks(tmp_path):
    target = tmp_path / "real.csv"
    target.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    r = _zero_input(link, tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert link.is_symlink() and os.readlink(link) == str(target)  # the link was replaced before
    assert target.read_text().startswith("t,")


def test_non_regular_outputs_are_refused_before_any_work(tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    r = _zero_input(fifo, tmp_path)  # became a regular file before
    _one_line_error(r, "not a regular file")
    assert fifo.exists() and not fifo.is_file()
    _one_line_error(_zero_input(Path("/dev/null"), tmp_path), "not a regular file")
    assert Path("/dev/null").is_char_device()


def test_compare_writes_nothing_when_an_output_cannot_be_written(tmp_path):
    out = tmp_path / "figs"
    (out / "compare_paper.csv").mkdir(parents=True)  # the CSV cannot be written
    r = _cli("hsv_env.compare", "--out", str(out), cwd=tmp_path)
    _one_line_error(r, "--out")
    assert not (out / "compare_paper.png").exists()  # the PNG was written before the CSV failed


@pytest.mark.parametrize("yaml_text,args,key", [
    ("seed: 0\nnum_envs: 2\ntotal_timesteps: 1000\n", ["--timesteps", "0"], "total_timesteps"),
    ("seed: 0\nnum_envs: '2'\ntotal_timesteps: 1000\n", [], "num_envs"),
    ("seed: 0\nnum_envs: 2\n", [], "total_timesteps"),
    ("seed: [0\n", [], "YAML"),
    ("- 1\n- 2\n", [], "mapping"),
    ("seed: 0\nnum_envs: 2\ntotal_timesteps: 1000\nfeatures: {fine_error: 'no'}\n", [], "fine_error"),
    ("seed: 0\nnum_envs: 2\ntotal_timesteps: 1000\n", ["--export", "bogus"], "--export"),  # after training before
])  # fmt: skip
def test_training_config_errors_are_one_line_and_come_first(tmp_path, capsys, yaml_text, args, key):
    pytest.importorskip("stable_baselines3")
    from hsv_env.cli.train import main

    cfg = tmp_path / "c.yaml"
    cfg.write_text(yaml_text)
    out = tmp_path / "run"
    assert main(["--config", str(cfg), "--out", str(out), "--no-progress", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0], err
    assert not out.exists()  # nothing built, nothing trained
