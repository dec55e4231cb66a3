"""Comparing models: one manipulation task on several URDFs → a tidy table and overlaid figures.

Swap a URDF (a longer arm, a heavier counterweight, a user's own machine with its own joint
names) and see what each drive must deliver for the same task. :func:`compare` returns one row
per model and joint (the role names swing, boom, arm, bucket, so that models with other URDF
names line up) with the columns :data:`COLUMNS` first, in SI units:

- ``M_static_peak``, ``M_dynamic_peak`` [N·m]: max |M_p| over the cycle, static and dynamic;
- ``P_peak`` [W]: max |N_p| = max |θ̇·M_p| (eq. 11);
- ``energy`` [J]: the energy the joint's drive delivers per cycle, ∫ max(N_p, 0) dt (the
  regenerative part, ∫ min(N_p, 0) dt ≤ 0, is ``energy_regenerative``; their sum
  ``energy_net``);

then :data:`EXTRA_COLUMNS`: the dynamic factor (peak dynamic / peak static moment), the URDF
joint name, the total mass, the cycle time, the ISO 7135 working-range figures in the digging
plane, ``reachable`` / ``status`` / ``message`` and the simulation's ``warnings``. A model that
cannot reach the task's targets gets rows with ``reachable`` False, ``status`` "unreachable",
the reason in ``message`` and NaN figures; it is not an error. The figures (:func:`figures`)
overlay the models' moments and powers over the cycle, their peaks and energies, and their
working ranges with the task's targets. Every number comes from the cycle results
(:class:`~excavator_pin.cycle.results.CycleSummary`); nothing is recomputed here.

Given each model's hydraulics (:func:`drive_table`, ``save(..., hydraulics=...)``), the table
gets :data:`DRIVE_COLUMNS` after those: the drives' peaks over the cycle from
:func:`~excavator_pin.drives.cycle_drives.cycle_drives` (NaN for a model without hydraulics);
and when a sidecar has a ``[system]`` or an ``[engine]``, :data:`ENERGY_COLUMNS` after those
(:func:`energy_table`: shaft energy, fuel per cycle and per bank m³, for every model).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ._budget import check_memory
from .compare_figures import figures
from .cycle.dynamics import simulate
from .cycle.results import CycleResult
from .cycle.task import BYTES_PER_SAMPLE, Task
from .cycle.task_file import load_task
from .errors import ExcavatorModelError, TaskError, UnreachableError
from .model import working_range
from .model.excavator import JOINT_ROLES, Excavator
from .model.loader import load

if TYPE_CHECKING:  # imported where used: pandas and matplotlib are slow to import
    import pandas as pd

__all__ = [
    "COLUMNS",
    "DRIVE_COLUMNS",
    "EXTRA_COLUMNS",
    "KEPT_BYTES_PER_SAMPLE",
    "ModelRun",
    "check_models_memory",
    "compare",
    "drive_table",
    "energy_table",
    "figures",
    "run_models",
    "save",
    "table",
]

#: the first columns of :func:`compare`'s table, in this order (SI: N·m, N·m, W, J)
COLUMNS = ("model", "joint", "M_static_peak", "M_dynamic_peak", "P_peak", "energy")
#: the columns that follow :data:`COLUMNS`
EXTRA_COLUMNS = (
    "dynamic_factor",
    "energy_regenerative",
    "energy_net",
    "urdf_joint",
    "total_mass_kg",
    "cycle_s",
    "max_reach_ground_m",
    "max_digging_depth_m",
    "max_dump_height_m",
    "max_cutting_height_m",
    "reachable",
    "status",
    "message",
    "warnings",
)
#: the columns the drives add after :data:`EXTRA_COLUMNS` (per joint: peak |cylinder force| [N]
#: and peak pressure [Pa] of the joint's cylinder, of the swing drive for swing; per model: peak
#: pump power [W], pump energy per cycle [J], least stability margin [m], the sidecar's path)
DRIVE_COLUMNS = (
    "F_cyl_peak_N",
    "p_peak_Pa",
    "pump_power_peak_W",
    "pump_energy_J",
    "stability_margin_min_m",
    "hydraulics",
)
#: the columns the energy audit adds after :data:`DRIVE_COLUMNS` when a model's sidecar has a
#: ``[system]`` or an ``[engine]`` (per model: the pumps' shaft energy per cycle [J], the fuel
#: per cycle [g] and per bank m³ [L]; NaN without hydraulics, fuel NaN without an engine)
ENERGY_COLUMNS = ("energy_shaft_J", "fuel_per_cycle_g", "fuel_per_m3_L")
_ENVELOPE_KEYS = (
    "max_reach_ground_m",
    "max_digging_depth_m",
    "max_dump_height_m",
    "max_cutting_height_m",
)


@dataclass(frozen=True)
class ModelRun:
    """One model's run of the task: its cycle ``result``, or why there is none.

    ``status`` is "ok" or "unreachable" (``result`` None, ``message`` the reason: which
    target, how far out of reach); ``envelope`` the working range in the digging plane.
    """

    label: str
    excavator: Excavator
    task: Task
    result: CycleResult | None
    status: str
    message: str
    envelope: working_range.Envelope

    @property
    def reachable(self) -> bool:
        return self.result is not None


def _excavator(label: str, model) -> Excavator:
    if isinstance(model, Excavator):
        return model
    if isinstance(model, (str, Path)):
        return load(model)
    raise ExcavatorModelError(
        f"model {label!r}: expected a URDF path or a loaded Excavator, got {type(model).__name__}"
    )


#: what each model's run keeps until the table and the figures are made [bytes per cycle
#: sample]: its cycle's arrays (measured: 18 MB more per model on the 16 t cycle of 16 001
#: samples, 1 against 9 models; rounded up)
KEPT_BYTES_PER_SAMPLE = 1400


def check_models_memory(n_models: int, task: Task) -> None:
    """:class:`ExcavatorModelError` when ``n_models`` runs of ``task`` (all kept until the
    table and the figures, and one simulation at a time) need more than the memory budget."""
    n = int(task.cycle_seconds * task.rate) + 1
    check_memory(
        n * (n_models * KEPT_BYTES_PER_SAMPLE + BYTES_PER_SAMPLE),
        f"comparing {n_models} models on a cycle of {n:,} samples",
        ExcavatorModelError,
        "compare fewer models at a time (or lower the task's time.rate_hz)",
    )


def _task(task: Task | str | Path | None) -> Task:
    if task is None or isinstance(task, (str, Path)):
        return load_task(task)
    if isinstance(task, Task):
        return task
    raise TaskError(
        f"task must be a Task, a TOML path or None (the default cycle), got {type(task).__name__}"
    )


def run_models(
    models: Mapping[str, str | Path | Excavator],
    task: Task | str | Path | None = None,
    *,
    fit: bool = False,
) -> list[ModelRun]:
    """Simulate the same ``task`` (None: the default cycle) on every model.

    ``models`` maps a label to a URDF path (loaded with the default roles) or to a loaded
    :class:`~excavator_pin.model.excavator.Excavator` (load it yourself to give it its roles).
    A model that cannot reach the task's targets is kept, with status "unreachable" and a
    message naming the target and its nearest feasible value; with ``fit`` the task is fitted
    to each model first (:func:`~excavator_pin.cycle.fit.fit_task`; the run's ``task``).
    """
    from .cycle.fit import fit_task
    from .cycle.portable import resolve

    if not isinstance(models, Mapping) or not models:
        raise ExcavatorModelError(
            "compare needs a mapping of at least one label → URDF path "
            f"or Excavator, got {models!r}"
        )
    task = _task(task)
    check_models_memory(len(models), task)
    runs = []
    for label, model in models.items():
        exc = _excavator(str(label), model)
        env = working_range.envelope(exc, task.dig.swing)
        task_m = task
        try:
            # the task as run on this model (dig.radius_fraction resolved)
            task_m = fit_task(exc, task)[0] if fit else resolve(exc, task)
            result, status, message = simulate(exc, task_m), "ok", ""
        except UnreachableError as err:
            result, status, message = None, "unreachable", str(err)
            try:
                near = () if fit else fit_task(exc, task_m)[1]
            except UnreachableError:
                near = ()
            if near:
                message += f"; nearest feasible: {'; '.join(near)} (--fit-task uses it)"
        runs.append(
            ModelRun(
                label=str(label),
                excavator=exc,
                task=task_m,
                result=result,
                status=status,
                message=message,
                envelope=env,
            )
        )
    return runs


def _value(mapping: Mapping[str, float | None], role: str) -> float:
    v = mapping.get(role)
    return math.nan if v is None else float(v)


def table(runs: list[ModelRun]) -> pd.DataFrame:
    """The comparison table of :func:`run_models`' runs (see the module docstring)."""
    import pandas as pd

    rows = []
    for run in runs:
        env = run.envelope.to_dict()
        s = run.result.summary if run.result is not None else None
        for role, urdf_name in zip(JOINT_ROLES, run.excavator.joint_names, strict=True):
            if s is None:
                peaks = dict.fromkeys(
                    (
                        "M_static_peak",
                        "M_dynamic_peak",
                        "P_peak",
                        "energy",
                        "dynamic_factor",
                        "energy_regenerative",
                        "energy_net",
                    ),
                    math.nan,
                )
            else:
                peaks = {
                    "M_static_peak": _value(s.peak_static, role),
                    "M_dynamic_peak": _value(s.peak_dynamic, role),
                    "P_peak": _value(s.peak_power, role),
                    "energy": _value(s.energy_positive, role),
                    "dynamic_factor": _value(s.dynamic_factor, role),
                    "energy_regenerative": _value(s.energy_regenerative, role),
                    "energy_net": _value(s.energy_net, role),
                }
            rows.append(
                {
                    "model": run.label,
                    "joint": role,
                    **peaks,
                    "urdf_joint": urdf_name,
                    "total_mass_kg": run.excavator.total_mass,
                    "cycle_s": run.task.cycle_seconds,
                    **{k: env[k] for k in _ENVELOPE_KEYS},
                    "reachable": run.reachable,
                    "status": run.status,
                    "message": run.message,
                    "warnings": "; ".join(s.warnings) if s is not None else "",
                }
            )
    df = pd.DataFrame(rows, columns=[*COLUMNS, *EXTRA_COLUMNS])
    return df.astype({"reachable": bool})


def drive_table(runs: list[ModelRun], hydraulics: Sequence) -> pd.DataFrame:
    """:data:`DRIVE_COLUMNS` for the rows of ``table(runs)``: ``hydraulics`` one
    :class:`~excavator_pin.drives.hydraulics.Hydraulics` or None per run (NaN for None or an
    unreachable task)."""
    import pandas as pd

    from .drives.cycle_drives import cycle_drives

    if len(hydraulics) != len(runs):
        raise ExcavatorModelError(
            f"give one hydraulics (or None) per model: {len(runs)} models, {len(hydraulics)} given"
        )
    rows = []
    for run, hyd in zip(runs, hydraulics, strict=True):
        drives = None
        if hyd is not None and run.result is not None:
            drives = cycle_drives(run.excavator, run.result, hyd)
        for role in JOINT_ROLES:
            row = dict.fromkeys(DRIVE_COLUMNS, math.nan)
            row["hydraulics"] = hyd.source if hyd is not None else ""
            if drives is not None:
                d = drives.states.summary(drives.t)
                if role == "swing":
                    row["p_peak_Pa"] = d["swing_pressure_peak_Pa"]
                else:
                    row["F_cyl_peak_N"] = d["cylinder_force_peak_N"][role]
                    row["p_peak_Pa"] = d["cylinder_pressure_peak_Pa"][role]
                row["pump_power_peak_W"] = d["pump_power_peak_W"]
                row["pump_energy_J"] = d.get("pump_energy_J", math.nan)
                row["stability_margin_min_m"] = drives.stability.summary()["stability_margin_min_m"]
            rows.append(row)
    return pd.DataFrame(rows, columns=list(DRIVE_COLUMNS))


def has_energy(hyd) -> bool:
    """Whether a model's hydraulics ask for the energy audit ([system] or [engine])."""
    return hyd is not None and (hyd.system is not None or hyd.engine is not None)


def energy_table(runs: list[ModelRun], hydraulics: Sequence) -> pd.DataFrame:
    """:data:`ENERGY_COLUMNS` for the rows of ``table(runs)`` from each model's energy audit
    (:func:`~excavator_pin.energy.balance.energy_audit`; the ideal bound for a sidecar without
    ``[system]``)."""
    import pandas as pd

    from .drives.cycle_drives import cycle_drives
    from .energy.balance import energy_audit

    rows = []
    for run, hyd in zip(runs, hydraulics, strict=True):
        row = dict.fromkeys(ENERGY_COLUMNS, math.nan)
        if hyd is not None and run.result is not None:
            f = energy_audit(run.result, cycle_drives(run.excavator, run.result, hyd)).figures
            row["energy_shaft_J"] = f["pump_shaft_J"]
            row["fuel_per_cycle_g"] = f.get("fuel_per_cycle_g", math.nan)
            per_m3 = f.get("fuel_per_m3_L")
            row["fuel_per_m3_L"] = math.nan if per_m3 is None else per_m3
        rows.extend(dict(row) for _ in JOINT_ROLES)
    return pd.DataFrame(rows, columns=list(ENERGY_COLUMNS))


def compare(
    models: Mapping[str, str | Path | Excavator], task: Task | str | Path | None = None
) -> pd.DataFrame:
    """Run one task on several models; one row per model and joint (module docstring).

    ``models``: label → URDF path or loaded :class:`~excavator_pin.model.excavator.Excavator` (each
    with its own roles); ``task``: a :class:`~excavator_pin.cycle.task.Task`, a TOML path or None
    (the default cycle).
    """
    return table(run_models(models, task))


# -- figures ---------------------------------------------------------------------------------
def save(runs: list[ModelRun], out: str | Path, hydraulics: Sequence | None = None) -> list[Path]:
    """Write ``out/compare.csv`` and ``out/figures/*.png``; returns the paths. With
    ``hydraulics`` (one Hydraulics or None per run, not all None) compare.csv gets
    :data:`DRIVE_COLUMNS` too (:func:`drive_table`)."""
    import pandas as pd

    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    path = out / "compare.csv"
    df = table(runs)
    if hydraulics is not None and any(h is not None for h in hydraulics):
        df = pd.concat([df, drive_table(runs, hydraulics)], axis=1)
        if any(has_energy(h) for h in hydraulics):
            df = pd.concat([df, energy_table(runs, hydraulics)], axis=1)
    df.to_csv(path, index=False)
    written = [path]
    for stem, fig in figures(runs).items():
        p = out / "figures" / f"{stem}.png"
        fig.savefig(p, dpi=110)
        written.append(p)
    return written
