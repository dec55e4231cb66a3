"""Kinematics of the excavator chain: tip pose, outer coordinates, inverse kinematics, envelope.

The paper's eq. (3) (joint and tip position vectors r_i, r_w) evaluated with numpy over any
number of poses, from the Pinocchio model itself: the constant joint placements and joint
axes are read once from the model at its neutral configuration, so any URDF works (any axis
sign, link lengths, offsets, a continuous swing joint, fixed joints in between).

Outer coordinates (the paper's "outer coordinates" of the tip in the digging plane), defined
for every pose:

- the *digging plane* is the vertical plane of the boom: its forward unit vector ``f`` is
  horizontal and perpendicular to the boom joint axis, pointing from the boom foot towards the
  arm; its normal is ``n = f × z`` (``z`` world up);
- *radius* [m]: ``(p_tip − p_swing) · f``, the signed horizontal distance of the bucket tip
  O_w from the swing axis along ``f`` (negative behind the swing axis);
- *height* [m]: the tip's world ``z`` (height above the ground z = 0 the tracks stand on);
- *cutting angle* [rad]: the angle of the bucket chord, from the bucket pivot O5 to the tip
  O_w, in the digging plane, measured from the forward direction ``f`` and positive upward
  (counter-clockwise seen from the right side, the model's sign for "raise"):
  ``atan2(c · z, c · f)`` with ``c = p_tip − p_O5``, in (−π, π]. −π/2 is a chord pointing
  straight down; the bucket's cutting edge makes a fixed, design-dependent angle with it.

Inverse kinematics and the envelope assume a planar manipulator (boom, arm and bucket axes
parallel and horizontal), as every backhoe excavator is.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import UnreachableError
from .loader import Excavator

__all__ = ["Envelope", "envelope", "inverse", "outer_coordinates", "tip_position"]

_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, eq=False)
class _Chain:
    """Constant data of the serial chain base → swing → boom → arm → bucket.

    Each role joint j gets an *axis frame*: its joint frame turned by the constant rotation
    ``C[j]`` so that the frame's z axis is the joint axis (then the joint's motion is a plain
    rotation about z). ``G[j]``, ``t[j]``: rotation and origin of axis frame j in axis frame
    j − 1 (in the world for the swing) at the neutral configuration; ``tip``, ``payload``:
    the frames' positions in the bucket's axis frame [m].
    """

    C: np.ndarray  # (4, 3, 3): joint frame → axis frame (columns u, v, e)
    G: np.ndarray  # (4, 3, 3)
    t: np.ndarray  # (4, 3) [m]
    tip: np.ndarray  # (3,) [m]
    payload: np.ndarray  # (3,) [m]
    sign: float  # +1/-1: orientation of f = sign · normalize(e_boom × z)
    lower: np.ndarray  # (4,) [rad], finite (continuous joints: ±π)
    upper: np.ndarray
    tip_radius: float  # |O5 → O_w| [m]
    plane_signs: np.ndarray  # (3,) dψ/dθ of boom, arm, bucket (±1 for a planar chain)


_CHAINS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _axis_basis(e: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit vector e."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(e[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(e, helper)
    u /= np.linalg.norm(u)
    return np.column_stack([u, np.cross(e, u), e])


def chain(exc: Excavator) -> _Chain:
    """The chain's constant data, read once from the model (cached per Excavator)."""
    cached = _CHAINS.get(exc)
    if cached is not None:
        return cached
    model = exc.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    C, G, t = [], [], []
    prev = pin.SE3.Identity()
    c_prev = np.eye(3)
    for jid in exc.joint_ids:
        rel = prev.actInv(data.oMi[jid])
        e = np.asarray(data.joints[jid].S).reshape(6, -1)[3:6, 0]
        c = _axis_basis(e / np.linalg.norm(e))
        C.append(c)
        G.append(c_prev.T @ np.asarray(rel.rotation) @ c)
        t.append(c_prev.T @ np.asarray(rel.translation))
        prev, c_prev = data.oMi[jid], c
    bucket = data.oMi[exc.joint_ids[3]]
    tip = c_prev.T @ np.asarray(bucket.actInv(data.oMf[exc.tip_frame].translation))
    payload = c_prev.T @ np.asarray(bucket.actInv(data.oMf[exc.payload_frame].translation))
    lower = np.where(np.isfinite(exc.lower), exc.lower, -math.pi)
    upper = np.where(np.isfinite(exc.upper), exc.upper, math.pi)
    ch = _Chain(
        C=np.array(C),
        G=np.array(G),
        t=np.array(t),
        tip=tip,
        payload=payload,
        sign=1.0,
        lower=lower,
        upper=upper,
        tip_radius=float(np.linalg.norm(tip)),
        plane_signs=np.ones(3),
    )
    # orient the digging plane: f points from the boom foot towards the arm pivot at mid range
    mid = np.array([0.0, *(0.5 * (lower[1:] + upper[1:]))])
    st = placements(ch, mid)
    ahead = float((st.p[2] - st.p[1]) @ _forward(ch, st))
    ch = _Chain(**{**ch.__dict__, "sign": -1.0 if ahead < 0 else 1.0})
    st = placements(ch, mid)
    n = np.cross(_forward(ch, st), _UP)
    plane_signs = np.array([float(np.sign(st.axis[j] @ n)) for j in (1, 2, 3)])
    ch = _Chain(**{**ch.__dict__, "plane_signs": plane_signs})
    _CHAINS[exc] = ch
    return ch


