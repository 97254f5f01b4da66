"""A campaign trusts nothing it finds: sizes and seeds checked before any file is written,
resume reads only the chunks of its spec and checks each one, a malformed campaign.json is a
one-line error. Each test failed before its fix."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("pyarrow")

from hsv_env import monte_carlo as cp  # noqa: E402
from hsv_env.errors import InvalidInputError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SMALL = dict(controllers="tsmc", episodes=8, severities="moderate", conditions="ideal", seed=5,
             chunk=4, batch=4, backend="local", progress=False)  # fmt: skip


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hsv_env.campaign", *args], capture_output=True,
                          text=True, timeout=300, cwd=cwd)  # fmt: skip


@pytest.fixture(scope="module")
def done(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("done")
    cp.run_campaign(**SMALL, out=out)
    return out


def _copy(done: Path, tmp_path: Path) -> Path:
    out = tmp_path / "c"
    shutil.copytree(done, out)
    return out


def test_stray_files_in_chunks_are_not_read(done, tmp_path, capsys):
    out = _copy(done, tmp_path)
    first = sorted((out / "chunks").glob("*.parquet"))[0]
    shutil.copy(first, out / "chunks" / "zz-copy.parquet")  # gave 12 rows for 8 episodes
    assert cp.load_results(out).num_rows == 8
    r = cp.run_campaign(**SMALL, out=out)
    assert r["timing"]["chunks_run"] == 0
    assert "zz-copy.parquet" in capsys.readouterr().err


def test_a_chunk_of_another_campaign_is_redone(done, tmp_path, capsys):
    other = tmp_path / "other"
    cp.run_campaign(**{**SMALL, "seed": 6}, out=other)
    out = _copy(done, tmp_path)
    name = sorted(p.name for p in (out / "chunks").glob("*.parquet"))[1]
    shutil.copy(
        other / "chunks" / name, out / "chunks" / name
    )  # right name, another seed: mixed in
    r = cp.run_campaign(**SMALL, out=out)
    assert r["timing"]["chunks_run"] == 1
    err = capsys.readouterr().err
    assert "another campaign" in err and "run again" in err
    t = cp.load_results(out)
    assert t["seed"].to_pylist() == [5 + i for i in range(8)]


@pytest.mark.parametrize("damage", ["garbage", "empty", "rows"])
def test_an_unreadable_or_wrong_chunk_is_redone_and_said_so(done, tmp_path, capsys, damage):
    out = _copy(done, tmp_path)
    path = sorted((out / "chunks").glob("*.parquet"))[0]
    if damage == "garbage":
        path.write_bytes(b"not parquet")  # blocked the campaign forever
    elif damage == "empty":
        path.write_bytes(b"")
    else:
        import pyarrow.parquet as pq

        pq.write_table(pq.read_table(path).slice(0, 2), path)
    r = cp.run_campaign(**SMALL, out=out)
    assert r["timing"]["chunks_run"] == 1
    assert "run again" in capsys.readouterr().err
    assert cp.load_results(out).num_rows == 8
    assert path.with_name(path.name + ".invalid").exists()


@pytest.mark.parametrize("seed,episodes", [(2**63 - 1, 8), (2**64 - 8, 8)])
def test_seeds_up_to_2_64_are_stored_as_uint64(tmp_path, seed, episodes):
    out = tmp_path / "s"
    cp.run_campaign(
        **{**SMALL, "seed": seed, "episodes": episodes}, out=out
    )  # OverflowError before
    assert cp.load_results(out)["seed"].to_pylist() == [seed + i for i in range(episodes)]


@pytest.mark.parametrize("args,key", [
    (["--seed", str(2**64)], "seed"),  # accepted, then failed after campaign.json, locking --out
    (["--seed", str(2**64 - 4)], "seed"),
    (["--episodes", str(10**12)], "episodes"),  # a MemoryError after writing campaign.json
    (["--worst", "-1"], "worst"),
    (["--batch", "0"], "batch"),
])  # fmt: skip
def test_cli_bounds_are_checked_before_any_file(tmp_path, args, key):
    out = tmp_path / "o"
    r = _cli("--controllers", "tsmc", "--episodes", "8", "--backend", "local", "--chunk", "8",
             "--batch", "8", "--out", str(out), "--no-progress", *args)  # fmt: skip
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0], r.stderr  # one line, not the usage block
    assert not out.exists()


@pytest.mark.parametrize("text,what", [("[]", "JSON object"), ("null", "JSON object"),
                                       ("[" * 100_000, "nested"), ("{", "unreadable"),
                                       ('{"controllers": ["tsmc"]}', "missing")])  # fmt: skip
def test_a_malformed_campaign_json_is_a_one_line_error(tmp_path, text, what):
    out = tmp_path / "m"
    out.mkdir()
    (out / "campaign.json").write_text(text)
    with pytest.raises(InvalidInputError, match=what):
        cp.run_campaign(**SMALL, out=out)
    r = _cli("--controllers", "tsmc", "--episodes", "8", "--backend", "local", "--chunk", "4",
             "--batch", "4", "--out", str(out), "--no-progress", "--conditions", "ideal",
             "--severity", "moderate", "--seed", "5")  # fmt: skip
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "Traceback" not in r.stderr
