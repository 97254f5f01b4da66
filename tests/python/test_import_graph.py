"""The package's import graph is a DAG in a checked layer order.

The graph is read from the source with :mod:`ast`: every ``import`` and ``from ... import``,
at module level and inside functions alike, relative imports resolved, and ``from P import x``
counted as an arrow to ``P.x`` when ``x`` is a submodule (else to ``P``). Importing a submodule
of another package also runs that package's ``__init__``: the arrow to each such ancestor
counts too (a module's own ancestors are initialised before it runs: an arrow to one only when
the module names it). The compiled core ``hsv_env._core`` is a module of its own (an extension, below
everything), so ``from . import _core`` is an arrow to it, not to the package ``__init__``.

Two rules:

- no cycle: an import inside a function is an import, it only happens later, so a cycle held
  open by one is still a cycle (and a module that imports a partially initialised one fails on
  the first name it asks for);
- `LAYERS`: each module imports only modules of its own layer or the layers below it (within a
  layer, the no-cycle rule orders them). A new module is placed in a layer here.

Imports inside functions are kept for optional or heavy third-party dependencies only (the
extras ``train``, ``bench`` and ``ray``: torch, stable-baselines3, ray, pyarrow, tensorboard;
matplotlib, whose pyplot import costs a second and which only the figures need), the
standard library, and the package's own modules that import an extra at module level
(`heavy_modules`: ``hsv_env.sb3``, ``hsv_env.policies.asymmetric``), which no module imports at
module level but another such one (``import hsv_env.policies`` works without torch).
`LOCAL_INTERNAL_IMPORTS` is the number of the package's other modules still imported inside a
function: it may only go down.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

import hsv_env
from hsv_env import cli

PACKAGE = Path(hsv_env.__file__).resolve().parent
ROOT_NAME = "hsv_env"

#: The layers, lowest first: a module (or package prefix, ``name.*``) may import its own layer
#: and the layers below.
LAYERS: tuple[tuple[str, ...], ...] = (
    # the compiled core and what everything else reads
    ("hsv_env._core", "hsv_env.errors", "hsv_env.files"),
    # the plant, its observation, options and registration; the suites and the tuning guard
    ("hsv_env.config", "hsv_env.observation", "hsv_env.options", "hsv_env.registration",
     "hsv_env.simulator", "hsv_env.suites", "hsv_env.cluster"),
    # the envs and what flies in them
    ("hsv_env.envs", "hsv_env.envs.*", "hsv_env.vector", "hsv_env.render", "hsv_env.open_loop",
     "hsv_env.controllers", "hsv_env.inversion", "hsv_env.sb3"),
    # the learned policies and the episode runner; the statistics (and their old path)
    ("hsv_env.policies.*", "hsv_env.policies", "hsv_env.rollout", "hsv_env.analysis",
     "hsv_env.analysis.statistics", "hsv_env.statistics"),
    # the registry of entries and what scores them (the figures and the faults' feasibility grid
    # of hsv_env.analysis, the campaigns of hsv_env.monte_carlo); training
    ("hsv_env.entries", "hsv_env.tuning", "hsv_env.oracle_results", "hsv_env.evaluation",
     "hsv_env.analysis.figures", "hsv_env.analysis.fault_feasibility",
     "hsv_env.monte_carlo", "hsv_env.monte_carlo.*", "hsv_env.train.*", "hsv_env.train"),
    # the commands, and the entry modules of python -m hsv_env.<command>
    ("hsv_env.cli._common", "hsv_env.cli.*", "hsv_env.cli", "hsv_env.__main__",
     *cli.ENTRY_MODULES.values()),
    # the package itself (its lazy attributes reach the layers below)
    ("hsv_env",),
)  # fmt: skip

#: Third-party modules an import inside a function may name (optional or slow to import).
LAZY_THIRD_PARTY = frozenset(
    {"torch", "stable_baselines3", "sb3_contrib", "ray", "pyarrow", "matplotlib", "tensorboard",
     "yaml", "tqdm", "rich", "hypothesis", "gymnasium"}
)  # fmt: skip
#: The extras' packages: a module of the package that imports one at module level is heavy.
EXTRAS = frozenset({"torch", "stable_baselines3", "sb3_contrib", "ray", "pyarrow"})
#: The package's own modules still imported inside a function (a ratchet: only down): none.
LOCAL_INTERNAL_IMPORTS = 0


def modules() -> dict[str, Path]:
    """Every module of the package, by dotted name (the extension ``_core`` by its stub)."""
    out: dict[str, Path] = {}
    for path in sorted([*PACKAGE.rglob("*.py"), PACKAGE / "_core.pyi"]):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out.setdefault(".".join(parts), path)
    return out


def _package_of(name: str, path: Path) -> str:
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def _function_nodes(tree: ast.AST) -> set[int]:
    inside: set[int] = set()
    for f in ast.walk(tree):
        if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            inside |= {id(n) for n in ast.walk(f) if n is not f}
    return inside


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """The nodes under ``if TYPE_CHECKING:`` (read by type checkers, never run)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and ast.unparse(node.test).endswith("TYPE_CHECKING"):
            for stmt in node.body:
                out |= {id(n) for n in ast.walk(stmt)}
    return out


