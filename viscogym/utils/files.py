"""The one reader of files a user may receive (scenes, grids, rate tables, agent metadata, run state,
hyperparameters): bounded, regular files only, decoded strictly, every failure one line.

- Only a regular file is read: a FIFO, a device (``/dev/zero``), a socket or a directory is refused
  before anything is read (opened with O_NONBLOCK, so opening a FIFO without a writer cannot hang).
- At most ``limit`` bytes are read, whatever ``stat`` says (a file in /proc says 0 bytes).
- Text is UTF-8, strictly; JSON and TOML documents are parsed within Python's own limits (nesting
  depth, digits of an integer), whose RecursionError and ValueError become the same one line.
- ``.npy`` arrays are read with ``allow_pickle=False``.

Every error is a :class:`UserFileError` (a ValueError) whose message names what the file is for,
its path, and what is allowed.
"""
from __future__ import annotations

import io
import json
import math
import os
import stat
from pathlib import Path

MAX_BYTES = 4 * 1024 * 1024
"""Default largest file read (4 MiB: the largest shipped rate table is about 0.3 MiB)."""


class UserFileError(ValueError):
    """A user's file that cannot be read or parsed (one line)."""


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISDIR, "a directory")):
        if test(mode):
            return name
    return "not a regular file"


def read_bytes(path: str | os.PathLike, what: str, limit: int = MAX_BYTES) -> bytes:
    """The bytes of the regular file ``path`` (``what``: what it is for, as the error names it),
    at most ``limit`` of them; UserFileError otherwise."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as err:
        raise UserFileError(f"{what} {path}: cannot be read ({err.strerror})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise UserFileError(f"{what} {path}: is {_kind(mode)}; allowed: a regular file")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as err:
        raise UserFileError(f"{what} {path}: cannot be read ({err.strerror})") from None
    finally:
        os.close(fd)
    if size > limit:
        raise UserFileError(f"{what} {path}: larger than {limit:,} bytes; allowed: at most {limit:,}")
    return b"".join(chunks)


def open_own(path: str | os.PathLike, flags: int, what: str = "file", mode: int = 0o644) -> int:
    """``os.open(path, flags)`` of a file this project writes in a folder a user may have received (a
    lock, a results file): never through a symbolic link (it would write to wherever the link points)
    and only a regular file (a FIFO or a device is never waited on); OSError with one line otherwise."""
    import errno

    try:
        fd = os.open(path, flags | os.O_NOFOLLOW | os.O_NONBLOCK, mode)
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise OSError(errno.ELOOP, f"{what} {path}: is a symbolic link; allowed: a regular file") from None
        raise
    kind = os.fstat(fd).st_mode
    if not stat.S_ISREG(kind):
        os.close(fd)
        raise OSError(errno.EINVAL, f"{what} {path}: is {_kind(kind)}; allowed: a regular file")
    return fd


def open_zip(path: str | os.PathLike, what: str):
    """A ``zipfile.ZipFile`` over the regular file ``path`` (a FIFO, a device or a directory refused
    before anything is read, so it cannot hang); UserFileError otherwise. The caller checks each
    entry's unpacked size (``ZipFile.getinfo(name).file_size``) before reading it."""
    import zipfile

    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as err:
        raise UserFileError(f"{what} {path}: cannot be read ({err.strerror})") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise UserFileError(f"{what} {path}: is {_kind(mode)}; allowed: a regular file")
    fh = os.fdopen(fd, "rb")
    try:
        return zipfile.ZipFile(fh)
    except (zipfile.BadZipFile, OSError, ValueError) as err:
        fh.close()
        raise UserFileError(f"{what} {path}: not a zip file ({(str(err).splitlines() or [''])[0]})") from None


