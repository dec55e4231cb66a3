"""``excavator-pin simulate``'s drive-limit lines: the warnings, the verdict, the retime.

The check itself (and ``--strict``, ``--retime``) is a stage of the cycle pipeline
(:func:`excavator_pin.pipeline.run_cycle`); this module only prints it.
"""

from __future__ import annotations

__all__ = ["print_limits"]


def print_limits(limits, retimed) -> None:
    """The drive-limit warnings (one per violated limit), a line on feasibility with the
    three limits used most (whenever the drives were checked), and the retimed cycle's report."""
    from ..drives.limits import verdict_line

    if limits is not None:
        for w in limits.warnings():
            print(f"warning: {w}")
        print(verdict_line(limits))
    if retimed is not None:
        for line in retimed.report_lines():
            print(line)
