"""The time-dynamic simulation: a manipulation task through one digging cycle.

The task in outer coordinates (:mod:`.task`: operations, phases, speed characters from
:mod:`.profiles`, TOML files) becomes a joint trajectory by inverse kinematics; :mod:`.soil` adds
the digging resistance W = k·b·h·ξ (eq. 11) and the payload; :mod:`.dynamics` computes the
static and dynamic driving moments, power, joint reactions and energy (eqs. 2–10) →
:class:`~.dynamics.CycleResult`; :mod:`.figures` draws figure 2 a–d from the result.

May import: :mod:`excavator_pin.model`. Never the space-static simulation, the drives or the
views (they use the cycle's results, not the reverse).
"""

from .dynamics import CycleResult, CycleSummary, simulate
from .soil import Soil
from .task import Task, compare_characters, load_task, trajectory

__all__ = [
    "CycleResult",
    "CycleSummary",
    "Soil",
    "Task",
    "compare_characters",
    "load_task",
    "simulate",
    "trajectory",
]
