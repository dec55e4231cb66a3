"""The ``excavator-pin`` command line: one module per sub-command, shared helpers here.

Every sub-command module has ``register(subparsers)``. Errors of the package (bad input) print
one line ``error: …`` on stderr and exit 2; output directories are written atomically, so a
failed run leaves no half output (:func:`output_dir`).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import os
import shutil
import sys
import tempfile
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path

from .._interrupt import restore as restore_interrupt
from ..errors import ExcavatorPinError
from ..model.excavator import DEFAULT_ROLES, Excavator
from ..model.loader import load

COMMANDS = ("info", "simulate", "sweep", "rate", "view", "compare", "report")


class CliError(ExcavatorPinError):
    """A command-line argument is invalid."""


class HelpFormatter(argparse.HelpFormatter):
    """Every option's default written one way, at the end of its help: ``(default: X)``.

    Added to an option with a default other than None, False or an empty list; a help that
    says its own default (for a computed one, e.g. "(default: the URDF's sidecar)") writes
    it in the same form itself.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "(default: " in text
            or default is None
            or default is False
            or default == []
            or default is argparse.SUPPRESS
            or action.nargs == 0
        ):
            return text
        return f"{text} (default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # one line, exit 2 (argparse prints usage too)
        raise CliError(f"{self.prog}: {message}")


def parse_roles(text: str | None) -> dict[str, str]:
    """``boom=boom_joint,tip=edge`` → {"boom": "boom_joint", "tip": "edge"}."""
    if not text:
        return {}
    roles = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise CliError(f"--roles: {item!r} is not ROLE=NAME; roles: {', '.join(DEFAULT_ROLES)}")
        roles[key] = value
    return roles


def add_model_args(parser: argparse.ArgumentParser) -> None:
    """The URDF positional argument (default: the shipped 16 t model) and ``--roles``."""
    parser.add_argument(
        "urdf", nargs="?", default=None, help="excavator URDF (default: the shipped 16 t model)"
    )
    parser.add_argument(
        "--roles",
        default=None,
        metavar="ROLE=NAME,...",
        help="map roles onto the URDF, e.g. boom=boom_joint,tip=edge "
        f"(roles: {', '.join(DEFAULT_ROLES)})",
    )


def add_out_arg(parser: argparse.ArgumentParser, command: str, contents: str) -> None:
    """``--out DIR``, default ``out/<command>``; ``contents`` says what the command writes."""
    parser.add_argument(
        "--out", default=f"out/{command}", metavar="DIR", help=f"output folder: {contents}"
    )


#: ``--hydraulics none`` switches the drives off
NO_HYDRAULICS = "none"


def add_hydraulics_arg(
    parser: argparse.ArgumentParser, what: str = "the drive outputs", can_switch_off: bool = True
) -> None:
    """``--hydraulics PATH|none``: a hydraulic sidecar, or none; default the URDF's sidecar."""
    off = (
        f", or {NO_HYDRAULICS} to switch them off"
        if can_switch_off
        else f" ({NO_HYDRAULICS} is an error: this command needs them)"
    )
    parser.add_argument(
        "--hydraulics",
        default=None,
        metavar="PATH|none",
        help=f"hydraulic sidecar TOML for {what}{off} "
        "(default: <urdf stem>.hydraulics.toml beside the URDF, if it exists)",
    )


def hydraulics_of(exc: Excavator, choice: str | None, option: str = "--hydraulics"):
    """The :class:`~excavator_pin.drives.hydraulics.Hydraulics` that ``--hydraulics`` chose
    for ``exc``: None for ``none`` or when the default sidecar does not exist; a bad sidecar
    (missing file given, invalid TOML or values) raises."""
    from ..drives.cycle_drives import sidecar_hydraulics
    from ..drives.sidecar import load_hydraulics

    if choice is None:
        return sidecar_hydraulics(exc)
    if choice == NO_HYDRAULICS:
        return None
    path = Path(choice)
    if not path.is_file():
        raise CliError(
            f"{option} {choice}: no such file; give a hydraulic sidecar TOML "
            f"(format in models/README.md) or {NO_HYDRAULICS}"
        )
    return load_hydraulics(exc, path)


