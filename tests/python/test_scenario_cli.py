"""``python -m hsv_env.scenario``, the compare CSV and the figure functions."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hsv_env import entries, open_loop
from hsv_env import evaluation as ev
from hsv_env.analysis import figures
from hsv_env.cli import scenario
from hsv_env.options import RESET_OPTIONS

ROOT = Path(__file__).resolve().parents[2]
OPTIONS = {
    "severity": "moderate",
    "shift": {"profile": "step", "vector": [0.5, 0.1, 0.0], "onset": 2.0},
    "reference": {
        "kind": "sine",
        "amplitude": [1.0, 1.0, 0.5],
        "frequency": [0.2, 0.2, 0.2],
        "phase": [0.0, 0.0, 0.0],
    },  # fmt: skip
}
# the paper's conditions and a lateral shift: the trim hold diverges in roll within seconds
DIVERGING = {**OPTIONS, "conditions": "ideal",
             "shift": {"profile": "step", "vector": [0.8, 0.2, 0.1], "onset": 2.0}}  # fmt: skip
COLUMNS = "controller,t,p,q,r,p_ref,q_ref,r_ref,da,de,dr,e_p,e_q,e_r,dx,dy,dz".split(",")


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "hsv_env.scenario", *args], capture_output=True, text=True, cwd=ROOT
    )


def test_cli_writes_si_csv_and_figure(tmp_path: Path) -> None:
    opts = tmp_path / "opts.json"
    opts.write_text(json.dumps(OPTIONS))
    png, out = tmp_path / "s.png", tmp_path / "s.csv"
    r = run_cli("--options", str(opts), "--controllers", "tsmc", "trim_hold",
                "--plot", str(png), "--csv", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with out.open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == COLUMNS == list(ev.TRACKING_COLUMNS)
    data = rows[1:]
    assert {row[0] for row in data} == {"tsmc", "trim_hold"}
    tsmc = np.array([[float(v) for v in row[1:]] for row in data if row[0] == "tsmc"])
    assert len(tsmc) == 1001  # t = 0 (the reset) and 1000 steps
    t, rate, ref, cmd, err, shift = (
        tsmc[:, 0],
        tsmc[:, 1:4],
        tsmc[:, 4:7],
        tsmc[:, 7:10],
        tsmc[:, 10:13],
        tsmc[:, 13:16],
    )
    np.testing.assert_allclose(t, np.arange(1001) * 0.01, atol=1e-12)
    # SI: the reference amplitude is 1 deg/s = 0.01745 rad/s; commands within ±20° = ±0.349 rad
    assert 0.015 < np.abs(ref[:, 0]).max() <= np.radians(1.0) + 1e-12
    assert np.abs(cmd).max() <= np.radians(20.0) + 1e-12
    np.testing.assert_allclose(err, rate - ref, atol=1e-15)
    assert np.all(shift[t < 2.0 - 1e-9] == 0.0)
    np.testing.assert_allclose(shift[t >= 2.0, :], [[0.5, 0.1, 0.0]] * int((t >= 2.0).sum()))
    assert "| TSMC | yes |" in r.stdout and "| trim hold |" in r.stdout


def test_cli_accepts_inline_json_and_draws_the_rest_from_the_seed(tmp_path: Path) -> None:
    a = run_cli(
        "--options", '{"severity": "severe"}', "--seed", "3", "--csv", str(tmp_path / "a.csv")
    )
    b = run_cli(
        "--options", '{"severity": "severe"}', "--seed", "3", "--csv", str(tmp_path / "b.csv")
    )
    c = run_cli(
        "--options", '{"severity": "severe"}', "--seed", "4", "--csv", str(tmp_path / "c.csv")
    )
    assert a.returncode == b.returncode == c.returncode == 0, a.stderr
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    assert (tmp_path / "a.csv").read_text() != (tmp_path / "c.csv").read_text()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--options", "{not json"], "neither a JSON object nor a readable file"),
        (["--options", "[1, 2]"], "expected a JSON object"),
        (["--options", '{"shift": {"profile": "wobble"}}'], "--options:"),
        (["--options", '{"reference": {"kind": "sine", "amplitude": [50, 1, 1]}}'], "--options:"),
        (["--options", '{"bogus": 1}'], "--options:"),
        (["--options", "{}", "--plot", "/nonexistent/dir/x.png"], "--plot: folder"),
        (["--options", "{}", "--plot", "OUT.txt"], "--plot:"),
        (["--options", "{}", "--csv", "/nonexistent/x.csv"], "--csv: folder"),
        (["--options", "{}", "--controllers", "pid"], "--controllers: 'pid' is not one of"),
        (["--options", "{}", "--controllers", "tsmc,pid"], "--controllers: 'pid' is not one of"),
        (["--options", "{}", "--seed", "x"], "invalid int"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line_and_writes_nothing(
    tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "out.csv"
    args = [a.replace("OUT", str(tmp_path / "out")) for a in args]
    r = run_cli(*args, *([] if "--csv" in args else ["--csv", str(out)]))
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert message in r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""
    assert list(tmp_path.iterdir()) == []


def test_cli_bad_options_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{oops")
    r = run_cli("--options", str(bad))
    assert r.returncode == 2 and "not JSON" in r.stderr and "Traceback" not in r.stderr


def test_every_option_documents_its_default() -> None:
    text = " ".join(run_cli("--help").stdout.split())
    for opt in ("--options", "--controllers", "--seed", "--plot", "--csv", "--policy", "--title"):
        assert opt in text
    assert "(default: 0)" in text and "(default: tsmc tsmc_rbf tsmc_smdo)" in text
    assert "(m)" in text and "(s)" in text and "(Hz)" in text


def test_tracking_figure_has_error_panels_and_clips_the_trim_hold() -> None:
    hist = scenario.fly(scenario.resolve(DIVERGING, 0), ["tsmc", "trim_hold"])
    fig = figures.build_tracking_figure(hist, "test", onset=2.0)
    axes = np.array(fig.axes).reshape(5, 3)[[0, 1, 2, 4]]  # row 3: the surfaces
    tsmc, hold = hist["tsmc"].trajectory, hist["trim_hold"].trajectory
    for i in range(3):
        lo, hi = axes[i, 0].get_ylim()
        ctrl = np.degrees(np.concatenate([tsmc["rate"][:, i], tsmc["rate_ref"][:, i]]))
        assert lo <= ctrl.min() and ctrl.max() <= hi
        assert hi - lo < 2 * (ctrl.max() - ctrl.min()) + 1e-9  # not squashed by the trim hold
        if i == 0:  # the trim hold's roll rate diverges far beyond these limits
            assert np.abs(np.degrees(hold["rate"][:, i])).max() > 3 * max(abs(lo), abs(hi))
        # the error panel shows e = ω − ω_ref at the controller's scale
        assert "e_" in axes[i, 1].get_ylabel()
        e = np.degrees(tsmc["rate"][:, i] - tsmc["rate_ref"][:, i])
        elo, ehi = axes[i, 1].get_ylim()
        assert elo <= e.min() and e.max() <= ehi and ehi - elo < 2 * (e.max() - e.min()) + 1e-9
        # the onset is marked in every panel
        assert any(np.allclose(ln.get_xdata(), 2.0) for ln in axes[i, 0].get_lines())
    assert "shift" in axes[3, 0].get_ylabel()
    text = " ".join(t.get_text() for t in axes[3, 2].texts)
    assert "trim hold" in text and "failed" in text


FAULTED = {**OPTIONS, "fault": {"kind": "stuck", "surface": "left_elevon", "onset": 2.5,
                                 "offset": 1.0}, "delay": 3}  # fmt: skip


def test_fault_figure_marks_the_fault_and_plots_the_true_surfaces(tmp_path: Path) -> None:
    sc = scenario.resolve(FAULTED, 0)
    title = scenario.default_title(sc)
    assert "stuck left_elevon (offset +1°) from t_f = 2.5 s" in title
    assert "delay 3 steps (30 ms)" in title
    hist = scenario.fly(sc, ["tsmc_smdo"])
    fig = figures.build_tracking_figure(hist, title, figures.onset_of(sc), figures.fault_of(sc))
    axes = np.array(fig.axes).reshape(5, 3)
    surf = axes[3]
    assert [a.get_title().split(":")[0] for a in surf] == [n for _, n in figures.SURFACE_LABELS]
    assert "stuck" in surf[1].get_title() and "stuck" not in surf[0].get_title()
    tr = hist["tsmc_smdo"].trajectory
    dl = surf[1].get_lines()[0].get_ydata()
    assert np.allclose(dl, np.degrees(tr["deflection"][:, 1]))  # the true position, not the command
    late = tr["t"] >= 2.5 + 0.5  # after the lag (tau 0.02 s): the stuck surface holds one position
    assert np.ptp(dl[late]) < 1e-3 < np.ptp(np.degrees(tr["deflection"][late, 0]))
    for ax in axes.ravel()[:-1]:  # the fault onset in every panel but the text
        assert any(np.allclose(ln.get_xdata(), 2.5) for ln in ax.get_lines()), ax.get_ylabel()


def test_help_lists_every_reset_option() -> None:
    text = " ".join(run_cli("--help").stdout.split())
    for keys in RESET_OPTIONS.values():
        for key in keys:
            assert key in text, key
    assert "fault {kind, surface, onset (s)" in text and "delay (steps)" in text


def test_entry_styles_tell_every_entry_apart() -> None:
    names = [*entries.NAMES, "runs/a", "runs/b", "mine:policy"]
    styles = figures.entry_styles(names)
    assert len(names) >= 14
    assert len({(v["color"], v["ls"]) for v in styles.values()}) == len(names)
    assert figures.entry_styles(["oracle"]) == {"oracle": styles["oracle"]}  # same in every figure


def test_boxplot_shows_success_percent() -> None:
    def res(sev: str, ok: bool, rms: float) -> ev.EpisodeResult:
        return ev.EpisodeResult("x", sev, ok, 1000 if ok else 10, None, {"rms": rms})

    results = {
        "tsmc": [res("mild", True, 0.1), res("mild", True, 0.2)],
        "ppo": [res("mild", True, 0.3), res("mild", False, 1.0), res("mild", False, 2.0),
                res("mild", False, 3.0)],
    }  # fmt: skip
    fig = figures.build_boxplot(results, ev.SEVERITIES)
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert texts == ["100%", "25%"]


def test_zero_input_figure_zooms_on_the_onset_and_marks_the_envelope_exit(tmp_path: Path) -> None:
    res = open_loop.zero_input_response(shift=(0.0, 0.1, 0.0), onset=1.0, duration=5.0)
    assert res.envelope_exit is not None
    t_exit, reason = res.envelope_exit
    assert reason == "beta_out_of_range" and 2.0 < t_exit < 4.0
    k = round(t_exit / 0.01)
    assert abs(np.degrees(res["beta"][k])) > 5.0 >= abs(np.degrees(res["beta"][k - 1]))
    inside = open_loop.zero_input_response(shift=(0.0, 0.0, 0.1), onset=1.0, duration=2.0)
    assert inside.envelope_exit is None
    png = tmp_path / "dy.png"
    open_loop.plot(res, png, 1.0, "dy")
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_compare_csv_is_si_with_the_scenario_columns(tmp_path: Path) -> None:
    from hsv_env import compare

    assert compare.main(["--out", str(tmp_path)]) == 0
    assert (tmp_path / "compare_paper.png").stat().st_size > 0
    with (tmp_path / "compare_paper.csv").open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == COLUMNS
    p_ref = np.array([float(r[5]) for r in rows[1:] if r[0] == "tsmc"])
    np.testing.assert_allclose(np.abs(p_ref).max(), np.radians(2.0), rtol=1e-3)  # 2 deg/s sine
