"""Shared pieces of every command (``python -m hsv_env.*``): the error contract and the help format.

A user error (a bad argument, a missing or corrupt file, a bad path, an input the core rejects,
a missing optional dependency) prints one line ``<prog>: error: <what>`` on stderr and exits
with status 2, with no traceback; Ctrl-C prints ``<prog>: interrupted`` and exits with 130. Commands check their arguments before they compute, and write
their files through [`Outputs`][hsv_env.cli._common.Outputs], which renames them into place only when everything
succeeded, so a failed command leaves no partial output.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, NoReturn

from ..errors import HSVError, InternalError, InvalidInputError
from ..files import parse_json, read_text, write_target

#: Where the commands write by default: ``runs/<command>`` under the current directory, never
#: into the repository's docs (which are written only when a command is told to).
OUT_ROOT = Path("runs")


def default_out(command: str) -> Path:
    """The default ``--out`` folder of ``command``: ``runs/<command>``."""
    return OUT_ROOT / command


class UsageError(ValueError):
    """A user error of a command: reported in one line, exit status 2."""


#: The name a command runs under when ``hsv-env COMMAND`` started it (set by
#: [`hsv_env.cli.main`][hsv_env.cli.main]); None under ``python -m``, which keeps each parser's own.
INVOKED_AS: str | None = None


def prog_name(prog: str) -> str:
    """The name of the running command in its usage and error lines: ``hsv-env bench`` when
    ``hsv-env bench`` runs it, else ``prog`` (``python -m hsv_env.bench``)."""
    return INVOKED_AS or prog


class ArgumentParser(argparse.ArgumentParser):
    """Every command's parser: named as it was invoked ([`prog_name`][hsv_env.cli._common.prog_name]), no
    abbreviated options (``--episode 3`` is an error, not ``--episodes 3``), the options'
    defaults in the help ([`HelpFormatter`][hsv_env.cli._common.HelpFormatter])."""

    def __init__(self, prog: str | None = None, **kwargs: Any) -> None:
        kwargs["allow_abbrev"] = False
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(prog=prog_name(prog) if prog else INVOKED_AS, **kwargs)

    def error(self, message: str) -> NoReturn:
        """A bad command line is a user error like any other: one line, ``<prog>: error: ...``,
        status 2 (through [`run`][hsv_env.cli._common.run]), not argparse's usage block."""
        raise UsageError(f"{message} (see {self.prog} --help)")


def run(prog: str, main: Callable[[list[str] | None], int], argv: Sequence[str] | None) -> int:
    """``main(argv)``, with user errors reported as one line and status 2, and an interruption
    (Ctrl-C, SIGINT) as one line and status 130."""
    if threading.current_thread() is threading.main_thread():  # (hsv_env.cli's, while importing)
        signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return main(None if argv is None else list(argv))
    except KeyboardInterrupt:
        print(f"{prog_name(prog)}: interrupted", file=sys.stderr, flush=True)
        return 130
    except InternalError:
        raise
    except (UsageError, HSVError, ValueError, OSError, ModuleNotFoundError) as e:
        msg = str(e)
        if isinstance(e, OSError) and e.filename is not None:
            msg = f"{e.strerror or e}: {e.filename}"
        print(f"{prog_name(prog)}: error: {' '.join(msg.split())}", file=sys.stderr)
        return 2


def writable_file(path: Path, what: str, folder: Path | None = None) -> Path:
    """Where to write ``path``: the file itself, or, for a symbolic link, the file it points to
    (written through, the link kept: [`hsv_env.files.write_target`][hsv_env.files.write_target]). A [`UsageError`][hsv_env.cli._common.UsageError]
    if that is a directory, exists but is not a regular file (a FIFO, a device, a socket: never
    replaced), is a link out of ``folder`` (when given), or cannot be created."""
    try:
        path = write_target(path, what, folder)
    except InvalidInputError as e:
        raise UsageError(str(e)) from None
    parent = path.parent
    probe = parent
    while not probe.exists():
        probe = probe.parent
    try:  # can a file be created where the missing directories would go?
        if not probe.is_dir():
            raise OSError
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError:
        raise UsageError(f"{what}: cannot write to {path}") from None
    return path


