"""``reset(options=...)``: the schema of the nested option dicts.

The schema is the core's (``hsv_env._core.RESET_OPTIONS``: section -> key -> (kind, unit, doc),
top-level keys under ``""``). The envs pass the nested dicts to the core as they are, and the
core returns ``info["scenario"]`` in the same form: every key, type, length and range is checked
once, by the core, whose errors ([`InvalidInputError`][hsv_env.errors.InvalidInputError], a
``ValueError``) name the option as ``section.key``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from . import _core

SEVERITIES: tuple[str, ...] = tuple(_core.SEVERITIES)
SHIFT_PROFILES: tuple[str, ...] = tuple(_core.SHIFT_PROFILES)
REFERENCE_KINDS: tuple[str, ...] = tuple(_core.REFERENCE_KINDS)
PROFILE_ORDER: tuple[str, ...] = tuple(_core.PROFILE_WEIGHT_NAMES)

#: section -> key -> (kind, unit, doc); top-level keys under "".
RESET_OPTIONS: dict[str, dict[str, tuple[str, str, str]]] = {
    s: dict(keys) for s, keys in _core.RESET_OPTIONS.items()
}
#: The attitude task's schema (``HSVCentroidAttitude-v0``, docs/attitude.md): the rate task's,
#: with its own ``reference`` section (kind, amplitude, times, levels, frequency).
ATTITUDE_RESET_OPTIONS: dict[str, dict[str, tuple[str, str, str]]] = {
    s: dict(keys) for s, keys in _core.ATTITUDE_RESET_OPTIONS.items()
}
ATTITUDE_KINDS: tuple[str, ...] = tuple(_core.ATTITUDE_KINDS)


__all__ = [
    "ATTITUDE_KINDS",
    "ATTITUDE_RESET_OPTIONS",
    "PROFILE_ORDER",
    "REFERENCE_KINDS",
    "RESET_OPTIONS",
    "SEVERITIES",
    "SHIFT_PROFILES",
]


def _options_help() -> str:
    parts = []
    for section, keys in RESET_OPTIONS.items():
        items = ", ".join(f"{k} ({unit})" if unit and unit != "-" else k
                          for k, (_kind, unit, _doc) in keys.items())  # fmt: skip
        parts.append(items if not section else f"{section} {{{items}}}")
    return "; ".join(parts)


#: Every ``reset(options=...)`` key with its unit, one line for a command's ``--help``:
#: ``severity, conditions, delay (steps), ...; shift {profile, vector (m), ...}; fault {...}``.
RESET_OPTIONS_HELP: str = _options_help()


def reset_options_table(schema: Mapping[str, Any] | None = None) -> str:
    """The ``reset(options=...)`` keys as a Markdown table (the README's, generated; of
    ``schema``, default the rate task's ``RESET_OPTIONS``)."""
    rows = ["| option | kind | unit | meaning |", "|---|---|---|---|"]
    for section, keys in (RESET_OPTIONS if schema is None else schema).items():
        for key, (kind, unit, doc) in keys.items():
            name = f'["{section}"]["{key}"]' if section else f'["{key}"]'
            rows.append(f"| `{name}` | {kind} | {unit or '-'} | {doc} |")
    return "\n".join(rows) + "\n"
