"""Output folders: a run's files reach ``--out`` whole or not at all, and only the tool's own.

Four hidden names in ``--out`` (docs/guide/limits_outputs.md):

* ``.excavator-pin.lock``, held (``fcntl.flock``) from the start of a run to its end: a second
  run into the same folder is refused at once, naming the first one's pid;
* ``.excavator-pin-manifest.json``, the files the last run wrote (with its command and the
  version): the only files a later run moves away or deletes, so a user's own files survive;
* ``.excavator-pin-journal.json``, written (by a rename) before the commit: the staged files
  and the old ones to move aside; a leftover journal is an interrupted commit, which the next
  run rolls back (or forward, when every new file was already in) before it does anything;
* ``.excavator-pin-new-*`` (the staged outputs) and ``.excavator-pin-old-*`` (the previous
  run's files during the commit): removed at the end, and by the next run after a SIGKILL.

The commit is a sequence of single renames (each atomic on POSIX): the journal into place, each
old file into the backup folder, each new file from the stage into ``--out``, the journal into
the backup folder (the commit's end); :data:`fault_hook` runs before each of them (the tests kill
the process there, ``EXCAVATOR_PIN_FAULT_AT_RENAME``). SIGTERM, SIGINT and SIGHUP wait while the
renames run (:func:`.signals.deferred`) and otherwise unwind the run, removing what it staged.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from ..errors import ExcavatorPinError
from . import signals

try:
    import fcntl
except ImportError:  # pragma: no cover (Windows: no lock)
    fcntl = None

from .paths import check_name_lengths

__all__ = [
    "JOURNAL",
    "LOCK",
    "MANIFEST",
    "OutputError",
    "check_out",
    "output_dir",
    "recover",
    "release_all",
]

PREFIX = ".excavator-pin-"
LOCK = ".excavator-pin.lock"
MANIFEST = ".excavator-pin-manifest.json"
JOURNAL = ".excavator-pin-journal.json"
#: ``K[:kill|raise|term],...``: what :func:`env_fault` does before the process's K-th rename
FAULT_ENV = "EXCAVATOR_PIN_FAULT_AT_RENAME"


class OutputError(ExcavatorPinError):
    """An output folder cannot be used: not a folder, not writable, or in use by another run."""


# -- fault injection --------------------------------------------------------------------------

_renames = 0


def env_fault(n: int, src: Path, dst: Path) -> None:
    """The default :data:`fault_hook`: ``EXCAVATOR_PIN_FAULT_AT_RENAME=3:raise,5`` raises
    OSError before this process's 3rd rename and SIGKILLs it before the 5th (``term``: SIGTERM
    to itself, which a commit defers to its end)."""
    spec = os.environ.get(FAULT_ENV)
    if not spec:
        return
    for item in spec.split(","):
        k, _, mode = item.strip().partition(":")
        if k.strip() != str(n):
            continue
        mode = mode.strip() or "kill"
        if mode == "raise":
            raise OSError(5, f"injected fault at rename {n} ({src.name} → {dst})")
        os.kill(os.getpid(), signal.SIGTERM if mode == "term" else signal.SIGKILL)


#: called as ``fault_hook(n, src, dst)`` before the process's n-th rename (n from 1)
fault_hook: Callable[[int, Path, Path], None] = env_fault


def _rename(src: Path, dst: Path) -> None:
    global _renames
    _renames += 1
    fault_hook(_renames, src, dst)
    os.rename(src, dst)


# -- the lock ---------------------------------------------------------------------------------


@dataclass
class _Claim:
    fd: int | None
    created: list[Path] = field(default_factory=list)  # folders this run made, outermost first
    command: str | None = None


_claims: dict[Path, _Claim] = {}
_command: list[str] = []


def _cannot(option: str, out: Path, exc: OSError) -> OutputError:
    return OutputError(f"{option} {out}: cannot write there: {exc.strerror or exc}")


def check_out(out: str | Path, option: str = "--out") -> Path:
    """Fail early, before any computation, when ``out`` cannot become an output folder (it is
    a file, an ancestor is a file, the nearest existing ancestor is not writable, or another
    run holds it); otherwise make it, lock it for this run (until :func:`release_all`) and
    recover an interrupted commit in it (:func:`recover`)."""
    out = Path(out)
    check_name_lengths(out, option)  # names that are too long fail here, not at the commit
    if out.exists() and not out.is_dir():
        raise OutputError(f"{option} {out} exists and is not a directory")
    probe = out
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise OutputError(f"{option} {out}: {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {out}: {probe} is not writable")
    _claim(out, option)
    return out


def _claim(out: Path, option: str) -> bool:
    """Lock ``out`` for this process; False when it already was."""
    key = out.resolve()
    if key in _claims:
        return False
    missing = []
    probe = key
    while not probe.exists():
        missing.append(probe)
        probe = probe.parent
    claim = _Claim(fd=None)
    try:
        for folder in reversed(missing):
            folder.mkdir()
            claim.created.append(folder)
        claim.fd = _lock(key / LOCK, out, option)
        _claims[key] = claim
        recover(key)
    except OSError as exc:
        _release(key, claim)
        raise _cannot(option, out, exc) from None
    except BaseException:
        _release(key, claim)
        raise
    return True


def _lock(path: Path, out: Path, option: str) -> int | None:
    if fcntl is None:  # pragma: no cover
        return None
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            os.close(fd)
            pid = text if text.isdigit() else "unknown"
            raise OutputError(
                f"{option} {out}: another excavator-pin run (pid {pid}) is writing there; "
                f"wait for it to end or give another {option}"
            ) from None
        try:  # the holder before us may have removed the file we opened: lock the new one
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            return fd
        os.close(fd)


def _release(key: Path, claim: _Claim) -> None:
    _claims.pop(key, None)
    if claim.fd is not None:
        with contextlib.suppress(OSError):
            if os.path.samestat(os.fstat(claim.fd), os.stat(key / LOCK)):
                os.unlink(key / LOCK)
        os.close(claim.fd)
    for folder in reversed(claim.created):  # what a failed run made, if still empty
        with contextlib.suppress(OSError):
            folder.rmdir()


def release_all() -> None:
    """Unlock every folder this process claimed (removing the lock files, and the folders it
    made that stayed empty)."""
    for key, claim in list(_claims.items()):
        _release(key, claim)


@contextlib.contextmanager
def command(name: str) -> Iterator[None]:
    """The running command's name, written into the manifest; releases the claims at the end."""
    _command.append(name)
    try:
        yield
    finally:
        _command.pop()
        release_all()