@dataclass(frozen=True)
class ChainState:
    """World placements of the role joints for poses (...).

    ``R`` (..., 4, 3, 3): world rotations of the joints' *axis frames* (z = joint axis; the
    joint frame's rotation is ``R[..., j, :, :] @ chain.C[j].T``); ``p`` (..., 4, 3) [m]: joint
    origins O2…O5; ``axis`` (..., 4, 3): joint axes in world; ``tip``, ``payload`` (..., 3) [m].
    """

    R: np.ndarray
    p: np.ndarray
    axis: np.ndarray
    tip: np.ndarray
    payload: np.ndarray


def _matmul_const(a, g: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """a (3, 3, N) @ g (3, 3) in component-major layout, skipping g's zero entries."""
    if out is None:
        out = np.empty(a.shape)
    for i in range(3):
        for k in range(3):
            terms = [(m, g[m, k]) for m in range(3) if g[m, k] != 0.0]
            row = out[i, k]
            if not terms:
                row[...] = 0.0
                continue
            m, gk = terms[0]
            np.multiply(a[i, m], gk, out=row) if gk != 1.0 else np.copyto(row, a[i, m])
            for m, gk in terms[1:]:
                row += a[i, m] * gk if gk != 1.0 else a[i, m]
    return out


def _matvec_const(a, v: np.ndarray) -> np.ndarray:
    """a (3, 3, N) @ v (3,) → (3, N), skipping v's zero entries."""
    out = np.zeros(a.shape[1:])
    for m in range(3):
        if v[m] != 0.0:
            out += a[:, m] * v[m]
    return out


def fk_component_major(ch: _Chain, angles: np.ndarray):
    """Forward kinematics for angles (4, N) [rad] in component-major layout (fast path).

    Returns R (4, 3, 3, N) axis-frame rotations, p (4, 3, N) joint origins [m], tip (3, N)
    and payload (3, N) positions [m]. In axis frames every joint turns about its frame's z
    axis: R'_j = R'_(j−1)·G_j·Rz(θ_j).
    """
    n = angles.shape[1]
    R = np.empty((4, 3, 3, n))
    p = np.empty((4, 3, n))
    a = np.empty((3, 3, n))
    for j in range(4):
        c, s = np.cos(angles[j]), np.sin(angles[j])
        if j == 0:
            a[...] = ch.G[0][:, :, None]
            p[0] = ch.t[0][:, None]
        else:
            _matmul_const(R[j - 1], ch.G[j], out=a)
            p[j] = p[j - 1] + _matvec_const(R[j - 1], ch.t[j])
        R[j, :, 0] = c * a[:, 0] + s * a[:, 1]
        R[j, :, 1] = c * a[:, 1] - s * a[:, 0]
        R[j, :, 2] = a[:, 2]
    tip = p[3] + _matvec_const(R[3], ch.tip)
    payload = p[3] + _matvec_const(R[3], ch.payload)
    return R, p, tip, payload


def placements(ch: _Chain, angles: np.ndarray) -> ChainState:
    """Forward kinematics (eq. 3) of the role-joint angles (..., 4) [rad], vectorised."""
    angles = np.asarray(angles, dtype=float)
    shape = angles.shape[:-1]
    flat = angles.reshape(-1, 4).T
    R, p, tip, payload = fk_component_major(ch, flat)
    R = np.moveaxis(R, -1, 0).reshape(shape + (4, 3, 3))
    p = np.moveaxis(p, -1, 0).reshape(shape + (4, 3))
    return ChainState(
        R=R,
        p=p,
        axis=R[..., :, :, 2],
        tip=tip.T.reshape(shape + (3,)),
        payload=payload.T.reshape(shape + (3,)),
    )


def _forward(ch: _Chain, st: ChainState) -> np.ndarray:
    """Forward unit vector f (..., 3) of the digging plane (horizontal, ⟂ boom axis)."""
    f = ch.sign * np.cross(st.axis[..., 1, :], _UP)
    return f / np.linalg.norm(f, axis=-1, keepdims=True)


def tip_position(exc: Excavator, angles: np.ndarray) -> np.ndarray:
    """World position [m] (..., 3) of the bucket tip O_w for role-joint angles (..., 4) [rad]."""
    return placements(chain(exc), _check_angles(angles)).tip


def plane_coordinates(
    ch: _Chain, st: ChainState, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(radius, height) [m] of world points (..., k, 3) in the digging plane of poses (...)."""
    f = _forward(ch, st)
    rel = points - st.p[..., 0, None, :]
    return np.einsum("...kj,...j->...k", rel, f), points[..., 2]


def _outer(ch: _Chain, st: ChainState):
    f = _forward(ch, st)
    radius = np.einsum("...j,...j->...", st.tip - st.p[..., 0, :], f)
    chord = st.tip - st.p[..., 3, :]
    angle = np.arctan2(chord[..., 2], np.einsum("...j,...j->...", chord, f))
    return radius, st.tip[..., 2].copy(), angle


def outer_coordinates(
    exc: Excavator, angles: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Outer coordinates of the tip for role-joint angles (..., 4) [rad].

    Returns (radius [m], height [m], cutting angle [rad]) arrays of shape (...), as defined in
    the module docstring: signed radius from the swing axis along the digging plane's forward
    direction, height above the ground z = 0, and the angle of the chord O5 → O_w from the
    forward horizontal, positive upward, in (−π, π].
    """
    ch = chain(exc)
    return _outer(ch, placements(ch, _check_angles(angles)))


def _check_angles(angles) -> np.ndarray:
    angles = np.asarray(angles, dtype=float)
    if angles.ndim == 0 or angles.shape[-1] != 4:
        raise ValueError(
            f"angles must have 4 columns (swing, boom, arm, bucket), got shape {angles.shape}"
        )
    return angles


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _outer_fast(ch: _Chain, angles: np.ndarray):
    """Outer coordinates (radius, height, cutting angle) (N,) of angles (4, N), component-major."""
    R, p, tip, _ = fk_component_major(ch, angles)
    zb = R[1, :, 2]
    f = ch.sign * np.array([zb[1], -zb[0]])  # (e_boom × z) horizontal part
    f /= np.sqrt(f[0] ** 2 + f[1] ** 2)
    radius = (tip[0] - p[0, 0]) * f[0] + (tip[1] - p[0, 1]) * f[1]
    chord = tip - p[3]
    psi = np.arctan2(chord[2], chord[0] * f[0] + chord[1] * f[1])
    return radius, tip[2], psi


def _residual(ch, x, swing, target):
    """Weighted residual (..., 3) [m] of planar poses x (..., 3) against (r, z, ψ)."""
    flat = x.reshape(-1, 3).T
    full = np.vstack([np.full(flat.shape[1], swing), flat])
    r, z, psi = _outer_fast(ch, full)
    out = np.stack([r - target[0], z - target[1], ch.tip_radius * _wrap(psi - target[2])], axis=-1)
    return out.reshape(x.shape[:-1] + (3,))


def inverse(
    exc: Excavator, radius: float, height: float, cutting_angle: float, swing: float = 0.0
) -> np.ndarray:
    """Role-joint angles (4,) [rad] that put the tip at outer coordinates, within the limits.

    ``radius`` [m], ``height`` [m], ``cutting_angle`` [rad] as in :func:`outer_coordinates`;
    ``swing`` [rad] is the swing joint's angle (the digging plane). Solved numerically on the
    model (bounded Levenberg–Marquardt from several starts across the joint-limit box); of
    several solutions, the one nearest the middle of the limits is returned. Raises
    :class:`UnreachableError` with the distance [m] and angle error [rad] of the nearest pose
    the chain can reach within its limits.
    """
    ch = chain(exc)
    target = np.array([radius, height, cutting_angle], dtype=float)
    if not np.all(np.isfinite(target)) or not math.isfinite(swing):
        raise UnreachableError(
            f"outer coordinates must be finite: radius {radius} m, height "
            f"{height} m, cutting angle {cutting_angle} rad, swing {swing} rad"
        )
    if not exc.continuous[0] and not ch.lower[0] <= swing <= ch.upper[0]:
        off = max(ch.lower[0] - swing, swing - ch.upper[0])
        raise UnreachableError(
            f"swing {swing:.4f} rad is {off:.4f} rad outside the swing joint "
            f"limits [{ch.lower[0]:.4f}, {ch.upper[0]:.4f}] rad"
        )
    x, res = _solve(ch, swing, target)
    err = np.linalg.norm(res[..., :2], axis=-1) + np.abs(res[..., 2])
    ok = err < 1e-9
    if not ok.any():
        best = int(np.argmin(np.sum(res**2, axis=-1)))
        dist = float(np.linalg.norm(res[best, :2]))
        dang = float(res[best, 2] / ch.tip_radius)
        reach = _outer(ch, placements(ch, np.array([swing, *x[best]])))
        raise UnreachableError(
            f"target radius {radius:.3f} m, height {height:.3f} m, cutting angle "
            f"{cutting_angle:.3f} rad is out of reach: the nearest pose within the joint limits "
            f"is {dist:.3f} m away (radius {float(reach[0]):.3f} m, height "
            f"{float(reach[1]):.3f} m) with its cutting angle {abs(dang):.3f} rad off"
        )
    mid = 0.5 * (ch.lower[1:] + ch.upper[1:])
    span = ch.upper[1:] - ch.lower[1:]
    cand = x[ok]
    best = cand[np.argmin(np.sum(((cand - mid) / span) ** 2, axis=-1))]
    return np.array([swing, *best])


def _solve(ch: _Chain, swing: float, target: np.ndarray, iterations: int = 60):
    """Bounded LM from a grid of starts; returns poses (S, 3) and residuals (S, 3).

    Each iteration evaluates the trial points with their central-difference neighbours in one
    batch, so an accepted step comes with its Jacobian.
    """
    lo, hi = ch.lower[1:], ch.upper[1:]
    grid = [lo + (hi - lo) * f for f in (0.15, 0.5, 0.85)]
    x = (
        np.array(np.meshgrid(*[[g[j] for g in grid] for j in range(3)], indexing="ij"))
        .reshape(3, -1)
        .T.copy()
    )
    eps = 1e-6
    offsets = np.vstack([np.zeros(3), eps * np.eye(3), -eps * np.eye(3)])  # (7, 3)

    def evaluate(pts):
        r = _residual(ch, pts[:, None, :] + offsets, swing, target)  # (S, 7, 3)
        jac = (r[:, 1:4] - r[:, 4:7]).transpose(0, 2, 1) / (2 * eps)  # (S, 3 res, 3 var)
        return r[:, 0], jac

    res, jac = evaluate(x)
    cost = np.sum(res**2, axis=-1)
    lam = np.full(len(x), 1e-2)
    active = np.ones(len(x), dtype=bool)
    stall = np.zeros(len(x), dtype=int)
    for _ in range(iterations):
        idx = np.nonzero(active)[0]
        if len(idx) == 0:
            break
        ja, ra = jac[idx], res[idx]
        jtj = ja.transpose(0, 2, 1) @ ja
        g = np.einsum("sij,si->sj", ja, ra)
        diag = np.diagonal(jtj, axis1=1, axis2=2)[:, :, None] + 1e-9
        step = -np.linalg.solve(jtj + lam[idx, None, None] * np.eye(3) * diag, g[..., None])
        x_new = np.clip(x[idx] + step[..., 0], lo, hi)
        res_new, jac_new = evaluate(x_new)
        cost_new = np.sum(res_new**2, axis=-1)
        better = cost_new < cost[idx]
        gain = (cost[idx] - cost_new) / np.maximum(cost[idx], 1e-300)
        stall[idx] = np.where(better & (gain > 0.05), 0, stall[idx] + 1)
        acc = idx[better]
        x[acc], res[acc], jac[acc], cost[acc] = (
            x_new[better],
            res_new[better],
            jac_new[better],
            cost_new[better],
        )
        lam[idx] = np.clip(np.where(better, lam[idx] * 0.3, lam[idx] * 10.0), 1e-12, 1e12)
        # done: converged, or stalled (a bounded local minimum: no more progress)
        active = (cost > 1e-26) & (stall < 5)
    return x, res


@dataclass(frozen=True)
class Envelope:
    """Working range of the bucket tip in the digging plane and its ISO 7135 figures.

    ``radius``, ``height`` [m]: closed boundary polygon of the tip's reachable region in the
    digging plane (outer coordinates, counter-clockwise, first vertex repeated at the end),
    for the joint limits of the model. ISO 7135 figures, all at the bucket tip (cutting-edge
    centre O_w):

    - ``max_reach_ground`` [m]: largest radius of the tip on the ground plane z = 0;
    - ``max_digging_depth`` [m]: largest depth of the tip below z = 0 (positive down);
    - ``max_dump_height`` [m]: ISO 7135 maximum dumping height, tip convention — the height
      above z = 0 of the bucket's cutting edge O_w when boom and arm hold the bucket pivot O5
      at its highest and the bucket is turned to dump, its chord O5 → O_w pointing straight
      down (or as near to it as the bucket limits allow), so the cutting edge is the bucket's
      lowest point. Spec sheets that quote the bucket pivot pin instead give
      ``max_pivot_height``;
    - ``max_cutting_height`` [m]: the highest point the tip reaches, bucket in any position;
    - ``max_pivot_height`` [m]: the highest point of the bucket pivot O5 (pivot convention).
    """

    radius: np.ndarray
    height: np.ndarray
    max_reach_ground: float
    max_digging_depth: float
    max_dump_height: float
    max_cutting_height: float
    max_pivot_height: float
    swing: float

    def to_dict(self) -> dict[str, float]:
        """The ISO 7135 figures with units in the keys (JSON-ready)."""
        return {
            "max_reach_ground_m": self.max_reach_ground,
            "max_digging_depth_m": self.max_digging_depth,
            "max_dump_height_m": self.max_dump_height,
            "max_cutting_height_m": self.max_cutting_height,
            "max_pivot_height_m": self.max_pivot_height,
        }


_ENVELOPES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _zoom(
    fun,
    lo,
    hi,
    n: int = 7,
    rounds: int = 40,
    start: np.ndarray | None = None,
    start_values: np.ndarray | None = None,
) -> tuple[float, np.ndarray]:
    """Maximise fun(x (m, d)) over the box [lo, hi]: best of ``start`` points (or a 25-point
    grid per axis), then grids of n points per axis zooming in on the best point."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    d = len(lo)
    if start is None:
        axes = [np.linspace(lo[k], hi[k], 25) for k in range(d)]
        start = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d)
    vals = fun(start) if start_values is None else start_values
    i = int(np.argmax(vals))
    best_f, best_x = float(vals[i]), start[i]
    if not math.isfinite(best_f):
        return best_f, best_x
    step = (hi - lo) / 24.0
    for _ in range(rounds):
        a, b = np.maximum(lo, best_x - 2 * step), np.minimum(hi, best_x + 2 * step)
        axes = [np.linspace(a[k], b[k], n) for k in range(d)]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d)
        vals = fun(pts)
        i = int(np.argmax(vals))
        if vals[i] >= best_f:
            best_f, best_x = float(vals[i]), pts[i]
        step = step / 2.0
    return best_f, best_x


def dump_limit(exc: Excavator) -> float:
    """The bucket joint limit [rad] of the dump position (the bucket opened outwards)."""
    ch = chain(exc)
    # opening the bucket turns its chord counter-clockwise relative to the arm (seen from the
    # right): the dump limit is the one with the larger relative chord angle ψ − ψ_arm.
    return float(ch.upper[3] if ch.plane_signs[2] > 0 else ch.lower[3])


def envelope(exc: Excavator, swing: float = 0.0, *, cell: float = 0.02) -> Envelope:
    """Working-range envelope of the tip in the digging plane at a swing angle [rad].

    The region is built from the planar chain's structure: arm and bucket, sampled so that the
    tip moves less than ``cell`` [m] between samples, give a set of tip points that the boom
    then turns about its pivot O3 through its whole range. Rasterised in polar coordinates
    about O3 (``cell`` [m] radially, ``cell`` at the farthest point tangentially), its outline
    is traced by marching squares, so the polygon lies within about one cell of the true
    boundary. The ISO 7135 figures (see :class:`Envelope`) are found by grid zooming on the
    chain itself, to better than 1 mm. Cached per excavator and arguments.
    """
    if not (math.isfinite(cell) and cell > 0):
        raise ValueError(f"cell must be a positive length [m], got {cell}")
    if not math.isfinite(swing):
        raise ValueError(f"swing must be a finite angle [rad], got {swing}")
    key = (float(swing), float(cell))
    per = _ENVELOPES.setdefault(exc, {})
    if key in per:
        return per[key]
    ch = chain(exc)
    lo, hi = ch.lower[1:], ch.upper[1:]

    def rz(x):
        full = np.concatenate([np.full(x.shape[:-1] + (1,), swing), x], axis=-1)
        return _outer(ch, placements(ch, full))

    st0 = placements(ch, np.array([swing, *(0.5 * (lo + hi))]))
    o3r, o3z = (float(c[0]) for c in plane_coordinates(ch, st0, st0.p[1][None]))
    poly = _outline(ch, rz, lo, hi, o3r, o3z, cell)

    axes = [np.linspace(lo[j], hi[j], 25) for j in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    z = rz(grid)[1]
    depth, _ = _zoom(lambda x: -rz(x)[1], lo, hi, start=grid, start_values=-z)
    cut_height, _ = _zoom(lambda x: rz(x)[1], lo, hi, start=grid, start_values=z)

    def pivot_height(x):
        full = np.concatenate(
            [np.full(x.shape[:-1] + (1,), swing), x, np.zeros(x.shape[:-1] + (1,))], axis=-1
        )
        return placements(ch, full).p[..., 3, 2]

    pivot, ba = _zoom(pivot_height, lo[:2], hi[:2])

    def hanging(k):  # closeness of the chord to straight down at the highest pivot pose
        x = np.concatenate([np.broadcast_to(ba, k.shape[:-1] + (2,)), k], axis=-1)
        return -np.abs(_wrap(rz(x)[2] + math.pi / 2))

    _, k_hang = _zoom(hanging, lo[2:], hi[2:])
    dump = float(rz(np.array([*ba, *k_hang]))[1])
    reach = _reach_ground(ch, swing, lo, hi, o3r, o3z, poly)
    env = Envelope(
        radius=poly[:, 0].copy(),
        height=poly[:, 1].copy(),
        max_reach_ground=float(reach),
        max_digging_depth=float(depth),
        max_dump_height=dump,
        max_cutting_height=float(cut_height),
        max_pivot_height=float(pivot),
        swing=float(swing),
    )
    per[key] = env
    return env


def _outline(ch, rz, lo, hi, o3r, o3z, cell) -> np.ndarray:
    """Closed outline (M, 2) [m] of the tip's region in the digging plane (see envelope)."""
    import contourpy

    b_ref = 0.5 * (lo[0] + hi[0])
    st = placements(ch, np.array([0.0, b_ref, 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])]))
    lever_arm = float(np.linalg.norm(st.tip - st.p[2])) + 0.5  # O4 → tip, any bucket angle
    lever_bucket = ch.tip_radius
    na = max(3, int(math.ceil((hi[1] - lo[1]) * lever_arm / cell)) + 1)
    nk = max(3, int(math.ceil((hi[2] - lo[2]) * lever_bucket / cell)) + 1)
    ak = np.stack(
        np.meshgrid(np.linspace(lo[1], hi[1], na), np.linspace(lo[2], hi[2], nk), indexing="ij"),
        axis=-1,
    ).reshape(-1, 2)
    r, z, _ = rz(np.concatenate([np.full((len(ak), 1), b_ref), ak], axis=-1))
    rho = np.hypot(r - o3r, z - o3z)
    phi = np.arctan2(z - o3z, r - o3r)
    centre = math.atan2(np.mean(np.sin(phi)), np.mean(np.cos(phi)))
    phi = _wrap(phi - centre)
    sweep = sorted([ch.plane_signs[0] * (lo[0] - b_ref), ch.plane_signs[0] * (hi[0] - b_ref)])
    dphi = cell / rho.max()
    drho = cell
    n_sweep = int(round((sweep[1] - sweep[0]) / dphi))
    phi0 = phi.min() + sweep[0] - 2 * dphi
    nphi = int(math.ceil((phi.max() - phi.min()) / dphi)) + n_sweep + 5
    nrho = int(math.ceil(rho.max() / drho)) + 4
    ip = np.floor((phi + sweep[0] - phi0) / dphi).astype(int)
    ir = np.floor(rho / drho).astype(int) + 1
    occ = np.zeros((nphi, nrho), dtype=bool)
    occ[ip, ir] = True
    occ = _close(occ)
    # the boom turns every point through the sweep: a running OR along φ over n_sweep cells
    c = np.concatenate([np.zeros((1, nrho), int), np.cumsum(occ, axis=0)], axis=0)
    shifted = np.zeros_like(c)
    shifted[n_sweep + 1 :] = c[: -(n_sweep + 1)] if n_sweep + 1 < len(c) else 0
    region = (c - shifted)[1:] > 0
    phis = phi0 + (np.arange(nphi) + 0.5) * dphi + centre
    rhos = (np.arange(nrho) - 1 + 0.5) * drho
    gen = contourpy.contour_generator(rhos, phis, region.astype(float))
    lines = gen.lines(0.5)
    line = max(lines, key=len)
    rr = o3r + line[:, 0] * np.cos(line[:, 1])
    zz = o3z + line[:, 0] * np.sin(line[:, 1])
    poly = np.column_stack([rr, zz])
    area = 0.5 * np.sum(poly[:-1, 0] * poly[1:, 1] - poly[1:, 0] * poly[:-1, 1])
    if area < 0:  # counter-clockwise in (radius, height)
        poly = poly[::-1]
    if not np.array_equal(poly[0], poly[-1]):
        poly = np.vstack([poly, poly[:1]])
    return poly


