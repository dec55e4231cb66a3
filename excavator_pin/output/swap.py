"""The commit of an output folder: the previous run's files give way to the new run's in one
atomic step, and a reader of ``--out`` sees the one set or the other, whole, at every instant.

**The set, not the folder.** What a commit replaces is the set of files a run writes (its
manifest, ``.excavator-pin-manifest.json``, lists them), never ``DIR`` itself: ``DIR`` keeps
its inode, a shell's working directory in it stays valid, the parent of ``DIR`` need not be
writable, and a user's own files in ``DIR`` are never moved, copied or relinked. Several
regular files cannot change with one rename, so for the few milliseconds of the commit each
of the run's names becomes a symlink through one pointer, ``DIR/.excavator-pin-current``, and
the pointer flips:

1. the previous run's files are hard-linked (copied where the file system cannot link) into
   a version folder ``.excavator-pin-old-*``; ``.excavator-pin-commit.json`` records both
   versions, their names and the folders the commit makes (each written whole by a rename);
2. the pointer is made, a symlink ``.excavator-pin-current → .excavator-pin-old-*``;
3. each name of either set becomes the symlink ``name → <up>/.excavator-pin-current/name``
   (made under a hidden name, renamed over ``name``): a name of the old set reads the same
   bytes before and after, a name only the new set has dangles until the flip;
4. **the commit**: a new pointer ``→ .excavator-pin-new-*`` (the stage holding the new set)
   is renamed over the old one. One rename: before it every name reads the old run, after it
   the new one;
5. settling (:func:`settle`): each symlink is replaced by its file from the version the
   pointer names (one rename, same bytes), a symlink to a name that version lacks is
   removed, the manifest last; then the pointer, the record and the version folders go.

A kill anywhere (SIGKILL, a power cut) leaves ``DIR`` readable as one whole run; the next run
into ``DIR`` settles it (step 5, towards whichever version the pointer names) before anything
else. A failure before step 4 settles back to the old version (the command then fails with
the previous results whole); after step 4 the new run is in, and what is left of settling is
the next run's. Where symlinks cannot be made (Windows without the privilege, some network
or FAT file systems), :func:`commit` falls back to renaming the new files in one by one:
then each name holds a whole file, old or new, but a kill can leave a mix of the two runs.

:data:`fault_hook` is a test hook: it runs before each rename, unlink and mkdir of a commit
(each step a reader of ``DIR`` could tell apart) and before the hard links (one step); the
tests make the process SIGKILL itself there with ``EXCAVATOR_PIN_FAULT_AT_STEP=K`` (before its
K-th step, :func:`env_fault`) for every K in turn.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path, PurePosixPath

from . import signals

__all__ = ["CURRENT", "FAULT_ENV", "MANIFEST", "PREFIX", "RECORD", "commit", "settle"]

PREFIX = ".excavator-pin-"
MANIFEST = ".excavator-pin-manifest.json"
#: the pointer: a symlink to the version folder every name of the set reads through
CURRENT = ".excavator-pin-current"
#: what the commit in progress is: the two version folders, their names, the folders it made
RECORD = ".excavator-pin-commit.json"
#: ``K[:kill|raise|term],...``: what :func:`env_fault` does before the process's K-th step
FAULT_ENV = "EXCAVATOR_PIN_FAULT_AT_STEP"


# -- the test hook ------------------------------------------------------------------------------

_steps = 0


def env_fault(n: int, what: str, path: Path) -> None:
    """The default :data:`fault_hook`, a test hook: ``EXCAVATOR_PIN_FAULT_AT_STEP=3:raise,5``
    raises OSError before this process's 3rd step of a commit and SIGKILLs it before the 5th
    (``term``: SIGTERM to itself, which a commit defers to its end)."""
    spec = os.environ.get(FAULT_ENV)
    if not spec:
        return
    for item in spec.split(","):
        k, _, mode = item.strip().partition(":")
        if k.strip() != str(n):
            continue
        mode = mode.strip() or "kill"
        if mode == "raise":
            raise OSError(5, f"injected fault at step {n} ({what} {path})")
        os.kill(os.getpid(), signal.SIGTERM if mode == "term" else signal.SIGKILL)


#: called as ``fault_hook(n, what, path)`` before the process's n-th step (n from 1)
fault_hook: Callable[[int, str, Path], None] = env_fault


def _step(what: str, path: Path) -> None:
    global _steps
    _steps += 1
    fault_hook(_steps, what, path)


def _rename(src: Path, dst: Path) -> None:
    _step("rename", dst)
    os.rename(src, dst)


def _unlink(path: Path) -> None:
    _step("unlink", path)
    path.unlink(missing_ok=True)


def _symlink(out: Path, target: str, where: Path) -> None:
    """Make ``where`` the symlink ``→ target`` in one rename (made under a hidden name in
    ``out``, so that a kill leaves nothing hidden deeper down)."""
    tmp = out / f"{PREFIX}link-{os.getpid()}-{_steps}"
    os.symlink(target, tmp)
    try:
        _rename(tmp, where)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


# -- the names ----------------------------------------------------------------------------------


def _target(out: Path, name: str) -> str:
    """What the name's symlink holds: the name inside the pointer, relative to the name's folder."""
    parent = os.path.realpath(out / PurePosixPath(name).parent)
    return os.path.relpath(out / CURRENT / name, parent)


def _ours(out: Path, name: str) -> bool:
    """Whether ``out/name`` is the commit's symlink (else a real file, or nothing)."""
    try:
        return os.readlink(out / name) == _target(out, name)
    except OSError:
        return False


