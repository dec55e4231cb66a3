"""Parametric excavator design → URDF (the paper's physical model, section 2).

A design is a frozen dataclass of dimensions [m], masses [kg], joint limits [rad] and joint
speed limits [rad/s]. Every segment is built from simple part shapes (boxes, cylinders, a
sphere); each part carries its share of the segment's mass, so the segment's centre of mass and
inertia tensor follow from the shapes by the parallel-axis theorem, and the same shapes are the
visual geometry. :func:`write_urdf` writes the URDF through yourdfpy.

The numbers of :data:`DEFAULT_DESIGN` (the seed paper's 16,000 kg machine with a 0.6 m³
bucket) are sourced, or marked as estimates, in ``models/README.md``.

Frames (DESIGN.md): world z up, x forward, y left, z = 0 on the ground. Boom, arm and bucket
rotate about -y, so a positive angle raises the segment (counter-clockwise seen from the right
side, x to the right and z up). Each segment frame's x axis points from its joint to the next
joint (the paper's vector s_i), so at zero angle boom, arm and bucket are in line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import yourdfpy

__all__ = [
    "DEFAULT_DESIGN",
    "DESIGNS",
    "ExcavatorDesign",
    "Part",
    "hydraulics_toml",
    "urdf_string",
    "write_hydraulics",
    "write_urdf",
]

_LATERAL_AXIS = (0.0, -1.0, 0.0)


@dataclass(frozen=True)
class Part:
    """A rigid part of a segment: a shape, its pose in the segment frame, its mass [kg].

    ``shape`` is ``"box"`` (``size`` = x, y, z lengths [m]), ``"cylinder"`` (``size`` =
    radius, length [m], axis along the part's z) or ``"sphere"`` (``size`` = radius [m]).
    ``xyz`` [m] and ``rpy`` [rad] place the part's centre in the segment frame (URDF origin).
    """

    name: str
    shape: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float]
    mass: float
    rgba: tuple[float, float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def inertia_about_centre(self) -> np.ndarray:
        """Inertia tensor [kg·m²] about the part's centre, in the part's own axes."""
        m = self.mass
        if self.shape == "box":
            a, b, c = self.size
            return np.diag([m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b)]) / 12.0
        if self.shape == "cylinder":
            r, h = self.size
            t = m * (3 * r * r + h * h) / 12.0
            return np.diag([t, t, m * r * r / 2.0])
        if self.shape == "sphere":
            (r,) = self.size
            return np.eye(3) * (2.0 / 5.0) * m * r * r
        raise ValueError(f"unknown part shape {self.shape!r}; valid: box, cylinder, sphere")

    def rotation(self) -> np.ndarray:
        """Rotation of the part's axes in the segment frame (URDF rpy convention)."""
        r, p, y = self.rpy
        rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
        ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
        rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
        return rz @ ry @ rx


def combine(parts: list[Part]) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], centre of mass [m] and inertia about it [kg·m²] of rigid parts (segment axes)."""
    mass = sum(p.mass for p in parts)
    com = sum(p.mass * np.asarray(p.xyz) for p in parts) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        rot = p.rotation()
        d = np.asarray(p.xyz) - com
        inertia += rot @ p.inertia_about_centre() @ rot.T
        inertia += p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def _plate(name, p0, p1, thickness, width, mass, rgba, y=0.0) -> Part:
    """A flat box from point p0 to p1 in the segment's x-z plane [m]."""
    (x0, z0), (x1, z1) = p0, p1
    length = math.hypot(x1 - x0, z1 - z0)
    pitch = -math.atan2(z1 - z0, x1 - x0)
    return Part(
        name,
        "box",
        (length, width, thickness),
        ((x0 + x1) / 2, y, (z0 + z1) / 2),
        mass,
        rgba,
        (0.0, pitch, 0.0),
    )


_YELLOW = (0.95, 0.72, 0.05, 1.0)
_DARK = (0.18, 0.18, 0.2, 1.0)
_STEEL = (0.55, 0.55, 0.58, 1.0)
_GLASS = (0.35, 0.55, 0.7, 1.0)
_RED = (0.7, 0.1, 0.1, 1.0)


