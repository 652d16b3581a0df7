"""Files a user names: read only from regular files, and only up to a size limit of their kind.

A scenario, a compose file, a feeder file, a weather file and a house FMU are read only when
the path (after following symlinks) is a regular file (``os.stat``, ``S_ISREG``) no larger
than the limit of its kind, both checked before a byte is read: a named pipe would block the
read forever, a device such as ``/dev/zero`` never ends, and a sparse file of gigabytes would be
read into memory before any check of its content. The limits are far above any real file of
the kind and are named in the message:

=====================  ===========  =====================================================
kind                   limit        why
=====================  ===========  =====================================================
scenario, compose      4 MiB        the shipped scenarios are under 2 kB each
feeder file            64 MiB       the 1,000-bus synthetic feeder takes 105 kB
weather file           270 MB       a leap year of 1-minute rows of 512 bytes (a MIDC
                                    file of 19 columns takes 134 bytes a minute); a gzip
                                    file is held to it before and after decompressing
house FMU              1 GiB        an FMU with its binaries and resources is megabytes
=====================  ===========  =====================================================
"""

from __future__ import annotations

import gzip
import io
import os
import stat
from pathlib import Path

#: Largest scenario or compose file [bytes].
SCENARIO_LIMIT_BYTES = 4 * 2**20
#: Largest feeder file [bytes].
FEEDER_LIMIT_BYTES = 64 * 2**20
#: Largest weather file, also once decompressed [bytes]: a leap year of 1-minute rows of
#: 512 bytes each.
WEATHER_LIMIT_BYTES = 366 * 1440 * 512
#: Largest house FMU [bytes].
FMU_LIMIT_BYTES = 2**30


class UserFileError(ValueError):
    """A named file that is not a regular file or is larger than its kind allows; the
    message names the file and the problem."""


def _kind(mode: int) -> str | None:
    """What a non-regular file is, in words (None for a regular file)."""
    for test, words in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISFIFO, "a named pipe"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return words
    return None if stat.S_ISREG(mode) else "not a regular file"


def size_text(n: float) -> str:
    """A size in bytes as people read it (``"2.15 GB"``, ``"4.2 MB"``, ``"913 bytes"``)."""
    if n >= 1e9:
        return f"{n / 1e9:.2f} GB"
    if n >= 1e6:
        return f"{n / 1e6:.1f} MB"
    if n >= 1e3:
        return f"{n / 1e3:.1f} kB"
    return f"{int(n)} bytes"


def _checked(st: os.stat_result, path: Path, limit_bytes: int, what: str) -> os.stat_result:
    kind = _kind(st.st_mode)
    if kind is not None:
        shown = f"{path} -> {path.resolve()}" if path.is_symlink() else str(path)
        raise UserFileError(
            f"{shown} is {kind}, not a file ({what} is read from regular files only)"
        )
    if st.st_size > limit_bytes:
        raise UserFileError(
            f"{path}: file of {size_text(st.st_size)} is too large for {what} (at most "
            f"{size_text(limit_bytes)})"
        )
    return st


def check_regular(path: str | os.PathLike, limit_bytes: int, what: str) -> os.stat_result:
    """The ``os.stat`` of ``path`` once it is known to be a regular file (symlinks followed)
    of at most ``limit_bytes``; nothing is opened.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    limit_bytes : int
        Its kind's limit (the ``*_LIMIT_BYTES`` of this module).
    what : str
        The kind in words for the message, e.g. ``"a weather file"``.

    Raises
    ------
    UserFileError
        If it is a folder, a named pipe, a device or a socket, or larger than the limit.
    OSError
        If it cannot be looked up (``FileNotFoundError`` if it does not exist).
    """
    path = Path(path)
    return _checked(os.stat(path), path, limit_bytes, what)


def read_bytes(path: str | os.PathLike, limit_bytes: int, what: str) -> bytes:
    """The content of a regular file of at most ``limit_bytes`` (see :func:`check_regular`).

    The file is checked before it is opened, opened without blocking, checked again on the
    descriptor, and at most ``limit_bytes + 1`` bytes are read from it.

    Raises
    ------
    UserFileError, OSError
        As :func:`check_regular`.
    """
    path = Path(path)
    check_regular(path, limit_bytes, what)
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    with os.fdopen(fd, "rb") as f:
        _checked(os.fstat(fd), path, limit_bytes, what)
        data = f.read(limit_bytes + 1)
    if len(data) > limit_bytes:
        raise UserFileError(
            f"{path}: file grew past {size_text(limit_bytes)} while read (at most that for {what})"
        )
    return data


def gunzip_limited(raw: bytes, path: str | os.PathLike, limit_bytes: int, what: str) -> bytes:
    """``raw`` decompressed (gzip, every member), refused once it passes ``limit_bytes``.

    Raises
    ------
    UserFileError
        If the decompressed content is larger than the limit.
    OSError, EOFError
        If ``raw`` is not whole gzip data (``gzip.BadGzipFile`` is an ``OSError``).
    """
    with gzip.GzipFile(fileobj=io.BytesIO(raw)) as g:
        data = g.read(limit_bytes + 1)
    if len(data) > limit_bytes:
        raise UserFileError(
            f"{path}: decompresses to more than {size_text(limit_bytes)}, too large for {what}"
        )
    return data
