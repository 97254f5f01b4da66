"""The speed table of ``python -m hsv_env.perf``: pasted into a Markdown file by
``--update-readme``, and the README's copy consistent with the figures it shows."""

from __future__ import annotations

import re
from pathlib import Path

from hsv_env.cli import perf

ROOT = Path(__file__).resolve().parents[2]


def _block(text: str) -> list[str]:
    i, j = text.index("<!-- perf:start -->"), text.index("<!-- perf:end -->")
    return text[i:j].splitlines()[1:]


def _rows(block: list[str]) -> list[list[str]]:
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in block if ln.startswith("| ")]


def _fake(sizes: list[int], planners: bool = True) -> dict:
    vec = {n: 1000.0 * n for n in sizes}
    costs = {"oracle": {"severe shift": 0.5, "stuck elevon, 20 ms delay": 2.5},
             "mpc": {"severe shift": 0.4, "stuck elevon, 20 ms delay": 0.4}}  # fmt: skip
    return {
        **({"planner_ms_per_step": costs} if planners else {}),
        "targets": perf.TARGETS, "single_env_steps_per_s": 2.0, "pendulum_steps_per_s": 1.0,
        "vector_env_steps_per_s": vec, "cartpole_vector_64_steps_per_s": 64_000.0,
        "vector_64_minimal_info_steps_per_s": 80_000.0, "vector_256_rss_mb": 1.0,
        "batch_threads": 2, "vector_env_one_thread_steps_per_s": {n: vec[n] / 2 for n in sizes if n >= 64},
    }  # fmt: skip


def _number(cell: str) -> float:
    return float(re.match(r"[\d,.]+", cell).group(0).replace(",", ""))  # type: ignore[union-attr]


def test_verdicts_follow_the_figures() -> None:
    res = _fake([1, 8, 64, 256])
    rows = {r[0]: r for r in _rows(perf.table_lines(res))}
    assert rows["ratio HSVCentroid / Pendulum"][1:] == ["2.00", "≥ 2: met"]
    assert rows["vector env, 256 sub-envs"][2] == "≥ 3 M: missed"
    assert rows["vector env, 256 sub-envs, 1 thread / 2 threads"][2] == "≥ 1.8: met"
    assert rows["oracle, CPU per control step on one core (severe shift)"][1:] == [
        "0.50 ms",
        "≤ 2 ms: met",
    ]
    assert (
        rows["oracle, CPU per control step on one core (stuck elevon, 20 ms delay)"][2]
        == "≤ 2 ms: missed"
    )
    res["pendulum_steps_per_s"] = 1.01
    assert perf.table_lines(res)[4].endswith("≥ 2: missed |")


def test_readme_speed_table_is_a_perf_table_with_its_machine() -> None:
    block = _block((ROOT / "README.md").read_text())
    head = " ".join(block[: block.index(perf.TABLE_HEADER[0])])
    assert "python -m hsv_env.perf --repeats" in head and " on " in head and "lane kernel" in head
    rows = _rows(block)
    sizes = [
        int(m.group(1)) for r in rows if (m := re.fullmatch(r"vector env, (\d+) sub-envs", r[0]))
    ]
    assert 64 in sizes and 256 in sizes
    planners = any(r[0].startswith("oracle, CPU per control step") for r in rows)
    want = [r[0] for r in _rows(perf.table_lines(_fake(sizes, planners)))]
    sweeps = [r[0] for r in rows if r[0].endswith("sweep of the public suite")]
    assert [r[0] for r in rows if r[0] not in sweeps] == want
    # each verdict is the one its figure gives
    for name, value, target in rows:
        m = re.match(r"≥ ([\d.]+)( M)?: (met|missed)", target)
        if m is None:
            continue
        goal = float(m.group(1)) * (1e6 if m.group(2) else 1)
        shown = re.search(r"speed-up ([\d.]+)", value)
        x = float(shown.group(1)) if shown else _number(value.split("× ")[0].split(", ")[-1])
        if "info='minimal'" in name:
            x = float(re.search(r"([\d.]+) × CartPole", value).group(1))  # type: ignore[union-attr]
        assert (x >= goal) == (m.group(3) == "met"), (name, value, target)


def test_update_readme_pastes_the_block_and_refuses_a_file_without_markers(
    tmp_path, capsys
) -> None:
    plain = tmp_path / "plain.md"
    plain.write_text("no markers\n")
    assert perf.main(["--repeats", "1", "--update-readme", str(plain)]) == 2
    assert plain.read_text() == "no markers\n"
    assert "perf:start" in capsys.readouterr().err
    page = tmp_path / "page.md"
    page.write_text("a\n<!-- perf:start -->\nold\n<!-- perf:end -->\nb\n")
    args = [
        "--repeats",
        "1",
        "--single-steps",
        "200",
        "--vector-steps",
        "4000",
        "--sizes",
        "64",
        "256",
        "--planner-steps",
        "20",
    ]
    assert perf.main([*args, "--update-readme", str(page)]) == 0
    text = page.read_text()
    assert text.startswith("a\n<!-- perf:start -->\n`python -m hsv_env.perf --repeats 1` on ")
    assert "old" not in text and text.endswith("<!-- perf:end -->\nb\n")
    rows = [r[0] for r in _rows(_block(text))]
    assert rows == [r[0] for r in _rows(perf.table_lines(_fake([64, 256])))]


def test_performance_page_carries_the_readme_speed_table() -> None:
    """One ``perf`` run fills both (``--update-readme README.md --update-readme docs/performance.md``)."""
    readme = _block((ROOT / "README.md").read_text())
    assert readme and _block((ROOT / "docs" / "performance.md").read_text()) == readme
