"""Signals end a run the way Ctrl-C does: by unwinding it, so its ``finally`` blocks remove
what it staged, and the command exits with 128 + the signal number (130 for SIGINT, 143 for
SIGTERM, 129 for SIGHUP).

:func:`handled` (installed by the command line's main) makes SIGTERM and SIGHUP raise
:class:`Terminated` and SIGINT KeyboardInterrupt; inside :func:`deferred` (an output commit's
renames, :mod:`.commit`) a signal waits until the block ends.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["HANDLED", "Terminated", "deferred", "handled"]


class Terminated(BaseException):  # noqa: N818 (like KeyboardInterrupt, not an error class)
    """SIGTERM or SIGHUP arrived: unwinds the run like KeyboardInterrupt does for SIGINT."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


_deferred: list[int] | None = None
HANDLED = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGINT", "SIGHUP") if hasattr(signal, n))


def _raise_for(signum: int) -> None:
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(signum)


def _on_signal(signum, _frame) -> None:
    if _deferred is not None:
        _deferred.append(signum)
    else:
        _raise_for(signum)


@contextlib.contextmanager
def handled() -> Iterator[None]:
    """SIGTERM, SIGHUP raise :class:`Terminated` and SIGINT KeyboardInterrupt (both unwind
    the run, so ``finally`` blocks remove what it staged), except during a commit's renames,
    which end first. Installed by the command line's main (in the main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _on_signal) for s in HANDLED}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    global _deferred
    if _deferred is not None:
        yield
        return
    _deferred = []
    try:
        yield
    finally:
        pending, _deferred = _deferred, None
        if pending:
            _raise_for(pending[0])
