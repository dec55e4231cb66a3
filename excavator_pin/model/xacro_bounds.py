"""The bounds of one xacro expansion: time, macro calls, text, numbers (:mod:`.xacro_eval`).

A few kilobytes of xacro can ask for more than the machine has (macros that call each other
twice, forty deep; ``${9**9**9}``; a property that doubles a string forty times). An expansion
is therefore counted while it runs, and refused, with one line, at the first bound it passes.
"""

from __future__ import annotations

import time
from collections.abc import Mapping

from ..errors import XacroRefusedError
from .urdf_tree import MAX_URDF_BYTES

__all__ = [
    "MAX_EXPANSION_BYTES",
    "MAX_EXPRESSION",
    "MAX_INT",
    "MAX_ITEMS",
    "MAX_MACRO_CALLS",
    "MAX_SECONDS",
    "MAX_TEXT",
    "Budget",
    "short",
    "size",
]

#: the longest expression that is parsed at all [characters]
MAX_EXPRESSION = 10_000
#: the longest string (or printed value) one expression may produce [characters]
MAX_TEXT = 1_000_000
#: the most items of a list, tuple or range one expression may build
MAX_ITEMS = 100_000
#: the largest integer an expression may produce (in magnitude)
MAX_INT = 10**100
#: the most macro calls one expansion may make
MAX_MACRO_CALLS = 10_000
#: the wall-clock time one expansion may take [s]
MAX_SECONDS = 10.0
#: the text one expansion may produce, counted generously as it is made (macro bodies, inserted
#: blocks, included files, expression values) [characters]: twice the URDF limit
MAX_EXPANSION_BYTES = 2 * MAX_URDF_BYTES


class Budget:
    """The bounds of one expansion of ``path``: time, macro calls, text produced.

    ``calls`` are the functions an expression may call (:func:`calls_of`).
    """

    def __init__(self, path, calls: Mapping[int, tuple], seconds: float | None = None):
        self.path = path
        self.calls = dict(calls)
        self.seconds = MAX_SECONDS if seconds is None else seconds
        self.deadline = time.monotonic() + self.seconds
        self.macro_calls = 0
        self.produced = 0
        self.refused: XacroRefusedError | None = None

    def refuse(self, kind: str, what: str, limit=None):
        """Raise (and remember) the one-line refusal ``path: xacro: what``."""
        err = XacroRefusedError(f"{self.path}: xacro: {what}", kind=kind, limit=limit)
        if self.refused is None:
            self.refused = err
        raise err

    def tick(self) -> None:
        if self.refused is not None:
            raise self.refused
        if time.monotonic() > self.deadline:
            self.refuse("time", f"expansion takes longer than {self.seconds:g} s", self.seconds)

    def macro_call(self, name: str) -> None:
        self.tick()
        self.macro_calls += 1
        if self.macro_calls > MAX_MACRO_CALLS:
            self.refuse(
                "macro-calls",
                f"more than {MAX_MACRO_CALLS:,} macro calls (at <{name}>)",
                MAX_MACRO_CALLS,
            )

    def produce(self, n: int, where: str) -> None:
        self.produced += n
        if self.produced > MAX_EXPANSION_BYTES:
            self.refuse(
                "size",
                f"the expansion grows past {MAX_EXPANSION_BYTES:,} characters ({where})",
                MAX_EXPANSION_BYTES,
            )


def size(value, limit: int = MAX_TEXT) -> int:
    """About how many characters ``str(value)`` has; stops counting once past ``limit``."""
    total, stack = 0, [value]
    while stack and total <= limit:
        v = stack.pop()
        if isinstance(v, str):
            total += len(v) + 2
        elif isinstance(v, (list, tuple, set, frozenset)) and not hasattr(v, "root"):
            total += 2 + 2 * len(v)
            stack.extend(v)
        elif isinstance(v, dict) and not hasattr(v, "root"):  # not a xacro table
            total += 2 + 4 * len(v)
            stack.extend(v.keys())
            stack.extend(v.values())
        else:
            total += 8
    return total


def short(expr: str) -> str:
    expr = " ".join(expr.split())
    return repr(expr if len(expr) <= 80 else expr[:77] + "...")


def _range_check(*args, **kwargs):
    if len(range(*args, **kwargs)) > MAX_ITEMS:
        return f"a range of more than {MAX_ITEMS:,} items"
    return None


def _round_check(number=None, ndigits=None):
    if isinstance(ndigits, int) and abs(ndigits) > 400:
        return f"round to {ndigits} digits"
    return None


def _tokenize_check(s=None, sep=",; ", skip_empty=True):
    if isinstance(sep, str) and any(c in sep for c in "[]\\"):
        return f"tokenize with the separators {sep!r} (no '[', ']' or backslash)"
    return None


CHECKS = {"range": _range_check, "round": _round_check, "tokenize": _tokenize_check}
