"""The package layout: the library apart from the commands (``hsv_env.cli``), one entry module per
command for ``python -m hsv_env.<command>``, and ``python -m hsv_env`` listing them.

The import rules are read from the source with :mod:`ast` (every import, also inside functions):
a command imports the library and :mod:`hsv_env.cli._common` only, never another command, and no
library module imports :mod:`hsv_env.cli`.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib

import hsv_env
from hsv_env import cli

PACKAGE = Path(hsv_env.__file__).resolve().parent
ROOT = Path(__file__).resolve().parents[2]
#: modules that only run: ``python -m hsv_env`` and the per-command entry modules
ENTRY = {"hsv_env.__main__", *cli.ENTRY_MODULES.values()}
COMMAND_MODULES = {f"hsv_env.cli.{name}" for name in cli.COMMANDS}


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imports_of(name: str, path: Path) -> set[str]:
    """Every module ``name`` imports (relative imports resolved; ``from P import x`` counts as
    both ``P`` and ``P.x``, since ``x`` may be a submodule)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join([*base, *([node.module] if node.module else [])])
            else:
                mod = node.module or ""
            found.add(mod)
            found |= {f"{mod}.{a.name}" for a in node.names}
    return found


MODULES = _modules()


def test_every_command_has_a_module_and_an_entry_module() -> None:
    assert set(cli.COMMANDS) == set(cli.ENTRY_MODULES)
    for name in cli.COMMANDS:
        assert f"hsv_env.cli.{name}" in MODULES, name
        assert cli.ENTRY_MODULES[name] in MODULES, name
    # and every module of hsv_env.cli is a command or the shared helper
    assert {m for m in MODULES if m.startswith("hsv_env.cli.")} == COMMAND_MODULES | {
        "hsv_env.cli._common"
    }


@pytest.mark.parametrize("module", sorted(COMMAND_MODULES))
def test_a_command_imports_no_other_command(module: str) -> None:
    bad = {
        m for m in imports_of(module, MODULES[module]) if m in (COMMAND_MODULES | ENTRY) - {module}
    }
    assert not bad, (
        f"{module} imports the command(s) {sorted(bad)}: move what they share into the library"
    )


def test_no_library_module_imports_the_commands() -> None:
    library = {
        m: p for m, p in MODULES.items() if m not in ENTRY and not m.startswith("hsv_env.cli")
    }
    assert {
        "hsv_env.evaluation",
        "hsv_env.policies",
        "hsv_env.monte_carlo",
        "hsv_env.open_loop",
    } <= set(library)
    for module, path in library.items():
        bad = {
            m
            for m in imports_of(module, path)
            if m == "hsv_env.cli" or m.startswith("hsv_env.cli.")
        }
        assert not bad, f"library module {module} imports {sorted(bad)}"


def test_the_import_reader_sees_relative_and_local_imports(tmp_path: Path) -> None:
    src = tmp_path / "mod.py"
    src.write_text("from .. import evaluation as ev\ndef f():\n    from ..cli import bench\n")
    found = imports_of("hsv_env.cli.mod", src)
    assert {"hsv_env.evaluation", "hsv_env.cli.bench"} <= found


@pytest.mark.parametrize("entry", sorted(set(cli.ENTRY_MODULES.values())))
def test_entry_modules_only_run_their_command(entry: str) -> None:
    command = next(n for n, m in cli.ENTRY_MODULES.items() if m == entry)
    tree = ast.parse(MODULES[entry].read_text())
    body = [
        n for n in tree.body if not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant))
    ]
    imports = [n for n in body if isinstance(n, ast.ImportFrom)]
    assert len(imports) == 1 and [a.name for a in imports[0].names] == ["main"], entry
    assert f"hsv_env.cli.{command}" in imports_of(entry, MODULES[entry])
    assert len(body) == 2 and isinstance(body[1], ast.If), f"{entry} does more than run its command"


def test_python_m_hsv_env_lists_every_command() -> None:
    r = subprocess.run([sys.executable, "-m", "hsv_env"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    for name, text in cli.COMMANDS.items():
        assert any(line.split()[:1] == [name] and text in line for line in lines), (name, r.stdout)


@pytest.mark.parametrize("name", sorted(cli.COMMANDS))
def test_python_m_entry_module_help(name: str) -> None:
    r = subprocess.run([sys.executable, "-m", cli.ENTRY_MODULES[name], "--help"],
                       capture_output=True, text=True, cwd=ROOT)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("usage: "), r.stdout
    assert "--" in r.stdout


def test_subcommand_runs_the_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        cli.main(["zero-input", "--help"])
    assert e.value.code == 0
    assert "usage: hsv-env zero-input" in capsys.readouterr().out  # named as it was typed
    assert cli.main(["no_such_command"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no_such_command" in err[0] and "bench" in err[0]


def test_console_script_is_the_dispatcher() -> None:
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"hsv-env": "hsv_env.cli:main"}


def test_one_usage_error() -> None:
    from hsv_env.cli._common import UsageError

    defined = [m for m, p in MODULES.items()
               if any(isinstance(n, ast.ClassDef) and n.name == "UsageError" for n in ast.walk(ast.parse(p.read_text())))]  # fmt: skip
    assert defined == ["hsv_env.cli._common"] and issubclass(UsageError, ValueError)


@pytest.mark.parametrize("name", sorted(cli.COMMANDS))
def test_every_command_names_itself_and_refuses_abbreviations(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        cli.main([name, "--help"])
    assert capsys.readouterr().out.startswith(f"usage: hsv-env {name}")
    # an abbreviation of --help (or of any option) is an error in one line, not a silent match
    assert cli.main([name, "--hel"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"hsv-env {name}: error: "), err
    assert err[0].endswith(f"(see hsv-env {name} --help)")
    from hsv_env.cli import _common

    assert _common.INVOKED_AS is None  # restored: a library call keeps the parsers' own names


def test_an_abbreviated_option_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["bench", "--episode", "3"]) == 2  # not --episodes 3
    assert capsys.readouterr().err == (
        "hsv-env bench: error: unrecognized arguments: --episode 3 (see hsv-env bench --help)\n"
    )


#: The longest function the library and the training scripts may have (lines, signature and
#: docstring included): a longer one does more than one thing.
MAX_FUNCTION_LINES = 80


def test_no_function_is_longer_than_the_limit() -> None:
    files = [*PACKAGE.rglob("*.py"), *(ROOT / "train").glob("*.py")]
    long = []
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                start = min([node.lineno, *(d.lineno for d in node.decorator_list)])
                n = (node.end_lineno or node.lineno) - start + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}::{node.name} {n} lines")
    assert long == []


#: A module moved into a folder by role, kept at its old path because the README or the docs
#: name it there: old path -> the module it re-exports.
OLD_PATHS = {"hsv_env.statistics": "hsv_env.analysis.statistics"}


@pytest.mark.parametrize("old", sorted(OLD_PATHS))
def test_an_old_path_re_exports_the_module_and_nothing_else(old: str) -> None:
    import importlib

    moved, kept = importlib.import_module(OLD_PATHS[old]), importlib.import_module(old)
    public = {n for n in vars(moved) if not n.startswith("_")}
    assert public and all(getattr(kept, n) is getattr(moved, n) for n in public)
    assert {n for n in vars(kept) if not n.startswith("_")} == public
    # the old file only re-exports (its docstring and one import)
    assert len(MODULES[old].read_text().splitlines()) <= 6