def _lexists(path: Path) -> bool:
    return path.exists() or path.is_symlink()


def _keep(src: Path, dst: Path) -> None:
    """``dst`` the same file as ``src``: a hard link, a copy where links are refused."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst, follow_symlinks=False)
    except OSError:
        if src.is_symlink():
            os.symlink(os.readlink(src), dst)
        else:
            shutil.copy2(src, dst)


def _write_whole(path: Path, data: dict) -> None:
    part = path.with_name(f"{path.name}.part")
    with open(part, "w", encoding="utf-8") as fh:
        json.dump(data, fh)
        fh.flush()
        os.fsync(fh.fileno())
    _rename(part, path)


def can_symlink(out: Path) -> bool:
    """Whether symlinks can be made in ``out`` (else :func:`commit` falls back)."""
    probe = out / f"{PREFIX}probe-{os.getpid()}"
    try:
        os.symlink(CURRENT, probe)
    except (OSError, NotImplementedError):
        return False
    probe.unlink()
    return True


# -- the commit ---------------------------------------------------------------------------------


def commit(out: Path, stage: Path, old: list[str], new: list[str], dirs: list[str]) -> None:
    """Replace the files ``old`` of ``out`` by the files ``new`` of ``stage`` (a folder inside
    ``out``) in one step (the module docstring); ``dirs``: the folders of ``new`` that ``out``
    lacks. Raises OSError, with ``out`` holding the old files, when it fails before the step."""
    if not can_symlink(out):
        return _one_by_one(out, stage, old, new, dirs)
    with signals.deferred():
        backup = Path(tempfile.mkdtemp(prefix=f"{PREFIX}old-", dir=out))
        record = {"old": backup.name, "new": stage.name, "old_files": old, "new_files": new}
        record["dirs"] = dirs
        try:
            _step("link", backup)  # the old files into the hidden folder, unseen: one step
            for f in old:
                _keep(out / f, backup / f)
            _write_whole(out / RECORD, record)
            _symlink(out, backup.name, out / CURRENT)
            for d in dirs:
                _step("mkdir", out / d)
                (out / d).mkdir()
            for name in sorted(set(old) | set(new)):
                _symlink(out, _target(out, name), out / name)
            _symlink(out, stage.name, out / CURRENT)  # the commit
        except BaseException:
            if (out / CURRENT).is_symlink():
                settle(out)  # back to the old version: its files into their places
            else:
                shutil.rmtree(backup, ignore_errors=True)
                for name in (RECORD, f"{RECORD}.part"):
                    (out / name).unlink(missing_ok=True)
            raise
        with contextlib.suppress(OSError):  # else the next run settles it: the new run is in
            settle(out)


def settle(out: Path) -> None:
    """Finish an interrupted or a just-flipped commit (the caller holds the lock): every name
    that is the commit's symlink becomes the file of the version the pointer names, or goes
    when that version lacks it; then the pointer, the record and the version folders go."""
    if not (out / CURRENT).is_symlink():
        return
    try:
        record = json.loads((out / RECORD).read_text(encoding="utf-8"))
        versions = [record["old"], record["new"]]
        names = [*record["old_files"], *record["new_files"]]
        dirs = list(record["dirs"])
    except (OSError, ValueError, KeyError, TypeError):
        raise OSError(f"{out / RECORD} is unreadable; remove {out / CURRENT} to go on") from None
    live = os.readlink(out / CURRENT)
    strings = all(isinstance(n, str) for n in (*versions, *names, *dirs))
    folders = strings and all(_version_name(v) for v in versions)
    if not folders or live not in versions or not all(safe(n) for n in (*names, *dirs)):
        raise OSError(f"{out / RECORD} names files outside the folder; remove it to go on")
    dead = set(names) - set(record["new_files" if live == record["new"] else "old_files"])
    for name in sorted(set(names), key=lambda n: (n == MANIFEST, n)):  # the manifest last
        if _ours(out, name):
            if _lexists(out / live / name):
                _rename(out / live / name, out / name)
            else:
                _unlink(out / name)
    _unlink(out / CURRENT)
    for v in versions:
        shutil.rmtree(out / v, ignore_errors=True)
    (out / RECORD).unlink(missing_ok=True)
    made = dirs if live == record["old"] else []  # the folders a rolled-back commit made
    _remove_empty(out, [*made, *(p.as_posix() for f in dead for p in PurePosixPath(f).parents)])


def _version_name(name: str) -> bool:
    """A version folder's name: ``.excavator-pin-old-*`` or ``-new-*``, directly in the folder."""
    tail = name.removeprefix(f"{PREFIX}old-").removeprefix(f"{PREFIX}new-")
    return tail != name and tail not in ("", ".", "..") and "/" not in tail and "\\" not in tail


