"""``reset(options=...)``: the nested option dicts and the flat dicts of the Rust core.

The schema is the core's (``hsv_env._core.RESET_OPTIONS``: section -> key -> (flat key, kind,
unit, doc), top-level keys under ``""``). This module only flattens and nests: every key, type,
length and range is checked once, by the core, whose errors
([`InvalidInputError`][hsv_env.errors.InvalidInputError], a ``ValueError``) name the option as
``section.key``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from . import _core

SEVERITIES: tuple[str, ...] = tuple(_core.SEVERITIES)
SHIFT_PROFILES: tuple[str, ...] = tuple(_core.SHIFT_PROFILES)
REFERENCE_KINDS: tuple[str, ...] = tuple(_core.REFERENCE_KINDS)
PROFILE_ORDER: tuple[str, ...] = tuple(_core.PROFILE_WEIGHT_NAMES)

#: section -> key -> (flat key, kind, unit, doc); top-level keys under "".
RESET_OPTIONS: dict[str, dict[str, tuple[str, str, str, str]]] = {
    s: dict(keys) for s, keys in _core.RESET_OPTIONS.items()
}
_TOP = RESET_OPTIONS[""]
#: The attitude task's schema (``HSVCentroidAttitude-v0``, docs/attitude.md): the rate task's,
#: with its own ``reference`` section (kind, amplitude, times, levels, frequency).
ATTITUDE_RESET_OPTIONS: dict[str, dict[str, tuple[str, str, str, str]]] = {
    s: dict(keys) for s, keys in _core.ATTITUDE_RESET_OPTIONS.items()
}
ATTITUDE_KINDS: tuple[str, ...] = tuple(_core.ATTITUDE_KINDS)


def flatten_reset_options(options: Any) -> Any:
    """A nested ``reset(options=...)`` dict as the core's flat dict.

    Unknown keys are passed on (``section.key`` for an unknown key of a known section) so that
    the core names them in its error; a non-dict is passed on as is for the same reason.
    """
    if not isinstance(options, Mapping):
        return options
    flat: dict[Any, Any] = {}
    for key, value in options.items():
        if key in _TOP:
            flat[_TOP[key][0]] = value
        elif key in RESET_OPTIONS and isinstance(value, Mapping):
            section = RESET_OPTIONS[key]
            other = ATTITUDE_RESET_OPTIONS.get(key, {})  # the attitude task's own keys
            for sub, v in value.items():
                spec = section.get(sub) or other.get(sub)
                flat[spec[0] if spec else f"{key}.{sub}"] = v
        elif key in RESET_OPTIONS and value is None:
            continue
        else:
            flat[key] = value
    return flat


def nest_scenario(flat: Mapping[str, Any]) -> dict[str, Any]:
    """The core's flat resolved scenario as the nested dict accepted by ``reset(options=...)``
    (of the attitude task when it holds the attitude reference's step times)."""
    schema = ATTITUDE_RESET_OPTIONS if "reference_times" in flat else RESET_OPTIONS
    out: dict[str, Any] = {}
    for section, keys in schema.items():
        if section == "":
            continue
        out[section] = {k: flat[spec[0]] for k, spec in keys.items()}
    top = {k: flat[spec[0]] for k, spec in _TOP.items()}
    return {"severity": top.pop("severity"), **out, **top}


__all__ = [
    "ATTITUDE_KINDS",
    "ATTITUDE_RESET_OPTIONS",
    "PROFILE_ORDER",
    "REFERENCE_KINDS",
    "RESET_OPTIONS",
    "SEVERITIES",
    "SHIFT_PROFILES",
    "flatten_reset_options",
    "nest_scenario",
]


def _options_help() -> str:
    parts = []
    for section, keys in RESET_OPTIONS.items():
        items = ", ".join(f"{k} ({unit})" if unit and unit != "-" else k
                          for k, (_f, _kind, unit, _doc) in keys.items())  # fmt: skip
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
        for key, (_flat, kind, unit, doc) in keys.items():
            name = f'["{section}"]["{key}"]' if section else f'["{key}"]'
            rows.append(f"| `{name}` | {kind} | {unit or '-'} | {doc} |")
    return "\n".join(rows) + "\n"
