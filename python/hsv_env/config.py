"""Constructor keywords of HSVCentroid-v0, shared by the single env, the native vector env and
the SB3 adapter. The keywords, their kinds and defaults are the Rust core's
(``hsv_env._core.ENV_DEFAULTS`` and ``ENV_PARAMS``, built from ``EnvConfig::default``); the core
validates them, once."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from . import _core

#: Every constructor keyword with its default (read-only).
ENV_DEFAULTS: Mapping[str, Any] = MappingProxyType(dict(_core.ENV_DEFAULTS))
#: Keyword -> (kind, unit, doc).
ENV_PARAMS: Mapping[str, tuple[str, str, str]] = MappingProxyType(dict(_core.ENV_PARAMS))
MAX_EPISODE_STEPS: int = _core.MAX_EPISODE_STEPS


def arguments_doc() -> str:
    """The constructor keywords as reStructuredText lines (for docstrings)."""
    lines = []
    for name, (kind, unit, doc) in ENV_PARAMS.items():
        u = f", {unit}" if unit else ""
        lines.append(f"    ``{name}`` ({kind}{u}; default ``{ENV_DEFAULTS[name]!r}``): {doc}.")
    return "\n".join(lines)


def env_options_table() -> str:
    """The constructor keywords as a Markdown table (the README's, generated)."""

    def fmt(v: Any) -> str:
        if isinstance(v, dict):
            return ", ".join(f"{k} {x:g}" for k, x in v.items())
        if isinstance(v, tuple):
            return "(" + ", ".join(f"{x:g}" for x in v) + ")"
        return repr(v)

    rows = ["| keyword | kind | unit | default | meaning |", "|---|---|---|---|---|"]
    for name, (kind, unit, doc) in ENV_PARAMS.items():
        rows.append(f"| `{name}` | {kind} | {unit or '-'} | {fmt(ENV_DEFAULTS[name])} | {doc} |")
    return "\n".join(rows) + "\n"


def condition_fields_table() -> str:
    """The keys of a custom ``conditions`` dict with the values of the named sets, as a Markdown
    table (docs/env.md's, generated from ``hsv_env._core.CONDITION_FIELDS`` and
    ``CONDITION_SETS``)."""
    sets = _core.CONDITION_SETS

    def fmt(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, tuple) and v and isinstance(v[0], tuple):
            return ", ".join(fmt(b) for b in v)
        if isinstance(v, tuple):
            return "(" + ", ".join(f"{x:g}" for x in v) + ")" if v else "none"
        return f"{v:g}" if isinstance(v, float) else repr(v)

    names = list(sets)
    rows = [
        "| key | kind | unit | " + " | ".join(f"`{n}`" for n in names) + " | meaning |",
        "|---|---|---|" + "---|" * len(names) + "---|",
    ]
    for key, (kind, unit, doc) in _core.CONDITION_FIELDS.items():
        values = " | ".join(fmt(sets[n].get(key)) if key in sets[n] else "-" for n in names)
        if key == "base":
            values = " | ".join("-" for _ in names)
        rows.append(f"| `{key}` | {kind} | {unit or '-'} | {values} | {doc} |")
    return "\n".join(rows) + "\n"
