"""The design, its parts, its URDF: the committed URDFs are what the designs generate; 16 t."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import MODELS

from excavator_pin.model import design, parts, urdf_writer
from excavator_pin.model.loader import default_model_path


@pytest.mark.parametrize("stem", sorted(design.DESIGNS))
def test_committed_urdf_is_regenerated_identically(stem):
    assert (MODELS / f"{stem}.urdf").read_text() == urdf_writer.urdf_string(design.DESIGNS[stem])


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