def _remove_empty(out: Path, folders: Iterable[str]) -> None:
    """Remove each of ``folders`` (names in ``out``) that is empty, the deepest first."""
    for d in sorted(set(folders) - {"."}, key=lambda p: p.count("/"), reverse=True):
        with contextlib.suppress(OSError):
            (out / d).rmdir()


def _one_by_one(out: Path, stage: Path, old: list[str], new: list[str], dirs: list[str]) -> None:
    """The fallback without symlinks: each new file renamed over its name, then the old ones
    the new run lacks removed (a kill in between leaves a mix, each file whole)."""
    with signals.deferred():
        for d in dirs:
            (out / d).mkdir()
        for f in sorted(new, key=lambda n: n == MANIFEST):
            _rename(stage / f, out / f)
        gone = set(old) - set(new)
        for f in gone:
            _unlink(out / f)
        _remove_empty(out, (p.as_posix() for f in gone for p in PurePosixPath(f).parents))


def safe(name: object) -> bool:
    """A name that stays inside the folder (never ``..``, ``/x``, hidden but the manifest)."""
    if name == MANIFEST:
        return True
    if not isinstance(name, str) or not name or "\\" in name or "\x00" in name:
        return False
    parts = PurePosixPath(name).parts
    return not PurePosixPath(name).is_absolute() and all(
        p not in ("..", ".") and not p.startswith(PREFIX) for p in parts
    )
