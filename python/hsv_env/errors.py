"""Exceptions of hsv_env.

Every error raised by the package derives from [`HSVError`][hsv_env._core.HSVError]:

- [`InvalidInputError`][hsv_env._core.InvalidInputError] (also a `ValueError`): a configuration value, an option, a
  command or an action is out of range, of the wrong type or shape, or unknown. Nothing changed.
- [`NumericalError`][hsv_env._core.NumericalError] (also a `RuntimeError`): a numerical procedure failed, e.g. no
  trim exists in the deflection range at the requested flight condition, or the input would make
  the state non-finite.
- [`InternalError`][hsv_env._core.InternalError] (also a `RuntimeError`): a bug (a Rust panic caught at the
  boundary). Please report it.

[`HSVError`][hsv_env._core.HSVError] itself is raised when an object (env, simulator, controller) is used by two
threads at once: they are not thread-safe.

The classes are created once, by the Rust core (``hsv_env._core``), and re-exported here.
"""

from __future__ import annotations

from collections.abc import Iterable

from ._core import HSVError, InternalError, InvalidInputError, NumericalError

__all__ = ["HSVError", "InvalidInputError", "NumericalError", "InternalError", "reject_unknown"]


def reject_unknown(keys: Iterable[str], known: Iterable[str], prefix: str = "") -> None:
    """Raise [`InvalidInputError`][hsv_env._core.InvalidInputError] naming the first key of ``keys`` (sorted) that is not in
    ``known``, as ``{prefix}{key}: unknown key (known: ...)``."""
    known = tuple(known)
    unknown = sorted(set(keys) - set(known))
    if unknown:
        raise InvalidInputError(f"{prefix}{unknown[0]}: unknown key (known: {', '.join(known)})")
