"""The constructor signature of the envs: every keyword of the core with its default."""

from __future__ import annotations

import inspect

from ..config import ENV_DEFAULTS


def keyword_signature() -> inspect.Signature:
    """``__init__``'s signature with every keyword and its default, from the core."""
    P = inspect.Parameter
    params = [P("self", P.POSITIONAL_OR_KEYWORD)]
    for name, default in ENV_DEFAULTS.items():
        kind = P.POSITIONAL_OR_KEYWORD if name == "severity" else P.KEYWORD_ONLY
        params.append(P(name, kind, default=default))
    params.append(P("render_mode", P.KEYWORD_ONLY, default=None))
    return inspect.Signature(params, return_annotation=None)