def read_text(path: str | os.PathLike, what: str, limit: int = MAX_BYTES) -> str:
    """:func:`read_bytes` decoded as UTF-8 (strict)."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise UserFileError(f"{what} {path}: not UTF-8 text (byte {err.start}); allowed: a UTF-8 file") from None


def parse_json(text: str, what: str, path: str | os.PathLike = "") -> object:
    """``text`` parsed as JSON; too deep a nesting or too long an integer is one line too."""
    where = f"{what} {path}".rstrip()
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise UserFileError(f"{where}: not JSON ({err.msg}, line {err.lineno} column {err.colno})") from None
    except RecursionError:
        raise UserFileError(f"{where}: nested too deeply; allowed: a plain JSON document") from None
    except ValueError as err:         # an integer of more than 4300 digits
        raise UserFileError(f"{where}: {str(err).splitlines()[0]}") from None


def read_json(path: str | os.PathLike, what: str, limit: int = MAX_BYTES) -> object:
    """The JSON document of ``path`` (:func:`read_text`, :func:`parse_json`)."""
    return parse_json(read_text(path, what, limit), what, path)


def read_npy(path: str | os.PathLike, what: str, limit: int = MAX_BYTES):
    """The array of the ``.npy`` file ``path``, read without unpickling. Its header is parsed first
    (a damaged one is one line, whatever numpy's parser raises), and an array whose header claims
    more bytes than the file holds is refused before numpy allocates it."""
    import numpy as np

    data = read_bytes(path, what, limit)

    def refused(detail: str) -> UserFileError:
        return UserFileError(f"{what} {path}: not a .npy array ({detail}); allowed: a numpy .npy file of numbers")

    fh = io.BytesIO(data)
    header = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
    detail = ""
    try:
        version = np.lib.format.read_magic(fh)
        if version not in header:
            detail = f"format version {version}; allowed: 1.0 or 2.0"
        else:
            shape, _, dtype = header[version](fh, max_header_size=10_000)
    except Exception as err:     # ValueError, SyntaxError, tokenize.TokenError, ...: a damaged header
        detail = (str(err).splitlines() or [""])[0] or type(err).__name__
    if detail:
        raise refused(detail)
    if dtype.hasobject:
        raise refused("an array of Python objects, which would need unpickling")
    claimed = math.prod(shape) * dtype.itemsize
    if claimed > len(data):
        raise refused(f"its header claims {claimed:,} bytes of data, the file holds {len(data):,}")
    try:
        return np.load(io.BytesIO(data), allow_pickle=False)
    except (ValueError, EOFError, OSError) as err:
        raise refused((str(err).splitlines() or [""])[0] or type(err).__name__) from None


# ------------------------------------------------------------------------------------------ output
class OutputError(OSError):
    """An output that cannot be written (one line naming the file and the cause)."""


def output_file(path: str | os.PathLike, option: str = "--out") -> Path:
    """``path`` checked before any work: not a directory, in a folder that exists (made if missing)
    and can be written; OutputError otherwise."""
    path = Path(path)
    if len(os.fsencode(path.name)) > NAME_MAX:
        raise OutputError(f"{option} {path.name[:40]}...: a file name of {len(os.fsencode(path.name))} bytes; "
                          f"allowed: at most {NAME_MAX}")
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a directory; allowed: a file name")
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"{option} {path}: its folder cannot be made ({err.strerror})") from None
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {path}: its folder {folder} cannot be written; allowed: a writable folder")
    probe = folder / f".viscogym-{os.getpid()}.probe"   # /proc and read-only mounts pass os.access
    try:
        os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
        os.unlink(probe)
    except OSError as err:
        raise OutputError(f"{option} {path}: its folder {folder} cannot be written ({err.strerror})") from None
    return path


NAME_MAX = 255
"""Longest file name (bytes) the usual file systems take."""


def temporary_name(path: Path, suffix: str = ".tmp") -> Path:
    """A hidden name beside ``path`` for writing it whole, short enough for any legal name of ``path``."""
    return path.with_name(f".{path.name[:100]}.{os.getpid()}{suffix}")


def write_atomic(path: str | os.PathLike, data: bytes | str, what: str = "output") -> None:
    """Write ``data`` to ``path`` whole or not at all: to a temporary file beside it, flushed and
    fsynced, then renamed over it. A full disk (ENOSPC), a file-size limit (EFBIG), a read-only
    or special target is one OutputError line, and no partial file is left. A target that is not a
    regular file (``/dev/null``, ``/dev/full``) is written directly, so its errors still show."""
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    special = path.exists() and not path.is_file()
    tmp = path if special else temporary_name(path)
    try:
        with open(tmp, "wb") as fh:
            fh.write(raw)
            fh.flush()
            if not special:
                os.fsync(fh.fileno())
        if not special:
            os.replace(tmp, path)
    except OSError as err:
        if not special:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        raise OutputError(f"{what} {path}: cannot be written ({err.strerror or err})") from None


def save_figure(fig, path: str | os.PathLike, **kwargs) -> None:
    """``fig.savefig`` through :func:`write_atomic` (matplotlib does not report a full disk)."""
    buf = io.BytesIO()
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    fig.savefig(buf, format=fmt, **kwargs)
    write_atomic(path, buf.getvalue(), "figure")
