"""The cycle pipeline: task → trajectory → soil → dynamics → drives → energy → retime → limits →
verdict → files, assembled in one place.

:func:`run_cycle` runs every stage a cycle needs and returns a frozen :class:`CycleRun` that
holds each stage's output; :func:`save` writes its cycle.csv, summary.json and figures into an
output folder in one commit. ``excavator-pin simulate``, ``report``, ``compare``, the study's
evaluator and the benchmarks all call them; none assembles the stages itself, so a new stage is
added here once.

May import: :mod:`excavator_pin.model`, :mod:`excavator_pin.cycle`,
:mod:`excavator_pin.workspace`, :mod:`excavator_pin.drives`, :mod:`excavator_pin.energy`.
"""

from .run import CycleRun, run_cycle, wants_energy
from .save import CYCLE_OUTPUTS, save, write
from .summary import summary

__all__ = ["CYCLE_OUTPUTS", "CycleRun", "run_cycle", "save", "summary", "wants_energy", "write"]
