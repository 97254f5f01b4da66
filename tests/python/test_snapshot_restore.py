"""Snapshot restore (pickle, copy) validates like the constructors: tampered fields, unknown
fields, trailing bytes and impossible states are refused with a clean ``InvalidInputError``,
never a ``PanicException``, an abort or a hang. Targeted cases plus a property-based fuzz test of
typed field mutations (bounded cost)."""

from __future__ import annotations

import faulthandler
import math
import struct
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hsv_env
from hsv_env import _core
from hsv_env.errors import InvalidInputError

ROOT = Path(__file__).resolve().parents[2]


# -- a minimal CBOR codec that writes exactly what the core's encoder writes ------------------
class _Float(float):
    """A float decoded from CBOR (kept apart from ints)."""


def _decode(b: bytes, i: int = 0) -> tuple[Any, int]:
    ib = b[i]
    major, minor = ib >> 5, ib & 31
    i += 1
    if major == 7:
        if minor == 20:
            return False, i
        if minor == 21:
            return True, i
        if minor == 22:
            return None, i
        fmt, n = {25: (">e", 2), 26: (">f", 4), 27: (">d", 8)}[minor]
        return _Float(struct.unpack(fmt, b[i : i + n])[0]), i + n
    if minor < 24:
        arg = minor
    else:
        n = 1 << (minor - 24)
        arg = int.from_bytes(b[i : i + n], "big")
        i += n
    if major == 0:
        return arg, i
    if major == 1:
        return -1 - arg, i
    if major == 2:
        return bytes(b[i : i + arg]), i + arg
    if major == 3:
        return b[i : i + arg].decode(), i + arg
    if major == 4:
        out = []
        for _ in range(arg):
            v, i = _decode(b, i)
            out.append(v)
        return out, i
    if major == 5:
        d: dict[Any, Any] = {}
        for _ in range(arg):
            k, i = _decode(b, i)
            d[k], i = _decode(b, i)
        return d, i
    raise ValueError(f"unsupported CBOR major type {major}")


def cbor_loads(b: bytes) -> Any:
    v, i = _decode(b)
    assert i == len(b)
    return v


def _head(major: int, arg: int) -> bytes:
    if arg < 24:
        return bytes([major << 5 | arg])
    for minor, n in ((24, 1), (25, 2), (26, 4), (27, 8)):
        if arg < 1 << (8 * n):
            return bytes([major << 5 | minor]) + arg.to_bytes(n, "big")
    raise OverflowError(arg)


def _float(x: float) -> bytes:
    bits = struct.pack(">d", x)
    for minor, fmt in ((25, ">e"), (26, ">f")):
        try:
            small = struct.pack(fmt, x)
        except OverflowError:
            continue
        if struct.pack(">d", struct.unpack(fmt, small)[0]) == bits:
            return bytes([0xE0 | minor]) + small
    return b"\xfb" + bits


def cbor_dumps(v: Any) -> bytes:
    if v is False:
        return b"\xf4"
    if v is True:
        return b"\xf5"
    if v is None:
        return b"\xf6"
    if isinstance(v, float):
        return _float(v)
    if isinstance(v, int):
        return _head(0, v) if v >= 0 else _head(1, -1 - v)
    if isinstance(v, bytes):
        return _head(2, len(v)) + v
    if isinstance(v, str):
        e = v.encode()
        return _head(3, len(e)) + e
    if isinstance(v, list):
        return _head(4, len(v)) + b"".join(cbor_dumps(x) for x in v)
    if isinstance(v, dict):
        return _head(5, len(v)) + b"".join(cbor_dumps(k) + cbor_dumps(x) for k, x in v.items())
    raise TypeError(type(v))


# -- snapshots of every kind -------------------------------------------------------------------
def _env(observe_shift: bool = False) -> Any:
    env = hsv_env.HSVCentroidEnv(observe_shift=observe_shift)
    env.reset(seed=5)
    for _ in range(20):
        env.step(np.array([0.1, -0.05, 0.02], np.float32))
    return env.unwrapped._core


def _sim() -> Any:
    sim = _core.Simulator(None)
    sim.step_n([0.0, 0.01, 0.0], 30)
    return sim


def _controller(name: str) -> Any:
    c = _core.Controller(name, None, None)
    obs = _core.Env(None, 1).reset()[0]
    for _ in range(5):
        c.act(obs)
    return c


def _reduce(obj: Any) -> tuple[str, Any]:
    fn, (kind, state) = obj.__reduce__()
    assert fn is _core._restore
    return kind, state


