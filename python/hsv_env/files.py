"""Reading and writing files that may come from someone else: the one place that opens them.

Reading: [`read_bytes`][hsv_env.files.read_bytes] (and [`read_text`][hsv_env.files.read_text], [`read_json`][hsv_env.files.read_json], [`open_regular`][hsv_env.files.open_regular])
opens the file without blocking (``O_NONBLOCK``, so a FIFO never hangs the open), refuses
anything that is not a regular file after the open (``fstat``: a FIFO, a device such as
``/dev/zero`` behind a symbolic link, a socket, a directory), and reads at most a byte bound,
counting the bytes actually read (a device or a growing file reports a size of 0). Every refusal
is an [`InvalidInputError`][hsv_env.errors.InvalidInputError] of one line naming the path.

Writing: [`write_target`][hsv_env.files.write_target] says where a file may be written: never over a directory, a
FIFO, a device or a socket (they would be replaced by a regular file, or block), and, for a
file inside a folder the command owns (``folder=``), never through a symbolic link that leaves
that folder. [`write_text`][hsv_env.files.write_text] writes through a temporary file renamed into place, so a
failure leaves the old file whole.
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from pathlib import Path
from typing import IO, Any

from .errors import InvalidInputError

__all__ = [
    "MAX_TEXT_BYTES",
    "read_bytes",
    "read_text",
    "read_json",
    "open_regular",
    "regular_file",
    "read_zip_member",
    "write_target",
    "write_text",
]

#: Default bound of a text file read (configuration, sidecar, manifest, Markdown): 64 MiB.
MAX_TEXT_BYTES = 64 * 1024 * 1024
_CHUNK = 1024 * 1024


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _error(what: str, path: Path | str, why: str) -> InvalidInputError:
    return InvalidInputError(f"{what}: {path}: {' '.join(why.split())}")


def regular_file(path: Path | str, what: str) -> Path:
    """``path`` if it names (directly or through links) an existing regular file, else a one-line
    [`InvalidInputError`][hsv_env.errors.InvalidInputError] naming ``what`` and the path. For paths handed to a library that
    opens them itself; prefer [`open_regular`][hsv_env.files.open_regular], which also checks after the open."""
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as e:
        raise _error(what, p, e.strerror or str(e)) from None
    if not stat.S_ISREG(st.st_mode):
        raise _error(what, p, f"is {_kind(st.st_mode)}, not a regular file")
    return p


def open_regular(path: Path | str, what: str) -> IO[bytes]:
    """``path`` opened for reading in binary, checked to be a regular file after the open (the
    open itself never blocks on a FIFO). The caller bounds what it reads."""
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise _error(what, p, e.strerror or str(e)) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise _error(what, p, f"is {_kind(st.st_mode)}, not a regular file")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path: Path | str, what: str, limit: int = MAX_TEXT_BYTES) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them (more is refused, counted
    as read, not as the file claims)."""
    with open_regular(path, what) as f:
        data = f.read(limit + 1)
    if len(data) > limit:
        raise _error(what, path, f"larger than {limit} bytes")
    return data


def read_zip_member(path: Path | str, member: str, what: str, limit: int) -> bytes | None:
    """The bytes of ``member`` of the zip archive ``path`` (a regular file), at most ``limit``:
    the bytes are counted as they are decompressed, whatever the archive's headers claim.
    ``None`` if ``path`` is not a zip archive; a one-line [`InvalidInputError`][hsv_env.errors.InvalidInputError] if the
    member is missing, too large or corrupt."""
    import zipfile

    with open_regular(path, what) as f:
        if not zipfile.is_zipfile(f):
            return None
        f.seek(0)
        try:
            with zipfile.ZipFile(f) as z:
                try:
                    info = z.getinfo(member)
                except KeyError:
                    raise _error(what, path, f"has no {member}") from None
                if info.file_size > limit:
                    raise _error(what, path, f"{member} is larger than {limit} bytes")
                parts, n = [], 0
                with z.open(info) as m:
                    while chunk := m.read(min(_CHUNK, limit + 1 - n)):
                        parts.append(chunk)
                        n += len(chunk)
                        if n > limit:
                            raise _error(what, path, f"{member} is larger than {limit} bytes")
                return b"".join(parts)
        except (zipfile.BadZipFile, OSError, EOFError, ValueError, NotImplementedError) as e:
            if isinstance(e, InvalidInputError):
                raise
            raise _error(what, path, f"{member}: corrupt archive ({e})") from None


def read_text(path: Path | str, what: str, limit: int = MAX_TEXT_BYTES) -> str:
    """[`read_bytes`][hsv_env.files.read_bytes] decoded as UTF-8."""
    try:
        return read_bytes(path, what, limit).decode()
    except UnicodeDecodeError as e:
        raise _error(what, path, f"not UTF-8 text ({e.reason})") from None


def parse_json(text: str, what: str) -> Any:
    """The JSON value of ``text``; malformed or too deeply nested text is an
    [`InvalidInputError`][hsv_env.errors.InvalidInputError] naming ``what``."""
    try:
        return json.loads(text)
    except RecursionError:
        raise InvalidInputError(f"{what}: JSON nested too deeply") from None
    except ValueError as e:
        raise InvalidInputError(f"{what}: not JSON ({' '.join(str(e).split())})") from None


def read_json(path: Path | str, what: str, limit: int = MAX_TEXT_BYTES) -> Any:
    """The JSON value of the regular file ``path`` ([`read_text`][hsv_env.files.read_text], then [`parse_json`][hsv_env.files.parse_json])."""
    return parse_json(read_text(path, what, limit), f"{what}: {path}")


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.relative_to(folder)
        return True
    except ValueError:
        return False


def write_target(path: Path | str, what: str, folder: Path | str | None = None) -> Path:
    """Where writing ``path`` goes: the path itself, or for a symbolic link the file it points to
    (written through, the link kept). Refused with a one-line [`InvalidInputError`][hsv_env.errors.InvalidInputError]: a
    directory, an existing file that is not regular (FIFO, device, socket), a link whose target
    is outside ``folder`` (when given: a file the command places in a folder it owns)."""
    p = Path(path)
    target = Path(os.path.realpath(p))
    if folder is not None:
        root = Path(os.path.realpath(folder))
        if not _inside(target, root):
            raise _error(what, p, f"resolves to {target}, outside {folder}; not written")
    try:
        st = os.stat(target)
    except FileNotFoundError:
        return target
    except OSError as e:
        raise _error(what, p, e.strerror or str(e)) from None
    if not stat.S_ISREG(st.st_mode):
        raise _error(what, p, f"exists and is {_kind(st.st_mode)}, not a regular file; not written")
    return target


def write_text(path: Path | str, text: str, what: str, folder: Path | str | None = None) -> Path:
    """Writes ``text`` to [`write_target`][hsv_env.files.write_target] (``path``) through a temporary file in the same
    folder renamed into place; returns the file written."""
    target = write_target(path, what, folder)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target
