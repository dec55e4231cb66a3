"""Load an excavator URDF into Pinocchio, map its roles, validate it (paper section 2).

:func:`load` returns an :class:`Excavator`: the read-only Pinocchio model with its data and
geometry, and the role mapping (swing, boom, arm, bucket joints; tip and payload frames) that
lets every other module work on any URDF without knowing its names. The support is always a
free-flyer zero joint: when the URDF has no floating joint, the loader adds it as the root.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from ..errors import ExcavatorModelError, ExcavatorModelWarning

__all__ = ["DEFAULT_ROLES", "Excavator", "JOINT_ROLES", "Segment", "default_model_path", "load"]

JOINT_ROLES = ("swing", "boom", "arm", "bucket")
FRAME_ROLES = ("tip", "payload")
DEFAULT_ROLES: Mapping[str, str] = {
    "swing": "swing",
    "boom": "boom",
    "arm": "arm",
    "bucket": "bucket",
    "tip": "bucket_tip",
    "payload": "bucket_payload",
}
_SEGMENT_NAMES = ("undercarriage", "upper", "boom", "arm", "bucket")
_FLOAT_ATTRS = {
    "origin": ("xyz", "rpy"),
    "mass": ("value",),
    "axis": ("xyz",),
    "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
    "limit": ("lower", "upper", "effort", "velocity"),
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "mesh": ("scale",),
}


def default_model_path() -> Path:
    """Path of the shipped default model, the 16 t excavator (package data)."""
    return Path(str(resources.files("excavator_pin") / "data" / "excavator_16t.urdf"))


@dataclass(frozen=True)
class Segment:
    """One chain segment L_i = {e_i, s_i, t_i, m_i, J_i} of the paper's eq. (1), local frame.

    e: joint axis unit vector (NaN for the zero joint, which has no single axis);
    s: vector from joint O_i to the next joint O_i+1 (for the bucket: to the tip O_w) [m];
    t: vector from O_i to the segment's centre of mass [m]; m: mass [kg];
    J: inertia tensor about the centre of mass [kg·m²].
    """

    index: int
    name: str
    joint: str
    e: np.ndarray
    s: np.ndarray
    t: np.ndarray
    m: float
    J: np.ndarray


@dataclass(frozen=True, eq=False)
class Excavator:
    """A loaded excavator: Pinocchio model, data, geometry and the role mapping.

    The model is read-only once loaded. ``joint_ids`` are the Pinocchio joint ids of swing,
    boom, arm and bucket, in that order (the order of every per-joint array in this package);
    ``lower``/``upper`` [rad] are their position limits (±inf for continuous joints) and
    ``velocity_limit`` [rad/s] their URDF speed limits (NaN where the URDF gives none).
    """

    model: pin.Model
    data: pin.Data
    visual_model: pin.GeometryModel
    collision_model: pin.GeometryModel
    path: Path | None
    roles: Mapping[str, str]
    base_joint: int
    joint_ids: tuple[int, int, int, int]
    tip_frame: int
    payload_frame: int
    continuous: tuple[bool, bool, bool, bool]
    lower: np.ndarray
    upper: np.ndarray
    velocity_limit: np.ndarray

    @property
    def joint_names(self) -> tuple[str, ...]:
        """URDF names of the swing, boom, arm and bucket joints."""
        return tuple(self.roles[r] for r in JOINT_ROLES)

    @property
    def total_mass(self) -> float:
        """Total mass of the machine [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    @property
    def idx_q(self) -> np.ndarray:
        """Index in q of each role joint's first coordinate."""
        return np.array([self.model.joints[j].idx_q for j in self.joint_ids])

    @property
    def idx_v(self) -> np.ndarray:
        """Index in v (and in τ) of each role joint."""
        return np.array([self.model.joints[j].idx_v for j in self.joint_ids])

    def configuration(self, angles: np.ndarray) -> np.ndarray:
        """Pinocchio configuration(s) q for role-joint angles [rad] (..., 4) → (..., nq).

        The base stays at identity, other joints at their neutral value; a continuous joint's
        angle θ is written as (cos θ, sin θ).
        """
        angles = np.asarray(angles, dtype=float)
        if angles.shape[-1] != 4:
            raise ValueError(
                f"angles must have 4 columns (swing, boom, arm, bucket), got shape {angles.shape}"
            )
        q = np.broadcast_to(pin.neutral(self.model), angles.shape[:-1] + (self.model.nq,)).copy()
        for k, (iq, unbounded) in enumerate(zip(self.idx_q, self.continuous, strict=True)):
            if unbounded:
                q[..., iq] = np.cos(angles[..., k])
                q[..., iq + 1] = np.sin(angles[..., k])
            else:
                q[..., iq] = angles[..., k]
        return q

    def angles(self, q: np.ndarray) -> np.ndarray:
        """Role-joint angles [rad] (..., 4) of Pinocchio configuration(s) q (..., nq)."""
        q = np.asarray(q, dtype=float)
        out = np.empty(q.shape[:-1] + (4,))
        for k, (iq, unbounded) in enumerate(zip(self.idx_q, self.continuous, strict=True)):
            out[..., k] = np.arctan2(q[..., iq + 1], q[..., iq]) if unbounded else q[..., iq]
        return out

    def tangent(self, rates: np.ndarray) -> np.ndarray:
        """Velocity (or acceleration) vector(s) (..., nv) from role-joint rates (..., 4)."""
        rates = np.asarray(rates, dtype=float)
        v = np.zeros(rates.shape[:-1] + (self.model.nv,))
        v[..., self.idx_v] = rates
        return v

    def segments(self) -> tuple[Segment, ...]:
        """The paper's segment table, eq. (1): segments 1–5 in their local frames."""
        model, data = self.model, self.model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        pin.updateFramePlacements(model, data)
        ids = (self.base_joint, *self.joint_ids)
        rows = []
        for i, jid in enumerate(ids):
            oMi = data.oMi[jid]
            nxt = data.oMf[self.tip_frame] if i == 4 else data.oMi[ids[i + 1]]
            s = oMi.actInv(nxt.translation)
            if i == 0:
                e = np.full(3, np.nan)
            else:
                e = np.asarray(data.joints[jid].S).reshape(6, -1)[3:6, 0].copy()
            inertia = model.inertias[jid]
            rows.append(
                Segment(
                    index=i + 1,
                    name=_SEGMENT_NAMES[i],
                    joint=model.names[jid],
                    e=e,
                    s=np.array(s),
                    t=np.array(inertia.lever),
                    m=float(inertia.mass),
                    J=np.array(inertia.inertia),
                )
            )
        return tuple(rows)


def _parse(path: Path) -> ElementTree.Element:
    if path.is_dir():
        raise ExcavatorModelError(
            f"URDF file not found: {path} is a directory; give the .urdf file in it"
        )
    if not path.is_file():
        raise ExcavatorModelError(f"URDF file not found: {path}")
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        raise ExcavatorModelError(f"{path} is not valid XML: {exc}") from None
    if root.tag != "robot":
        raise ExcavatorModelError(f"{path}: root element is <{root.tag}>, a URDF needs <robot>")
    return root


def _owner(el: ElementTree.Element, parents: dict) -> str:
    while el is not None and el.tag not in ("link", "joint"):
        el = parents.get(el)
    return f"{el.tag} {el.get('name')!r}" if el is not None else "robot"


def _check_numbers(root: ElementTree.Element) -> None:
    parents = {c: p for p in root.iter() for c in p}
    for el in root.iter():
        for attr in _FLOAT_ATTRS.get(el.tag, ()):
            text = el.get(attr)
            if text is None:
                continue
            try:
                values = [float(x) for x in text.split()]
            except ValueError:
                raise ExcavatorModelError(
                    f"{_owner(el, parents)}: <{el.tag} {attr}={text!r}> is not a number"
                ) from None
            if not all(math.isfinite(v) for v in values):
                raise ExcavatorModelError(
                    f"{_owner(el, parents)}: <{el.tag} {attr}={text!r}> is not finite"
                )


def _check_inertials(root: ElementTree.Element) -> None:
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass_el = inertial.find("mass")
        mass = float(mass_el.get("value", "0")) if mass_el is not None else 0.0
        name = link.get("name")
        if mass < 0:
            raise ExcavatorModelError(f"link {name!r}: mass {mass} kg is negative")
        if mass == 0:
            continue
        el = inertial.find("inertia")
        g = {
            k: float(el.get(k, "0")) if el is not None else 0.0
            for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        }
        inertia = np.array(
            [
                [g["ixx"], g["ixy"], g["ixz"]],
                [g["ixy"], g["iyy"], g["iyz"]],
                [g["ixz"], g["iyz"], g["izz"]],
            ]
        )
        principal = np.linalg.eigvalsh(inertia)
        if principal[0] <= 0:
            raise ExcavatorModelError(
                f"link {name!r}: inertia is not positive definite (principal moments "
                f"{np.round(principal, 6).tolist()} kg·m²)"
            )
        a, b, c = principal
        if a + b < c * (1 - 1e-9):
            raise ExcavatorModelError(
                f"link {name!r}: inertia breaks the triangle inequality (principal moments "
                f"{np.round(principal, 6).tolist()} kg·m²: {a:g} + {b:g} < {c:g})"
            )


def _package_dirs(path: Path, extra) -> list[Path]:
    dirs = [Path(d) for d in (extra or [])]
    dirs += [Path(d) for d in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if d]
    return dirs + list(path.parent.parents) + [path.parent]


def _resolve_mesh(filename: str, path: Path, dirs: list[Path]) -> Path | None:
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        for d in dirs:
            for cand in (d / package / rest, d / rest if d.name == package else None):
                if cand is not None and cand.is_file():
                    return cand
        return None
    if filename.startswith("file://"):
        cand = Path(filename[len("file://") :])
    else:
        cand = Path(filename) if os.path.isabs(filename) else path.parent / filename
    return cand if cand.is_file() else None


def _drop_missing_meshes(root: ElementTree.Element, path: Path, dirs: list[Path]) -> None:
    """Resolve mesh paths to absolute files; drop (with a warning) visuals whose mesh is missing."""
    for link in root.iter("link"):
        for kind in ("visual", "collision"):
            for el in list(link.findall(kind)):
                mesh = el.find("geometry/mesh")
                if mesh is None:
                    continue
                found = _resolve_mesh(mesh.get("filename", ""), path, dirs)
                if found is None:
                    warnings.warn(
                        f"link {link.get('name')!r}: mesh {mesh.get('filename')!r} not "
                        f"found; the {kind} is left out",
                        ExcavatorModelWarning,
                        stacklevel=3,
                    )
                    link.remove(el)
                else:
                    mesh.set("filename", str(found))


def _is_revolute(joint: pin.JointModel) -> bool:
    # RX/RY/RZ, RevoluteUnaligned, RUBX/RUBY/RUBZ, RevoluteUnboundedUnaligned
    return joint.nv == 1 and joint.shortname().startswith("JointModelR")


def _role_joint(model: pin.Model, role: str, name: str) -> int:
    revolute = [
        n for n, j in zip(model.names[1:], model.joints[1:], strict=True) if _is_revolute(j)
    ]
    if not model.existJointName(name):
        others = [
            n
            for n, j in zip(model.names[1:], model.joints[1:], strict=True)
            if j.shortname() != "JointModelFreeFlyer"
        ]  # the zero joint has no role
        raise ExcavatorModelError(
            f"role {role!r}: no joint {name!r} in the URDF; its joints "
            f"are: {', '.join(others) or '(none)'}"
        )
    jid = model.getJointId(name)
    if not _is_revolute(model.joints[jid]):
        raise ExcavatorModelError(
            f"role {role!r}: joint {name!r} is {model.joints[jid].shortname()}, but a revolute "
            f"or continuous joint is needed; the revolute joints are: "
            f"{', '.join(revolute) or '(none)'}"
        )
    return jid


def _role_frame(model: pin.Model, role: str, name: str) -> int:
    names = [
        f.name for f in model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.FIXED_JOINT)
    ]
    if not model.existFrame(name):
        raise ExcavatorModelError(
            f"role {role!r}: no frame {name!r} in the URDF; its links and "
            f"fixed joints are: {', '.join(dict.fromkeys(names))}"
        )
    if model.existFrame(name, pin.FrameType.BODY):
        return model.getFrameId(name, pin.FrameType.BODY)
    return model.getFrameId(name)