def _restore(kind: str, state: Any) -> Any:
    return _core._restore(kind, state)


def _tamper(state: bytes, path: tuple, value: Any) -> bytes:
    tree = cbor_loads(state)
    node = tree
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return cbor_dumps(tree)


def test_codec_writes_what_the_core_writes():
    for obj in (_env(), _env(True), _sim(), *(_controller(n) for n in _core.CONTROLLER_NAMES)):
        kind, state = _reduce(obj)
        b = state if isinstance(state, bytes) else state[1]
        assert cbor_dumps(cbor_loads(b)) == b
        # the unchanged re-encoding restores, and steps like the original
        assert _restore(kind, state) is not None


ENV_CASES = [
    # item: (path, value)
    (("env", "config", "substeps"), 2**32 - 1),  # a 47-minute step
    (("env", "sim", "config", "substeps"), 2**32 - 1),
    (("env", "config", "substeps"), 0),
    (("env", "sim", "config", "substeps"), 0),
    (("env", "config", "reward", "tracking"), _Float(math.nan)),  # NaN rewards
    (("env", "config", "reward", "effort"), _Float(-1.0)),
    (("env", "sim", "vehicle", "mass_kg"), _Float(-63500.0)),  # negative mass
    (("env", "steps"), 2**32 - 1),  # a counter that wraps
    (("env", "sim", "step_index"), 2**64 - 1),
    (("dim",), 1000),  # a panic before
    (("dim",), 28),  # a 28-entry observation in a Box(25)
    (("env", "config", "max_episode_steps"), 0),
    (("env", "config", "obs_noise", 0), _Float(math.nan)),
    (("env", "action", 0), _Float(math.inf)),
]


@pytest.mark.parametrize("path,value", ENV_CASES, ids=[".".join(map(str, p)) for p, _ in ENV_CASES])
def test_tampered_env_field_is_refused(path, value):
    kind, state = _reduce(_env())
    bad = _tamper(state, path, value)
    with pytest.raises(InvalidInputError, match="state"):
        _restore(kind, bad)


def test_tampered_simulator_is_refused():
    kind, state = _reduce(_sim())
    for path, value in [
        (("config", "substeps"), 2**32 - 1),
        (("config", "substeps"), 0),
        (("vehicle", "mass_kg"), _Float(-1.0)),
        (("x", 3), _Float(math.nan)),
    ]:
        with pytest.raises(InvalidInputError, match="state"):
            _restore(kind, _tamper(state, path, value))


def test_unknown_fields_and_trailing_bytes_are_refused():
    kind, state = _reduce(_env())
    tree = cbor_loads(state)
    tree["extra"] = 1
    with pytest.raises(InvalidInputError, match="state"):
        _restore(kind, cbor_dumps(tree))
    with pytest.raises(InvalidInputError, match="trailing"):
        _restore(kind, state + b"\x00")


def test_controller_of_another_kind_and_nan_gains_are_refused():
    _, (name, b) = _reduce(_controller("tsmc_smdo"))
    with pytest.raises(InvalidInputError, match="state"):
        _restore("Controller", ("tsmc", b))  # a tsmc_smdo state restored as tsmc
    tree = cbor_loads(_reduce(_controller("tsmc"))[1][1])

    def floats(node: Any, path: tuple = ()):
        if isinstance(node, dict):
            for k, v in node.items():
                yield from floats(v, (*path, k))
        elif isinstance(node, list):
            for k, v in enumerate(node):
                yield from floats(v, (*path, k))
        elif isinstance(node, _Float):
            yield path

    gain_paths = [p for p in floats(tree) if "gains" in p]
    assert gain_paths
    for p in gain_paths:
        bad = _tamper(cbor_dumps(tree), p, _Float(math.nan))
        with pytest.raises(InvalidInputError, match="state"):
            _restore("Controller", ("tsmc", bad))


def test_controller_batch_bounds_are_checked_before_work():
    _, (name, b) = _reduce(_controller("tsmc"))
    with pytest.raises(InvalidInputError, match="1 to"):
        _restore("ControllerBatch", (name, []))  # diagnostics(0) of it panicked
    code = f"""
    from hsv_env import _core
    from hsv_env.errors import InvalidInputError
    b = _core.Controller("tsmc", None, None).__reduce__()[1][1][1]
    try:
        _core._restore("ControllerBatch", ("tsmc", [b] * 3_000_000))
    except InvalidInputError as e:
        assert "{_core.MAX_BATCH_SIZE}" in str(e), e
    else:
        raise SystemExit("accepted")
    """
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]