@dataclass(frozen=True)
class ExcavatorDesign:
    """Dimensions [m], masses [kg], limits [rad] and speeds [rad/s] of a backhoe excavator.

    Defaults are the 16,000 kg, 0.6 m³ machine of the seed paper; ``models/README.md`` gives
    the source or the estimate behind each number. Angles are joint coordinates: boom relative
    to the platform (0 = boom chord horizontal), arm relative to the boom chord, bucket
    relative to the arm (0 = in line), all positive upward (about -y).
    """

    name: str = "excavator_16t"

    # segment 1: undercarriage (support), frame on the ground at the swing axis
    track_length: float = 3.75  # overall track length [m]
    track_gauge: float = 1.99  # distance between track centres [m]
    shoe_width: float = 0.60  # track shoe width [m]
    track_height: float = 0.85  # [m]
    track_mass: float = 2150.0  # each track, with frame, rollers, shoes [kg]
    carbody_mass: float = 2055.0  # centre frame [kg]
    swing_ring_mass: float = 300.0  # slewing ring, lower race [kg]
    swing_height: float = 1.00  # swing bearing top above the ground [m]

    # segment 2: upper structure, frame on the swing axis at swing_height
    platform_mass: float = 1600.0  # revolving frame [kg]
    counterweight_mass: float = 3000.0
    counterweight_x: float = -2.17  # counterweight centre [m] (tail radius ≈ -x + 0.3)
    engine_mass: float = 1050.0  # engine, pumps, cooling [kg]
    tank_mass: float = 450.0  # fuel and hydraulic tanks, filled [kg]
    cab_mass: float = 700.0
    operator_mass: float = 75.0  # ISO 7135 operator [kg]
    boom_foot: tuple[float, float] = (0.20, 0.90)  # boom pivot O3 (x, z) in the upper frame [m]

    # segment 3: boom (mono boom, bent); the chord runs from O3 to the arm pivot O4
    boom_length: float = 5.00  # O3 → O4 [m]
    boom_knee: tuple[float, float] = (2.30, 0.70)  # bend point (x, z) in the boom frame [m]
    boom_mass: float = 1250.0  # incl. boom and arm cylinders, lumped [kg]

    # segment 4: arm (stick), O4 → bucket pivot O5
    arm_length: float = 2.80  # [m]
    arm_tail: float = 0.75  # knuckle behind O4, arm-cylinder lever [m]
    arm_mass: float = 680.0  # incl. bucket cylinder and linkage, lumped [kg]

    # segment 5: bucket, O5 → cutting-edge centre O_w
    bucket_tip_radius: float = 1.30  # O5 → O_w [m]
    bucket_width: float = 1.00  # outer width = cut width b [m]
    bucket_depth: float = 0.62  # back plate offset from the O5–O_w chord [m]
    bucket_capacity: float = 0.60  # ISO 7451 heaped capacity [m³]
    bucket_mass: float = 540.0  # [kg]

    # joint limits [rad] and speed limits [rad/s]
    boom_limits: tuple[float, float] = (-0.95, 1.05)
    arm_limits: tuple[float, float] = (-2.70, -0.55)
    bucket_limits: tuple[float, float] = (-2.55, 0.65)
    swing_speed: float = 1.15  # 11 rpm
    boom_speed: float = 0.70
    arm_speed: float = 0.80
    bucket_speed: float = 1.30
    # URDF <limit effort>: the drives' rated moments [N·m] (estimates, see models/README.md)
    swing_effort: float = 45.0e3
    boom_effort: float = 450.0e3
    arm_effort: float = 200.0e3
    bucket_effort: float = 120.0e3

    # hydraulic cylinder mounting points (x, z) [m], each in the frame of the segment named
    # (tuned so that every stroke spans its joint range without a dead centre: models/README.md)
    boom_cyl_base: tuple[float, float] = (0.42, 0.24)  # upper
    boom_cyl_rod: tuple[float, float] = (2.24, 0.24)  # boom
    arm_cyl_base: tuple[float, float] = (2.72, 0.83)  # boom
    arm_cyl_rod: tuple[float, float] = (-0.72, 0.11)  # arm
    bucket_cyl_base: tuple[float, float] = (0.35, 0.60)  # arm
    bucket_rocker_pin: tuple[float, float] = (2.275, -0.05)  # arm: rocker pivot on the arm
    bucket_link_pin: tuple[float, float] = (-0.245, 0.425)  # bucket: H-link pin on the bucket
    bucket_rocker_length: float = 0.58  # rocker pivot → cylinder rod pin [m]
    bucket_link_length: float = 0.59  # cylinder rod pin → H-link pin on the bucket [m]

    # hydraulic drives, written to the sidecar <name>.hydraulics.toml (estimates, README)
    # cylinders: count, bore, rod diameter [m], retracted length pin to pin [m], stroke [m]
    boom_cyl: tuple[int, float, float, float, float] = (2, 0.105, 0.075, 1.62, 1.20)
    arm_cyl: tuple[int, float, float, float, float] = (1, 0.125, 0.090, 1.75, 1.30)
    bucket_cyl: tuple[int, float, float, float, float] = (1, 0.105, 0.075, 1.45, 1.06)
    relief_pressure: float = 32.0e6  # implement circuits [Pa]
    swing_motor_displacement: float = 80e-6  # [m³/rev]
    swing_gear_ratio: float = 140.0  # motor turns per turn of the upper structure
    swing_motor_efficiency: tuple[float, float] = (0.90, 0.95)  # mechanical, volumetric
    swing_relief_pressure: float = 27.0e6  # [Pa]
    pump_max_flow: float = 4.667e-3  # both pumps together [m³/s] (≈ 280 L/min)
    pump_efficiency: float = 0.85  # overall, hydraulic power / shaft power
    tumbler_distance: float = 3.00  # idler to sprocket centres [m] (tipping lines)
    track_friction: float = 0.50  # track–ground friction coefficient [-]

    extra_parts: dict[str, tuple[Part, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for f in self.__dataclass_fields__:
            v = getattr(self, f)
            if isinstance(v, float) and not math.isfinite(v):
                raise ValueError(f"design field {f} = {v} is not finite")
        for f in (
            "track_mass",
            "carbody_mass",
            "platform_mass",
            "counterweight_mass",
            "engine_mass",
            "cab_mass",
            "boom_mass",
            "arm_mass",
            "bucket_mass",
            "boom_length",
            "arm_length",
            "bucket_tip_radius",
            "bucket_width",
        ):
            if getattr(self, f) <= 0:
                raise ValueError(f"design field {f} = {getattr(self, f)} must be > 0")
        for f in ("boom_limits", "arm_limits", "bucket_limits"):
            lo, hi = getattr(self, f)
            if not lo < hi:
                raise ValueError(f"design field {f} = {(lo, hi)}: lower must be < upper")

    def replace(self, **changes) -> ExcavatorDesign:
        """A copy with some fields changed (the dataclass is frozen)."""
        return replace(self, **changes)

    @property
    def total_mass(self) -> float:
        """Operating mass [kg]: the sum of every segment's parts."""
        return sum(p.mass for parts in self.segment_parts().values() for p in parts)

    # -- part shapes of each segment, in its own frame ---------------------------------------
    def segment_parts(self) -> dict[str, list[Part]]:
        """The parts of every moving link, keyed by URDF link name."""
        parts = {
            "undercarriage": self._undercarriage(),
            "upper": self._upper(),
            "boom_link": self._boom(),
            "arm_link": self._arm(),
            "bucket_link": self._bucket(),
        }
        for link, extra in self.extra_parts.items():
            parts[link] = parts[link] + list(extra)
        return parts

    def _undercarriage(self) -> list[Part]:
        h, g = self.track_height, self.track_gauge / 2
        return [
            Part(
                "track_left",
                "box",
                (self.track_length, self.shoe_width, h),
                (0.0, g, h / 2),
                self.track_mass,
                _DARK,
            ),
            Part(
                "track_right",
                "box",
                (self.track_length, self.shoe_width, h),
                (0.0, -g, h / 2),
                self.track_mass,
                _DARK,
            ),
            Part(
                "carbody",
                "box",
                (1.6, 2 * g - self.shoe_width, 0.5),
                (0.0, 0.0, 0.62),
                self.carbody_mass,
                _DARK,
            ),
            Part(
                "swing_ring",
                "cylinder",
                (0.60, self.swing_height - 0.87),
                (0.0, 0.0, (self.swing_height + 0.87) / 2),
                self.swing_ring_mass,
                _STEEL,
            ),
        ]

    def _upper(self) -> list[Part]:
        cw = self.counterweight_x
        fx, fz = self.boom_foot
        return [
            Part(
                "platform",
                "box",
                (3.3, 2.50, 0.30),
                (-0.55, 0.0, 0.15),
                self.platform_mass,
                _YELLOW,
            ),
            Part(
                "counterweight",
                "box",
                (0.60, 2.50, 1.00),
                (cw, 0.0, 0.60),
                self.counterweight_mass,
                _DARK,
            ),
            Part(
                "engine_hood",
                "box",
                (1.30, 2.40, 0.85),
                (cw + 0.95, 0.0, 0.72),
                self.engine_mass,
                _YELLOW,
            ),
            Part("tank", "box", (0.90, 0.80, 0.85), (0.55, -0.80, 0.72), self.tank_mass, _YELLOW),
            Part("cab", "box", (1.00, 0.95, 1.55), (0.40, 0.75, 1.07), self.cab_mass, _GLASS),
            Part("operator", "sphere", (0.30,), (0.30, 0.75, 0.85), self.operator_mass, _RED),
            Part("boom_bracket", "box", (0.45, 0.40, fz), (fx, 0.0, fz / 2), 0.0, _YELLOW),
        ]

    def _boom(self) -> list[Part]:
        kx, kz = self.boom_knee
        l1, l2 = math.hypot(kx, kz), math.hypot(self.boom_length - kx, kz)
        m1 = self.boom_mass * l1 / (l1 + l2)
        return [
            _plate("boom_lower", (0.0, 0.0), (kx, kz), 0.50, 0.40, m1, _YELLOW),
            _plate(
                "boom_upper",
                (kx, kz),
                (self.boom_length, 0.0),
                0.45,
                0.38,
                self.boom_mass - m1,
                _YELLOW,
            ),
        ]

    def _arm(self) -> list[Part]:
        t, la = self.arm_tail, self.arm_length
        return [
            _plate("arm_beam", (-t, 0.10), (la, 0.0), 0.38, 0.32, 0.85 * self.arm_mass, _YELLOW),
            _plate(
                "arm_knuckle", (-t, 0.10), (0.15, 0.30), 0.25, 0.34, 0.15 * self.arm_mass, _YELLOW
            ),
        ]

    def bucket_profile(self) -> list[tuple[float, float]]:
        """Cross-section of the bucket shell (x, z) [m] in the bucket frame, pivot to edge."""
        r, d = self.bucket_tip_radius, self.bucket_depth
        return [(0.0, 0.0), (0.10, 0.30), (0.42 * r, d), (0.85 * r, 0.72 * d), (r, 0.0)]

    def payload_centroid(self) -> tuple[float, float]:
        """Centroid (x, z) [m] of the soil in a full bucket: the shell's cross-section area."""
        pts = np.array(self.bucket_profile())
        x, z = pts[:, 0], pts[:, 1]
        cross = x * np.roll(z, -1) - np.roll(x, -1) * z
        area = cross.sum() / 2
        cx = ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
        cz = ((z + np.roll(z, -1)) * cross).sum() / (6 * area)
        return float(cx), float(cz)

    def _bucket(self) -> list[Part]:
        prof = self.bucket_profile()
        w = self.bucket_width
        lengths = [math.dist(a, b) for a, b in zip(prof[:-1], prof[1:], strict=True)]
        shell = 0.7 * self.bucket_mass
        parts = [
            _plate(f"bucket_shell_{i}", a, b, 0.03, w, shell * li / sum(lengths), _YELLOW)
            for i, (a, b, li) in enumerate(zip(prof[:-1], prof[1:], lengths, strict=True))
        ]
        cx, cz = self.payload_centroid()
        side = (0.2 * self.bucket_mass) / 2
        for sign, nm in ((1, "left"), (-1, "right")):
            parts.append(
                Part(
                    f"bucket_side_{nm}",
                    "box",
                    (0.9 * self.bucket_tip_radius, 0.02, 0.8 * self.bucket_depth),
                    (cx, sign * (w / 2 - 0.01), cz),
                    side,
                    _YELLOW,
                )
            )
        parts.append(
            Part(
                "cutting_edge",
                "box",
                (0.12, w, 0.04),
                (self.bucket_tip_radius - 0.06, 0.0, 0.02),
                0.1 * self.bucket_mass,
                _STEEL,
            )
        )
        return parts

    # -- joints and fixed frames ---------------------------------------------------------------
    def fixed_frames(self) -> dict[str, tuple[str, tuple[float, float, float]]]:
        """Fixed frames: name → (parent link, position [m] in the parent frame)."""
        cx, cz = self.payload_centroid()

        def xz(p):
            return (p[0], 0.0, p[1])

        return {
            "bucket_tip": ("bucket_link", (self.bucket_tip_radius, 0.0, 0.0)),
            "bucket_payload": ("bucket_link", (cx, 0.0, cz)),
            "boom_cyl_base": ("upper", xz(self.boom_cyl_base)),
            "boom_cyl_rod": ("boom_link", xz(self.boom_cyl_rod)),
            "arm_cyl_base": ("boom_link", xz(self.arm_cyl_base)),
            "arm_cyl_rod": ("arm_link", xz(self.arm_cyl_rod)),
            "bucket_cyl_base": ("arm_link", xz(self.bucket_cyl_base)),
            "bucket_rocker_pin": ("arm_link", xz(self.bucket_rocker_pin)),
            "bucket_link_pin": ("bucket_link", xz(self.bucket_link_pin)),
        }

    def joints(self) -> list[dict]:
        """Moving joints: name, type, parent, child, origin xyz [m], axis, limits."""
        fx, fz = self.boom_foot
        return [
            dict(
                name="swing",
                parent="undercarriage",
                child="upper",
                xyz=(0.0, 0.0, self.swing_height),
                axis=(0.0, 0.0, 1.0),
                limits=(-math.pi, math.pi),
                speed=self.swing_speed,
                effort=self.swing_effort,
            ),
            dict(
                name="boom",
                parent="upper",
                child="boom_link",
                xyz=(fx, 0.0, fz),
                axis=_LATERAL_AXIS,
                limits=self.boom_limits,
                speed=self.boom_speed,
                effort=self.boom_effort,
            ),
            dict(
                name="arm",
                parent="boom_link",
                child="arm_link",
                xyz=(self.boom_length, 0.0, 0.0),
                axis=_LATERAL_AXIS,
                limits=self.arm_limits,
                speed=self.arm_speed,
                effort=self.arm_effort,
            ),
            dict(
                name="bucket",
                parent="arm_link",
                child="bucket_link",
                xyz=(self.arm_length, 0.0, 0.0),
                axis=_LATERAL_AXIS,
                limits=self.bucket_limits,
                speed=self.bucket_speed,
                effort=self.bucket_effort,
            ),
        ]


DEFAULT_DESIGN = ExcavatorDesign()


def _origin(xyz, rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = Part("", "sphere", (0.0,), (0, 0, 0), 0.0, _DARK, tuple(rpy)).rotation()
    t[:3, 3] = xyz
    return t


def _round(x, nd=6):
    return np.round(np.asarray(x, dtype=float), nd) + 0.0  # + 0.0 turns -0.0 into 0.0


def _link(name: str, parts: list[Part]) -> yourdfpy.Link:
    mass, com, inertia = combine(parts)
    visuals, collisions = [], []
    for p in parts:
        if p.shape == "box":
            geom = yourdfpy.Geometry(box=yourdfpy.Box(size=_round(p.size, 4)))
        elif p.shape == "cylinder":
            geom = yourdfpy.Geometry(
                cylinder=yourdfpy.Cylinder(radius=round(p.size[0], 4), length=round(p.size[1], 4))
            )
        else:
            geom = yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=round(p.size[0], 4)))
        origin = _origin(_round(p.xyz, 4), _round(p.rpy, 6))
        visuals.append(
            yourdfpy.Visual(
                name=p.name,
                origin=origin,
                geometry=geom,
                material=yourdfpy.Material(
                    name=f"{name}_{p.name}", color=yourdfpy.Color(rgba=np.array(p.rgba))
                ),
            )
        )
    inertial = yourdfpy.Inertial(
        origin=_origin(_round(com)), mass=round(mass, 4), inertia=_round(inertia, 4)
    )
    return yourdfpy.Link(name=name, inertial=inertial, visuals=visuals, collisions=collisions)


def robot(design: ExcavatorDesign = DEFAULT_DESIGN) -> yourdfpy.Robot:
    """The yourdfpy robot of a design: the design card of DESIGN.md."""
    parts = design.segment_parts()
    links = [yourdfpy.Link(name="ground")] + [_link(n, p) for n, p in parts.items()]
    joints = [
        yourdfpy.Joint(
            name="zero_joint",
            type="floating",
            parent="ground",
            child="undercarriage",
            origin=np.eye(4),
        )
    ]
    for j in design.joints():
        lo, hi = j["limits"]
        jtype = "revolute"
        joints.append(
            yourdfpy.Joint(
                name=j["name"],
                type=jtype,
                parent=j["parent"],
                child=j["child"],
                origin=_origin(_round(j["xyz"])),
                axis=np.array(j["axis"]),
                limit=yourdfpy.Limit(
                    effort=j["effort"], velocity=j["speed"], lower=round(lo, 6), upper=round(hi, 6)
                ),
            )
        )
    for name, (parent, xyz) in design.fixed_frames().items():
        links.append(yourdfpy.Link(name=name))
        joints.append(
            yourdfpy.Joint(
                name=f"{name}_joint",
                type="fixed",
                parent=parent,
                child=name,
                origin=_origin(_round(xyz)),
            )
        )
    return yourdfpy.Robot(name=design.name, links=links, joints=joints)


def urdf_string(design: ExcavatorDesign = DEFAULT_DESIGN) -> str:
    """The URDF text of a design (deterministic: same design, same bytes)."""
    urdf = yourdfpy.URDF(robot=robot(design), build_scene_graph=False, load_meshes=False)
    text = urdf.write_xml_string()
    if isinstance(text, bytes):
        text = text.decode()
    header = (
        f"<!-- Generated by excavator_pin.model.design from ExcavatorDesign(name={design.name!r})"
        f"; total mass {design.total_mass:.1f} kg. Do not edit: regenerate with "
        f"`python -m excavator_pin.model.design`. -->\n"
    )
    root = ElementTree.fromstring(text.encode())
    ElementTree.indent(root, space="  ")
    body = ElementTree.tostring(root, encoding="unicode")
    body = re.sub(r"(?<![\d.])-0\.0(?![\d.])", "0.0", body)  # yourdfpy writes -0.0 pitches
    return '<?xml version="1.0" encoding="utf-8"?>\n' + header + body + "\n"


def write_urdf(path: str | Path, design: ExcavatorDesign = DEFAULT_DESIGN) -> Path:
    """Write the design's URDF to ``path``; returns the path."""
    path = Path(path)
    path.write_text(urdf_string(design))
    return path


def _g(x: float) -> str:
    return repr(float(x))


def hydraulics_toml(design: ExcavatorDesign = DEFAULT_DESIGN) -> str:
    """The hydraulic sidecar (``<name>.hydraulics.toml``) of a design: cylinders on the URDF's
    mounting frames, swing drive, pump, undercarriage footprint. SI units throughout."""
    lines = [
        f"# Hydraulic drives and footprint of {design.name}.urdf (excavator_pin sidecar, "
        f"format 1).",
        "# Generated by excavator_pin.model.design; regenerate with "
        "`python -m excavator_pin.model.design`.",
        "# SI units: m, m², m³, Pa, m³/s. Numbers are estimates: see models/README.md.",
        "format = 1",
        "",
        "[footprint]  # undercarriage frame: x forward, y left",
        f"track_length = {_g(design.track_length)}      # overall track length [m]",
        f"tumbler_distance = {_g(design.tumbler_distance)}  # idler to sprocket centres: "
        f"front/rear tipping lines [m]",
        f"track_gauge = {_g(design.track_gauge)}       # track centre to centre: side tipping "
        f"lines [m]",
        f"shoe_width = {_g(design.shoe_width)}        # [m]",
        f"friction = {_g(design.track_friction)}          # track-ground friction coefficient "
        f"(ISO 6015 slipping limit) [-]",
        "",
        "[pump]",
        f"max_flow = {_g(design.pump_max_flow)}  # all main pumps together [m³/s]",
        f"efficiency = {_g(design.pump_efficiency)}  # overall: hydraulic power / shaft power [-]",
        "",
        "[swing]",
        f"displacement = {_g(design.swing_motor_displacement)}  # motor [m³/rev]",
        f"gear_ratio = {_g(design.swing_gear_ratio)}  # motor turns per turn of the upper "
        f"structure [-]",
        f"mechanical_efficiency = {_g(design.swing_motor_efficiency[0])}",
        f"volumetric_efficiency = {_g(design.swing_motor_efficiency[1])}",
        f"relief_pressure = {_g(design.swing_relief_pressure)}  # [Pa]",
    ]
    cyls = {
        "boom": (design.boom_cyl, "boom_cyl_base", "boom_cyl_rod"),
        "arm": (design.arm_cyl, "arm_cyl_base", "arm_cyl_rod"),
        "bucket": (design.bucket_cyl, "bucket_cyl_base", None),
    }
    for role, ((count, bore, rod, retracted, stroke), base, rod_frame) in cyls.items():
        lines += ["", f"[cylinders.{role}]", f'base_frame = "{base}"']
        if rod_frame:
            lines.append(f'rod_frame = "{rod_frame}"')
        lines += [
            f"count = {int(count)}  # identical cylinders in parallel",
            f"bore = {_g(bore)}  # [m]",
            f"rod_diameter = {_g(rod)}  # [m]",
            f"retracted_length = {_g(retracted)}  # pin to pin, fully retracted [m]",
            f"stroke = {_g(stroke)}  # [m]",
            f"relief_pressure = {_g(design.relief_pressure)}  # [Pa]",
        ]
    lines += [
        "",
        "[cylinders.bucket.linkage]  # the rod drives the common pin C of rocker and H-link",
        'rocker_pin_frame = "bucket_rocker_pin"  # rocker pivot P, on the arm',
        'link_pin_frame = "bucket_link_pin"  # H-link pin D, on the bucket',
        f"rocker_length = {_g(design.bucket_rocker_length)}  # |C - P| [m]",
        f"link_length = {_g(design.bucket_link_length)}  # |C - D| [m]",
        "assembly = 1  # closure branch: sign of ((D - P) x (C - P)) . bucket axis",
    ]
    return "\n".join(lines) + "\n"


def write_hydraulics(path: str | Path, design: ExcavatorDesign = DEFAULT_DESIGN) -> Path:
    """Write the design's hydraulic sidecar to ``path``; returns the path."""
    path = Path(path)
    path.write_text(hydraulics_toml(design))
    return path


#: Every design shipped as a URDF in ``models/``: file stem → design.
DESIGNS: dict[str, ExcavatorDesign] = {
    "excavator_16t": DEFAULT_DESIGN,
    # the same machine with a 0.5 m longer arm (estimates: models/README.md)
    "excavator_16t_long_arm": DEFAULT_DESIGN.replace(
        name="excavator_16t_long_arm",
        arm_length=3.30,
        arm_mass=800.0,
        bucket_rocker_pin=(2.775, -0.05),
        bucket_cyl_base=(0.85, 0.60),
    ),
}


def main(argv: list[str] | None = None) -> None:
    """Regenerate ``models/*.urdf`` (and the packaged default) from :data:`DESIGNS`."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m excavator_pin.model.design",
        description="Regenerate the shipped URDFs from the designs.",
    )
    parser.add_argument("--models", default="models", help="folder for the URDFs [models]")
    args = parser.parse_args(argv)
    out = Path(args.models)
    out.mkdir(parents=True, exist_ok=True)
    for stem, design in DESIGNS.items():
        print(write_urdf(out / f"{stem}.urdf", design))
        print(write_hydraulics(out / f"{stem}.hydraulics.toml", design))
    data = Path(__file__).parents[1] / "data"
    print(write_urdf(data / "excavator_16t.urdf", DEFAULT_DESIGN))
    print(write_hydraulics(data / "excavator_16t.hydraulics.toml", DEFAULT_DESIGN))


if __name__ == "__main__":
    main()
