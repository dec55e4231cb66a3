"""Driving moments and power of hydraulic excavators from a URDF, with Pinocchio."""

from .compare import compare
from .cycle import (
    CycleResult,
    CycleSummary,
    Soil,
    Task,
    compare_characters,
    load_task,
    trajectory,
)
from .drives import (
    DriveStates,
    Footprint,
    Hydraulics,
    LiftCapacity,
    StabilityResult,
    ToolForce,
    drive_states,
    iso6015,
    lift_capacity,
    load_hydraulics,
    stability,
)
from .errors import (
    ExcavatorModelError,
    ExcavatorPinError,
    GridError,
    HydraulicsError,
    SoilError,
    TaskError,
    UnreachableError,
)
from .model import (
    DEFAULT_ROLES,
    Envelope,
    Excavator,
    Segment,
    envelope,
    load,
    outer_coordinates,
    tip_position,
)
from .simulation import simulate
from .workspace import DiggingForce, Grid, WorkspaceResult, WorldWrench, static_moments, sweep

__version__ = "0.1.0"

__all__ = [
    "CycleResult",
    "CycleSummary",
    "DEFAULT_ROLES",
    "DiggingForce",
    "DriveStates",
    "Envelope",
    "Excavator",
    "ExcavatorModelError",
    "ExcavatorPinError",
    "Footprint",
    "Grid",
    "GridError",
    "Hydraulics",
    "HydraulicsError",
    "LiftCapacity",
    "Segment",
    "Soil",
    "SoilError",
    "StabilityResult",
    "Task",
    "TaskError",
    "ToolForce",
    "UnreachableError",
    "WorkspaceResult",
    "WorldWrench",
    "compare",
    "compare_characters",
    "drive_states",
    "envelope",
    "iso6015",
    "lift_capacity",
    "load",
    "load_hydraulics",
    "load_task",
    "outer_coordinates",
    "simulate",
    "stability",
    "static_moments",
    "sweep",
    "tip_position",
    "trajectory",
]
