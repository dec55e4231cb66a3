"""A digging cycle with its drives: :func:`simulate`, the cycle.csv that ``simulate`` writes.

:func:`excavator_pin.cycle.simulate` is the time-dynamic simulation alone (the paper's
section 3). Here the drives are added on top, through the one cycle pipeline
(:func:`excavator_pin.pipeline.run_cycle`): when the model has hydraulics (its sidecar
``<stem>.hydraulics.toml``, another file, or a
:class:`~excavator_pin.drives.hydraulics.Hydraulics`), the cylinder forces, pressures and flows,
the swing drive, the pump and the stability margin at every sample are attached to the result
as :attr:`~excavator_pin.cycle.results.CycleResult.extra_columns`, so that
``simulate(exc).to_dataframe()`` is cycle.csv, column for column (the CLI writes that table).

A top-level module like :mod:`excavator_pin.compare`: it may import the procedures, the drives
and the pipeline; nothing in them imports it.
"""

from __future__ import annotations

from pathlib import Path

from .cycle.results import CycleResult
from .cycle.task import Task
from .drives.cycle_drives import CycleDrives
from .drives.source import HYDRAULICS_CHOICES, HydraulicsSource, resolve_hydraulics
from .energy.balance import EnergyAudit
from .model.excavator import Excavator
from .pipeline import run_cycle

__all__ = [
    "HYDRAULICS_CHOICES",
    "resolve_hydraulics",
    "simulate",
    "simulate_with_drives",
    "simulate_with_energy",
]


def simulate_with_drives(
    excavator: Excavator,
    task: Task | str | Path | None = None,
    *,
    hydraulics: HydraulicsSource = "sidecar",
    method: str = "fast",
) -> tuple[CycleResult, CycleDrives | None]:
    """The cycle with the drives' columns attached, and the drives (None without hydraulics);
    see :func:`simulate`."""
    run = run_cycle(excavator, task, hydraulics=hydraulics, method=method)
    return run.result, run.drives


def simulate_with_energy(
    excavator: Excavator,
    task: Task | str | Path | None = None,
    *,
    hydraulics: HydraulicsSource = "sidecar",
    method: str = "fast",
) -> tuple[CycleResult, CycleDrives | None, EnergyAudit | None]:
    """:func:`simulate_with_drives` and the energy audit
    (:func:`~excavator_pin.energy.balance.energy_audit`) when the sidecar asks for one
    (:func:`~excavator_pin.pipeline.wants_energy`: a non-ideal ``[system]`` or an
    ``[engine]``; None otherwise); its columns (``p_pump_Pa``, ``Q_delivered_m3_s``,
    ``P_shaft_W``, ``fuel_g_s``) come after the drives'."""
    run = run_cycle(excavator, task, hydraulics=hydraulics, method=method)
    return run.result, run.drives, run.audit


def simulate(
    excavator: Excavator,
    task: Task | str | Path | None = None,
    *,
    hydraulics: HydraulicsSource = "sidecar",
    method: str = "fast",
) -> CycleResult:
    """Simulate a digging cycle and, when the model has hydraulics, its drives.

    ``task``: a :class:`~excavator_pin.cycle.task.Task`, the path of a TOML task file, or None
    (the default task). ``hydraulics``: ``"sidecar"`` (default: the URDF's sidecar if it has
    one), ``"none"`` (the cycle alone), a sidecar path or a Hydraulics
    (:mod:`excavator_pin.drives.source`; None is refused). The result's ``to_dataframe()`` is
    the cycle.csv table: the contract columns
    (:data:`~excavator_pin.cycle.results.CYCLE_COLUMNS`), then the drives' columns
    (``F_cyl_J``, ``p_cyl_J``, ``Q_cyl_J`` for boom, arm, bucket, ``stability_margin_m``, …).
    ``method``: "fast" (the vectorised recursion, default) or "pinocchio" (``pin.rnea`` sample
    by sample, the same result; :data:`excavator_pin.cycle.dynamics.METHODS`). The whole run,
    with the verdict and the retime, is :func:`excavator_pin.pipeline.run_cycle`.
    """
    return run_cycle(excavator, task, hydraulics=hydraulics, method=method).result
