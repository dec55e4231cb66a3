"""Digging resistance (eq. 11): magnitude, direction, cut thickness, cut volume, payload."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from user_models import VARIED

import excavator_pin as ep
from excavator_pin.cycle.soil import Soil, bucket_width, resistance
from excavator_pin.model import kinematics as kin
from excavator_pin.model.design import DEFAULT_DESIGN
from excavator_pin.model.urdf_writer import write_urdf


@pytest.fixture(scope="module")
def exc():
    return ep.load()


@pytest.fixture(scope="module")
def result(exc):
    return ep.cycle.simulate(exc)


def _run(soil, tip, vel, *, omega=None, t=None, surface=0.0):
    n = len(tip)
    t = np.arange(n) * 1e-3 if t is None else t
    return resistance(
        soil,
        t=t,
        tip=tip,
        tip_velocity=vel,
        omega=np.zeros((n, 3)) if omega is None else omega,
        forward=np.tile([1.0, 0.0, 0.0], (n, 1)),
        digging=np.ones(n, bool),
        surface_height=surface,
        discharge=np.zeros(n),
        width=1.2,
    )


def test_horizontal_drag_cuts_its_depth():
    """A tip dragged horizontally at depth d cuts a chip of thickness d: W = k·b·d·ξ."""
    n = 11
    tip = np.column_stack([np.linspace(6, 5, n), np.zeros(n), np.full(n, -0.25)])
    vel = np.tile([-0.5, 0.0, 0.0], (n, 1))
    soil = Soil(k=120e3, xi=1.3)
    res = _run(soil, tip, vel, t=np.linspace(0, 2.0, n))  # 1 m at 0.5 m/s
    np.testing.assert_allclose(res.h, 0.25)
    np.testing.assert_allclose(res.W, np.tile([120e3 * 1.2 * 0.25 * 1.3, 0, 0], (n, 1)))
    # bank volume: b · d · distance
    assert res.volume[-1] == pytest.approx(1.2 * 0.25 * 1.0, rel=1e-12)


def test_vertical_penetration_cuts_no_chip():
    n = 5
    tip = np.column_stack([np.full(n, 6.0), np.zeros(n), np.linspace(-0.1, -0.5, n)])
    vel = np.tile([0.0, 0.0, -0.4], (n, 1))
    res = _run(Soil(k=1e5), tip, vel)
    assert np.all(res.h == 0) and np.all(res.W == 0) and res.volume[-1] == 0


def test_above_the_surface_no_resistance():
    n = 5
    tip = np.column_stack([np.linspace(6, 5, n), np.zeros(n), np.full(n, 0.3)])
    res = _run(Soil(k=1e5), tip, np.tile([-1.0, 0, 0], (n, 1)), surface=0.2)
    assert np.all(res.W == 0)


def test_inclined_path_thickness_and_normal_part():
    """Path at 30° down: h = d·cos 30°; the normal part is ⟂ v, upward; power = −|W_t|·|v|."""
    n = 101
    ang = math.radians(30)
    s = np.linspace(0, 1, n)
    direction = np.array([-math.cos(ang), 0.0, -math.sin(ang)])
    tip = np.array([6.0, 0.0, 0.0]) + s[:, None] * direction
    vel = np.tile(0.8 * direction, (n, 1))
    omega = np.tile([0.0, -0.3, 0.0], (n, 1))
    soil = Soil(k=1e5, normal_ratio=0.25, moment_arm=0.4)
    res = _run(soil, tip, vel, omega=omega, t=np.linspace(0, 1.25, n))  # 1 m at 0.8 m/s
    depth = -tip[:, 2]
    np.testing.assert_allclose(res.h, depth * math.cos(ang), atol=1e-15)
    w_t = 1e5 * 1.2 * res.h
    along = res.W @ direction
    np.testing.assert_allclose(along, -w_t, rtol=1e-12, atol=1e-9)
    normal = res.W - along[:, None] * direction
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 0.25 * w_t, rtol=1e-12, atol=1e-9)
    assert np.all(normal[1:, 2] > 0)  # pushes the tip out, towards the surface
    np.testing.assert_allclose(res.Mw, -0.4 * w_t[:, None] * np.array([0, -1.0, 0]), atol=1e-9)
    np.testing.assert_allclose(res.power, -w_t * 0.8 - 0.4 * w_t * 0.3, rtol=1e-12, atol=1e-9)
    # wedge between the path and the surface: area = ½·L cos·L sin
    assert res.volume[-1] == pytest.approx(1.2 * 0.5 * math.cos(ang) * math.sin(ang), rel=1e-4)


def test_semicircular_cut_volume():
    """A tip on a half circle below the surface sweeps π R²/2 per metre of width."""
    n = 20001
    phi = np.linspace(0, math.pi, n)
    R, t = 0.4, np.linspace(0, 2, n)
    tip = np.column_stack([5 + R * np.cos(phi), np.zeros(n), -R * np.sin(phi)])
    dphi = math.pi / 2
    vel = np.column_stack([-R * np.sin(phi) * dphi, np.zeros(n), -R * np.cos(phi) * dphi])
    res = _run(Soil(k=1e5), tip, vel, t=t)
    assert res.volume[-1] == pytest.approx(1.2 * math.pi * R**2 / 2, rel=1e-6)


def test_cycle_resistance_opposes_the_tip(exc, result):
    r = result
    cut = r.h > 0
    assert cut.sum() > 100
    kin_tip = kin.placements(kin.chain(exc), r.q)
    assert np.all(r.P_resistance <= 0)
    # |W| = k·b·h·ξ with b the bucket width of the design
    task = r.trajectory.task
    np.testing.assert_allclose(
        np.linalg.norm(r.W, axis=1),
        task.soil.k * DEFAULT_DESIGN.bucket_width * r.h * task.soil.xi,
        rtol=1e-12,
        atol=1e-9,
    )
    # only while digging, below the surface
    dig = r.trajectory.mask("digging")
    assert not np.any(cut & ~dig)
    assert np.all(kin_tip.tip[cut, 2] < task.dig.surface_height)


def test_cycle_volume_is_the_area_under_the_path(result):
    """V = b × area between the tip path and the surface (shoelace on the sampled path)."""
    r = result
    cut = r.h > 0
    x, z = r.chain_radius[cut, 4], r.chain_height[cut, 4]
    # close the polygon along the surface z = 0
    xs = np.r_[x, x[-1], x[0]]
    zs = np.r_[z, 0.0, 0.0]
    area = 0.5 * abs(np.sum(xs * np.roll(zs, -1) - np.roll(xs, -1) * zs))
    assert r.V_cut[-1] == pytest.approx(DEFAULT_DESIGN.bucket_width * area, rel=2e-3)
    assert r.summary.cut["volume_bank_m3"] == r.V_cut[-1]


def test_payload_grows_is_carried_and_dumped(result):
    r = result
    s = r.trajectory.task.soil
    ops = r.phases
    dig = r.trajectory.mask("digging")
    np.testing.assert_allclose(
        r.m_payload[dig],
        s.density * np.minimum(s.loosening * r.V_cut[dig], s.bucket_volume),
        rtol=1e-12,
    )
    full = r.m_payload[dig][-1]
    assert full == pytest.approx(s.density * s.loosening * r.V_cut[-1])
    transfer = (r.t >= ops["transfer"][0]) & (r.t <= ops["transfer"][1])
    assert np.all(r.m_payload[transfer] == full)
    discharge = (r.t >= ops["discharge"][0]) & (r.t <= ops["discharge"][1])
    assert np.all(np.diff(r.m_payload[discharge]) <= 0)
    back = r.t > ops["discharge"][1]
    assert np.all(r.m_payload[back] == 0)
    assert r.summary.cut["fill_check"] == "ok"
    assert 0.8 <= r.summary.cut["fill"] <= 1.0


@pytest.mark.parametrize("depth, status", [(0.45, "overfilled"), (0.2, "underfilled")])
def test_fill_check_flags(exc, depth, status):
    task = ep.load_task()
    res = ep.cycle.simulate(exc, task.replace(dig=replace(task.dig, depth=depth)))
    assert res.summary.cut["fill_check"] == status
    assert any(status in w for w in res.summary.warnings)
    # an overfilled bucket carries its heaped volume; the rest spills
    assert res.m_payload.max() <= task.soil.density * task.soil.bucket_volume + 1e-9


def test_bucket_width_from_geometry(exc, tmp_path):
    assert bucket_width(exc) == pytest.approx(DEFAULT_DESIGN.bucket_width)
    wide = ep.load(write_urdf(tmp_path / "wide.urdf", VARIED.replace(bucket_width=1.25)))
    assert bucket_width(wide) == pytest.approx(1.25)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"k": -1.0}, r"soil\.k_Pa = -1 must not be negative"),
        ({"k": float("nan")}, r"soil\.k_Pa = nan is not a finite number"),
        ({"k": 1e5, "xi": 0.0}, r"soil\.xi = 0 must be > 0"),
        ({"k": 1e5, "loosening": 0.8}, r"soil\.loosening = 0.8 must be >= 1"),
        ({"k": 1e5, "width": -1.0}, r"soil\.width_m = -1 must be > 0"),
        (
            {"k": 1e5, "fill_min": 1.0, "fill_max": 0.9},
            r"soil\.fill_min = 1 must be < soil\.fill_m",
        ),
        ({"k": "hard"}, r"soil\.k_Pa = 'hard' must be a number"),
    ],
)
def test_soil_validation(kwargs, message):
    with pytest.raises(ep.SoilError, match=message):
        Soil(**kwargs)