def load_model(args: argparse.Namespace) -> Excavator:
    """Load the excavator named by :func:`add_model_args`' arguments."""
    return load(args.urdf, parse_roles(args.roles))


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except OSError:  # a name too long, say
        return False


#: characters the temporary folder beside ``--out`` adds to its name (".NAME-" + 8 random)
_TMP_EXTRA = 10


def check_name_lengths(path: Path, option: str, extra: int = 0) -> None:
    """CliError when a component of ``path`` (the last plus ``extra`` bytes) is longer than
    the file system allows, or the whole path is."""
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
            raise CliError(
                f"{option}: the name {shown!r} is {len(os.fsencode(part))} bytes long; "
                f"the file system allows {name_max - (extra if i == len(parts) - 1 else 0)}"
            )
    if len(os.fsencode(str(path.absolute()))) + extra >= path_max:
        raise CliError(f"{option}: the path is longer than the file system allows ({path_max})")


def check_out(out: str | Path, option: str = "--out") -> Path:
    """Fail early, before any computation, when ``out`` cannot become an output folder: it is
    a file, an ancestor is a file, the nearest existing ancestor is not writable, or a name
    in it is too long for the file system."""
    out = Path(out)
    check_name_lengths(out, option, _TMP_EXTRA)
    if out.exists() and not out.is_dir():
        raise CliError(f"{option} {out} exists and is not a directory")
    probe = out
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise CliError(f"{option} {out}: {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise CliError(f"{option} {out}: {probe} is not writable")
    return out


@contextlib.contextmanager
def output_dir(out: str | Path, owned: Sequence[str] = ()) -> Iterator[Path]:
    """Yield a fresh temporary folder; on success move its contents into ``out``.

    Nothing reaches ``out`` unless the whole block succeeds. Files already in ``out`` with the
    same names are replaced; names in ``owned`` (what the command can write) that this run did
    not write are removed, so no stale output of an earlier run is left beside the new one;
    others are kept. Failing to write (permissions, a file in the way, a full disk) raises
    :class:`CliError`.
    """
    out = check_out(out)
    try:
        parent = out.resolve().parent
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=parent))
    except OSError as exc:
        raise CliError(f"--out {out}: cannot write there: {exc.strerror or exc}") from None
    try:
        yield tmp
        out.mkdir(exist_ok=True)
        written = {item.name for item in tmp.iterdir()}
        for item in tmp.iterdir():
            _remove(out / item.name)
            item.replace(out / item.name)
        for name in set(owned) - written:
            _remove(out / name)
    except OSError as exc:
        raise CliError(f"--out {out}: cannot write there: {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every sub-command registered."""
    parser = _Parser(
        prog="excavator-pin",
        description="Driving moments and power of hydraulic excavators from a URDF.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"excavator-pin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


class _PipeSafeStdout(io.TextIOBase):
    """stdout that goes quiet when its reader leaves (``excavator-pin rate | head``): the job
    still runs to its end and writes its files, instead of dying on BrokenPipeError."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._stream = open(os.devnull, "w")  # noqa: SIM115 (lives as long as the process)
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._stream = open(os.devnull, "w")  # noqa: SIM115

    def isatty(self) -> bool:
        return self._stream.isatty()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 2 bad input)."""
    stdout, sys.stdout = sys.stdout, _PipeSafeStdout(sys.stdout)
    try:
        return _main(argv)
    finally:
        sys.stdout.flush()
        sys.stdout = stdout


def _main(argv: Sequence[str] | None) -> int:
    try:
        restore_interrupt()  # from here on Ctrl-C is a KeyboardInterrupt, caught below
        args = build_parser().parse_args(argv)
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            return int(args.func(args) or 0)
    except ExcavatorPinError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
