"""A campaign's results: the rows of its chunks, the summary per controller and severity,
the worst cases, the replay of one episode, the tables. Part of [`hsv_env.monte_carlo`][hsv_env.monte_carlo]."""

from __future__ import annotations

import io
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import evaluation as ev
from ..analysis import statistics as st
from ..analysis.figures import LABELS
from ..errors import InvalidInputError
from ..files import write_target
from .chunks import _policy
from .spec import PEAKS, POLICY_ENTRY, WORST_CASES, WORST_METRIC, CampaignSpec, conditions_kwargs
from .store import (
    DIGESTS,
    OUT_FILES,
    _read_manifest,
    _schema,
    _sha256,
    _spec_from_json,
    _write,
    chunk_digests,
    chunk_name,
)


def load_results(out: str | Path) -> Any:
    """Every per-episode row of a campaign directory as one pyarrow Table (sorted): the chunk
    files of its ``campaign.json`` only (files of other names in ``chunks/`` are not read)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out)
    spec = _spec_from_json(_read_manifest(out / "campaign.json"), out / "campaign.json")
    files = [
        f for c in spec.chunks() if (f := out / "chunks" / f"{chunk_name(*c)}.parquet").exists()
    ]
    if not files:
        return _schema().empty_table()
    digests = chunk_digests(out)
    for f in files:
        if digests.get(f.name) != _sha256(f):
            raise InvalidInputError(
                f"chunk: {f}: not the digest recorded in {DIGESTS}; run the campaign again "
                "(it runs that chunk again)"
            )
    t = pa.concat_tables([pq.read_table(f) for f in files])
    return t.sort_by([("controller", "ascending"), ("episode", "ascending")])


def _records(table: Any) -> list[dict[str, Any]]:
    d = table.to_pydict()
    n = table.num_rows
    return [
        {"controller": d["controller"][k], "id": d["episode"][k], "severity": d["severity"][k],
         "success": d["success"][k], "metrics": {m: d[m][k] for m in ev.METRICS}}
        for k in range(n)
    ]  # fmt: skip


def entry_labels(spec: CampaignSpec) -> dict[str, str]:
    """The table label of every entry: the registry's, and for a policy of one's own
    (``--policy``, the `POLICY_ENTRY`, flown beside the shipped ``ppo``) its path."""
    labels = dict(LABELS)
    if spec.policy is not None:
        labels[POLICY_ENTRY] = spec.policy
    return labels


def aggregate(
    table: Any, severities: Sequence[str] | None = None, labels: Mapping[str, str] | None = None
) -> list[dict[str, Any]]:
    """The bench's suite table (docs/benchmark.md §4) per controller and severity: success rate,
    mean / IQM / p95 of every metric and 95 % bootstrap intervals of the mean and IQM
    ([`hsv_env.analysis.statistics.group_table`][hsv_env.analysis.statistics.group_table]), each controller under its ``labels`` entry
    (default: the registry's labels)."""
    labels = LABELS if labels is None else labels

    sevs = list(severities) if severities is not None else list(ev.SEVERITIES)
    by_c: dict[str, list[dict[str, Any]]] = {}
    for r in _records(table):
        by_c.setdefault(r["controller"], []).append(r)
    rows: list[dict[str, Any]] = []
    for c, rs in by_c.items():
        rows += st.group_table(rs, list(ev.METRICS), sevs, controller=labels.get(c, c))
    return rows


def worst_cases(
    table: Any, k: int = WORST_CASES, metric: str = WORST_METRIC
) -> list[dict[str, Any]]:
    """Per controller the ``k`` worst episodes: failures first (fewest steps flown first), then
    the largest ``metric``; each with its options (``env.reset(options=...)`` replays it)."""
    d = table.to_pydict()
    out: list[dict[str, Any]] = []
    for c in dict.fromkeys(d["controller"]):
        idx = [j for j, cc in enumerate(d["controller"]) if cc == c]
        idx.sort(key=lambda j: (d["success"][j], d["steps"][j] if not d["success"][j] else 0,
                                -_nan_low(d[metric][j]), d["episode"][j]))  # fmt: skip
        for j in idx[:k]:
            out.append({
                "controller": c, "episode": d["episode"][j], "seed": d["seed"][j],
                "severity": d["severity"][j], "conditions": d["conditions"][j],
                "success": d["success"][j], "steps": d["steps"][j],
                "termination_reason": d["termination_reason"][j] or None,
                **{m: d[m][j] for m in dict.fromkeys(("rms", metric, *PEAKS))},
                "options": json.loads(d["options"][j]),
            })  # fmt: skip
    return out


def _nan_low(v: float) -> float:
    return -math.inf if v is None or math.isnan(v) else v


def replay(out: str | Path, controller: str, episode: int) -> ev.EpisodeResult:
    """Reflies one stored episode (from its stored options) and returns its result."""
    spec = _spec_from_json(_read_manifest(Path(out) / "campaign.json"))
    import pyarrow.compute as pc

    t = load_results(out)
    t = t.filter(pc.and_(pc.equal(t["controller"], controller), pc.equal(t["episode"], episode)))
    if t.num_rows != 1:
        raise InvalidInputError(
            f"episode: no result for controller {controller!r}, episode {episode}"
        )
    opts = json.loads(t["options"][0].as_py())
    ep = {"id": f"{episode:07d}", "severity": t["severity"][0].as_py(), "options": opts}
    return ev.run_batched(_policy(controller, spec.policy), [ep], conditions_kwargs(spec.conditions),
                          num_envs=1)[0]  # fmt: skip


def to_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Per severity: the suite table of [`hsv_env.evaluation.to_markdown`][hsv_env.evaluation.to_markdown] (the one formatter,
    [`hsv_env.analysis.statistics.markdown`][hsv_env.analysis.statistics.markdown], with `hsv_env.evaluation.SUMMARY_COLUMNS`): success
    %, ``rms_after_onset`` mean and IQM with 95 % intervals and p95, the whole-episode RMS, the
    peak q error, chattering and saturation."""

    def heading(sev: str, rs: Sequence[Mapping[str, Any]]) -> str:
        return f"**{sev}** ({rs[0]['episodes']} episodes per controller)"

    return "\n" + st.markdown(rows, ev.SUMMARY_COLUMNS, "severity", ev.SEVERITIES, heading)


def _num(v: float | None, digits: int) -> str:
    return "–" if v is None or math.isnan(v) else f"{v:.{digits}f}"


def worst_markdown(
    cases: Sequence[dict[str, Any]],
    per_controller: int = 3,
    labels: Mapping[str, str] | None = None,
) -> str:
    """The first ``per_controller`` worst cases of each controller as a table, each controller
    under its ``labels`` entry (default: the registry's labels)."""
    labels = LABELS if labels is None else labels
    extra = WORST_METRIC != "rms"
    head = "| controller | episode | severity | outcome | RMS (°/s) | "
    head += "RMS after onset (°/s) | " if extra else ""
    head += "peak p / q / r (°/s) | shift | reference | initial h, V |"
    lines = [head, "|---" * (head.count(" | ") + 1) + "|"]
    seen: dict[str, int] = {}
    for c in cases:
        if seen.get(c["controller"], 0) >= per_controller:
            continue
        seen[c["controller"]] = seen.get(c["controller"], 0) + 1
        o = c["options"]
        sh, rf, ini = o.get("shift", {}), o.get("reference", {}), o.get("initial", {})
        vec = ", ".join(f"{x:+.2f}" for x in sh.get("vector", []))
        outcome = "ok" if c["success"] else f"{c['termination_reason']} at step {c['steps']}"
        lines.append(
            f"| {labels.get(c['controller'], c['controller'])} | {c['episode']} (seed {c['seed']}) | "
            f"{c['severity']} | {outcome} | {c['rms']:.3f} | "
            + (f"{_num(c[WORST_METRIC], 3)} | " if extra else "")
            + " / ".join(_num(c[m], 2) for m in PEAKS)
            + " | "
            f"{sh.get('profile', 'none')} ({vec}) m, t0 {sh.get('onset', 0):.2f} s | {rf.get('kind', '')} | "
            f"{ini.get('altitude', float('nan')) / 1000:.1f} km, {ini.get('velocity', float('nan')):.0f} m/s |"
        )
    return "\n".join(lines) + "\n"


def report(
    out: str | Path, worst: int = WORST_CASES
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Writes summary.{md,csv,json} and worst_cases.{json,md} from the chunk files."""
    import csv

    out = Path(out)
    spec = _spec_from_json(_read_manifest(out / "campaign.json"))
    table = load_results(out)
    labels = entry_labels(spec)
    rows = aggregate(table, spec.severities, labels)
    cases = worst_cases(table, worst)
    md = to_markdown(rows)
    for name in OUT_FILES[2:]:  # all checked before any is written
        write_target(out / name, name, folder=out)
    _write(out, "summary.md", md)
    _write(out, "summary.json", json.dumps(rows, indent=1))
    if rows:
        f = io.StringIO(newline="")
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        _write(out, "summary.csv", f.getvalue())
    _write(out, "worst_cases.json", json.dumps(cases, indent=1))
    _write(out, "worst_cases.md", worst_markdown(cases, labels=labels))
    return rows, cases
