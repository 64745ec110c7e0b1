"""Reading a file a user names: one set of rules for every kind of file pamleg reads.

Every user file -- a leg file, a schedule CSV, a design spec and its base leg,
a force map, a design run's checkpoint -- is read by :func:`read_user_bytes`
(or :func:`read_user_text`), so every reader refuses the same things the same
way, in one line:

* the path is checked with ``os.stat`` first: a missing file, a symbolic link
  loop, a folder, a FIFO, a socket or a device (``/dev/zero``) is refused and
  never opened for reading (opening a FIFO blocks, reading a device never
  ends);
* a file larger than the kind's limit is refused before it is read;
* the file is opened non-blocking, checked again (it may have been replaced
  since the ``stat``), and read with one bounded read, so no file can hang
  the command or exhaust its memory;
* text is UTF-8; a byte-order mark at the start is dropped.

The limits of each kind are listed in ``docs/cli.md`` ("Files pamleg reads").
"""

from __future__ import annotations

import os
import stat

from ..errors import PamlegError

__all__ = ["UserFileError", "read_user_bytes", "read_user_text"]


class UserFileError(PamlegError):
    """A user file that cannot be read: missing, not a regular file, too large, not UTF-8.

    Parameters
    ----------
    path : str or Path
        The file, as the user named it.
    reason : str
        What is wrong, without the path (``'no such file'``).
    """

    def __init__(self, path: str | os.PathLike, reason: str):
        self.path, self.reason = str(path), reason
        super().__init__(f"{self.path}: {reason}")


def _size(n: int) -> str:
    """``n`` bytes in words: ``'1 MiB'``, ``'64 KiB'``, else the byte count."""
    for shift, unit in ((30, "GiB"), (20, "MiB"), (10, "KiB")):
        if n >= 1 << shift and n % (1 << shift) == 0:
            return f"{n >> shift} {unit}"
    return f"{n} bytes"


def _kind(mode: int) -> str:
    """What a file that is not a regular file is, in words."""
    for test, word in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a device"),
                       (stat.S_ISBLK, "a device")):
        if test(mode):
            return word
    return "a special file"  # pragma: no cover - no other kind on POSIX


def read_user_bytes(path: str | os.PathLike, *, what: str, limit: int) -> bytes:
    """The bytes of a user file: a regular file of at most `limit` bytes, in one bounded read.

    Parameters
    ----------
    path : str or path-like
        The file; a symbolic link is followed.
    what : str, keyword-only
        The kind of file, for messages, with its article (``'a leg file'``).
    limit : int, bytes, keyword-only
        The largest file accepted.

    Returns
    -------
    bytes

    Raises
    ------
    UserFileError
        One line: ``PATH: no such file``, ``PATH: cannot read: a directory, not a
        regular file`` (a FIFO, a socket, a device), ``PATH: file is N bytes; ...
        at most ...``, or ``PATH: cannot read: <the system's reason>``.
    """
    if limit < 0:
        raise ValueError(f"limit must not be negative, got {limit}")
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise UserFileError(path, "no such file") from None
    except OSError as exc:  # a symlink loop, no permission, a name too long, ...
        raise UserFileError(path, f"cannot read: {exc.strerror or exc}") from None
    except ValueError:  # a NUL character in the name (possible in a TOML string)
        raise UserFileError(path, "cannot read: the name holds a NUL character") from None
    if not stat.S_ISREG(info.st_mode):
        raise UserFileError(path, f"cannot read: {_kind(info.st_mode)}, not a regular file")
    words = _size(limit)
    too_large = f"{what} is at most {limit} bytes" + ("" if words.endswith("bytes")
                                                      else f" ({words})")
    if info.st_size > limit:
        raise UserFileError(path, f"file is {info.st_size} bytes; {too_large}")
    try:
        # O_NONBLOCK: if the path was replaced by a FIFO since the stat, the open
        # does not wait for a writer; the fstat below then refuses it.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
                     | getattr(os, "O_NOCTTY", 0))
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):  # replaced since the stat
                raise UserFileError(path, "cannot read: not a regular file")
            data = f.read(limit + 1)  # buffered: reads until limit + 1 bytes or the end
    except OSError as exc:
        raise UserFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > limit:  # grew since the stat
        raise UserFileError(path, f"file is more than {limit} bytes; {too_large}")
    return data


def read_user_text(path: str | os.PathLike, *, what: str, limit: int) -> str:
    """The text of a user file: :func:`read_user_bytes`, decoded as UTF-8.

    A UTF-8 byte-order mark at the start (some Windows editors write one) is dropped.

    Parameters
    ----------
    path : str or path-like
        The file; a symbolic link is followed.
    what : str, keyword-only
        The kind of file, for messages, with its article (``'a leg file'``).
    limit : int, bytes, keyword-only
        The largest file accepted.

    Returns
    -------
    str

    Raises
    ------
    UserFileError
        As :func:`read_user_bytes`, or ``PATH: cannot read: not UTF-8 text
        (<reason> at byte N)``.
    """
    data = read_user_bytes(path, what=what, limit=limit)
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        raise UserFileError(path, f"cannot read: not UTF-8 text ({exc.reason} at byte "
                            f"{exc.start})") from None
