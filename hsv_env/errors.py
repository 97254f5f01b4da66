"""Exceptions of hsv_env.

Every error raised by the package derives from :class:`HSVError`:

- :class:`InvalidInputError` (also a :class:`ValueError`): a configuration value, an option, a
  command or an action is out of range, of the wrong type or shape, or unknown. Nothing changed.
- :class:`NumericalError` (also a :class:`RuntimeError`): a numerical procedure failed, e.g. no
  trim exists in the deflection range at the requested flight condition.
- :class:`InternalError` (also a :class:`RuntimeError`): a bug (a Rust panic caught at the
  boundary). Please report it.
"""

from __future__ import annotations


class HSVError(Exception):
    """Base class of every hsv_env error."""


class InvalidInputError(HSVError, ValueError):
    """Bad input: out of range, wrong type or shape, unknown key. The state is unchanged."""


class NumericalError(HSVError, RuntimeError):
    """A numerical procedure (e.g. trim) failed."""


class InternalError(HSVError, RuntimeError):
    """A bug: an internal invariant failed (a caught Rust panic)."""


__all__ = ["HSVError", "InvalidInputError", "NumericalError", "InternalError"]
