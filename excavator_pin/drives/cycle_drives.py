"""Hydraulics and stability added to the outputs of ``simulate``.

Over a cycle (:class:`~excavator_pin.cycle.results.CycleResult`): the cylinder forces, pressures
  and flows from the dynamic driving moments and rates, the swing drive and the pump, and the
  stability of the support reaction (F_base, M_base); cycle.csv columns after the contract's
  (``F_cyl_J, p_cyl_J, Q_cyl_J`` for J = boom, arm, bucket, then ``stability_margin_m`` and the
  rest), summary.json keys (pump power, peaks, flags, the least stability margin) and figures;

The hydraulic parameters come from the URDF's sidecar (:func:`~.sidecar.load_hydraulics`);
a URDF without one gets no such columns, and the summary says why.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.excavator import Excavator
from .hydraulics import DriveStates, Hydraulics, drive_states
from .sidecar import sidecar_path
from .source import HydraulicsSource, resolve_hydraulics, sidecar_hydraulics
from .stability import StabilityResult, stability

__all__ = [
    "CycleDrives",
    "cycle_columns",
    "cycle_drives",
    "cycle_summary",
    "drive_columns",
    "drive_summary",
    "save_cycle_drive_figures",
    "sidecar_hydraulics",
]


@dataclass(frozen=True)
class CycleDrives:
    """Drive states and stability at the N samples of a cycle (times ``t`` [s])."""

    t: np.ndarray
    hydraulics: Hydraulics
    states: DriveStates
    stability: StabilityResult

    def columns(self) -> dict[str, np.ndarray]:
        """cycle.csv columns in order: F_cyl_J [N], p_cyl_J [Pa], Q_cyl_J [m³/s] for boom, arm,
        bucket; stability_margin_m [m]; then stability_ratio [-], cop_x_m, cop_y_m [m],
        p_swing_Pa, Q_swing_m3_s, Q_pump_m3_s, P_pump_W."""
        drives = self.states.columns()
        cols = {c: v for c, v in drives.items() if c.startswith(("F_cyl_", "p_cyl_", "Q_cyl_"))}
        cols["stability_margin_m"] = self.stability.margin
        cols["stability_ratio"] = self.stability.ratio
        cols["cop_x_m"] = self.stability.cop[:, 0]
        cols["cop_y_m"] = self.stability.cop[:, 1]
        for c in ("p_swing_Pa", "Q_swing_m3_s", "Q_pump_m3_s", "P_pump_W"):
            cols[c] = drives[c]
        return cols

    def summary(self) -> dict:
        """summary.json keys: pump power (peak and mean [W], energy [J]), the drives' peaks and
        flags, the least stability margin."""
        d = self.states.summary(self.t)
        out = {
            "pump_power_peak_W": d.pop("pump_power_peak_W"),
            "pump_power_mean_W": d.pop("pump_power_mean_W"),
        }
        out["drives"] = {"hydraulics": self.hydraulics.source, **d}
        out["stability"] = self.stability.summary(self.t)
        return out


def _gravity(exc: Excavator, result) -> np.ndarray | None:
    """Gravity in the undercarriage frame on a slope (None on level ground)."""
    from ..cycle.ground import machine_gravity

    ground = result.trajectory.task.ground
    return None if ground.level else machine_gravity(ground, exc.model.gravity.linear)


def cycle_drives(exc: Excavator, result, hyd: HydraulicsSource = "sidecar") -> CycleDrives | None:
    """Drives and stability of a simulated cycle; ``hyd`` as everywhere (:mod:`.source`: the
    URDF's sidecar by default); None without hydraulics (``"none"``, or no sidecar)."""
    hyd = resolve_hydraulics(exc, hyd)
    if hyd is None:
        return None
    states = drive_states(exc, hyd, result.q, result.dq, result.M_dynamic)
    stab = stability(
        exc, hyd.footprint, result.q, result.F_base, result.M_base, gravity=_gravity(exc, result)
    )
    return CycleDrives(t=np.asarray(result.t), hydraulics=hyd, states=states, stability=stab)


def drive_columns(drives: CycleDrives | None) -> dict[str, np.ndarray]:
    """The columns ``simulate`` appends to cycle.csv from drives computed once by
    :func:`cycle_drives` (empty without a sidecar, i.e. ``drives`` None)."""
    return {} if drives is None else drives.columns()


def drive_summary(exc: Excavator, drives: CycleDrives | None) -> dict:
    """The keys ``simulate`` appends to summary.json from drives computed once by
    :func:`cycle_drives` (without a sidecar: a note saying where it was looked for)."""
    if drives is None:
        where = sidecar_path(exc.path) if exc.path is not None else "(no URDF path)"
        return {
            "drives": None,
            "drives_note": f"no hydraulic sidecar at {where}: no cylinder, "
            f"pump or stability outputs",
        }
    return drives.summary()


def cycle_columns(exc: Excavator, result) -> dict[str, np.ndarray]:
    """The columns ``simulate`` appends to cycle.csv (empty without a sidecar)."""
    return drive_columns(cycle_drives(exc, result))


def cycle_summary(exc: Excavator, result) -> dict:
    """The keys ``simulate`` appends to summary.json."""
    return drive_summary(exc, cycle_drives(exc, result))


def save_cycle_drive_figures(
    exc: Excavator, drives: CycleDrives | None, folder: str | Path
) -> list[Path]:
    """figures/cycle_drives.png and figures/cycle_stability.png from drives computed once by
    :func:`cycle_drives` (none without a sidecar, i.e. ``drives`` None)."""
    from .drive_figures import cycle_drives_figure, stability_figure

    if drives is None:
        return []
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    name = exc.model.name
    figs = {
        "cycle_drives.png": cycle_drives_figure(drives.t, drives.states, drives.hydraulics, name),
        "cycle_stability.png": stability_figure(
            drives.t, drives.stability, drives.hydraulics.footprint, name
        ),
    }
    paths = []
    for fname, fig in figs.items():
        fig.savefig(folder / fname, dpi=120)
        paths.append(folder / fname)
    return paths
