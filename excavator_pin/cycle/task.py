"""The manipulation task (paper, section 3): trajectory, operations, times → joint trajectory.

A task is a digging cycle of four operations — digging, transfer (lift and swing loaded),
discharge (unloading) and return (swing back empty) — between four key poses of the chain:

- start of the cut: the tip on the ground surface in the digging plane (``dig.swing_rad``)
  at ``dig.radius_m``, with the cutting angle ``dig.cutting_angle_rad`` (arm-and-bucket
  digging) or the one that makes the bucket's arc reach ``dig.depth_m`` (bucket-only
  digging, boom and arm held);
- end of the cut: the bucket curled to ``dig.end_cutting_angle_rad`` with the boom held (and,
  bucket-only, the arm too). For arm-and-bucket digging the arm's end angle is solved so the
  tip path, as the arm and bucket move with their speed profiles, reaches the desired
  highest digging depth ``dig.depth_m`` below the surface and returns to it;
- start of the discharge: in the unloading plane (``unload.swing_rad``), boom and arm as at
  the end of the discharge, the bucket still as curled at the end of the cut;
- end of the discharge: the tip at ``unload.radius_m``, ``unload.height_m`` with the opened
  bucket at ``unload.cutting_angle_rad``.

The cycle returns to the start of the cut. The inner coordinates of the key poses come from
the inverse kinematics, so every segment's range of motion in every operation follows.

Times, as in the paper, refer to the total cycle time T (given, or derived from a desired
productivity): every operation has a start and an end, and every segment that moves in an
operation has a phase (start, end) inside it with the fractions of the phase it spends
accelerating and decelerating, which set the character of its angular speed
(:mod:`excavator_pin.cycle.profiles`). Phase times are rounded to the sample grid (1/rate).
Task files are TOML (:func:`load_task`); ``tasks/default_cycle.toml`` documents every key.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import numpy as np

from .._repr import compact_repr
from ..errors import SoilError, TaskError, UnreachableError
from ..model import kinematics as kin
from ..model.excavator import JOINT_ROLES, Excavator
from .profiles import PROFILES, progress
from .soil import Soil

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "DEFAULT_CHARACTERS",
    "DIGGING_KINEMATICS",
    "MAX_SAMPLES",
    "OPERATIONS",
    "Dig",
    "Phase",
    "PhaseMotion",
    "SpeedCharacter",
    "Task",
    "Trajectory",
    "Unload",
    "compare_characters",
    "default_task_path",
    "load_task",
    "parse_task",
    "trajectory",
]

OPERATIONS = ("digging", "transfer", "discharge", "return")
DIGGING_KINEMATICS = ("bucket", "arm_and_bucket")
#: Most samples a cycle may have (cycle time × rate): a simulation holds about 1.5 kB per
#: sample in memory, so this is some 3 GB; the paper's cycles need 10⁴–10⁵.
MAX_SAMPLES = 2_000_000
POSES = ("start_of_cut", "end_of_cut", "start_of_discharge", "end_of_discharge")
_OP_POSES = {"digging": (0, 1), "transfer": (1, 2), "discharge": (2, 3), "return": (3, 0)}


def default_task_path() -> Path:
    """Path of the shipped default task file (package data, same bytes as tasks/)."""
    return Path(str(resources.files("excavator_pin") / "data" / "default_cycle.toml"))


def _number(value, key: str, *, positive=False, nonneg=False, unit: str = "") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TaskError(f"{key} = {value!r} must be a number{unit}")
    value = float(value)
    if not math.isfinite(value):
        raise TaskError(f"{key} = {value} is not a finite number")
    if positive and value <= 0:
        raise TaskError(f"{key} = {value:g} must be > 0")
    if nonneg and value < 0:
        raise TaskError(f"{key} = {value:g} must not be negative")
    return value


@dataclass(frozen=True)
class Phase:
    """One segment's motion in one operation; times are fractions of the cycle time [-].

    start, end: its start and end; accel, decel: the fractions of the phase spent
    accelerating and decelerating (0 < accel, 0 < decel, accel + decel ≤ 1).
    """

    start: float
    end: float
    accel: float = 0.25
    decel: float = 0.25


@dataclass(frozen=True)
class Dig:
    """The digging plane and the cut (see the module docstring): angles [rad], lengths [m]."""

    radius: float
    depth: float
    end_cutting_angle: float
    cutting_angle: float | None = None
    kinematics: str = "arm_and_bucket"
    swing: float = 0.0
    surface_height: float = 0.0


@dataclass(frozen=True)
class Unload:
    """The unloading plane and the end of the discharge: angles [rad], lengths [m]."""

    swing: float
    radius: float
    height: float
    cutting_angle: float


@dataclass(frozen=True)
class Task:
    """A digging cycle: poses, operations and phases (fractions of the cycle), soil, timing.

    Give ``cycle_time`` [s] or ``productivity`` [bank m³/h]; ``rate`` [Hz] is the sample rate;
    ``profile`` the speed character of every phase. Validated on construction: every error is
    a :class:`TaskError` (or :class:`SoilError`) naming the task-file key.
    """

    dig: Dig
    unload: Unload
    soil: Soil
    operations: Mapping[str, tuple[float, float]]
    phases: Mapping[str, Mapping[str, Phase]]
    cycle_time: float | None = None
    productivity: float | None = None
    profile: str = "trapezoidal"
    rate: float = 1000.0
    name: str = ""
    source: str = field(default="<task>", compare=False)

    def __post_init__(self) -> None:
        try:
            _validate(self)
        except TaskError as exc:
            raise type(exc)(f"{self.source}: {exc}") from None

    def replace(self, **changes) -> Task:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    @property
    def cycle_seconds(self) -> float:
        """Total cycle time T [s]: given, or 3600·V·fill / (loosening·Q) from productivity."""
        if self.cycle_time is not None:
            return self.cycle_time
        s = self.soil
        return 3600.0 * s.bucket_volume * s.fill_factor / (s.loosening * self.productivity)

    def with_character(self, profile: str, accel: float, decel: float) -> Task:
        """The same task with every phase given one speed character."""
        phases = {
            op: {seg: replace(p, accel=accel, decel=decel) for seg, p in segs.items()}
            for op, segs in self.phases.items()
        }
        return self.replace(profile=profile, phases=phases)


def _validate(task: Task) -> None:
    if task.profile not in PROFILES:
        raise TaskError(f"time.profile = {task.profile!r}; valid: {', '.join(PROFILES)}")
    _number(task.rate, "time.rate_hz", positive=True)
    if (task.cycle_time is None) == (task.productivity is None):
        raise TaskError("give exactly one of time.cycle_s and time.productivity_m3_h")
    if task.cycle_time is not None:
        _number(task.cycle_time, "time.cycle_s", positive=True)
    if task.productivity is not None:
        _number(task.productivity, "time.productivity_m3_h", positive=True)
    T = task.cycle_seconds
    if T * task.rate < 10:
        raise TaskError(
            f"cycle time {T:g} s at time.rate_hz = {task.rate:g} gives fewer than 10 samples"
        )
    if T * task.rate > MAX_SAMPLES:
        raise TaskError(
            f"cycle time {T:g} s at time.rate_hz = {task.rate:g} gives "
            f"{T * task.rate:.3g} samples, more than the {MAX_SAMPLES:,} a cycle may "
            f"have; lower time.rate_hz (or the cycle time)"
        )
    d = task.dig
    if d.kinematics not in DIGGING_KINEMATICS:
        raise TaskError(
            f"dig.kinematics = {d.kinematics!r}; valid: {', '.join(DIGGING_KINEMATICS)}"
        )
    for name, key in (
        ("radius", "radius_m"),
        ("end_cutting_angle", "end_cutting_angle_rad"),
        ("swing", "swing_rad"),
        ("surface_height", "surface_height_m"),
    ):
        _number(getattr(d, name), f"dig.{key}")
    _number(d.depth, "dig.depth_m", positive=True)
    if d.kinematics == "arm_and_bucket":
        if d.cutting_angle is None:
            raise TaskError(
                "dig.cutting_angle_rad is required with dig.kinematics = 'arm_and_bucket'"
            )
        _number(d.cutting_angle, "dig.cutting_angle_rad")
    elif d.cutting_angle is not None:
        raise TaskError(
            "dig.cutting_angle_rad is not used with dig.kinematics = "
            "'bucket': the start of the cut follows from dig.radius_m and "
            "dig.depth_m; remove it"
        )
    u = task.unload
    for name, key in (
        ("swing", "swing_rad"),
        ("radius", "radius_m"),
        ("height", "height_m"),
        ("cutting_angle", "cutting_angle_rad"),
    ):
        _number(getattr(u, name), f"unload.{key}")
    ops = dict(task.operations)
    unknown = set(ops) - set(OPERATIONS)
    if unknown:
        raise TaskError(
            f"unknown operation(s) {sorted(unknown)} in [operations]; valid: "
            f"{', '.join(OPERATIONS)}"
        )
    prev_name, prev_end = None, 0.0
    for op in OPERATIONS:
        if op not in ops:
            raise TaskError(
                f"operations.{op} is missing: give [start, end] as fractions of the cycle time"
            )
        span = ops[op]
        if not isinstance(span, (tuple, list)) or len(span) != 2:
            raise TaskError(f"operations.{op} = {span!r} must be [start, end]")
        a = _number(span[0], f"operations.{op}[0]")
        b = _number(span[1], f"operations.{op}[1]")
        if a < 0 or b > 1:
            raise TaskError(
                f"operations.{op} = [{a:g}, {b:g}] lies outside the cycle "
                f"[0, 1] (fractions of the cycle time)"
            )
        if not a < b:
            raise TaskError(f"operations.{op} = [{a:g}, {b:g}]: start must be before end")
        if a < prev_end:
            raise TaskError(
                f"operations.{op} starts at {a:g}, before operations."
                f"{prev_name} ends at {prev_end:g}: operations must not overlap"
            )
        prev_name, prev_end = op, b
    unknown = set(task.phases) - set(OPERATIONS)
    if unknown:
        raise TaskError(
            f"unknown operation(s) {sorted(unknown)} in [phases]; valid: {', '.join(OPERATIONS)}"
        )
    for op, segs in task.phases.items():
        for seg, ph in segs.items():
            key = f"phases.{op}.{seg}"
            if seg not in JOINT_ROLES:
                raise TaskError(
                    f"unknown segment {seg!r} in [phases.{op}]; valid: {', '.join(JOINT_ROLES)}"
                )
            a = _number(ph.start, f"{key}.start")
            b = _number(ph.end, f"{key}.end")
            if a < 0 or b > 1:
                raise TaskError(f"{key} = [{a:g}, {b:g}] lies outside the cycle [0, 1]")
            if not a < b:
                raise TaskError(f"{key}: start {a:g} must be before end {b:g}")
            lo, hi = ops[op]
            if a < lo or b > hi:
                raise TaskError(
                    f"{key} = [{a:g}, {b:g}] lies outside operations.{op} = [{lo:g}, {hi:g}]"
                )
            acc = _number(ph.accel, f"{key}.accel", positive=True)
            dec = _number(ph.decel, f"{key}.decel", positive=True)
            if acc + dec > 1 + 1e-12:
                raise TaskError(
                    f"{key}: accel + decel = {acc + dec:g} exceeds the phase (must be <= 1)"
                )


# -- TOML ----------------------------------------------------------------------------------

_TIME_KEYS = {"cycle_s", "productivity_m3_h", "rate_hz", "profile"}
_DIG_KEYS = {
    "kinematics": "kinematics",
    "swing_rad": "swing",
    "surface_height_m": "surface_height",
    "radius_m": "radius",
    "depth_m": "depth",
    "cutting_angle_rad": "cutting_angle",
    "end_cutting_angle_rad": "end_cutting_angle",
}
_UNLOAD_KEYS = {
    "swing_rad": "swing",
    "radius_m": "radius",
    "height_m": "height",
    "cutting_angle_rad": "cutting_angle",
}
_SOIL_KEYS = {
    "k_Pa": "k",
    "xi": "xi",
    "width_m": "width",
    "normal_ratio": "normal_ratio",
    "moment_arm_m": "moment_arm",
    "density_kg_m3": "density",
    "loosening": "loosening",
    "bucket_volume_m3": "bucket_volume",
    "fill_factor": "fill_factor",
    "fill_min": "fill_min",
    "fill_max": "fill_max",
    "payload_kg": "payload",
}
_PHASE_KEYS = {"start", "end", "accel", "decel"}
_TOP_KEYS = {"name", "time", "dig", "unload", "soil", "operations", "phases"}


def _table(data, key: str, src: str) -> dict:
    value = data.get(key)
    if not isinstance(value, dict):
        raise TaskError(f"{src}: [{key}] is missing or not a table")
    return value


def _keys(table: dict, valid, where: str, src: str) -> None:
    unknown = sorted(set(table) - set(valid))
    if unknown:
        raise TaskError(
            f"{src}: unknown key {where}{unknown[0]!r}; valid keys: {', '.join(sorted(valid))}"
        )


def _required(table: dict, keys, where: str, src: str) -> None:
    for k in keys:
        if k not in table:
            raise TaskError(f"{src}: {where}.{k} is missing")


def parse_task(data: Mapping, source: str = "<task>") -> Task:
    """Build a :class:`Task` from a parsed task file (nested dicts), validating every key.

    Errors (:class:`TaskError`, :class:`SoilError`) start with ``source``.
    """
    try:
        return _parse(data, source)
    except (TaskError, SoilError) as exc:
        msg = str(exc)
        if msg.startswith(f"{source}: "):
            raise
        raise type(exc)(f"{source}: {msg}") from None


def _parse(data: Mapping, src: str) -> Task:
    _keys(data, _TOP_KEYS, "", src)
    time = _table(data, "time", src)
    _keys(time, _TIME_KEYS, "time.", src)
    dig = _table(data, "dig", src)
    _keys(dig, _DIG_KEYS, "dig.", src)
    _required(dig, ("radius_m", "depth_m", "end_cutting_angle_rad"), "dig", src)
    unload = _table(data, "unload", src)
    _keys(unload, _UNLOAD_KEYS, "unload.", src)
    _required(unload, _UNLOAD_KEYS, "unload", src)
    soil = _table(data, "soil", src)
    _keys(soil, _SOIL_KEYS, "soil.", src)
    _required(soil, ("k_Pa",), "soil", src)
    for k, v in soil.items():
        _number(v, f"soil.{k}")
    soil_obj = Soil(**{_SOIL_KEYS[k]: float(v) for k, v in soil.items()})
    ops = _table(data, "operations", src)
    phases_in = _table(data, "phases", src)
    phases: dict[str, dict[str, Phase]] = {}
    for op, segs in phases_in.items():
        if op not in OPERATIONS:
            raise TaskError(
                f"{src}: unknown operation {op!r} in [phases]; valid: {', '.join(OPERATIONS)}"
            )
        if not isinstance(segs, dict):
            raise TaskError(f"{src}: [phases.{op}] must be a table of segments")
        phases[op] = {}
        for seg, ph in segs.items():
            if seg not in JOINT_ROLES:
                raise TaskError(
                    f"{src}: unknown segment {seg!r} in [phases.{op}]; valid: "
                    f"{', '.join(JOINT_ROLES)}"
                )
            if not isinstance(ph, dict):
                raise TaskError(
                    f"{src}: phases.{op}.{seg} must be a table {{start, end, accel, decel}}"
                )
            _keys(ph, _PHASE_KEYS, f"phases.{op}.{seg}.", src)
            _required(ph, ("start", "end"), f"phases.{op}.{seg}", src)
            for k, v in ph.items():
                _number(v, f"phases.{op}.{seg}.{k}")
            phases[op][seg] = Phase(**{k: float(v) for k, v in ph.items()})
    if "profile" in time and not isinstance(time["profile"], str):
        raise TaskError(
            f"{src}: time.profile = {time['profile']!r} must be a string; valid: "
            f"{', '.join(PROFILES)}"
        )
    if "kinematics" in dig and not isinstance(dig["kinematics"], str):
        raise TaskError(
            f"{src}: dig.kinematics must be a string; valid: {', '.join(DIGGING_KINEMATICS)}"
        )
    for k, v in dig.items():
        if k != "kinematics":
            _number(v, f"dig.{k}")
    for k, v in unload.items():
        _number(v, f"unload.{k}")
    for k in ("cycle_s", "productivity_m3_h", "rate_hz"):
        if k in time:
            _number(time[k], f"time.{k}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise TaskError(f"{src}: name = {name!r} must be a string")
    return Task(
        dig=Dig(**{_DIG_KEYS[k]: (v if k == "kinematics" else float(v)) for k, v in dig.items()}),
        unload=Unload(**{_UNLOAD_KEYS[k]: float(v) for k, v in unload.items()}),
        soil=soil_obj,
        operations={k: tuple(v) if isinstance(v, list) else v for k, v in ops.items()},
        phases=phases,
        cycle_time=time.get("cycle_s"),
        productivity=time.get("productivity_m3_h"),
        profile=time.get("profile", "trapezoidal"),
        rate=float(time.get("rate_hz", 1000.0)),
        name=name,
        source=src,
    )


def load_task(path: str | Path | None = None) -> Task:
    """Read and validate a TOML task file (None: the shipped default cycle)."""
    path = default_task_path() if path is None else Path(path)
    if path.is_dir():
        raise TaskError(f"task file not found: {path} is a directory; give the .toml file")
    if not path.is_file():
        raise TaskError(f"task file not found: {path}")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise TaskError(f"{path}: not valid TOML: {exc}") from None
    return parse_task(data, str(path))


# -- the joint trajectory ------------------------------------------------------------------


@dataclass(frozen=True)
class PhaseMotion:
    """A phase as sampled: segment motion q_start → q_end [rad] over start … end [s], with
    the end of acceleration and the start of deceleration [s] (all on the sample grid)."""

    operation: str
    segment: str
    start: float
    accel_end: float
    decel_start: float
    end: float
    q_start: float
    q_end: float


@dataclass(frozen=True)
class Trajectory:
    """A sampled joint trajectory: t (N,) [s]; q, dq, ddq (N, 4) [rad, rad/s, rad/s²] of
    swing, boom, arm, bucket, exact derivatives of each other (see :mod:`.profiles`).

    ``operations``: name → (start, end) [s]; ``phases``: the sampled phases; ``poses``: the
    four key poses (4,) [rad]; ``profile``: the speed character.
    """

    __repr__ = compact_repr

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    rate: float
    profile: str
    operations: Mapping[str, tuple[float, float]]
    phases: tuple[PhaseMotion, ...]
    poses: Mapping[str, np.ndarray]
    task: Task

    @property
    def cycle_time(self) -> float:
        """Duration of the sampled cycle [s]."""
        return float(self.t[-1] - self.t[0])

    def progress(self, operation: str, segment: str) -> np.ndarray:
        """Progress s(t) ∈ [0, 1] (N,) of a segment's phase in an operation (0 if none)."""
        for ph in self.phases:
            if ph.operation == operation and ph.segment == segment:
                return progress(
                    self.t, ph.start, ph.accel_end, ph.decel_start, ph.end, self.profile
                )[0]
        return np.zeros_like(self.t)

    def mask(self, operation: str) -> np.ndarray:
        """Samples (N,) bool within an operation's [start, end]."""
        a, b = self.operations[operation]
        return (self.t >= a - 1e-12) & (self.t <= b + 1e-12)