def _close(occ: np.ndarray) -> np.ndarray:
    """Binary closing with a 3 × 3 square (fills one-cell gaps between samples)."""

    def dilate(a):
        out = a.copy()
        out[1:] |= a[:-1]
        out[:-1] |= a[1:]
        b = out.copy()
        out[:, 1:] |= b[:, :-1]
        out[:, :-1] |= b[:, 1:]
        return out

    def erode(a):
        return ~dilate(~a)

    return erode(dilate(occ))


def _reach_ground(ch, swing, lo, hi, o3r, o3z, poly) -> float:
    """Largest tip radius on z = 0: for each (arm, bucket) the boom turns the tip on a circle
    about O3; take its far crossing with z = 0 where the boom angle it needs is in limits."""
    b_ref = 0.5 * (lo[0] + hi[0])
    sigma = ch.plane_signs[0]

    def reach(x):
        full = np.concatenate(
            [np.full(x.shape[:-1] + (1,), swing), np.full(x.shape[:-1] + (1,), b_ref), x], axis=-1
        )
        r, z, _ = _outer(ch, placements(ch, full))
        rho = np.hypot(r - o3r, z - o3z)
        with np.errstate(invalid="ignore"):
            phi_t = np.arcsin(np.clip(-o3z / rho, -1.0, 1.0))
        phi0 = np.arctan2(z - o3z, r - o3r)
        boom = b_ref + _wrap(phi_t - phi0) / sigma
        ok = (boom >= lo[0]) & (boom <= hi[0]) & (rho >= abs(o3z))
        return np.where(ok, o3r + rho * np.cos(phi_t), -np.inf)

    best, _ = _zoom(reach, lo[1:], hi[1:], start=None)
    if math.isfinite(best):
        return best
    # the boom limits bind: fall back on the polygon's crossings of z = 0
    r, z = poly[:, 0], poly[:, 1]
    s = np.sign(z)
    cross = np.nonzero(s[:-1] * s[1:] <= 0)[0]
    if len(cross) == 0:
        return float("nan")
    xs = [
        r[i] - z[i] * (r[i + 1] - r[i]) / (z[i + 1] - z[i]) if z[i + 1] != z[i] else r[i]
        for i in cross
    ]
    return float(max(xs))
