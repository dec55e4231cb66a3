"""The fast path of the static moments: the chain's recursion vectorised over poses (eq. 10–11).

With the chain at rest (dq = ddq = 0) the driving moment of joint i is

    M_p,i = e_i · M_r,i = −e_i · Σ_{k beyond i} (r_k − r_i) × F_k   (eq. 10 summed out, eq. 11)

over every gravity force m_k·g (segments and payload) and external force on the subtree beyond
joint i. :func:`coefficients` runs that sum from the bucket joint down to the swing joint
(``for i in (3, 2, 1, 0)``), the subtree's mass and first moment accumulated on the way.

Everything beyond the bucket joint is rigid in the bucket frame, so for fixed swing, boom and
arm angles every output (tip position, moments, support wrench, the tip-velocity Jacobian
columns) is an exact linear function of (1, cos θ, sin θ) of the bucket angle θ. A sweep
evaluates the coefficients once per (swing, boom, arm) block from the model's own joint
placements, axes and inertias (:class:`Chain`), and the bucket angles with one matrix product
(:func:`finish` adds a digging force). The result equals ``pin.computeStaticTorque`` pose by
pose (tested to 1e-9 relative); :func:`fast_path_unsupported` says which models it does not
cover (:mod:`.statics` then falls back to Pinocchio's own path).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..errors import GridError
from ..model.excavator import JOINT_ROLES, Excavator
from .loads import DiggingForce, TipLoad, WorldWrench
from .results import StaticMoments

__all__ = [
    "Chain",
    "coefficients",
    "fast_path_unsupported",
    "fast_static_moments",
    "finish",
    "frames",
    "tip_rows",
]

_ROTATIONS = (
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelRUBX",
    "JointModelRUBY",
    "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
)
UP = np.array([0.0, 0.0, 1.0])  # the world vertical
WORLD_X = np.array([1.0, 0.0, 0.0])  # forward at zero swing (turned by the swing angle)


def fast_path_unsupported(excavator: Excavator) -> str | None:
    """Why the vectorised path cannot handle this model, or None if it can."""
    model = excavator.model
    for role, jid in zip(JOINT_ROLES, excavator.joint_ids, strict=True):
        short = model.joints[jid].shortname()
        if short not in _ROTATIONS:
            return f"role joint {role!r} is {short}, not a one-axis rotation"
    mimic = [n for n, j in zip(model.names, model.joints, strict=True) if "Mimic" in j.shortname()]
    if mimic:
        return f"mimic joints {mimic}"
    if np.any(np.asarray(model.gravity.angular) != 0):
        return "the model's gravity has an angular part"
    return None


def _skew(v: np.ndarray) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rodrigues: rotations about a unit axis by angles (n,) → (n, 3, 3)."""
    k = _skew(axis)
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def _bucket_basis(axis: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Rot(axis, θ)·u = B @ (1, cos θ, sin θ): the 3×3 matrix B of a bucket-frame vector u."""
    along = axis * (axis @ u)
    return np.stack([along, u - along, np.cross(axis, u)], axis=1)


class Chain:
    """The model read once for the fast path: placements, axes, segment masses and first moments.

    Segment j (swing, boom, arm, bucket) is every body whose nearest role-joint ancestor is j
    (other joints rigid at their neutral value); the base segment is the rest. ``R0[j]``,
    ``p0[j]``: joint j's frame at zero angle in the previous role joint's frame (swing: world);
    ``axis[j]`` in joint j's frame; ``mass[j]`` [kg], ``moment1[j]`` = Σ m·c [kg·m] in joint j's
    frame; base: world. ``tip``, ``payload``: points in the bucket joint's frame [m].
    """

    def __init__(self, excavator: Excavator):
        model = excavator.model
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        pin.updateFramePlacements(model, data)
        roles = list(excavator.joint_ids)
        frames = [data.oMi[j] for j in roles]
        self.axis = np.array([np.asarray(data.joints[j].S).reshape(6, -1)[3:6, 0] for j in roles])
        self.axis /= np.linalg.norm(self.axis, axis=1, keepdims=True)
        rel = [frames[0]] + [frames[j - 1].inverse() * frames[j] for j in range(1, 4)]
        self.R0 = np.array([m.rotation for m in rel])
        self.p0 = np.array([m.translation for m in rel])
        self.mass = np.zeros(4)
        self.moment1 = np.zeros((4, 3))
        self.base_mass, self.base_moment1 = 0.0, np.zeros(3)
        for k in range(1, model.njoints):
            inertia = model.inertias[k]
            seg, a = -1, k
            while a > 0:
                if a in roles:
                    seg = roles.index(a)
                    break
                a = model.parents[a]
            if seg < 0:
                self.base_mass += inertia.mass
                self.base_moment1 += inertia.mass * data.oMi[k].act(inertia.lever)
            else:
                local = frames[seg].inverse() * data.oMi[k]
                self.mass[seg] += inertia.mass
                self.moment1[seg] += inertia.mass * local.act(inertia.lever)
        self.tip = frames[3].actInv(data.oMf[excavator.tip_frame].translation)
        self.payload = frames[3].actInv(data.oMf[excavator.payload_frame].translation)
        self.gravity = np.array(model.gravity.linear)
        self.pivot = frames[0].translation.copy()
        x_local = self.R0[0].T @ WORLD_X
        self.forward_local = x_local
        self.tip_basis = _bucket_basis(self.axis[3], self.tip)

    def reach_bound(self) -> tuple[float, float, float]:
        """(horizontal distance of the boom pivot from the swing pivot [m], its height [m],
        an upper bound of the boom-pivot-to-tip distance [m]) — the sweep's map extent."""
        boom_pivot = self.pivot + self.R0[0] @ self.p0[1]
        offset = boom_pivot - self.pivot
        horizontal = math.hypot(offset[0], offset[1])
        length = float(
            np.linalg.norm(self.p0[2]) + np.linalg.norm(self.p0[3]) + np.linalg.norm(self.tip)
        )
        return horizontal, float(boom_pivot[2]), length


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def _placed(chain: Chain, j: int, angles: np.ndarray) -> np.ndarray:
    """R0[j]·Rot(axis_j, θ) for angles (n,), computed once per distinct angle."""
    values, inverse = np.unique(angles, return_inverse=True)
    return (chain.R0[j] @ _rotations(chain.axis[j], values))[inverse.ravel()]


def frames(chain: Chain, swing: np.ndarray, boom: np.ndarray, arm: np.ndarray):
    """World frames per block (angles (n,) [rad]): rotations and origins of the swing, boom,
    arm and bucket (at zero bucket angle) joints, their world axes e (4, n, 3), and the
    horizontal forward and left unit vectors of the working plane (n, 3)."""
    n = swing.shape[0]
    rs = _placed(chain, 0, swing)
    rb = rs @ _placed(chain, 1, boom)
    ra = rb @ _placed(chain, 2, arm)
    rk = ra @ chain.R0[3]
    ps = np.broadcast_to(chain.p0[0], (n, 3))
    pb = ps + rs @ chain.p0[1]
    pa = pb + rb @ chain.p0[2]
    pk = pa + ra @ chain.p0[3]
    rot, org = (rs, rb, ra, rk), (ps, pb, pa, pk)
    e = np.stack([r @ a for r, a in zip(rot, chain.axis, strict=True)])
    forward = rs @ chain.forward_local
    forward[:, 2] = 0.0
    norm = np.linalg.norm(forward, axis=1)
    if np.any(norm < 1e-9):
        raise GridError(
            "the world x axis turned by the swing angle is vertical; "
            "the working plane's forward direction is undefined"
        )
    forward /= norm[:, None]
    return rot, org, e, forward, np.cross(UP, forward)


def tip_rows(
    chain: Chain, rot: np.ndarray, org: np.ndarray, forward: np.ndarray, left: np.ndarray
) -> np.ndarray:
    """Rows 0–4 of :func:`coefficients` (n, 5, 3): tip position, offset along forward, left.

    ``rot``, ``org``: the bucket joint's frame at zero bucket angle (n, 3, 3), (n, 3).
    """
    tip = rot @ chain.tip_basis
    tip[:, :, 0] += org
    rel = tip.copy()
    rel[:, :, 0] -= chain.pivot
    return np.concatenate(
        [
            tip,
            np.einsum("nd,ndk->nk", forward, rel)[:, None],
            np.einsum("nd,ndk->nk", left, rel)[:, None],
        ],
        axis=1,
    )


def coefficients(
    chain: Chain,
    swing: np.ndarray,
    boom: np.ndarray,
    arm: np.ndarray,
    payload: float,
    tip_load: TipLoad | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per block (swing, boom, arm angles (n,) [rad]) the coefficient tensor K (n, Q, 3).

    Row q of K is output q as a linear form of (1, cos θ, sin θ) of the bucket angle θ. Rows:
    0–2 tip position [m]; 3, 4 tip offset from the swing pivot along forward and along the
    machine's left [m]; 5–8 the driving moments without a digging force [N·m]; 9–14 the support
    wrench without a digging force; with a digging force 15–26 the tip's linear velocity per unit
    rate of each joint, J_i = e_i × (r_tip − r_i) [m/rad]. Also returns σ (n,), the digging
    joint's sense (0 without a digging force).
    """
    n = swing.shape[0]
    g = chain.gravity
    rot, org, e, forward, left = frames(chain, swing, boom, arm)
    rk, pk = rot[3], org[3]
    m_bucket = chain.mass[3] + payload
    h_bucket = chain.moment1[3] + payload * chain.payload
    first = rk @ _bucket_basis(chain.axis[3], h_bucket)  # Σ m (r − r_k), bucket
    # first moments about the world origin of the swing, boom and arm segments
    f_up = [chain.mass[j] * org[j] + rot[j] @ chain.moment1[j] for j in range(3)]

    k = np.zeros((n, 15 if not isinstance(tip_load, DiggingForce) else 27, 3))
    k[:, 0:5] = tip_rows(chain, rk, pk, forward, left)
    tip = k[:, 0:3]

    mass_beyond = m_bucket
    up_sum = np.zeros((n, 3))
    for i in (3, 2, 1, 0):
        if i < 3:
            up_sum = up_sum + f_up[i]
            mass_beyond = mass_beyond + chain.mass[i]
        x = first.copy()  # Σ m (r − r_i), beyond i
        x[:, :, 0] += up_sum + m_bucket * pk - mass_beyond * org[i]
        k[:, 5 + i] = -np.einsum("nd,ndk->nk", np.cross(g, e[i]), x)
    x0 = first.copy()
    x0[:, :, 0] += chain.base_moment1 + sum(f_up) + m_bucket * pk
    total = chain.base_mass + chain.mass.sum() + payload
    k[:, 9, 0], k[:, 10, 0], k[:, 11, 0] = -total * g
    k[:, 12:15] = np.einsum("ij,njk->nik", _skew(g), x0)

    sense = np.zeros(n)
    if isinstance(tip_load, WorldWrench):
        f, mw = tip_load.force, tip_load.moment
        for i in range(4):
            lever = tip.copy()
            lever[:, :, 0] -= org[i]
            k[:, 5 + i] -= np.einsum("nd,ndk->nk", np.cross(f, e[i]), lever)
            k[:, 5 + i, 0] -= e[i] @ mw
        k[:, 9:12, 0] -= f
        k[:, 12:15] += np.einsum("ij,njk->nik", _skew(f), tip)
        k[:, 12:15, 0] -= mw
    elif isinstance(tip_load, DiggingForce):
        d = JOINT_ROLES.index(tip_load.joint)
        along = _dot(e[d], left)
        if np.any(np.abs(along) < 1e-6):
            raise GridError(
                f"the digging sense of the {tip_load.joint} joint is undefined: "
                "its axis is not along the machine's lateral axis"
            )
        sense = np.sign(along)
        for i in range(4):
            lever = tip.copy()
            lever[:, :, 0] -= org[i]
            k[:, 15 + 3 * i : 18 + 3 * i] = np.cross(e[i][:, :, None], lever, axis=1)
    return k, sense


def finish(y: np.ndarray, sense: np.ndarray, tip_load: TipLoad | None) -> StaticMoments:
    """Per-pose outputs from the evaluated linear forms y (Q, N) (adds a digging force)."""
    tip = y[0:3].T
    radius = np.hypot(y[3], y[4])
    radius = np.where(y[3] < 0, -radius, radius)
    moments = y[5:9].T.copy()
    support = y[9:15].T.copy()
    if isinstance(tip_load, DiggingForce):
        jac = y[15:27].reshape(4, 3, -1)
        d = JOINT_ROLES.index(tip_load.joint)
        speed = np.sqrt(np.einsum("in,in->n", jac[d], jac[d]))
        scale = np.divide(tip_load.force * sense, speed, out=np.zeros_like(speed), where=speed > 0)
        moments += np.einsum("jin,in->nj", jac, jac[d]) * scale[:, None]
        w = -(jac[d] * scale).T  # (N, 3) [N]
        support[:, 0:3] -= w
        support[:, 3:6] -= np.cross(tip, w)
    return StaticMoments(
        tip=np.ascontiguousarray(tip),
        M_static=moments,
        support=support,
        radius=radius,
        method="fast",
    )


def fast_static_moments(
    chain: Chain, angles: np.ndarray, payload: float, tip_load: TipLoad | None
) -> StaticMoments:
    """Static results at arbitrary poses (angles (N, 4) [rad], checked), one block per pose."""
    k, sense = coefficients(chain, angles[:, 0], angles[:, 1], angles[:, 2], payload, tip_load)
    t = np.stack([np.ones(len(angles)), np.cos(angles[:, 3]), np.sin(angles[:, 3])], axis=1)
    return finish(np.einsum("nqj,nj->qn", k, t), sense, tip_load)