def _check_limits(root: ElementTree.Element) -> None:
    """Revolute and prismatic joints need position limits, lower < upper (URDF spec)."""
    for joint in root.iter("joint"):
        if joint.get("type") not in ("revolute", "prismatic"):
            continue
        name, limit = joint.get("name"), joint.find("limit")
        if limit is None or limit.get("lower") is None or limit.get("upper") is None:
            raise ExcavatorModelError(
                f"joint {name!r} ({joint.get('type')}) has no position "
                f"limits <limit lower=... upper=...>; give them in radians"
                f" (or make it a continuous joint)"
            )
        lo, hi = float(limit.get("lower")), float(limit.get("upper"))
        if not lo < hi:
            raise ExcavatorModelError(
                f"joint {name!r}: limits reversed or empty, lower {lo} >= upper {hi}"
            )


def _limits(root: ElementTree.Element, name: str, continuous: bool) -> tuple[float, float, float]:
    joint = next(j for j in root.iter("joint") if j.get("name") == name)
    limit = joint.find("limit")
    vel = float(limit.get("velocity")) if limit is not None and limit.get("velocity") else math.nan
    if continuous:
        return -math.inf, math.inf, vel
    return float(limit.get("lower")), float(limit.get("upper")), vel


@contextlib.contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Capture what C++ (urdfdom) writes to file descriptor 2, to put it in our error message."""
    lines: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(
                ln.strip() for ln in tmp.read().decode(errors="replace").splitlines() if ln.strip()
            )


def _is_ancestor(model: pin.Model, a: int, b: int) -> bool:
    while b > 0:
        b = model.parents[b]
        if b == a:
            return True
    return False


def load(
    path: str | Path | None = None,
    roles: Mapping[str, str] | None = None,
    *,
    package_dirs: list[str | Path] | None = None,
) -> Excavator:
    """Load an excavator URDF (None: the shipped 16 t model) and map its roles.

    ``roles`` overrides some or all of :data:`DEFAULT_ROLES` (keys swing, boom, arm, bucket,
    tip, payload). ``package_dirs`` are searched for ``package://`` meshes besides the URDF's
    own folders and ``ROS_PACKAGE_PATH``. Raises :class:`ExcavatorModelError` on anything that
    cannot be an excavator; a missing mesh only warns and drops that visual.
    """
    path = default_model_path() if path is None else Path(path)
    root = _parse(path)
    merged = dict(DEFAULT_ROLES)
    if roles is not None and not isinstance(roles, Mapping):
        raise ExcavatorModelError(
            f"roles must be a mapping role → URDF name, got "
            f"{type(roles).__name__}; roles: {', '.join(DEFAULT_ROLES)}"
        )
    for key, value in (roles or {}).items():
        if key not in DEFAULT_ROLES:
            raise ExcavatorModelError(
                f"unknown role {key!r}; valid roles: {', '.join(DEFAULT_ROLES)}"
            )
        if not isinstance(value, str) or not value:
            raise ExcavatorModelError(
                f"role {key!r}: the URDF name must be a non-empty string, got {value!r}"
            )
        merged[key] = value
    _check_numbers(root)
    _check_inertials(root)
    _drop_missing_meshes(root, path, _package_dirs(path, package_dirs))
    xml = ElementTree.tostring(root, encoding="unicode")

    floating = [j.get("name") for j in root.iter("joint") if j.get("type") == "floating"]
    if len(floating) > 1:
        raise ExcavatorModelError(
            f"{path}: {len(floating)} floating joints ({floating}); an excavator has one zero joint"
        )
    _check_limits(root)
    try:
        with _captured_stderr() as parser_said, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if floating:
                model = pin.buildModelFromXML(xml)
            else:
                model = pin.buildModelFromXML(xml, pin.JointModelFreeFlyer(), "zero_joint")
    except (RuntimeError, ValueError) as exc:
        detail = next((ln for ln in parser_said if ln.startswith("Error:")), str(exc))
        raise ExcavatorModelError(f"{path}: Pinocchio cannot build the model: {detail}") from None
    base = model.getJointId(floating[0] if floating else "zero_joint")
    if base != 1 or model.joints[base].shortname() != "JointModelFreeFlyer":
        raise ExcavatorModelError(
            f"{path}: the floating joint {floating[0]!r} must join the "
            f"root link to the undercarriage"
        )

    jids = tuple(_role_joint(model, r, merged[r]) for r in JOINT_ROLES)
    chain = (base, *jids)
    for a, b in zip(chain[:-1], chain[1:], strict=True):
        if not _is_ancestor(model, a, b):
            raise ExcavatorModelError(
                f"joint {model.names[b]!r} does not follow {model.names[a]!r} in the chain; "
                f"the roles must run swing → boom → arm → bucket"
            )
    fids = [_role_frame(model, r, merged[r]) for r in FRAME_ROLES]
    for role, fid in zip(FRAME_ROLES, fids, strict=True):
        parent = model.frames[fid].parentJoint
        if parent != jids[3] and not _is_ancestor(model, jids[3], parent):
            raise ExcavatorModelError(
                f"role {role!r}: frame {merged[role]!r} is not on the "
                f"bucket segment (joint {merged['bucket']!r})"
            )
    for role, jid in zip(("undercarriage", *JOINT_ROLES), chain, strict=True):
        if model.inertias[jid].mass <= 0:
            raise ExcavatorModelError(
                f"segment {role!r} (joint {model.names[jid]!r}) has "
                f"mass {model.inertias[jid].mass} kg; it must be > 0"
            )
    continuous = tuple(model.joints[j].nq == 2 for j in jids)
    lims = np.array(
        [_limits(root, merged[r], c) for r, c in zip(JOINT_ROLES, continuous, strict=True)]
    )

    dirs = [str(d) for d in _package_dirs(path, package_dirs) if d.is_dir()]
    try:
        visual = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.VISUAL, package_dirs=dirs)
        collision = pin.buildGeomFromUrdfString(
            model, xml, pin.GeometryType.COLLISION, package_dirs=dirs
        )
    except (RuntimeError, ValueError) as exc:
        raise ExcavatorModelError(f"{path}: cannot build the geometry: {exc}") from None
    return Excavator(
        model=model,
        data=model.createData(),
        visual_model=visual,
        collision_model=collision,
        path=path,
        roles=merged,
        base_joint=base,
        joint_ids=jids,
        tip_frame=fids[0],
        payload_frame=fids[1],
        continuous=continuous,
        lower=lims[:, 0].copy(),
        upper=lims[:, 1].copy(),
        velocity_limit=lims[:, 2].copy(),
    )
