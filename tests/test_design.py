"""The design, its parts, its URDF: the committed URDFs are what the designs generate; 16 t."""

from __future__ import annotations

import re
from xml.etree import ElementTree

import numpy as np
import pytest
import yourdfpy
from conftest import MODELS
from urdf_text import assert_same_urdf

from excavator_pin.model import design, parts, urdf_writer
from excavator_pin.model.loader import default_model_path


@pytest.mark.parametrize("stem", sorted(design.DESIGNS))
def test_committed_urdf_is_regenerated(stem):
    """Same structure and words, every number within 1e-9 (urdf_text.ABS_TOL)."""
    committed = (MODELS / f"{stem}.urdf").read_text()
    assert_same_urdf(urdf_writer.urdf_string(design.DESIGNS[stem]), committed)


def test_urdf_comparison_can_fail():
    """The comparison above sees a changed number, word or element."""
    text = (MODELS / "excavator_16t.urdf").read_text()
    assert_same_urdf(text.replace('rpy="0.0 -0.622367', 'rpy="0.0 -0.6223670000001'), text)
    for changed in (
        text.replace('rpy="0.0 -0.622367', 'rpy="0.0 -0.622368'),
        text.replace('type="revolute"', 'type="continuous"', 1),
        text.replace("<geometry>", "<geometry><x/>", 1),
        text.replace('<material name="', '<material name="x', 1),
    ):
        with pytest.raises(AssertionError):
            assert_same_urdf(changed, text)


def _written_rpys(text: str) -> list[tuple[float, ...]]:
    return [tuple(map(float, m.split())) for m in re.findall(r'rpy="([^"]*)"', text)]


def test_written_origins_are_the_designs_numbers():
    """Every visual's rpy is written as the design's number rounded to 1e-6, digit for digit
    (the bucket shell's −0.622367 came back as −0.6223669999999999 under numpy 2.4 before the
    writer rounded after yourdfpy's matrix → Euler conversion)."""
    d = design.DEFAULT_DESIGN
    text = urdf_writer.urdf_string(d)
    want = [
        " ".join(repr(round(float(a), 6) + 0.0) for a in p.rpy)
        for ps in d.segment_parts().values()
        for p in ps
    ]
    visual = r'<visual name="[^"]*">\s*<geometry>.*?</geometry>\s*<origin xyz="[^"]*" rpy="([^"]*)"'
    got = re.findall(visual, text, flags=re.S)
    assert got == want
    assert "-0.622367 " in text and "0.6223669999" not in text


def test_written_text_is_independent_of_the_last_bit(monkeypatch):
    """The URDF text is the same byte for byte when the matrix → Euler conversion is off by a
    few ulps either way, as a new numpy or trimesh may be; and random angles with six decimals
    (seeded), as the design writes them, come back digit for digit."""
    tra = yourdfpy.urdf.tra
    clean = urdf_writer.urdf_string(design.DEFAULT_DESIGN)
    euler = tra.euler_from_matrix
    for direction in (np.inf, -np.inf):

        def noisy(matrix, *a, direction=direction, **k):
            angles = np.asarray(euler(matrix, *a, **k), dtype=float)
            for _ in range(3):
                angles = np.nextafter(angles, direction)
            return tuple(angles)

        monkeypatch.setattr(tra, "euler_from_matrix", noisy)
        assert urdf_writer.urdf_string(design.DEFAULT_DESIGN) == clean
    monkeypatch.setattr(tra, "euler_from_matrix", euler)
    rng = np.random.default_rng(18)
    parts_ = [
        parts.Part(f"p{i}", "sphere", (0.1,), (0.0, 0.0, 0.0), 1.0, parts.DARK, tuple(rpy))
        for i, rpy in enumerate(np.round(rng.uniform(-1.5, 1.5, (200, 3)), 6))
    ]
    parts_.append(
        parts.Part("bad", "sphere", (0.1,), (0, 0, 0), 1.0, parts.DARK, (0, -0.622367, 0))
    )
    root = ElementTree.Element("robot")
    link = urdf_writer._link("l", parts_)
    for v in link.visuals:
        ElementTree.SubElement(
            root, "origin", rpy=" ".join(map(str, tra.euler_from_matrix(v.origin)))
        )
    urdf_writer._stable_origins(root)
    written = [tuple(map(float, o.get("rpy").split())) for o in root.iter("origin")]
    assert written == [tuple(round(float(a), 6) + 0.0 for a in p.rpy) for p in parts_]


def test_packaged_default_equals_models_copy():
    assert default_model_path().read_text() == (MODELS / "excavator_16t.urdf").read_text()


def test_default_mass_is_16_tonnes():
    assert design.DEFAULT_DESIGN.total_mass == pytest.approx(16000.0, rel=0.02)


def test_combine_parallel_axis_two_spheres():
    """Two equal point-like spheres 2a apart: I_perp = 2·m·a² + own inertia (parallel axis)."""
    m, a, r = 3.0, 0.7, 0.01
    spheres = [
        parts.Part(n, "sphere", (r,), (0.0, 0.0, z), m, (1, 1, 1, 1))
        for n, z in (("p", a), ("q", -a))
    ]
    mass, com, inertia = parts.combine(spheres)
    own = 2 * 0.4 * m * r * r
    assert mass == 2 * m
    np.testing.assert_allclose(com, 0.0, atol=1e-15)
    np.testing.assert_allclose(np.diag(inertia), [2 * m * a * a + own] * 2 + [own], rtol=1e-12)


def test_rotated_box_inertia_is_rotation_of_the_tensor():
    box = parts.Part("b", "box", (2.0, 0.5, 0.3), (0, 0, 0), 10.0, (1, 1, 1, 1), (0.3, -0.7, 1.1))
    _, _, inertia = parts.combine([box])
    R = box.rotation()
    np.testing.assert_allclose(R.T @ inertia @ R, box.inertia_about_centre(), atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)


def test_invalid_design_field_is_rejected():
    with pytest.raises(ValueError, match="boom_limits"):
        design.DEFAULT_DESIGN.replace(boom_limits=(1.0, -1.0))
    with pytest.raises(ValueError, match="arm_mass"):
        design.DEFAULT_DESIGN.replace(arm_mass=0.0)