# -- the commit -------------------------------------------------------------------------------


@contextlib.contextmanager
def output_dir(out: str | Path, owned: Sequence[str] = ()) -> Iterator[Path]:
    """Yield a fresh staging folder (inside ``out``); on success commit its files into ``out``.

    Nothing reaches ``out`` unless the whole block succeeds, and then all of it: a run killed
    or failing at any point leaves the previous run's files or the new ones, never a mix (see
    the module docstring). The previous run's files (its manifest) that this run did not write
    again are removed; other files, a user's own, are kept. Without a manifest (a folder
    written before there was one), the regular files named in ``owned`` count as the tool's.
    Failing to write (permissions, a file in the way, a full disk) raises :class:`OutputError`.
    """
    key = Path(out).resolve()
    ours = key not in _claims  # claimed by the command's check_out, or here for this block
    out = check_out(out)
    try:
        try:
            stage = Path(tempfile.mkdtemp(prefix=f"{PREFIX}new-", dir=key))
        except OSError as exc:
            raise _cannot("--out", out, exc) from None
        try:
            yield stage
            _commit(key, stage, owned)
        except OSError as exc:
            raise _cannot("--out", out, exc) from None
        finally:  # unless a commit failed to roll back: the next run needs the stage then
            if not (key / JOURNAL).exists():
                shutil.rmtree(stage, ignore_errors=True)
    finally:
        if ours:
            _release(key, _claims[key])


def _files(root: Path) -> list[str]:
    return sorted(
        p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file() or p.is_symlink()
    )


def _safe(name: object) -> bool:
    """A manifest entry that names a file inside the folder (never ``..``, ``/x``, hidden)."""
    if not isinstance(name, str) or not name or "\\" in name or "\x00" in name:
        return False
    parts = PurePosixPath(name).parts
    return not PurePosixPath(name).is_absolute() and all(
        p not in ("..", ".") and not p.startswith(PREFIX) for p in parts
    )


def manifest_files(out: Path) -> list[str] | None:
    """The files the manifest in ``out`` lists (safe names only), None without one."""
    try:
        data = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    files = data.get("files") if isinstance(data, dict) else None
    return [f for f in files if _safe(f)] if isinstance(files, list) else None