def imports(name: str, path: Path, known: set[str]) -> Iterator[tuple[str, bool, int]]:
    """``(imported module, inside a function, line)`` for every import of module ``name`` that
    runs (not those under ``if TYPE_CHECKING:``): absolute names as written, relative ones
    resolved, ``from P import x`` as ``P.x`` when that is a module of ``known``."""
    if path.suffix == ".pyi":
        return
    tree = ast.parse(path.read_text(), str(path))
    inside = _function_nodes(tree)
    typing_only = _type_checking_nodes(tree)
    package = _package_of(name, path)
    for node in ast.walk(tree):
        targets: list[str] = []
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join([*parts, *([base] if base else [])])
            for a in node.names:
                full = f"{base}.{a.name}"
                targets.append(full if full in known else base)
        for t in targets:
            yield t, id(node) in inside, node.lineno


def _guarded_nodes(tree: ast.AST) -> set[int]:
    """The nodes of a ``try:`` whose handler catches a failed import (an optional import)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Try) and any(
            h.type is not None and "ImportError" in ast.unparse(h.type) for h in node.handlers
        ):
            for stmt in node.body:
                out |= {id(n) for n in ast.walk(stmt)}
    return out


def heavy_modules(mods: dict[str, Path] | None = None) -> set[str]:
    """The package's modules that need a package of `EXTRAS` to import: one imported at module
    level, outside a function and a ``try`` that catches its absence."""
    mods = modules() if mods is None else mods
    heavy = set()
    for m, p in mods.items():
        if p.suffix == ".pyi":
            continue
        tree = ast.parse(p.read_text(), str(p))
        lazy = _function_nodes(tree) | _guarded_nodes(tree) | _type_checking_nodes(tree)
        for node in ast.walk(tree):
            if id(node) in lazy:
                continue
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            else:
                continue
            if any(n.split(".")[0] in EXTRAS for n in names):
                heavy.add(m)
    return heavy


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def graph(mods: dict[str, Path] | None = None) -> dict[str, set[str]]:
    """module -> the package's modules it imports (with the ``__init__`` of every package of
        another branch that an import runs first; an ancestor of the importer counts only when it is
    named, ``from . import name`` reading a name of that ``__init__``)."""
    mods = modules() if mods is None else mods
    known = set(mods)
    out: dict[str, set[str]] = {m: set() for m in mods}
    for m, p in mods.items():
        own = set(_ancestors(m))  # initialised (or being initialised) before m runs
        for t, _, _ in imports(m, p, known):
            for target in [*(a for a in _ancestors(t) if a not in own), t]:
                if target in known and target != m:
                    out[m].add(target)
    return out


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return found


def layer_of(name: str) -> int:
    """The layer of module ``name``: the first of `LAYERS` naming it, exactly or by a
    ``prefix.*`` pattern (exact names win over patterns)."""
    for i, layer in enumerate(LAYERS):
        if name in layer:
            return i
    for i, layer in enumerate(LAYERS):
        if any(p.endswith(".*") and name.startswith(p[:-1]) for p in layer):
            return i
    raise AssertionError(f"{name} is in no layer of LAYERS: place it in one")


# --------------------------------------------------------------------------- the rules
def test_the_import_graph_has_no_cycle() -> None:
    g = graph()
    assert sum(map(len, g.values())) > 100  # the reader sees the package's imports
    assert cycles(g) == []


def test_every_import_goes_down_the_layers() -> None:
    g = graph()
    upward = [
        f"{m} (layer {layer_of(m)}) imports {t} (layer {layer_of(t)})"
        for m, ts in sorted(g.items())
        for t in sorted(ts)
        if layer_of(t) > layer_of(m)
    ]
    assert upward == []


def test_imports_inside_functions_are_of_optional_dependencies() -> None:
    mods = modules()
    known = set(mods)
    heavy = heavy_modules(mods)
    internal, other = [], []
    for m, p in mods.items():
        for t, inside, line in imports(m, p, known):
            if not inside:
                continue
            top = t.split(".")[0]
            if top == ROOT_NAME:
                if t not in heavy:
                    internal.append(f"{m}:{line} imports {t}")
            elif top not in LAZY_THIRD_PARTY and top not in _stdlib():
                other.append(f"{m}:{line} imports {t}")
    assert other == []
    assert len(internal) <= LOCAL_INTERNAL_IMPORTS, (
        "import the package's own modules at module level (the graph and its layers say where "
        "one may):\n" + "\n".join(internal)
    )


def test_a_module_needing_an_extra_is_imported_lazily() -> None:
    mods = modules()
    heavy = heavy_modules(mods)
    assert {"hsv_env.sb3", "hsv_env.policies.asymmetric"} <= heavy
    eager = [
        f"{m}:{line} imports {t} at module level"
        for m, p in mods.items()
        if m not in heavy
        for t, inside, line in imports(m, p, set(mods))
        if t in heavy and not inside
    ]
    assert eager == []


def _stdlib() -> frozenset[str]:
    import sys

    return frozenset(sys.stdlib_module_names)


# --------------------------------------------------------------------------- the reader
def test_the_reader_sees_a_cycle_held_open_inside_a_function(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("def f():\n    from .sub import c\n")
    (pkg / "sub" / "__init__.py").write_text("from ..a import x\n")
    (pkg / "sub" / "c.py").write_text("import math\n")
    mods = {"pkg": pkg / "__init__.py", "pkg.a": pkg / "a.py", "pkg.b": pkg / "b.py",
            "pkg.sub": pkg / "sub" / "__init__.py", "pkg.sub.c": pkg / "sub" / "c.py"}  # fmt: skip
    g = graph(mods)
    # b -> sub.c inside a function; importing sub.c runs sub/__init__, which imports a
    assert g["pkg.b"] == {"pkg.sub", "pkg.sub.c"}
    assert cycles(g) == [["pkg.a", "pkg.b", "pkg.sub"]]
    assert [(t, inside) for t, inside, _ in imports("pkg.b", mods["pkg.b"], set(mods))] == [
        ("pkg.sub.c", True)
    ]


def test_the_core_extension_is_a_module_not_the_package() -> None:
    g = graph()
    assert "hsv_env._core" in g["hsv_env.observation"]
    assert ROOT_NAME not in g["hsv_env.observation"]


@pytest.mark.parametrize("name", ["hsv_env.evaluation", "hsv_env.entries", "hsv_env.tuning"])
def test_each_module_imports_alone(name: str) -> None:
    """A module imported first, in a fresh interpreter, initialises (no half-built cycle)."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", f"import {name}"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