def _snap(x: float, rate: float) -> float:
    return round(x * rate) / rate


def _phase_times(task: Task, T: float) -> dict[tuple[str, str], tuple[float, float, float, float]]:
    out = {}
    for op, segs in task.phases.items():
        for seg, ph in segs.items():
            t0, t1 = _snap(ph.start * T, task.rate), _snap(ph.end * T, task.rate)
            ta = _snap(t0 + ph.accel * (t1 - t0), task.rate)
            td = _snap(t1 - ph.decel * (t1 - t0), task.rate)
            if not (t0 < ta <= td < t1):
                raise TaskError(
                    f"{task.source}: phases.{op}.{seg} lasts {t1 - t0:g} s: too "
                    f"short at time.rate_hz = {task.rate:g} for its accel and decel "
                    f"parts ({ta - t0:g} s, {t1 - td:g} s)"
                )
            out[op, seg] = (t0, ta, td, t1)
    return out


def _ik(exc: Excavator, r, z, psi, swing, keys: str, src: str) -> np.ndarray:
    try:
        return kin.inverse(exc, r, z, psi, swing)
    except UnreachableError as err:
        raise UnreachableError(f"{src}: {keys}: {err}") from None


def _curl_to(exc: Excavator, pose: np.ndarray, angle: float) -> np.ndarray:
    """Bucket joint angle(s) that curl (turn the chord clockwise seen from the right, towards
    the machine) from ``pose`` (..., 4) until the cutting angle is ``angle``."""
    ch = kin.chain(exc)
    psi = kin.outer_coordinates(exc, pose)[2]
    turn = np.mod(psi - angle, 2 * math.pi)
    return pose[..., 3] - turn / ch.plane_signs[2]