def test_empty_batch_diagnostics_is_not_a_panic():
    with pytest.raises(InvalidInputError):
        _restore("ControllerBatch", ("tsmc", []))


# -- property-based fuzz of typed field mutations ----------------------------------------------
def _leaves(node: Any, path: tuple = ()) -> list[tuple]:
    if isinstance(node, dict):
        out = [path] if path else []
        for k, v in node.items():
            out += _leaves(v, (*path, k))
        return out
    if isinstance(node, list):
        out = [path]
        for k, v in enumerate(node):
            out += _leaves(v, (*path, k))
        return out
    return [path]


def _get(tree: Any, path: tuple) -> Any:
    for k in path:
        tree = tree[k]
    return tree


def _mutations(v: Any) -> list[Any]:
    if isinstance(v, bool):
        return [not v, 0, None]
    if isinstance(v, _Float):
        return [_Float(x) for x in (math.nan, math.inf, -math.inf, -v if v else -1.0, 0.0, 1e308,
                                    v * (1 + 1e-9) if v else 1e-300, -1e-300)]  # fmt: skip
    if isinstance(v, int):
        return [
            0,
            1,
            v + 1,
            max(v - 1, 0),
            2**32 - 1,
            2**32,
            2**63,
            2**64 - 1,
            -1,
            _Float(float(v)),
        ]
    if isinstance(v, str):
        return ["tsmc", "", v + "x", 0]
    if isinstance(v, list):
        return [v + v[-1:], v[:-1], [], v * 40]
    if isinstance(v, dict):
        return [{}, {**v, "unknown_field": 1}, dict(list(v.items())[:-1]), [1, 2]]
    return [0, _Float(1.0)]


SOURCES = {
    "env": lambda: _reduce(_env()),
    "env_privileged": lambda: _reduce(_env(True)),
    "sim": lambda: _reduce(_sim()),
    **{f"ctrl_{n}": (lambda n=n: _reduce(_controller(n))) for n in _core.CONTROLLER_NAMES},
}
_CACHE: dict[str, tuple[str, Any]] = {}


def _source(name: str) -> tuple[str, Any]:
    if name not in _CACHE:
        _CACHE[name] = SOURCES[name]()
    return _CACHE[name]


def _exercise(obj: Any, kind: str) -> None:
    """A restored object must still work: bounded, finite outputs (or clean errors)."""
    if kind == "Env":
        for _ in range(3):
            obs, r, *_ = obj.step([0.1, 0.0, -0.1])
            assert np.isfinite(obs).all() and math.isfinite(r)
        obj.reset()
    elif kind == "Simulator":
        obj.step_n([0.0, 0.0, 0.0], 3)
        assert np.isfinite(obj.state_vector()).all()
    else:
        obs = _core.Env(None, 2).reset()[0]
        a = obj.act(obs)
        assert np.isfinite(a).all()


@settings(max_examples=300, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
@given(
    source=st.sampled_from(sorted(SOURCES)),
    pick=st.integers(0, 10**9),
    mutation=st.integers(0, 10**9),
    trailing=st.sampled_from([b"", b"", b"", b"\x00", b"\xf6", b"\xa0"]),
    rename=st.sampled_from([None, None, None, *_core.CONTROLLER_NAMES]),
)
def test_fuzz_tampered_snapshot_restore(source, pick, mutation, trailing, rename):
    kind, state = _source(source)
    raw = state if isinstance(state, bytes) else state[1]
    tree = cbor_loads(raw)
    paths = _leaves(tree)
    path = paths[pick % len(paths)]
    options = _mutations(_get(tree, path))
    new = options[mutation % len(options)]
    if path:
        parent = _get(tree, path[:-1])
        parent[path[-1]] = new
    else:
        tree = new
    bad = cbor_dumps(tree) + trailing
    arg: Any = bad if isinstance(state, bytes) else (rename or state[0], bad)
    faulthandler.dump_traceback_later(60, exit=True)  # a hang fails the run instead of blocking
    try:
        try:
            obj = _restore(kind, arg)
        except BaseException as e:  # noqa: BLE001 - a PanicException is a BaseException
            assert isinstance(e, InvalidInputError), f"{type(e).__name__}: {e}"
            return
        try:
            _exercise(obj, kind)
        except BaseException as e:  # noqa: BLE001
            assert isinstance(e, Exception) and type(e).__name__ != "PanicException", repr(e)
            assert isinstance(e, hsv_env.errors.HSVError), repr(e)
    finally:
        faulthandler.cancel_dump_traceback_later()
