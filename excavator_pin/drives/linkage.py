"""Cylinder geometry: length L(θ) and lever dL/dθ of a cylinder across one revolute joint.

Two kinds, both exact and vectorised over the joint angle θ [rad]:

- :class:`DirectCylinder` (boom, arm): the base pin is fixed to the joint's parent side, the
  rod pin to its child side. In the joint's frame at θ = 0 (fixed to the parent),
  ``L(θ) = |R(a, θ)·b − c|`` and ``dL/dθ = (R·b − c)·(a × R·b) / L``.
- :class:`FourBarCylinder` (bucket): the cylinder drives the rod pin C shared by a rocker
  (pivot P on the parent) and an H-link (to the pin D on the child). C is the intersection of
  the circles |C − P| = rocker and |C − D(θ)| = link in the plane normal to the joint axis;
  its velocity follows from differentiating the two closure equations,
  ``(C − P)·Ċ = 0`` and ``(C − D)·(Ċ − Ḋ) = 0``, so dL/dθ is exact, not a finite difference.

By virtual work a cylinder force F [N] (positive = pushing, i.e. extending) gives the joint
moment ``M = F·dL/dθ`` [N·m]; conversely ``F = M / (dL/dθ)``. Where a four-bar cannot close,
L and dL/dθ are NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CylinderGeometry", "DirectCylinder", "FourBarCylinder"]


def _rotate(axis: np.ndarray, v: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Rodrigues: v (3,) rotated about the unit ``axis`` by each θ → (N, 3)."""
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    par = axis * (axis @ v)
    return par + c * (v - par) + s * np.cross(axis, v)


@dataclass(frozen=True)
class CylinderGeometry:
    """L(θ) and dL/dθ for an array of joint angles; subclasses give the mechanism."""

    axis: np.ndarray  # unit joint axis in the joint frame

    def length(self, theta) -> tuple[np.ndarray, np.ndarray]:
        """Pin-to-pin length L [m] and lever dL/dθ [m/rad] at joint angles θ [rad]."""
        raise NotImplementedError


@dataclass(frozen=True)
class DirectCylinder(CylinderGeometry):
    """A cylinder from ``base`` (parent side) to ``rod`` (child side), joint-frame points [m].

    ``base`` is expressed in the joint frame at θ = 0 (it is fixed there), ``rod`` in the
    child joint's frame (it turns with θ).
    """

    base: np.ndarray
    rod: np.ndarray

    def length(self, theta) -> tuple[np.ndarray, np.ndarray]:
        theta = np.asarray(theta, dtype=float)
        shape = theta.shape
        rb = _rotate(self.axis, self.rod, theta.ravel())
        d = rb - self.base
        L = np.linalg.norm(d, axis=1)
        dL = np.einsum("ij,ij->i", d, np.cross(self.axis, rb)) / L
        return L.reshape(shape), dL.reshape(shape)


@dataclass(frozen=True)
class FourBarCylinder(CylinderGeometry):
    """A cylinder from ``base`` to the rocker/H-link pin C of a four-bar (bucket linkage).

    ``base`` and ``rocker_pin`` are fixed to the parent (joint frame at θ = 0), ``link_pin``
    to the child (child joint frame) [m]; ``rocker`` |C − P| and ``link`` |C − D| are the
    link lengths [m]. ``assembly`` (+1 or −1) picks the closure branch: the sign of
    ((D − P) × (C − P))·axis.
    """

    base: np.ndarray
    rocker_pin: np.ndarray
    link_pin: np.ndarray
    rocker: float
    link: float
    assembly: int

    def _basis(self) -> tuple[np.ndarray, np.ndarray]:
        a = self.axis
        helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        u1 = helper - a * (a @ helper)
        u1 /= np.linalg.norm(u1)
        return u1, np.cross(a, u1)

    def planar(self, p: np.ndarray) -> np.ndarray:
        """Coordinates (…, 2) [m] of 3-D joint-frame points in the plane normal to the axis."""
        u1, u2 = self._basis()
        return np.stack([p @ u1, p @ u2], axis=-1)

    def pins(self, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Planar positions (N, 2) of D and C, and the rocker's rate dφ_rocker/dθ (N,)."""
        theta = np.asarray(theta, dtype=float).ravel()
        P = self.planar(self.rocker_pin)
        d0 = self.planar(self.link_pin)
        c, s = np.cos(theta), np.sin(theta)
        D = np.stack([c * d0[0] - s * d0[1], s * d0[0] + c * d0[1]], axis=1)
        PD = D - P
        dist = np.linalg.norm(PD, axis=1)
        x = (dist**2 + self.rocker**2 - self.link**2) / (2 * dist)
        with np.errstate(invalid="ignore"):
            h = np.sqrt(self.rocker**2 - x**2)  # NaN where the four-bar cannot close
        u = PD / dist[:, None]
        n = np.stack([-u[:, 1], u[:, 0]], axis=1)
        C = P + x[:, None] * u + self.assembly * h[:, None] * n
        CP, CD = C - P, C - D
        det = CP[:, 0] * CD[:, 1] - CP[:, 1] * CD[:, 0]
        Ddot = np.stack([-D[:, 1], D[:, 0]], axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            omega = np.einsum("ij,ij->i", CD, Ddot) / det
        return D, C, omega

    def transmission_angle(self, theta) -> np.ndarray:
        """Angle between rocker and H-link at C [rad], in [0, π/2]; 0 is a toggle (dead centre)."""
        theta = np.asarray(theta, dtype=float)
        D, C, _ = self.pins(theta)
        P = self.planar(self.rocker_pin)
        CP, CD = C - P, C - D
        cross = np.abs(CP[:, 0] * CD[:, 1] - CP[:, 1] * CD[:, 0])
        return np.arcsin(np.clip(cross / (self.rocker * self.link), 0.0, 1.0)).reshape(theta.shape)

    def length(self, theta) -> tuple[np.ndarray, np.ndarray]:
        theta = np.asarray(theta, dtype=float)
        shape = theta.shape
        _, C, omega = self.pins(theta)
        P = self.planar(self.rocker_pin)
        B = self.planar(self.base)
        off = float(self.axis @ (self.rocker_pin - self.base))  # out-of-plane offset [m]
        CB = C - B
        L = np.sqrt(np.einsum("ij,ij->i", CB, CB) + off * off)
        CP = C - P
        Cdot = omega[:, None] * np.stack([-CP[:, 1], CP[:, 0]], axis=1)
        dL = np.einsum("ij,ij->i", CB, Cdot) / L
        return L.reshape(shape), dL.reshape(shape)
