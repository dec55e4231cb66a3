"""Paths the file system can hold: every name in ``--out`` or ``--html`` within its limits."""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import ExcavatorPinError

__all__ = ["HTML_TMP_EXTRA", "NameTooLong", "check_name_lengths"]


class NameTooLong(ExcavatorPinError):
    """A name in an output path is longer than the file system allows."""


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
