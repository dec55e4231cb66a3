"""The fastest feasible cycle: :func:`retime` (``excavator-pin simulate --retime``).

The task's cycle is simulated once as written; its joint path and the order of its events are
kept, and only the timing changes. The cycle is cut where the whole machine is at rest (every
θ̇ = 0; in the paper's sequential cycle, between the operations): each moving piece, all the
motions that overlap in it taken together as one path q(s) in joint space, is retimed with
``toppra``'s time-optimal path parameterization under every drive limit that a timing can
change (:mod:`.path_constraints`: the relief pressures × the cylinders' levers, the swing
motor's torque at relief, the joint speeds and the pump's flow), with the full dynamics, the
digging resistance and the payload, both functions of the path position. Rests between pieces
take no time in the fastest cycle and are dropped.

The retimed cycle is resampled at the task's rate and simulated again from scratch
(:func:`~excavator_pin.cycle.dynamics.simulate_trajectory`, the drives, the limits check of
:mod:`.limits`), so that its report is the ordinary one: the limits it touches are measured
on the result, not taken from the optimiser. A safety margin (``margin``, 0.3 %) keeps the
interpolation between the optimiser's gridpoints inside the limits.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from ..cycle.dynamics import simulate_trajectory
from ..cycle.joint_trajectory import PhaseMotion, Trajectory, trajectory
from ..cycle.newton_euler import lumped_bodies
from ..cycle.profiles import progress
from ..cycle.results import CycleResult
from ..cycle.task import Task, check_cycle_memory
from ..cycle.task_file import load_task
from ..errors import DriveLimitError
from ..model import kinematics as kin
from ..model.excavator import Excavator
from .cycle_drives import CycleDrives, cycle_drives, drive_columns
from .limits import LimitCheck, check_limits, swing_torques
from .source import HydraulicsSource, resolve_hydraulics

__all__ = ["RetimedCycle", "RetimedTrajectory", "retime", "scale_time"]


@dataclass(frozen=True)
class RetimedTrajectory(Trajectory):
    """A trajectory retimed along the path of ``original``: ``path_time`` (N,) [s] is the
    original time (the path position) at each new sample; phase progress follows it."""

    path_time: np.ndarray | None = None
    original: Trajectory | None = None

    def progress(self, operation: str, segment: str) -> np.ndarray:
        for ph in self.original.phases:
            if ph.operation == operation and ph.segment == segment:
                s = self.path_time
                p = self.original
                return progress(s, ph.start, ph.accel_end, ph.decel_start, ph.end, p.profile)[0]
        return np.zeros_like(self.t)


@dataclass(frozen=True)
class RetimedCycle:
    """The fastest feasible timing of a task's path (see the module).

    ``result``, ``drives``, ``check``: the retimed cycle simulated and checked;
    ``original``, ``original_drives``: the task's cycle as written, simulated;
    ``original_time`` [s]: its cycle time; ``binding``: operation → (drive, limit, peak
    use [-]) of the limit closest to its bound in that operation; ``volume_bank`` [m³];
    ``gridpoints``: the optimiser's.
    """

    result: CycleResult
    drives: CycleDrives
    check: LimitCheck
    original: CycleResult
    original_drives: CycleDrives
    original_time: float
    binding: Mapping[str, tuple[str, str, float]]
    volume_bank: float
    gridpoints: int

    @property
    def cycle_time(self) -> float:
        """The retimed cycle's duration [s]."""
        return self.result.summary.cycle_time

    @property
    def productivity(self) -> float:
        """Bank m³ per hour at the retimed cycle time: 3600·V_bank / T."""
        return 3600.0 * self.volume_bank / self.cycle_time

    def summary(self) -> dict:
        """summary.json's ``retime``."""
        ops = self.result.phases
        return {
            "cycle_time_s": self.cycle_time,
            "original_cycle_time_s": self.original_time,
            "productivity_bank_m3_h": self.productivity,
            "volume_bank_m3": self.volume_bank,
            "feasible": self.check.feasible,
            "gridpoints": self.gridpoints,
            "operations": {
                op: {
                    "start_s": ops[op][0],
                    "end_s": ops[op][1],
                    "duration_s": ops[op][1] - ops[op][0],
                    "binding": f"{d} {lim}",
                    "peak_use": use,
                    "at_limit": self.at_limit(op),
                }
                for op, (d, lim, use) in self.binding.items()
            },
        }

    def at_limit(self, operation: str, within: float = 0.01) -> list[str]:
        """The limits whose peak use in ``operation`` is within ``within`` of 1 (or over),
        "drive limit" each, highest first."""
        peaks = self.check.peak(self.result.trajectory.mask(operation))
        near = sorted((u, f"{d} {lim}") for (d, lim), u in peaks.items() if u >= 1 - within)
        return [name for _, name in reversed(near)]

    def report_lines(self) -> list[str]:
        """What ``simulate --retime`` prints."""
        lines = [
            f"retimed: {self.cycle_time:.3f} s (task: {self.original_time:g} s), "
            f"{self.productivity:.1f} bank m³/h ({self.volume_bank:.3f} m³ bank per cycle)"
        ]
        ops = self.result.phases
        for op, (d, lim, use) in self.binding.items():
            others = [n for n in self.at_limit(op) if n != f"{d} {lim}"]
            also = f"; also at its limit: {', '.join(others)}" if others else ""
            lines.append(
                f"  {op}: {ops[op][1] - ops[op][0]:.3f} s, bound by the {d} {lim} "
                f"(peak use {use:.3f}){also}"
            )
        return lines


