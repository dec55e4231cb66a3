"""The ratings: what a brochure says of a machine, from its URDF and its hydraulic sidecar.

:mod:`.iso6015` (the bucket and arm digging forces, with the limit that applies),
:mod:`.iso10567` (the rated lift capacity: tipping or hydraulic), :mod:`.brochure` (both at
``excavator-pin rate``'s radii and heights, and a fine map) and :mod:`.figures` (their
figures). The drives' components and the cycle analyses stay in :mod:`excavator_pin.drives`.

May import: :mod:`excavator_pin.model`, :mod:`excavator_pin.cycle`,
:mod:`excavator_pin.workspace`, :mod:`excavator_pin.drives`.
"""

from .iso6015 import ToolForce, iso6015
from .iso10567 import LiftCapacity, lift_capacity

__all__ = ["LiftCapacity", "ToolForce", "iso6015", "lift_capacity"]
