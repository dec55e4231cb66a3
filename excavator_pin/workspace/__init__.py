"""The space-static simulation: the driving moments over the whole working area.

:mod:`.grid` (the joint-space grid of poses), :mod:`.loads` (payload, digging force, world
wrench at the tip), :mod:`.statics` (static moments: the vectorised recursion of
:mod:`.fast_statics` and Pinocchio's own path, selectable), :mod:`.sweep` (``sweep`` over
millions of poses, reduced as it streams), :mod:`.results` (:class:`~.results.StaticMoments`,
:class:`~.results.WorkspaceResult` and its files), :mod:`.maps` (streaming moment maps over the
tip plane) and :mod:`.figures` (the heat maps).

May import: :mod:`excavator_pin.model`. Never the cycle, the drives or the views.
"""

from .grid import Grid
from .loads import DiggingForce, WorldWrench
from .results import WorkspaceResult
from .statics import static_moments
from .sweep import sweep

__all__ = ["DiggingForce", "Grid", "WorkspaceResult", "WorldWrench", "static_moments", "sweep"]
