"""The memory budget: requests whose arrays cannot fit are refused before they are allocated.

Each computation that grows with its input (a cycle's samples, a sweep's poses and map cells,
a rating grid, a viewer animation's frames) estimates the bytes it needs from its sizes and
calls :func:`check_memory` first, so a request too large for the machine is one error naming
the sizes, the need and the budget, never a MemoryError halfway through. The budget is
:data:`DEFAULT_FRACTION` of the physical memory, or of what the process's address-space
limit (``ulimit -v``) still leaves when that is less; the environment variable :data:`ENV`
(bytes, or with a suffix: ``500M``, ``16G``) replaces it.
"""

from __future__ import annotations

import math
import os
import re

from .errors import ExcavatorPinError

__all__ = ["DEFAULT_FRACTION", "ENV", "check_memory", "memory_budget", "physical_memory"]

#: the environment variable that sets the budget [bytes; suffixes k, M, G, T]
ENV = "EXCAVATOR_PIN_MEMORY"
#: the default budget's share of the physical memory
DEFAULT_FRACTION = 0.5
_SUFFIX = {"": 1, "k": 1e3, "m": 1e6, "g": 1e9, "t": 1e12}


def physical_memory() -> float:
    """The machine's RAM [bytes] (inf where the OS does not say)."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return math.inf


def _address_space_left() -> float:
    """What ``ulimit -v`` (RLIMIT_AS) leaves this process [bytes]: inf without a limit."""
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft == resource.RLIM_INFINITY:
            return math.inf
        with open("/proc/self/statm") as f:
            used = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        return float(max(soft - used, 0))
    except (ImportError, OSError, ValueError, IndexError):
        return math.inf


def memory_budget() -> tuple[float, str]:
    """(the budget [bytes], where it comes from, for messages)."""
    text = os.environ.get(ENV, "").strip()
    if text:
        m = re.fullmatch(r"(\d+(?:\.\d*)?(?:[eE]\d+)?)\s*([kKmMgGtT]?)[bB]?", text)
        if m is None:
            raise ExcavatorPinError(
                f"{ENV}={text!r} is not a number of bytes; give e.g. 8G, 500M or 2e9"
            )
        return float(m.group(1)) * _SUFFIX[m.group(2).lower()], f"{ENV}={text}"
    ram, left = physical_memory(), _address_space_left()
    if left < ram:
        return DEFAULT_FRACTION * left, f"{DEFAULT_FRACTION:.0%} of what ulimit -v leaves"
    return DEFAULT_FRACTION * ram, f"{DEFAULT_FRACTION:.0%} of this machine's memory"


def _gb(n: float) -> str:
    return f"{n / 1e9:,.1f} GB" if n >= 1e8 else f"{n / 1e6:,.1f} MB"


def check_memory(need: float, what: str, error: type[Exception], hint: str) -> None:
    """Raise ``error`` when ``need`` [bytes] exceeds the budget: the message says ``what``
    needs it, the budget, ``hint`` (how to ask for less) and how to raise the budget."""
    budget, source = memory_budget()
    if not need <= budget:
        raise error(
            f"{what} needs about {_gb(need)}, more than the memory budget of {_gb(budget)} "
            f"({source}); {hint}, or raise the budget with {ENV}=<bytes>"
        )
