"""The machine: the parametric design → URDF, the loader with its roles, and the kinematics.

Holds :mod:`.design` (a frozen :class:`~.design.ExcavatorDesign` whose parts carry the masses,
written out as a URDF and its hydraulic sidecar), :mod:`.loader` (``load(path, roles)`` →
:class:`~.loader.Excavator`: the Pinocchio model, the roles and the checks of a user's file) and
:mod:`.kinematics` (tip pose, outer coordinates, inverse kinematics, the working range).

May import: Pinocchio, yourdfpy, numpy and :mod:`excavator_pin.errors`. Nothing here imports
the procedures (``cycle``, ``workspace``), the drives or the views.
"""

from .kinematics import Envelope, envelope, outer_coordinates, tip_position
from .loader import (
    DEFAULT_ROLES,
    FRAME_ROLES,
    JOINT_ROLES,
    Excavator,
    Segment,
    default_model_path,
    load,
)

__all__ = [
    "DEFAULT_ROLES",
    "Envelope",
    "Excavator",
    "FRAME_ROLES",
    "JOINT_ROLES",
    "Segment",
    "default_model_path",
    "envelope",
    "load",
    "outer_coordinates",
    "tip_position",
]
