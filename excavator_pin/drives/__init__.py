"""The drives: what the cylinders, the swing motor and the pump must do, and can.

:mod:`.linkage` (cylinder lengths and levers, direct and four-bar), :mod:`.hydraulics` (the
cylinders, swing drive and pump, and the drive states: forces, pressures, flows),
:mod:`.sidecar` (the URDF's hydraulic sidecar, read and checked), :mod:`.source` (the words
``hydraulics`` takes), :mod:`.stability` (tipping lines and the margin of the support
reaction), :mod:`.limits` (the drive limits checked over a cycle),
:mod:`.retime` (the fastest feasible timing of a cycle, with :mod:`.path_constraints`),
:mod:`.cycle_drives` and :mod:`.stability_map` (the drives added to a cycle's and a sweep's
outputs) and :mod:`.drive_figures` (their figures). The ratings (ISO 6015, ISO 10567) are
:mod:`excavator_pin.ratings`.

May import: :mod:`excavator_pin.model`, :mod:`excavator_pin.cycle`,
:mod:`excavator_pin.workspace`. The procedures never import the drives.
"""

from .hydraulics import DriveStates, Hydraulics, drive_states
from .limits import LimitCheck, check_limits
from .retime import RetimedCycle, retime
from .sidecar import load_hydraulics
from .stability import Footprint, StabilityResult, stability

__all__ = [
    "DriveStates",
    "Footprint",
    "Hydraulics",
    "LimitCheck",
    "RetimedCycle",
    "StabilityResult",
    "check_limits",
    "drive_states",
    "load_hydraulics",
    "retime",
    "stability",
]