def json_value(text: str, what: str) -> Any:
    """The JSON value of ``text``, or a one-line [`UsageError`][hsv_env.cli._common.UsageError] naming ``what`` (malformed,
    or nested too deeply for the parser)."""
    try:
        return parse_json(text, what)
    except InvalidInputError as e:
        raise UsageError(str(e)) from None


def json_file(path: Path, what: str) -> Any:
    """The JSON value of the file ``path``, or a one-line [`UsageError`][hsv_env.cli._common.UsageError] naming it."""
    try:
        text = read_text(path, what)  # a regular file, bounded
    except InvalidInputError as e:
        raise UsageError(str(e)) from None
    return json_value(text, f"{what} {path}")


def bounded(value: int, what: str, low: int, high: int) -> int:
    """``value`` if ``low <= value <= high``, else a one-line [`UsageError`][hsv_env.cli._common.UsageError] naming ``what``."""
    if not low <= value <= high:
        raise UsageError(f"{what}: must be in [{low}, {high}], got {value}")
    return value


class Outputs:
    """Files written to temporary names and renamed into place on success (all or nothing); a
    file left empty is not written."""

    def __init__(self) -> None:
        self._pending: list[tuple[Path, Path]] = []

    def path(self, final: Path, what: str = "output") -> Path:
        """A temporary path for ``final`` (in its directory, created if needed)."""
        final = writable_file(final, what)
        final.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=final.parent, prefix=f".{final.name}.", suffix=final.suffix)
        os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        self._pending.append((Path(tmp), final))
        return Path(tmp)

    def __enter__(self) -> Outputs:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            for tmp, final in self._pending:
                if tmp.stat().st_size == 0:  # nothing was written (e.g. no curve to plot)
                    tmp.unlink()
                else:
                    os.replace(tmp, final)
        else:
            for tmp, _ in self._pending:
                tmp.unlink(missing_ok=True)
        self._pending = []


def names(
    values: Sequence[str] | str | None, option: str, choices: Sequence[str] | None = None
) -> list[str]:
    """The one list syntax of every command: names separated by spaces, commas or both
    (``--controllers tsmc tsmc_smdo`` = ``--controllers tsmc,tsmc_smdo``), checked against
    ``choices`` with a one-line error naming the option."""
    items = [values] if isinstance(values, str) else list(values or [])
    out = [s.strip() for it in items for s in str(it).split(",") if s.strip()]
    if not out:
        raise UsageError(f"{option}: expected at least one name")
    if choices is not None:
        bad = [s for s in out if s not in choices]
        if bad:
            raise UsageError(f"{option}: {bad[0]!r} is not one of {', '.join(choices)}")
    return out


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Appends each option's default to its help, unless the help already states it.

    Flags read "(default: off)"; list defaults are shown space-separated, as typed.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "(default" in text or action.default is argparse.SUPPRESS or not action.option_strings:
            return text
        if isinstance(action, argparse._StoreTrueAction):
            return f"{text} (default: off)"
        if isinstance(action, argparse._HelpAction | argparse._VersionAction):
            return text
        d = action.default
        if d is None:
            return text
        if isinstance(d, list | tuple):
            d = " ".join(str(x) for x in d) or "none"
        return f"{text} (default: {d})"


def markers(block: str) -> tuple[str, str]:
    """The start and end markers of a generated block of a Markdown file."""
    return f"<!-- {block}:start -->", f"<!-- {block}:end -->"


def paste(text: str, generated: dict[str, str]) -> str:
    """``text`` with each generated block pasted between its markers, where they are."""
    for block, body in generated.items():
        start, end = markers(block)
        if start in text and end in text:
            i, j = text.index(start) + len(start), text.index(end)
            text = text[:i] + "\n" + body + "\n" + text[j:]
    return text


def marked_files(paths: Sequence[Path], blocks: Sequence[str]) -> dict[Path, str]:
    """The text of each ``--update-readme`` file, read before any work; a file that cannot be
    read, or that has no pair of markers of ``blocks``, is a usage error."""
    texts: dict[Path, str] = {}
    for path in paths:
        try:
            texts[path] = read_text(path, "--update-readme")  # a regular file, bounded
        except InvalidInputError as e:
            raise UsageError(str(e)) from None
        if not [b for b in blocks if all(m in texts[path] for m in markers(b))]:
            raise UsageError(
                f"--update-readme: {path} lacks every pair of markers "
                f"{', '.join(' ... '.join(markers(b)) for b in blocks)}"
            )
    return texts
