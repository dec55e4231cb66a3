"""The checks of a user's URDF before Pinocchio reads it (paper section 2: the model's data).

Pinocchio's URDF parser accepts files that cannot be an excavator, or fails on them with a
message that names no element. These checks read the XML first and raise
:class:`~excavator_pin.errors.ExcavatorModelError` naming the link or joint and the bad value:
the file exists and is a ``<robot>``, every number is a finite number, every inertia is
positive definite and obeys the triangle inequality, revolute and prismatic joints have
position limits with lower < upper. Meshes are looked up in the package directories; a
missing mesh only warns (:class:`~excavator_pin.errors.ExcavatorModelWarning`) and drops
that visual.
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from ..errors import ExcavatorModelError, ExcavatorModelWarning

__all__ = [
    "check_inertials",
    "check_limits",
    "check_numbers",
    "drop_missing_meshes",
    "mesh_search_dirs",
    "parse",
]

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


def parse(path: Path) -> ElementTree.Element:
    """The URDF's ``<robot>`` element; the file must exist and be XML."""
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


def check_numbers(root: ElementTree.Element) -> None:
    """Every numeric attribute (origins, masses, inertias, limits, shapes) is finite."""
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


def check_inertials(root: ElementTree.Element) -> None:
    """Masses are ≥ 0; a massive link's inertia is positive definite and physical."""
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


def mesh_search_dirs(path: Path, extra) -> list[Path]:
    """Folders searched for meshes: ``extra``, ``ROS_PACKAGE_PATH``, the URDF's folders."""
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


def drop_missing_meshes(root: ElementTree.Element, path: Path, dirs: list[Path]) -> None:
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


def check_limits(root: ElementTree.Element) -> None:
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
