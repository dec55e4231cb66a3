"""The paper's Newton–Euler recursion, eqs. (2)–(10), written from the paper in plain numpy.

Independent of Pinocchio on purpose: the chain is read from the URDF's XML (joint origins, axes,
link inertials) and the recursion runs in the absolute frame OXYZ, segment by segment, exactly
as the paper writes it. Used by the tests as the reference the package's moments must match.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.etree import ElementTree

import numpy as np

G = np.array([0.0, 0.0, -9.81])


def rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _rodrigues(axis, angle) -> np.ndarray:
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def _vec(text, default="0 0 0"):
    return np.array([float(x) for x in (text or default).split()])


@dataclass
class Seg:
    """Segment L_i: joint placement in the parent's frame, axis e_i, COM t_i, m_i, J_i."""

    joint: str
    origin_R: np.ndarray
    origin_p: np.ndarray
    axis: np.ndarray
    t: np.ndarray
    m: float
    J: np.ndarray


def read_chain(urdf_path, joint_names, tip_link):
    """Segments 1..n (segment 1 = the undercarriage, child of the floating joint) and O_w."""
    root = ElementTree.parse(urdf_path).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    links = {lk.get("name"): lk for lk in root.iter("link")}
    by_child = {j.find("child").get("link"): j for j in root.iter("joint")}

    def inertial(link_name):
        el = links[link_name].find("inertial")
        o = el.find("origin")
        R = rpy_matrix(_vec(o.get("rpy") if o is not None else None))
        t = _vec(o.get("xyz") if o is not None else None)
        g = {
            k: float(el.find("inertia").get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        }
        J = np.array(
            [
                [g["ixx"], g["ixy"], g["ixz"]],
                [g["ixy"], g["iyy"], g["iyz"]],
                [g["ixz"], g["iyz"], g["izz"]],
            ]
        )
        return t, float(el.find("mass").get("value")), R @ J @ R.T

    floating = next(j for j in joints.values() if j.get("type") == "floating")
    base_link = floating.find("child").get("link")
    t, m, J = inertial(base_link)
    segs = [Seg("zero", np.eye(3), np.zeros(3), np.zeros(3), t, m, J)]
    for name in joint_names:
        j = joints[name]
        o = j.find("origin")
        child = j.find("child").get("link")
        t, m, J = inertial(child)
        segs.append(
            Seg(
                name,
                rpy_matrix(_vec(o.get("rpy") if o is not None else None)),
                _vec(o.get("xyz") if o is not None else None),
                _vec(j.find("axis").get("xyz")),
                t,
                m,
                J,
            )
        )
    # O_w: the tip link's placement in the last segment's frame (through fixed joints)
    R, p = np.eye(3), np.zeros(3)
    link = tip_link
    last_child = joints[joint_names[-1]].find("child").get("link")
    while link != last_child:
        j = by_child[link]
        o = j.find("origin")
        Rj, pj = (
            rpy_matrix(_vec(o.get("rpy") if o is not None else None)),
            _vec(o.get("xyz") if o is not None else None),
        )
        R, p = Rj @ R, Rj @ p + pj
        link = j.find("parent").get("link")
    return segs, p


def newton_euler(segs, tip, theta, dtheta, ddtheta, W=None, Mw=None):
    """Driving moments M_p,i (eq. 11a) and the zero-joint reaction, support fixed.

    theta, dtheta, ddtheta: joint angles [rad], speeds [rad/s], accelerations [rad/s²] of
    segments 2..n. W, Mw: force [N] and moment [N·m] of the soil on the bucket at O_w, world
    axes. Returns (M_p of joints 2..n, F_r1, M_r1 about the world origin), every vector in OXYZ.
    """
    n = len(segs)
    A = [np.eye(3)] * n  # A_i0: local → absolute (eq. 2)
    r = [np.zeros(3)] * n  # r_i: joint centres (eq. 3)
    e = [np.zeros(3)] * n
    for i in range(1, n):
        s = segs[i]
        Ri = A[i - 1] @ s.origin_R
        e[i] = Ri @ s.axis / np.linalg.norm(s.axis)
        A[i] = Ri @ _rodrigues(s.axis, theta[i - 1])
        r[i] = r[i - 1] + A[i - 1] @ s.origin_p
    rw = r[n - 1] + A[n - 1] @ tip
    rt = [r[i] + A[i] @ segs[i].t for i in range(n)]

    # kinematics, eqs. (4)–(7), in OXYZ; w_0 = -g puts gravity in the inertial forces
    om = [np.zeros(3)] * n
    ep = [np.zeros(3)] * n
    for i in range(1, n):
        om[i] = om[i - 1] + dtheta[i - 1] * e[i]
        ep[i] = ep[i - 1] + ddtheta[i - 1] * e[i] + np.cross(om[i - 1], dtheta[i - 1] * e[i])
    wc = [np.zeros(3)] * n  # COM accelerations
    wo = -G  # acceleration of joint O_1 (support fixed, gravity as -g)
    for i in range(n):
        if i > 0:  # acceleration of joint O_i from O_{i-1}
            d = r[i] - r[i - 1]
            wo = wo + np.cross(ep[i - 1], d) + np.cross(om[i - 1], np.cross(om[i - 1], d))
        d = rt[i] - r[i]
        wc[i] = wo + np.cross(ep[i], d) + np.cross(om[i], np.cross(om[i], d))

    # inertial force and moment, eqs. (8)–(9) (J_i to OXYZ: A J A^T)
    Fu = [-segs[i].m * wc[i] for i in range(n)]
    Mu = []
    for i in range(n):
        J = A[i] @ segs[i].J @ A[i].T
        Mu.append(-(J @ ep[i] + np.cross(om[i], J @ om[i])))

    # equilibrium of each separated segment, eq. (10), from the bucket down; F_n+1 = W
    W = np.zeros(3) if W is None else np.asarray(W, float)
    Mw = np.zeros(3) if Mw is None else np.asarray(Mw, float)
    F_next, M_next, r_next = -W, -Mw, rw
    Mp = np.zeros(n - 1)
    for i in range(n - 1, -1, -1):
        F = F_next - Fu[i]
        M = M_next + np.cross(r_next - r[i], F_next) - np.cross(rt[i] - r[i], Fu[i]) - Mu[i]
        if i > 0:
            Mp[i - 1] = e[i] @ M  # eq. (11a): M_p,i = (e_i, M_r,i)
        F_next, M_next, r_next = F, M, r[i]
    return Mp, F_next, M_next
