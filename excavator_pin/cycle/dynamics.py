"""Time-dynamic simulation of a digging cycle: driving moments, power, reactions, energy.

``simulate(excavator, task)`` samples the task's joint trajectory, the digging resistance and
the soil in the bucket, and runs the paper's Newton–Euler recursion over every sample:

- forward, eqs. (4)–(7): angular velocity and acceleration of every segment, linear
  acceleration of its centre of mass;
- inertial loads, eqs. (8)–(9): F_i = −m_i·w_i, M_i = −(J_i·ε_i + ω_i × J_i·ω_i);
- backward, eq. (10): the reaction force F_r,i and moment M_r,i in every joint, from the
  bucket (loaded by W and M_w at O_w and by the soil's weight and inertia at ``bucket_payload``)
  down to the zero joint, whose reaction is the support's wrench on the undercarriage;
- eq. (11) (the second one): driving moment M_p,i = e_i·M_r,i and power N_p,i = θ̇_i·M_p,i.

The static moments take θ̇ = θ̈ = 0 (gravity, payload weight and resistance only).

The recursion is written in world axes, vectorised over the samples (numpy, component-major
arrays), on the Pinocchio model's own data: every body downstream of a role joint and up to
the next is lumped into that role's segment (non-role joints stay at their neutral value), so
the moments equal ``pin.rnea`` with ``fext`` on the full model — the tests check this sample
by sample to 1e-9.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .._repr import compact_repr
from ..errors import TaskError
from ..model import kinematics as kin
from ..model.loader import JOINT_ROLES, Excavator
from .soil import Resistance, bucket_width, resistance
from .task import Task, Trajectory, load_task, trajectory

if TYPE_CHECKING:  # imported where used: slow to import, not needed by simulate()
    import pandas as pd

__all__ = ["CYCLE_COLUMNS", "CycleResult", "CycleSummary", "cycle_table", "simulate"]

#: Columns of cycle.csv (the contract), in order; J = swing, boom, arm, bucket.
CYCLE_COLUMNS: tuple[str, ...] = (
    ("t",)
    + tuple(
        f"{k}_{j}" for k in ("q", "dq", "ddq", "M_static", "M_dynamic", "P") for j in JOINT_ROLES
    )
    + (
        "W_x",
        "W_y",
        "W_z",
        "Mw_x",
        "Mw_y",
        "Mw_z",
        "m_payload",
        "F_base_x",
        "F_base_y",
        "F_base_z",
        "M_base_x",
        "M_base_y",
        "M_base_z",
    )
)


# -- the lumped chain ---------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Bodies:
    """Mass [kg], centre of mass [m] and inertia about it [kg·m²] of the base and of the four
    role segments (each in its joint's axis frame, see kinematics), and gravity [m/s²]."""

    m: np.ndarray  # (4,)
    c: np.ndarray  # (4, 3)
    inertia: np.ndarray  # (4, 3, 3)
    m_base: float
    c_base: np.ndarray  # (3,) world
    g: np.ndarray  # (3,)


_BODIES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _bodies(exc: Excavator) -> _Bodies:
    cached = _BODIES.get(exc)
    if cached is not None:
        return cached
    model = exc.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    ch = kin.chain(exc)
    owners = [exc.base_joint, *exc.joint_ids]
    lumped = [pin.Inertia.Zero() for _ in owners]
    for k in range(1, model.njoints):
        a = k
        while a not in owners and a > 0:
            a = model.parents[a]
        if a == 0:  # above the zero joint: never moves, carried by the support directly
            a = exc.base_joint
        i = owners.index(a)
        lumped[i] += data.oMi[a].actInv(data.oMi[k]).act(model.inertias[k])
    m = np.array([lumped[i + 1].mass for i in range(4)])
    c = np.array([ch.C[i].T @ lumped[i + 1].lever for i in range(4)])
    inertia = np.array([ch.C[i].T @ lumped[i + 1].inertia @ ch.C[i] for i in range(4)])
    base = lumped[0]
    out = _Bodies(
        m=m,
        c=c,
        inertia=inertia,
        m_base=float(base.mass),
        c_base=np.array(data.oMi[exc.base_joint].act(base.lever)),
        g=np.array(model.gravity.linear),
    )
    _BODIES[exc] = out
    return out


# -- vectorised Newton–Euler in component-major arrays (..., 3, N) -------------------------


def _cross(a, b):
    """a × b for arrays (..., 3, N) (components on axis −2)."""
    a0, a1, a2 = a[..., 0, :], a[..., 1, :], a[..., 2, :]
    b0, b1, b2 = b[..., 0, :], b[..., 1, :], b[..., 2, :]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.multiply(a1, b2, out=out[..., 0, :])
    out[..., 0, :] -= a2 * b1
    np.multiply(a2, b0, out=out[..., 1, :])
    out[..., 1, :] -= a0 * b2
    np.multiply(a0, b1, out=out[..., 2, :])
    out[..., 2, :] -= a1 * b0
    return out


def _dot(a, b):
    """a · b for arrays (..., 3, N) → (..., N)."""
    return a[..., 0, :] * b[..., 0, :] + a[..., 1, :] * b[..., 1, :] + a[..., 2, :] * b[..., 2, :]


def _rot(R, v):
    """R (3, 3, N) @ v (3, N) for one segment."""
    return np.array([R[i, 0] * v[0] + R[i, 1] * v[1] + R[i, 2] * v[2] for i in range(3)])


def _rot_t(R, v):
    """R^T @ v for one segment."""
    return np.array([R[0, i] * v[0] + R[1, i] * v[1] + R[2, i] * v[2] for i in range(3)])


def _const(M, v):
    """Constant M (3, 3) @ v (3, N), skipping zero entries."""
    out = np.zeros(v.shape)
    for i in range(3):
        for k in range(3):
            if M[i, k] != 0.0:
                out[i] += M[i, k] * v[k]
    return out


@dataclass(frozen=True)
class _Kinematics:
    """Per-sample chain kinematics (component-major): axis-frame rotations R (4,3,3,N), joint
    origins p (4,3,N), axes z (4,3,N), angular velocities w (4,3,N), joint-origin velocities
    vO (4,3,N), tip and payload positions and velocities (3,N)."""

    R: np.ndarray
    p: np.ndarray
    z: np.ndarray
    w: np.ndarray
    vO: np.ndarray
    tip: np.ndarray
    payload: np.ndarray
    v_tip: np.ndarray
    v_payload: np.ndarray


def _kinematics(ch, q, dq) -> _Kinematics:
    """Eqs. (3)–(4), (6): positions, angular velocities, velocities of the joint centres."""
    R, p, tip, payload = kin.fk_component_major(ch, q)
    z = R[:, :, 2]
    w = np.empty_like(p)
    vO = np.empty_like(p)
    for j in range(4):
        if j == 0:
            w[0] = z[0] * dq[0]
            vO[0] = 0.0
        else:
            w[j] = w[j - 1] + z[j] * dq[j]
            vO[j] = vO[j - 1] + _cross(w[j - 1], p[j] - p[j - 1])
    v_tip = vO[3] + _cross(w[3], tip - p[3])
    v_pay = vO[3] + _cross(w[3], payload - p[3])
    return _Kinematics(
        R=R, p=p, z=z, w=w, vO=vO, tip=tip, payload=payload, v_tip=v_tip, v_payload=v_pay
    )


def _newton_euler(b: _Bodies, k: _Kinematics, dq, ddq, m_pay, W, Mw, motion: bool):
    """Eqs. (5), (7)–(10) over all samples, one segment at a time.

    Returns the joint reactions f, n (4, 3, N) (n about each joint centre O_i), the driving
    moments τ = e·n (4, N), the support's wrench on the undercarriage F_base, M_base (3, N)
    about the world origin, the kinetic and the potential energy (N,) [J].
    """
    ns = k.p.shape[-1]
    g = b.g[:, None]
    F = np.empty((4, 3, ns))
    L = np.empty((4, 3, ns))  # moment of segment i's loads about the world origin
    e_kin = np.zeros(ns)
    e_pot = np.full(ns, -b.m_base * float(b.g @ b.c_base))
    dp = k.payload - k.p[3]
    alpha = np.zeros((3, ns))
    aO = np.zeros((3, ns))
    for j in range(4):
        R, z, w = k.R[j], k.z[j], k.w[j]
        d = np.zeros((3, ns))
        for m in range(3):
            if b.c[j, m] != 0.0:
                d += R[:, m] * b.c[j, m]
        com = k.p[j] + d
        e_pot -= b.m[j] * _dot(g, com)
        if motion:
            if j > 0:  # eqs. (5), (7)
                wp, r = k.w[j - 1], k.p[j] - k.p[j - 1]
                aO = aO + _cross(alpha, r) + _cross(wp, _cross(wp, r))
                alpha = alpha + z * ddq[j] + _cross(wp, z * dq[j])
            else:
                alpha = z * ddq[0]
            a_c = aO + _cross(alpha, d) + _cross(w, _cross(w, d))
            F[j] = b.m[j] * (a_c - g)  # −eq. (8)
            w_loc = _rot_t(R, w)
            Iw = _const(b.inertia[j], w_loc)
            N = _rot(R, _const(b.inertia[j], _rot_t(R, alpha)) + _cross(w_loc, Iw))  # −eq. (9)
            v_c = k.vO[j] + _cross(w, d)
            e_kin += 0.5 * (b.m[j] * _dot(v_c, v_c) + _dot(w_loc, Iw))
            L[j] = N + _cross(com, F[j])
        else:
            F[j] = -b.m[j] * g
            L[j] = _cross(com, F[j])
    e_pot -= m_pay * _dot(g, k.payload)
    if motion:
        w3 = k.w[3]
        F_pay = m_pay * (aO + _cross(alpha, dp) + _cross(w3, _cross(w3, dp)) - g)
        e_kin += 0.5 * m_pay * _dot(k.v_payload, k.v_payload)
    else:
        F_pay = -m_pay * g
    # eq. (10) as sums over the subtree: force, and moment about the world origin
    f = np.empty((4, 3, ns))
    lam = np.empty((4, 3, ns))
    f[3] = F[3] + F_pay - W
    lam[3] = L[3] + _cross(k.payload, F_pay) - _cross(k.tip, W) - Mw
    for j in (2, 1, 0):
        np.add(f[j + 1], F[j], out=f[j])
        np.add(lam[j + 1], L[j], out=lam[j])
    n = np.empty((4, 3, ns))
    tau = np.empty((4, ns))
    for j in range(4):
        n[j] = lam[j] - _cross(k.p[j], f[j])
        tau[j] = _dot(k.z[j], n[j])
    weight = -b.m_base * g
    F_base = f[0] + weight
    M_base = lam[0] + np.cross(b.c_base, weight[:, 0])[:, None]
    return f, n, tau, F_base, M_base, e_kin, e_pot


# -- results ------------------------------------------------------------------------------


def _per_joint(values) -> dict[str, float]:
    return {
        j: (None if not math.isfinite(v) else float(v))
        for j, v in zip(JOINT_ROLES, values, strict=True)
    }


@dataclass(frozen=True)
class CycleSummary:
    """The cycle's figures: peaks, energies, dynamic factors, the cut and the envelope.

    Per-joint mappings (role → value): ``peak_static``, ``peak_dynamic`` [N·m] (max |M|);
    ``dynamic_factor`` [-] (peak dynamic / peak static; NaN where the static moment is nil,
    as for the swing); ``peak_power`` [W] (max |P|); ``peak_power_positive`` [W] (max P),
    ``peak_power_regenerative`` [W] (min P, ≤ 0); ``energy_positive``, ``energy_regenerative``
    [J] (∫ max(P, 0) dt and ∫ min(P, 0) dt), ``energy_net`` [J]; ``peak_rate`` [rad/s].
    ``resistance_work`` [J] (≤ 0): work of W and M_w. ``cut``: the cut and fill check;
    ``envelope``: the ISO 7135 figures [m]; ``operations``: name → (start, end) [s].
    """

    __repr__ = compact_repr

    cycle_time: float
    samples: int
    rate: float
    profile: str
    digging: str
    peak_static: Mapping[str, float]
    peak_dynamic: Mapping[str, float]
    dynamic_factor: Mapping[str, float]
    peak_power: Mapping[str, float]
    peak_power_positive: Mapping[str, float]
    peak_power_regenerative: Mapping[str, float]
    energy_positive: Mapping[str, float]
    energy_regenerative: Mapping[str, float]
    energy_net: Mapping[str, float]
    peak_rate: Mapping[str, float]
    velocity_limit: Mapping[str, float]
    resistance_work: float
    cut: Mapping[str, object]
    envelope: Mapping[str, float]
    operations: Mapping[str, tuple[float, float]]
    warnings: tuple[str, ...]

    def to_dict(self) -> dict:
        """JSON-ready dict with units in the keys (``summary.json``)."""
        tot = {
            "positive": sum(self.energy_positive.values()),
            "regenerative": sum(self.energy_regenerative.values()),
            "net": sum(self.energy_net.values()),
        }
        return {
            "cycle_time_s": self.cycle_time,
            "samples": self.samples,
            "rate_hz": self.rate,
            "profile": self.profile,
            "digging_kinematics": self.digging,
            "operations_s": {k: list(v) for k, v in self.operations.items()},
            "peak_moment_static_Nm": dict(self.peak_static),
            "peak_moment_dynamic_Nm": dict(self.peak_dynamic),
            "dynamic_factor": dict(self.dynamic_factor),
            "peak_power_W": dict(self.peak_power),
            "peak_power_positive_W": dict(self.peak_power_positive),
            "peak_power_regenerative_W": dict(self.peak_power_regenerative),
            "energy_positive_J": dict(self.energy_positive),
            "energy_regenerative_J": dict(self.energy_regenerative),
            "energy_net_J": dict(self.energy_net),
            "energy_total_J": tot,
            "resistance_work_J": self.resistance_work,
            "peak_rate_rad_s": dict(self.peak_rate),
            "velocity_limit_rad_s": dict(self.velocity_limit),
            "cut": dict(self.cut),
            "envelope": dict(self.envelope),
            "warnings": list(self.warnings),
        }


@dataclass(frozen=True)
class CycleResult:
    """A simulated digging cycle (world frame, SI units; per-joint columns in the order
    swing, boom, arm, bucket).

    t (N,) [s]; q, dq, ddq (N, 4) [rad, rad/s, rad/s²]; M_static, M_dynamic (N, 4) [N·m]
    driving moments M_p = e·M_r (static: θ̇ = θ̈ = 0); P (N, 4) [W] = dq·M_dynamic; W, Mw
    (N, 3) [N, N·m] the soil's wrench on the bucket at the tip; m_payload (N,) [kg]; F_base,
    M_base (N, 3) [N, N·m] the support's wrench on the undercarriage about the world origin
    (dynamic); F_joint, M_joint (N, 4, 3) [N, N·m] the full reaction wrench (F_r,i, M_r,i) of
    eq. (10) in each joint — what the segment before applies to the segment — about the
    joint centre O_i; E_kin, E_pot (N,) [J] kinetic and potential energy of the machine with
    its payload; P_resistance (N,) [W] power of W and M_w (≤ 0); h (N,) [m] cut thickness;
    V_cut (N,) [m³] bank volume cut so far; chain_radius, chain_height (N, 5) [m] digging-plane
    coordinates of O2, O3, O4, O5 and the tip; joint_names: URDF names of the four joints;
    phases: operation → (start, end) [s]; summary: :class:`CycleSummary`.
    """

    __repr__ = compact_repr

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    M_static: np.ndarray
    M_dynamic: np.ndarray
    P: np.ndarray
    W: np.ndarray
    Mw: np.ndarray
    m_payload: np.ndarray
    F_base: np.ndarray
    M_base: np.ndarray
    F_joint: np.ndarray
    M_joint: np.ndarray
    E_kin: np.ndarray
    E_pot: np.ndarray
    P_resistance: np.ndarray
    h: np.ndarray
    V_cut: np.ndarray
    chain_radius: np.ndarray
    chain_height: np.ndarray
    joint_names: tuple[str, ...]
    phases: Mapping[str, tuple[float, float]]
    summary: CycleSummary
    trajectory: Trajectory = field(repr=False)

    def to_dataframe(self) -> pd.DataFrame:
        """The cycle.csv table: exactly :data:`CYCLE_COLUMNS`."""
        return cycle_table(self)


def cycle_table(result: CycleResult, extra: Mapping[str, np.ndarray] | None = None) -> pd.DataFrame:
    """The cycle.csv table: the contract columns :data:`CYCLE_COLUMNS`, then ``extra``
    columns (name → (N,) array) in their given order (e.g. hydraulics adds F_cyl_J …)."""
    import pandas as pd

    cols: dict[str, np.ndarray] = {"t": result.t}
    for name, arr in (
        ("q", result.q),
        ("dq", result.dq),
        ("ddq", result.ddq),
        ("M_static", result.M_static),
        ("M_dynamic", result.M_dynamic),
        ("P", result.P),
    ):
        for i, j in enumerate(JOINT_ROLES):
            cols[f"{name}_{j}"] = arr[:, i]
    for name, arr in (("W", result.W), ("Mw", result.Mw)):
        for i, ax in enumerate("xyz"):
            cols[f"{name}_{ax}"] = arr[:, i]
    cols["m_payload"] = result.m_payload
    for name, arr in (("F_base", result.F_base), ("M_base", result.M_base)):
        for i, ax in enumerate("xyz"):
            cols[f"{name}_{ax}"] = arr[:, i]
    for name, arr in (extra or {}).items():
        if name in cols:
            raise ValueError(f"extra column {name!r} clashes with a contract column")
        arr = np.asarray(arr)
        if arr.shape != result.t.shape:
            raise ValueError(
                f"extra column {name!r} has shape {arr.shape}, expected {result.t.shape}"
            )
        cols[name] = arr
    return pd.DataFrame(cols)


def _integral(y: np.ndarray, t: np.ndarray):
    """Trapezoidal ∫ y dt over axis 0 (the profiles make it second order across their
    acceleration steps, see :mod:`.profiles`)."""
    dt = np.diff(t).reshape((-1,) + (1,) * (y.ndim - 1))
    out = np.sum(0.5 * (y[1:] + y[:-1]) * dt, axis=0)
    return float(out) if y.ndim == 1 else out


def _summary(exc, traj, M_s, M_d, P, res: Resistance, task: Task, depth_max) -> CycleSummary:
    """Peaks and energies; M_s, M_d, P are (4, N) (one row per joint)."""
    t = traj.t
    ps = np.abs(M_s).max(axis=1)
    pd_ = np.abs(M_d).max(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(ps > 1e-9 * np.maximum(pd_, 1.0), pd_ / ps, np.nan)
    e_pos = _integral(np.maximum(P, 0.0).T, t)
    e_neg = _integral(np.minimum(P, 0.0).T, t)
    soil = task.soil
    bank = float(res.volume[-1])
    loose = bank * soil.loosening
    fill = loose / soil.bucket_volume
    status = (
        "underfilled" if fill < soil.fill_min else "overfilled" if fill > soil.fill_max else "ok"
    )
    warnings = []
    if status != "ok":
        warnings.append(
            f"the cut fills the bucket to {fill:.2f} of its {soil.bucket_volume:g} "
            f"m³ ({status}; band [{soil.fill_min:g}, {soil.fill_max:g}])"
        )
    peak_rate = np.abs(traj.dq.T).max(axis=1)
    for j, r, lim in zip(JOINT_ROLES, peak_rate, exc.velocity_limit, strict=True):
        if math.isfinite(lim) and r > lim:
            warnings.append(
                f"the {j} turns at up to {r:.3f} rad/s, above its URDF velocity "
                f"limit {lim:.3f} rad/s"
            )
    env = kin.envelope(exc, task.dig.swing)
    cut = {
        "width_m": res.width,
        "volume_bank_m3": bank,
        "volume_loose_m3": loose,
        "bucket_volume_m3": soil.bucket_volume,
        "fill": fill,
        "fill_check": status,
        "fill_band": [soil.fill_min, soil.fill_max],
        "max_thickness_m": float(res.h.max()),
        "max_depth_m": depth_max,
        "payload_max_kg": float(res.m_payload.max()),
        "peak_resistance_N": float(np.linalg.norm(res.W, axis=1).max()),
        "k_Pa": soil.k,
        "xi": soil.xi,
    }
    return CycleSummary(
        cycle_time=traj.cycle_time,
        samples=len(t),
        rate=traj.rate,
        profile=traj.profile,
        digging=task.dig.kinematics,
        peak_static=_per_joint(ps),
        peak_dynamic=_per_joint(pd_),
        dynamic_factor=_per_joint(factor),
        peak_power=_per_joint(np.abs(P).max(axis=1)),
        peak_power_positive=_per_joint(P.max(axis=1)),
        peak_power_regenerative=_per_joint(P.min(axis=1)),
        energy_positive=_per_joint(e_pos),
        energy_regenerative=_per_joint(e_neg),
        energy_net=_per_joint(np.add(e_pos, e_neg)),
        peak_rate=_per_joint(peak_rate),
        velocity_limit=_per_joint(exc.velocity_limit),
        resistance_work=_integral(res.power, t),
        cut=cut,
        envelope=env.to_dict(),
        operations=dict(traj.operations),
        warnings=tuple(warnings),
    )


def simulate(excavator: Excavator, task: Task | str | Path | None = None) -> CycleResult:
    """Simulate a digging cycle on an excavator; see the module.

    ``task`` is a :class:`Task`, the path of a TOML task file, or None (the default task).
    """
    if task is None or isinstance(task, (str, Path)):
        task = load_task(task)
    elif not isinstance(task, Task):
        raise TaskError(f"task must be a Task, a TOML file path or None, got {type(task).__name__}")
    traj = trajectory(excavator, task)
    return simulate_trajectory(excavator, traj)


def simulate_trajectory(excavator: Excavator, traj: Trajectory) -> CycleResult:
    """Simulate an already sampled trajectory of its task (see :func:`simulate`)."""
    task = traj.task
    ch = kin.chain(excavator)
    b = _bodies(excavator)
    q, dq, ddq = (np.ascontiguousarray(a.T) for a in (traj.q, traj.dq, traj.ddq))
    k = _kinematics(ch, q, dq)
    # digging plane: forward direction f ⟂ boom axis, horizontal
    f = ch.sign * np.array([k.z[1][1], -k.z[1][0], np.zeros_like(k.z[1][0])])
    f /= np.sqrt(f[0] ** 2 + f[1] ** 2)
    width = task.soil.width if task.soil.width is not None else bucket_width(excavator)
    res = resistance(
        task.soil,
        t=traj.t,
        tip=k.tip.T,
        tip_velocity=k.v_tip.T,
        omega=k.w[3].T,
        forward=f.T,
        digging=traj.mask("digging"),
        surface_height=task.dig.surface_height,
        discharge=traj.progress("discharge", "bucket"),
        width=width,
    )
    W, Mw, m_pay = res.W.T, res.Mw.T, res.m_payload
    f_d, n_d, tau_d, Fb, Mb, e_kin, e_pot = _newton_euler(b, k, dq, ddq, m_pay, W, Mw, True)
    tau_s = _newton_euler(b, k, dq, ddq, m_pay, W, Mw, False)[2]
    P = dq * tau_d
    rel = np.concatenate([k.p, k.tip[None]], axis=0) - k.p[0][None]
    radius = np.einsum("kin,in->nk", rel, f)
    height = np.concatenate([k.p[:, 2], k.tip[2][None]], axis=0).T
    dig = traj.mask("digging")
    depth_max = (
        float(max(0.0, (task.dig.surface_height - k.tip[2][dig]).max())) if dig.any() else 0.0
    )
    summary = _summary(excavator, traj, tau_s, tau_d, P, res, task, depth_max)
    return CycleResult(
        t=traj.t,
        q=traj.q,
        dq=traj.dq,
        ddq=traj.ddq,
        M_static=tau_s.T,
        M_dynamic=tau_d.T,
        P=P.T,
        W=res.W,
        Mw=res.Mw,
        m_payload=m_pay,
        F_base=Fb.T,
        M_base=Mb.T,
        F_joint=np.moveaxis(f_d, -1, 0).copy(),
        M_joint=np.moveaxis(n_d, -1, 0).copy(),
        E_kin=e_kin,
        E_pot=e_pot,
        P_resistance=res.power,
        h=res.h,
        V_cut=res.volume,
        chain_radius=radius,
        chain_height=height,
        joint_names=excavator.joint_names,
        phases=dict(traj.operations),
        summary=summary,
        trajectory=traj,
    )