def _commit(out: Path, stage: Path, owned: Sequence[str]) -> None:
    from .. import __version__

    new = _files(stage)
    manifest = {
        "tool": "excavator-pin",
        "version": __version__,
        "command": _command[-1] if _command else None,
        "files": new,
    }
    (stage / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    new.append(MANIFEST)
    for name in new:  # a folder where a file goes, or a file where a folder goes: say so now
        for parent in [*reversed(PurePosixPath(name).parents[:-1]), PurePosixPath(name)]:
            there = out / parent
            wants_dir = parent != PurePosixPath(name)
            if there.exists() and there.is_dir() != wants_dir and not there.is_symlink():
                raise OSError(f"{there} is in the way ({'a file' if wants_dir else 'a folder'})")
    listed = manifest_files(out)
    if listed is None:
        listed = [n for n in owned if (out / n).is_file()]
    mine = set(listed) | set(new) | {MANIFEST}
    old = sorted(f for f in mine if (out / f).is_file() or (out / f).is_symlink())
    dirs = sorted(
        {p.as_posix() for f in new for p in PurePosixPath(f).parents[:-1]} - {"."},
        key=lambda p: p.count("/"),
    )
    dirs = [d for d in dirs if not (out / d).exists()]
    backup = Path(tempfile.mkdtemp(prefix=f"{PREFIX}old-", dir=out))
    for f in old:
        (backup / f).parent.mkdir(parents=True, exist_ok=True)
    journal = {"stage": stage.name, "backup": backup.name, "old": old, "new": new, "dirs": dirs}
    part = out / f"{JOURNAL}.part"
    with open(part, "w", encoding="utf-8") as fh:
        json.dump(journal, fh)
        fh.flush()
        os.fsync(fh.fileno())
    with signals.deferred():
        try:
            _rename(part, out / JOURNAL)
        except BaseException:
            part.unlink(missing_ok=True)
            shutil.rmtree(backup, ignore_errors=True)
            raise
        try:
            for f in old:
                _rename(out / f, backup / f)
            for d in dirs:
                (out / d).mkdir()
            for f in new:
                _rename(stage / f, out / f)
            _rename(out / JOURNAL, backup / JOURNAL)  # the commit's end
        except BaseException:
            _roll_back(out, journal)
            shutil.rmtree(backup, ignore_errors=True)
            raise
        shutil.rmtree(backup, ignore_errors=True)
        kept = {p.as_posix() for f in new for p in PurePosixPath(f).parents}
        for d in sorted({p for f in old for p in PurePosixPath(f).parents[:-1]}, key=str)[::-1]:
            if d.as_posix() not in kept:  # a folder the previous run's files left empty
                with contextlib.suppress(OSError):
                    (out / d).rmdir()


def _roll_back(out: Path, journal: dict) -> None:
    """Undo an interrupted commit: new files back to the stage, old ones back into place."""
    stage, backup = out / journal["stage"], out / journal["backup"]
    for f in journal["new"]:
        if not (stage / f).exists() and (out / f).exists() and (stage / f).parent.is_dir():
            _rename(out / f, stage / f)
    for f in journal["old"]:
        if (backup / f).exists() or (backup / f).is_symlink():
            _rename(backup / f, out / f)
    for d in reversed(journal["dirs"]):
        with contextlib.suppress(OSError):
            (out / d).rmdir()
    _rename(out / JOURNAL, backup / JOURNAL)


def recover(out: Path) -> None:
    """Bring ``out`` back to one complete run after a killed one (the caller holds the lock):
    an interrupted commit is rolled back, or forward when all its new files were in; then
    every leftover staging or backup folder is removed."""
    journal_path = out / JOURNAL
    if journal_path.exists():
        try:
            journal = json.loads(journal_path.read_text(encoding="utf-8"))
            names = [journal["stage"], journal["backup"], *journal["old"], *journal["new"]]
            names += journal["dirs"]
        except (OSError, ValueError, KeyError, TypeError):
            raise OSError(f"{journal_path} is unreadable; remove it to go on") from None
        if not all(isinstance(n, str) for n in names) or not all(
            _safe(n) for n in (*journal["old"], *journal["new"], *journal["dirs"]) if n != MANIFEST
        ):
            raise OSError(f"{journal_path} names files outside the folder; remove it to go on")
        stage = out / journal["stage"]
        if not stage.is_dir() or any((stage / f).exists() for f in journal["new"]):
            with signals.deferred():
                _roll_back(out, journal)
        else:  # every new file is in: the commit only missed its end
            backup = out / journal["backup"]
            backup.mkdir(exist_ok=True)
            _rename(journal_path, backup / JOURNAL)
    for entry in out.iterdir():
        if entry.name.startswith(PREFIX) and entry.name != MANIFEST:
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry, ignore_errors=True)
            elif entry.name != LOCK:
                entry.unlink(missing_ok=True)
