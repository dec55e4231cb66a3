"""Which hydraulics a call uses: the one meaning of the word ``hydraulics`` everywhere.

Every function and command that takes ``hydraulics`` (``simulate``, ``run_cycle``, ``retime``,
``cycle_drives``, ``sweep``'s stability map, ``--hydraulics``) takes exactly one of:

- ``"sidecar"`` (the default everywhere): the URDF's own sidecar ``<stem>.hydraulics.toml``
  when it exists, no hydraulics when it does not (a sidecar that exists but is bad raises);
- ``"none"``: no hydraulics (the cycle alone: no drives, limits or energy);
- a path (:class:`str` other than the two words, or :class:`~pathlib.Path`): that sidecar file,
  which must exist;
- a :class:`~.hydraulics.Hydraulics`: itself.

``None`` is refused (:class:`~excavator_pin.errors.HydraulicsError`): it used to mean "none"
in one function and "the sidecar" in another.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import HydraulicsError
from ..model.excavator import Excavator
from .hydraulics import Hydraulics
from .sidecar import load_hydraulics, sidecar_path

__all__ = [
    "HYDRAULICS_CHOICES",
    "NO_HYDRAULICS",
    "SIDECAR",
    "HydraulicsSource",
    "resolve_hydraulics",
    "sidecar_hydraulics",
]

SIDECAR = "sidecar"
NO_HYDRAULICS = "none"
#: the words ``hydraulics`` takes besides a path or a Hydraulics object
HYDRAULICS_CHOICES = (SIDECAR, NO_HYDRAULICS)

HydraulicsSource = Hydraulics | str | Path


def sidecar_hydraulics(exc: Excavator) -> Hydraulics | None:
    """The model's hydraulics, or None when it has no sidecar (a bad sidecar still raises)."""
    if exc.path is None or not sidecar_path(exc.path).is_file():
        return None
    return load_hydraulics(exc)


def resolve_hydraulics(excavator: Excavator, hydraulics: HydraulicsSource) -> Hydraulics | None:
    """The hydraulics ``hydraulics`` names for ``excavator`` (see the module), None for none."""
    if isinstance(hydraulics, Hydraulics):
        return hydraulics
    if isinstance(hydraulics, str) and hydraulics == NO_HYDRAULICS:
        return None
    if isinstance(hydraulics, str) and hydraulics == SIDECAR:
        return sidecar_hydraulics(excavator)
    if isinstance(hydraulics, (str, Path)):
        return load_hydraulics(excavator, hydraulics)  # it must exist
    what = "None" if hydraulics is None else f"{hydraulics!r} ({type(hydraulics).__name__})"
    raise HydraulicsError(
        f"hydraulics = {what}; valid: {SIDECAR!r}, {NO_HYDRAULICS!r}, a sidecar path or a "
        f"Hydraulics ({SIDECAR!r}: the URDF's own sidecar if it has one; {NO_HYDRAULICS!r}: "
        f"no hydraulics)"
    )