def _pieces(dq: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i0, i1] (inclusive) of the moving stretches, with their rest samples at
    either end."""
    moving = np.any(dq != 0.0, axis=1)
    edges = np.diff(np.r_[0, moving.astype(int), 0])
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
    n = len(dq)
    return [(max(i - 1, 0), min(j + 1, n - 1)) for i, j in zip(starts, ends, strict=True)]


def _solve_piece(idx, coeffs, lo, hi, sbound, traj) -> tuple[np.ndarray, np.ndarray]:
    """ṡ at the gridpoints t[idx] of one piece (toppra, seidel solver)."""
    import toppra.algorithm as algo

    from .path_constraints import DriveTorqueConstraint, PathSpeedConstraint, SampledPath

    a, b, c = (x[idx] for x in coeffs)
    grid = traj.t[idx]
    path = SampledPath(grid, traj.q[idx], traj.dq[idx], traj.ddq[idx])
    cons = [DriveTorqueConstraint(a, b, c, lo[idx], hi[idx]), PathSpeedConstraint(sbound[idx])]
    inst = algo.TOPPRA(cons, path, gridpoints=grid, solver_wrapper="seidel")
    _, sd, _ = inst.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        return grid, None
    return grid, sd


def _grid(i0: int, i1: int, step: int, events: np.ndarray) -> np.ndarray:
    """Gridpoints of the piece [i0, i1]: every ``step`` samples, and the samples at and next
    to every phase event (where a profile's acceleration steps)."""
    idx = np.arange(i0, i1 + 1, step)
    ev = events[(events >= i0) & (events <= i1)]
    return np.unique(np.r_[idx, ev, i1])


def retime(
    exc: Excavator,
    task: Task | None = None,
    hyd: HydraulicsSource = "sidecar",
    *,
    grid_step: float = 0.004,
    margin: float = 0.003,
    speed_cap: float = 50.0,
    refine: int = 2,
) -> RetimedCycle:
    """The fastest timing of the task's joint path within every drive limit (see the module).

    ``hyd``: the drives, as everywhere (:mod:`.source`: the URDF's sidecar by default);
    ``grid_step`` [s of the task's time]: the
    optimiser's gridpoint spacing; ``margin`` [-]: the fraction of every limit held back;
    ``speed_cap`` [-]: the largest path speed ṡ (where no limit bounds it, e.g. at rest);
    ``refine``: the rounds of gridpoints added where the resampled cycle still goes over a
    limit between gridpoints (where an acceleration steps inside a grid interval).
    Raises :class:`~excavator_pin.errors.DriveLimitError` when no timing is feasible (a static
    moment over a relief limit, say).
    """
    task = load_task() if task is None else task
    hyd = resolve_hydraulics(exc, hyd)
    if hyd is None:
        raise DriveLimitError(
            "retime needs the drives' limits: give a model with a hydraulic sidecar or a "
            "sidecar file"
        )
    check_cycle_memory(task)
    traj = trajectory(exc, task, swing_torque=swing_torques(hyd))
    orig = simulate_trajectory(exc, traj)
    rate = task.rate
    step = max(1, int(round(grid_step * rate)))
    pieces = _pieces(traj.dq)
    times = np.array([[p.start, p.accel_end, p.decel_start, p.end] for p in traj.phases])
    ev = np.rint(times.ravel() * rate).astype(int)
    events = np.unique(np.r_[ev - 1, ev, ev + 1])
    for _ in range(refine + 1):
        grids = [_grid(i0, i1, step, events) for i0, i1 in pieces]
        new_traj, result, drives, check = _retime_on(
            exc, hyd, traj, orig, pieces, grids, margin, speed_cap
        )
        if check.feasible:
            break
        # where the samples between gridpoints went over: every sample around there a gridpoint
        bad = np.rint(new_traj.path_time[check.over().any(axis=1)] * rate).astype(int)
        events = np.unique(np.r_[events, (bad[:, None] + np.arange(-4, 5)).ravel()])
    binding = {op: check.binding(new_traj.mask(op)) for op in new_traj.operations}
    return RetimedCycle(
        result=result,
        drives=drives,
        check=check,
        original=orig,
        original_drives=cycle_drives(exc, orig, hyd),
        original_time=traj.cycle_time,
        binding=binding,
        volume_bank=float(result.V_cut[-1]),
        gridpoints=int(sum(len(g) for g in grids)),
    )


def _retime_on(exc, hyd, traj, orig, pieces, grids, margin, speed_cap):
    """Retime every piece on its gridpoints, resample, simulate and check the result."""
    from .path_constraints import path_coefficients, speed_bound, torque_bounds

    sl = np.unique(np.concatenate(grids))
    lever = np.column_stack(
        [hyd.cylinders[r].length(traj.q[sl, k + 1])[1] for k, r in enumerate(hyd.cylinders)]
    )
    coeffs_sub = path_coefficients(
        lumped_bodies(exc),
        kin.chain(exc),
        traj.q[sl],
        traj.dq[sl],
        traj.ddq[sl],
        orig.m_payload[sl],
        orig.W[sl],
        orig.Mw[sl],
        orig.M_static[sl],
        orig.M_dynamic[sl],
    )
    lo_s, hi_s = torque_bounds(hyd, lever, traj.dq[sl, 0], margin)
    over = (coeffs_sub[2] < lo_s) | (coeffs_sub[2] > hi_s)
    if over.any():
        i, j = np.argwhere(over)[0]
        raise DriveLimitError(
            f"no timing of this path is feasible: at t = {traj.t[sl][i]:.3f} s of the task the "
            f"{('swing', 'boom', 'arm', 'bucket')[j]}'s static moment {coeffs_sub[2][i, j]:.4g} "
            f"N·m alone lies outside its relief range [{lo_s[i, j]:.4g}, {hi_s[i, j]:.4g}] N·m"
        )
    sb_s = speed_bound(hyd, exc.velocity_limit, lever, traj.dq[sl], margin, speed_cap)
    n = len(traj.t)

    def full(x):  # scattered onto full-length arrays indexed by sample
        out = np.zeros((n,) + x.shape[1:])
        out[sl] = x
        return out

    coeffs = tuple(full(x) for x in coeffs_sub)
    lo, hi, sbound = full(lo_s), full(hi_s), full(sb_s)
    knots_s, knots_t, knots_sd = [], [], []  # each piece retimed: new time of each gridpoint
    t_now = 0.0
    for (i0, i1), idx in zip(pieces, grids, strict=True):
        grid, sd = _solve_piece(idx, coeffs, lo, hi, sbound, traj)
        if sd is None:
            raise DriveLimitError(
                f"no timing of the motion from {traj.t[i0]:.3f} to {traj.t[i1]:.3f} s of the "
                f"task stays within the drive limits (toppra found no parameterization)"
            )
        dt = 2 * np.diff(grid) / (sd[1:] + sd[:-1])
        knots_s.append(grid)
        knots_t.append(t_now + np.r_[0.0, np.cumsum(dt)])
        knots_sd.append(sd)
        t_now = knots_t[-1][-1]
    new_traj = _resample(traj, knots_s, knots_t, knots_sd)
    result = simulate_trajectory(exc, new_traj)
    drives = cycle_drives(exc, result, hyd)
    result = replace(result, extra_columns=drive_columns(drives))
    return new_traj, result, drives, check_limits(exc, drives, result.dq)


def _resample(traj: Trajectory, knots_s, knots_t, knots_sd) -> RetimedTrajectory:
    """The retimed trajectory at the task's rate: s(t), ṡ, s̈ piecewise (constant s̈ between
    gridpoints), then q(s), θ̇ = q'·ṡ, θ̈ = q'·s̈ + q''·ṡ² by interpolation of the path."""
    S, T, SD = (np.concatenate(k) for k in (knots_s, knots_t, knots_sd))
    # drop duplicated knots where pieces meet (same path point, same time, both at rest)
    keep = np.r_[True, np.diff(T) > 0]
    S, T, SD = S[keep], T[keep], SD[keep]
    rate = traj.rate
    n = int(np.floor(T[-1] * rate + 1e-9)) + 1
    t = np.arange(n) / rate
    if t[-1] < T[-1] - 1e-12:
        t = np.r_[t, T[-1]] if T[-1] - t[-1] > 0.5 / rate else t
    k = np.clip(np.searchsorted(T, t, side="right") - 1, 0, len(T) - 2)
    tau = t - T[k]
    ds = S[k + 1] - S[k]
    u = np.where(ds > 0, (SD[k + 1] ** 2 - SD[k] ** 2) / (2 * np.where(ds > 0, ds, 1)), 0.0)
    s = np.minimum(S[k] + SD[k] * tau + 0.5 * u * tau**2, S[k + 1])
    sd = SD[k] + u * tau
    st = traj.t
    qs = [
        np.column_stack([np.interp(s, st, x[:, j]) for j in range(4)])
        for x in (traj.q, traj.dq, traj.ddq)
    ]
    q, dq, ddq = qs[0], qs[1] * sd[:, None], qs[1] * u[:, None] + qs[2] * (sd**2)[:, None]

    def new_time(x: float) -> float:
        return float(np.interp(x, S, T))

    ops = {op: (new_time(a), new_time(b)) for op, (a, b) in traj.operations.items()}
    phases = tuple(
        PhaseMotion(
            p.operation,
            p.segment,
            new_time(p.start),
            new_time(p.accel_end),
            new_time(p.decel_start),
            new_time(p.end),
            p.q_start,
            p.q_end,
        )
        for p in traj.phases
    )
    return RetimedTrajectory(
        t=t,
        q=q,
        dq=dq,
        ddq=ddq,
        rate=rate,
        profile=traj.profile,
        operations=ops,
        phases=phases,
        poses=traj.poses,
        task=traj.task,
        path_time=s,
        original=traj,
    )


def scale_time(traj: Trajectory, factor: float) -> Trajectory:
    """The same trajectory ``factor`` times faster (t/factor, θ̇·factor, θ̈·factor²)."""
    f = float(factor)
    fields = {
        "t": traj.t / f,
        "dq": traj.dq * f,
        "ddq": traj.ddq * f * f,
        "rate": traj.rate * f,
        "operations": {op: (a / f, b / f) for op, (a, b) in traj.operations.items()},
        "phases": tuple(
            replace(
                p,
                start=p.start / f,
                accel_end=p.accel_end / f,
                decel_start=p.decel_start / f,
                end=p.end / f,
            )
            for p in traj.phases
        ),
    }
    return replace(traj, **fields)
