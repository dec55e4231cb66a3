"""Ctrl-C while the command line starts: one line and exit 130, not a traceback from an import.

``excavator-pin`` and ``python -m excavator_pin`` spend a fraction of a second importing NumPy,
Pinocchio and the package before :func:`excavator_pin.cli.main` (which turns Ctrl-C into
``error: interrupted``, exit 130) runs. :func:`quiet_while_starting`, called first thing by the
package's ``__init__`` only when the process is that command, answers SIGINT the same way
until :func:`restore` (called by ``main``) gives Python its usual KeyboardInterrupt back.
Importing the package from Python code changes nothing.
"""

from __future__ import annotations

import os
import signal
import sys

__all__ = ["quiet_while_starting", "restore"]


def _is_the_command() -> bool:
    argv = getattr(sys, "orig_argv", sys.argv)
    if os.path.basename(sys.argv[0] or "") in ("excavator-pin", "excavator-pin.exe"):
        return True
    return any(a == "-m" and b == "excavator_pin" for a, b in zip(argv, argv[1:], strict=False))


def _interrupted(signum, frame):  # noqa: ARG001
    sys.stderr.write("error: interrupted\n")
    sys.stderr.flush()
    os._exit(130)  # no exception: none to be printed halfway through an import


def quiet_while_starting() -> None:
    """Answer SIGINT with one line and exit 130, when this process is the command line and
    SIGINT has Python's default handler (an ignored SIGINT stays ignored)."""
    try:
        if _is_the_command() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _interrupted)
    except (ValueError, OSError):  # not the main thread
        pass


def restore() -> None:
    """Give SIGINT back to Python (KeyboardInterrupt) if :func:`quiet_while_starting` took it."""
    try:
        if signal.getsignal(signal.SIGINT) is _interrupted:
            signal.signal(signal.SIGINT, signal.default_int_handler)
    except (ValueError, OSError):
        pass