def _dig_poses(exc: Excavator, task: Task, t: np.ndarray, times) -> tuple[np.ndarray, np.ndarray]:
    d, src = task.dig, task.source
    ch = kin.chain(exc)
    R = ch.tip_radius
    if d.kinematics == "bucket":
        if not d.depth < 2 * R:
            raise UnreachableError(
                f"{src}: dig.depth_m = {d.depth:g} m: bucket-only digging "
                f"cuts at most the bucket's tip radius × 2 = {2 * R:.3f} m "
                f"deep"
            )
        psi0 = math.atan2(d.depth - R, math.sqrt(R * R - (R - d.depth) ** 2))
        a = _ik(
            exc,
            d.radius,
            d.surface_height,
            psi0,
            d.swing,
            "dig (radius_m, depth_m: start of the bucket-only cut)",
            src,
        )
        b = a.copy()
        b[3] = _curl_to(exc, a, d.end_cutting_angle)
        turn = (a[3] - b[3]) * ch.plane_signs[2]
        if turn < math.pi + 2 * psi0 - 1e-9:
            raise UnreachableError(
                f"{src}: dig.end_cutting_angle_rad = {d.end_cutting_angle:g}: the "
                f"bucket stops with its tip below the surface; curl further (to "
                f"{_wrap(-math.pi - psi0):.3f} rad or beyond)"
            )
        if not ch.lower[3] - 1e-12 <= b[3] <= ch.upper[3] + 1e-12:
            raise UnreachableError(
                f"{src}: dig.end_cutting_angle_rad = "
                f"{d.end_cutting_angle:g}: the bucket joint would need "
                f"{b[3]:.3f} rad, outside its limits [{ch.lower[3]:.3f}, "
                f"{ch.upper[3]:.3f}] rad"
            )
        return a, b
    a = _ik(
        exc,
        d.radius,
        d.surface_height,
        d.cutting_angle,
        d.swing,
        "dig (radius_m, surface_height_m, cutting_angle_rad: start of the cut)",
        src,
    )
    # the path as arm and bucket follow their phases in the digging operation
    sa = _seg_progress(t, times, "digging", "arm", task.profile)
    sk = _seg_progress(t, times, "digging", "bucket", task.profile)
    lo_op, hi_op = task.operations["digging"]
    T = task.cycle_seconds
    sel = (t >= lo_op * T - 1e-9) & (t <= hi_op * T + 1e-9)
    idx = np.nonzero(sel)[0]
    if len(idx) > 150:
        idx = np.unique(np.r_[idx[:: max(1, len(idx) // 150)], idx[-1]])
    sa, sk = sa[idx], sk[idx]

    def evaluate(a1):
        a1 = np.atleast_1d(a1)
        pose_end = np.broadcast_to(a, a1.shape + (4,)).copy()
        pose_end[:, 2] = a1
        k1 = _curl_to(exc, pose_end, d.end_cutting_angle)
        path = np.broadcast_to(a, a1.shape + sa.shape + (4,)).copy()
        path[..., 2] = a[2] + (a1[:, None] - a[2]) * sa
        path[..., 3] = a[3] + (k1[:, None] - a[3]) * sk
        r, z, _ = kin.outer_of_state(ch, kin.placements(ch, path))
        depth = d.surface_height - z.min(axis=1)
        ok = (
            (k1 >= ch.lower[3])
            & (k1 <= ch.upper[3])
            & (z[:, -1] >= d.surface_height - 1e-9)
            & (r[:, -1] < r[:, 0])
        )
        return depth, ok, k1

    cand = np.linspace(ch.lower[2], ch.upper[2], 41)
    depth, ok, _ = evaluate(cand)
    f = depth - d.depth
    roots = []
    for i in range(len(cand) - 1):
        if ok[i] and ok[i + 1] and f[i] * f[i + 1] <= 0 and f[i] != f[i + 1]:
            roots.append(
                _illinois(
                    lambda x: evaluate(x)[0][0] - d.depth, cand[i], cand[i + 1], f[i], f[i + 1]
                )
            )
    if not roots:
        feasible = depth[ok]
        rng = (
            f"{feasible.min():.3f}–{feasible.max():.3f} m"
            if len(feasible)
            else "none: no arm angle brings the tip back to the surface"
        )
        raise UnreachableError(
            f"{src}: dig.depth_m = {d.depth:g} m cannot be reached: with "
            f"the cut starting at dig.radius_m = {d.radius:g} m, "
            f"dig.cutting_angle_rad = {d.cutting_angle:g} and ending at "
            f"dig.end_cutting_angle_rad = {d.end_cutting_angle:g} with the "
            f"tip back on the surface, the depths possible are {rng}"
        )
    a1 = min(roots, key=lambda x: abs(x - a[2]))
    b = a.copy()
    b[2] = a1
    b[3] = evaluate(a1)[2][0]
    return a, b


def _illinois(fun, a, b, fa, fb, tol=1e-11, iterations=60) -> float:
    """Root of fun in [a, b] (fa, fb of opposite signs) by the Illinois false position."""
    side = 0
    for _ in range(iterations):
        c = (a * fb - b * fa) / (fb - fa)
        fc = fun(c)
        if fc == 0 or abs(b - a) < tol:
            return c
        if fc * fb < 0:
            a, fa = b, fb
            side_new = -1
        else:
            fa = fa / 2 if side == 1 else fa
            side_new = 1
        b, fb = c, fc
        side = side_new
    return 0.5 * (a + b)


def _wrap(x: float) -> float:
    return (x + math.pi) % (2 * math.pi) - math.pi


def _seg_progress(t, times, op, seg, profile):
    if (op, seg) not in times:
        return np.zeros_like(t)
    return progress(t, *times[op, seg], profile)[0]


def trajectory(excavator: Excavator, task: Task | None = None) -> Trajectory:
    """Sample a task's joint trajectory on an excavator (None: the default task)."""
    task = load_task() if task is None else task
    src = task.source
    T = task.cycle_seconds
    n = int(round(T * task.rate)) + 1
    t = np.arange(n) / task.rate
    times = _phase_times(task, T)
    start, end_cut = _dig_poses(excavator, task, t, times)
    u = task.unload
    end_dis = _ik(
        excavator,
        u.radius,
        u.height,
        u.cutting_angle,
        u.swing,
        "unload (radius_m, height_m, cutting_angle_rad)",
        src,
    )
    start_dis = end_dis.copy()
    start_dis[3] = end_cut[3]
    poses = (start, end_cut, start_dis, end_dis)
    ops = {
        op: (_snap(a * T, task.rate), _snap(b * T, task.rate))
        for op, (a, b) in task.operations.items()
    }
    q = np.broadcast_to(start, (n, 4)).copy()
    dq = np.zeros((n, 4))
    ddq = np.zeros((n, 4))
    motions = []
    for op in OPERATIONS:
        i, j = _OP_POSES[op]
        delta = poses[j] - poses[i]
        for k, seg in enumerate(JOINT_ROLES):
            if (op, seg) not in times:
                if abs(delta[k]) > 1e-9:
                    raise TaskError(
                        f"{src}: phases.{op}.{seg} is missing: the {seg} turns "
                        f"{delta[k]:+.4f} rad in the {op} operation"
                    )
                continue
            t0, ta, td, t1 = times[op, seg]
            i0, i1 = np.searchsorted(t, t0 - 1e-9), np.searchsorted(t, t1 + 1e-9)
            s, ds, dds = progress(t[i0:i1], t0, ta, td, t1, task.profile)
            q[i0:i1, k] += delta[k] * s
            q[i1:, k] += delta[k]
            dq[i0:i1, k] += delta[k] * ds
            ddq[i0:i1, k] += delta[k] * dds
            motions.append(
                PhaseMotion(op, seg, t0, ta, td, t1, float(poses[i][k]), float(poses[j][k]))
            )
    return Trajectory(
        t=t,
        q=q,
        dq=dq,
        ddq=ddq,
        rate=float(task.rate),
        profile=task.profile,
        operations=ops,
        phases=tuple(motions),
        poses=dict(zip(POSES, (p.copy() for p in poses), strict=True)),
        task=task,
    )


# -- the paper's figure 2b: several characters of angular speed for one task --------------


@dataclass(frozen=True)
class SpeedCharacter:
    """A character of angular speed: profile kind and the accelerating/decelerating
    fractions of every phase."""

    __repr__ = compact_repr

    name: str
    profile: str
    accel: float
    decel: float


DEFAULT_CHARACTERS: tuple[SpeedCharacter, ...] = (
    SpeedCharacter("trapezoidal, ramps 25 %", "trapezoidal", 0.25, 0.25),
    SpeedCharacter("trapezoidal, ramps 10 %", "trapezoidal", 0.10, 0.10),
    SpeedCharacter("triangular", "trapezoidal", 0.5, 0.5),
    SpeedCharacter("smooth, ramps 25 %", "smooth", 0.25, 0.25),
)


def compare_characters(
    excavator: Excavator,
    task: Task | None = None,
    characters: Sequence[SpeedCharacter] = DEFAULT_CHARACTERS,
) -> dict[str, Trajectory]:
    """One task under several characters of angular speed (the paper's figure 2b).

    Returns name → trajectory; each character is applied to every phase of the task.
    """
    task = load_task() if task is None else task
    return {
        c.name: trajectory(excavator, task.with_character(c.profile, c.accel, c.decel))
        for c in characters
    }
