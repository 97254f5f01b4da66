"""A campaign's folder: its manifest (``campaign.json``), the chunk files (parquet, written
atomically), their digests, and the other files it writes. Part of [`hsv_env.monte_carlo`][hsv_env.monte_carlo]."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from .. import evaluation as ev
from ..errors import InvalidInputError
from ..files import open_regular, read_text, write_target, write_text
from .spec import SPEC_VERSION, CampaignSpec

SPEC_KEYS = ("controllers", "episodes", "severities", "conditions", "seed", "chunk", "policy",
             "batch", "version", "env_id", "suite")  # fmt: skip


#: Columns of the per-episode result, in order.
ROW_KEYS: tuple[str, ...] = (
    "controller", "episode", "seed", "severity", "conditions", "success", "steps",
    "termination_reason", *ev.FAULT_FIELDS, *ev.METRICS, "options",
)  # fmt: skip


def _spec_from_json(d: Any, where: Any = "campaign.json") -> CampaignSpec:
    """The spec of a ``campaign.json`` value, checked (one-line errors naming the key)."""
    if not isinstance(d, dict):
        raise InvalidInputError(f"{where}: expected a JSON object (a campaign's specification), got "
                                f"{type(d).__name__}")  # fmt: skip
    keys = set(d)
    if keys != set(SPEC_KEYS):
        odd = sorted(keys ^ set(SPEC_KEYS))[0]
        raise InvalidInputError(f"{where}: {'unknown' if odd in keys else 'missing'} key {odd!r}")
    d = dict(d)
    for k in ("controllers", "severities"):
        if not isinstance(d[k], list) or not all(isinstance(x, str) for x in d[k]):
            raise InvalidInputError(f"{where}: {k} must be a list of names")
    d["controllers"], d["severities"] = tuple(d["controllers"]), tuple(d["severities"])
    if d["version"] != SPEC_VERSION:
        raise InvalidInputError(
            f"{where}: version {d['version']!r}, this hsv_env writes {SPEC_VERSION}"
        )
    try:
        return CampaignSpec(**d)
    except InvalidInputError as e:
        raise InvalidInputError(f"{where}: {e}") from None


def _read_manifest(path: Path) -> Any:
    try:
        return json.loads(read_text(path, "campaign.json"))
    except RecursionError:
        raise InvalidInputError(f"{path}: JSON nested too deeply; not a campaign.json this "
                                "command wrote: use another --out") from None  # fmt: skip
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise InvalidInputError(f"{path}: unreadable ({' '.join(str(e).split())}); not a "
                                "campaign.json this command wrote: use another --out") from None  # fmt: skip


def chunk_name(controller: str, start: int, stop: int) -> str:
    return f"{controller}-{start:08d}-{stop:08d}"


def _schema() -> Any:
    import pyarrow as pa

    types = {"controller": pa.string(), "episode": pa.int64(), "seed": pa.uint64(),
             "severity": pa.string(), "conditions": pa.string(), "success": pa.bool_(),
             "steps": pa.int64(), "termination_reason": pa.string(), "options": pa.string(),
             "fault_kind": pa.string(), "fault_surface": pa.string(), "delay": pa.int64()}  # fmt: skip
    return pa.schema([(k, types.get(k, pa.float64())) for k in ROW_KEYS])


#: The manifest of the chunks' digests (``chunks/digests.jsonl``): one line
#: ``{"chunk": name, "sha256": hex}`` appended after each chunk is in place; the last line of a
#: name wins. A chunk whose file does not have its recorded digest is not a result of this
#: campaign (tampered, or written by something else) and is run again.
DIGESTS = "digests.jsonl"


def _sha256(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    with open_regular(path, "chunk") as f:
        while block := f.read(1 << 20):
            h.update(block)
    return h.hexdigest()


def chunk_digests(out: Path) -> dict[str, str]:
    """The recorded digest of each chunk of the campaign in ``out`` (an unreadable or partial
    line, as a crash in the middle of an append leaves, is skipped)."""
    path = out / "chunks" / DIGESTS
    if not path.exists():
        return {}
    found: dict[str, str] = {}
    for line in read_text(path, DIGESTS, 256 * 1024 * 1024).splitlines():
        try:
            d = json.loads(line)
        except ValueError:
            continue
        if (
            isinstance(d, dict)
            and isinstance(d.get("chunk"), str)
            and isinstance(d.get("sha256"), str)
        ):
            found[d["chunk"]] = d["sha256"]
    return found


def _record_digest(out: Path, name: str, path: Path) -> None:
    target = write_target(out / "chunks" / DIGESTS, DIGESTS, folder=out)
    line = json.dumps({"chunk": name, "sha256": _sha256(path)}) + "\n"
    fd = os.open(target, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NONBLOCK, 0o666)
    try:
        os.write(fd, line.encode())
    finally:
        os.close(fd)


def _write_chunk(out: Path, result: dict[str, Any]) -> Path:
    """Writes a chunk's rows atomically (temporary file, then rename) and records its digest."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = (
        out
        / "chunks"
        / f"{chunk_name(result['controller'], result['start'], result['stop'])}.parquet"
    )
    table = pa.Table.from_pydict(result["columns"], schema=_schema())
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    _record_digest(out, path.name, path)
    return path


#: The files a campaign writes in its folder besides ``chunks/``.
OUT_FILES: tuple[str, ...] = ("campaign.json", "timing.json", "summary.md", "summary.json",
                              "summary.csv", "worst_cases.json", "worst_cases.md")  # fmt: skip


def _write(out: Path, name: str, text: str) -> None:
    """Writes ``out/name`` (never onto a FIFO or device, never through a link out of ``out``)."""
    write_text(out / name, text, name, folder=out)
