"""Paths the file system can hold: every name in ``--out`` or ``--html`` within its limits, and
an output file's path that is a regular file or nothing yet (never a FIFO or a device)."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import ExcavatorPinError

__all__ = ["HTML_TMP_EXTRA", "NameTooLong", "NotAFile", "check_file_out", "check_name_lengths"]


class NameTooLong(ExcavatorPinError):
    """A name in an output path is longer than the file system allows."""


class NotAFile(ExcavatorPinError):
    """An output file's path exists and is not a regular file (a folder, a FIFO, a device)."""


_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def check_file_out(path: str | Path, option: str) -> Path:
    """:class:`NotAFile` when ``path`` (followed through symlinks) exists and is not a regular
    file: a written file replaces what is there, and a FIFO, a device or a socket is not the
    user's old output to replace. Called before the computation and again just before the
    rename that writes the file."""
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):  # nothing there yet (the parent: checked later)
        return path
    except OSError as exc:
        raise NotAFile(f"{option} {path}: cannot write there: {exc.strerror or exc}") from None
    if not stat.S_ISREG(mode):
        kind = next((k for test, k in _KINDS if test(mode)), "not a regular file")
        raise NotAFile(f"{option} {path} exists and is {kind}; give a new or a regular file")
    return path


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except OSError:  # a name too long, say
        return False


#: bytes a temporary name adds to a written file's name (``view --html``'s ".FILE.PID.part")
HTML_TMP_EXTRA = 17


def check_name_lengths(path: Path, option: str, extra: int = 0) -> None:
    """:class:`NameTooLong` when a component of ``path`` (the last plus ``extra`` bytes) is
    longer than the file system allows, or the whole path is."""
    probe = path.absolute()
    while not _exists(probe) and probe != probe.parent:
        probe = probe.parent
    try:
        name_max = os.pathconf(probe, "PC_NAME_MAX")
        path_max = os.pathconf(probe, "PC_PATH_MAX")
    except (OSError, ValueError, AttributeError):
        name_max, path_max = 255, 4096
    parts = path.parts
    for i, part in enumerate(parts):
        size = len(os.fsencode(part)) + (extra if i == len(parts) - 1 else 0)
        if size > name_max:
            shown = part if len(part) <= 40 else f"{part[:20]}...{part[-10:]}"
            raise NameTooLong(
                f"{option}: the name {shown!r} is {len(os.fsencode(part))} bytes long; "
                f"the file system allows {name_max - (extra if i == len(parts) - 1 else 0)}"
            )
    if len(os.fsencode(str(path.absolute()))) + extra >= path_max:
        raise NameTooLong(f"{option}: the path is longer than the file system allows ({path_max})")
