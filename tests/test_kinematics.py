"""Kinematics: FK against Pinocchio, outer coordinates, IK ∘ FK round trips, envelope figures."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from user_models import ROLES, VARIED, flipped_urdf

import excavator_pin as ep
from excavator_pin.model import kinematics as kin
from excavator_pin.model import working_range
from excavator_pin.model.design import DEFAULT_DESIGN
from excavator_pin.model.urdf_writer import write_urdf


@pytest.fixture(scope="module")
def default():
    return ep.load()


@pytest.fixture(scope="module")
def varied(tmp_path_factory):
    return ep.load(write_urdf(tmp_path_factory.mktemp("varied") / "varied.urdf", VARIED))


@pytest.fixture(scope="module")
def flipped(tmp_path_factory):
    return ep.load(flipped_urdf(tmp_path_factory.mktemp("flip") / "user.urdf"), ROLES)


def random_angles(exc, n, seed):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(exc.lower), exc.lower, -math.pi)
    hi = np.where(np.isfinite(exc.upper), exc.upper, math.pi)
    return rng.uniform(lo, hi, (n, 4))


def test_flipped_model_is_what_it_claims(flipped):
    assert flipped.continuous == (True, False, False, False)
    assert flipped.model.nq == 12
    axes = [s.e for s in flipped.segments()[2:]]
    np.testing.assert_allclose(axes, [[0, 1, 0]] * 3)


@pytest.mark.parametrize("name", ["default", "varied", "flipped"])
def test_tip_position_matches_pinocchio(name, request):
    exc = request.getfixturevalue(name)
    angles = random_angles(exc, 20, seed=1)
    tips = kin.tip_position(exc, angles.reshape(4, 5, 4))
    assert tips.shape == (4, 5, 3)
    data = exc.model.createData()
    for a, tip in zip(angles, tips.reshape(-1, 3), strict=True):
        pin.framesForwardKinematics(exc.model, data, exc.configuration(a))
        np.testing.assert_allclose(tip, data.oMf[exc.tip_frame].translation, atol=1e-12)


@pytest.mark.parametrize("name", ["default", "varied", "flipped"])
def test_outer_coordinates_definition(name, request):
    """Radius, height and cutting angle from Pinocchio's frames, written out independently."""
    exc = request.getfixturevalue(name)
    angles = random_angles(exc, 20, seed=2)
    r, z, psi = kin.outer_coordinates(exc, angles)
    data = exc.model.createData()
    for k, a in enumerate(angles):
        pin.framesForwardKinematics(exc.model, data, exc.configuration(a))
        tip = data.oMf[exc.tip_frame].translation
        o5 = data.oMi[exc.joint_ids[3]].translation
        # these models have the boom plane through the swing axis: radius is the signed
        # horizontal distance, the forward direction the upper structure's x axis
        fwd = data.oMi[exc.joint_ids[0]].rotation[:, 0]
        assert r[k] == pytest.approx(tip[:2] @ fwd[:2], abs=1e-12)
        assert z[k] == pytest.approx(tip[2], abs=1e-12)
        chord = tip - o5
        assert psi[k] == pytest.approx(math.atan2(chord[2], chord[:2] @ fwd[:2]), abs=1e-12)


def test_flipped_axes_give_mirrored_angles(default, flipped):
    """Same machine, axes reversed: the same target needs the negated joint angles."""
    for target in [(7.0, 0.0, -1.2), (5.5, 3.0, -1.4), (4.0, -2.5, -2.5)]:
        a = kin.inverse(default, *target, swing=0.4)
        b = kin.inverse(flipped, *target, swing=0.4)
        np.testing.assert_allclose(b[1:], -a[1:], atol=1e-7)
        assert b[0] == pytest.approx(0.4)


@pytest.mark.parametrize("name", ["default", "varied", "flipped"])
def test_inverse_round_trip(name, request):
    exc = request.getfixturevalue(name)
    angles = random_angles(exc, 40, seed=3)
    r, z, psi = kin.outer_coordinates(exc, angles)
    for k in range(len(angles)):
        sol = kin.inverse(exc, r[k], z[k], psi[k], swing=angles[k, 0])
        assert sol.shape == (4,)
        lo, hi = kin.chain(exc).lower, kin.chain(exc).upper
        assert np.all(sol[1:] >= lo[1:]) and np.all(sol[1:] <= hi[1:])
        back = kin.outer_coordinates(exc, sol)
        np.testing.assert_allclose([float(b) for b in back], [r[k], z[k], psi[k]], atol=1e-9)


def test_unreachable_says_how_far(default):
    env = working_range.envelope(default)
    far = env.max_reach_ground + 2.0
    with pytest.raises(ep.UnreachableError, match=r"out of reach.* 2\.\d\d\d m away"):
        kin.inverse(default, far, 0.0, -1.0)
    with pytest.raises(ep.UnreachableError, match="outside the swing joint limits"):
        kin.inverse(default, 6.0, 0.0, -1.0, swing=4.0)
    with pytest.raises(ep.UnreachableError, match="finite"):
        kin.inverse(default, float("nan"), 0.0, -1.0)


def test_envelope_iso_figures_default_analytic(default):
    """The default design's chain is straight at zero angles (design.py), so its ISO figures
    follow from its dimensions and limits by plane geometry."""
    d = DEFAULT_DESIGN
    env = working_range.envelope(default)
    o3 = np.array([d.boom_foot[0], d.swing_height + d.boom_foot[1]])
    # digging depth: boom at its lower limit, arm and bucket hanging straight down in line
    o4 = o3 + d.boom_length * np.array([math.cos(d.boom_limits[0]), math.sin(d.boom_limits[0])])
    depth = -(o4[1] - d.arm_length - d.bucket_tip_radius)
    assert env.max_digging_depth == pytest.approx(depth, abs=1e-6)
    # reach at ground: arm least folded, bucket chord along O3→O5, boom turning it onto z = 0
    a = d.arm_limits[1]
    o35 = np.hypot(d.boom_length + d.arm_length * math.cos(a), d.arm_length * math.sin(a))
    rho = o35 + d.bucket_tip_radius
    assert env.max_reach_ground == pytest.approx(o3[0] + math.sqrt(rho**2 - o3[1] ** 2), abs=1e-6)
    # pivot height: boom at its upper limit, arm turned to point O4→O5 straight up if it can
    arm_abs = np.clip(math.pi / 2 - d.boom_limits[1], *d.arm_limits) + d.boom_limits[1]
    o4 = o3 + d.boom_length * np.array([math.cos(d.boom_limits[1]), math.sin(d.boom_limits[1])])
    pivot = o4[1] + d.arm_length * math.sin(arm_abs)
    assert env.max_pivot_height == pytest.approx(pivot, abs=1e-6)


@pytest.mark.parametrize("name", ["default", "varied", "flipped"])
def test_envelope_against_random_poses(name, request):
    exc = request.getfixturevalue(name)
    env = working_range.envelope(exc)
    angles = random_angles(exc, 60_000, seed=4)
    angles[:, 0] = 0.0
    # extremes often sit on the limits: put each coordinate on a limit a third of the time
    rng = np.random.default_rng(5)
    lo, hi = kin.chain(exc).lower, kin.chain(exc).upper
    pick = rng.integers(0, 6, angles.shape)
    angles = np.where(pick == 0, lo, np.where(pick == 1, hi, angles))
    angles[:, 0] = 0.0
    r, z, _ = kin.outer_coordinates(exc, angles)
    assert env.max_digging_depth >= -z.min() - 1e-9
    assert env.max_digging_depth <= -z.min() + 0.02
    assert env.max_cutting_height >= z.max() - 1e-9
    assert env.max_cutting_height <= z.max() + 0.02
    ground = np.abs(z) < 0.01
    assert env.max_reach_ground >= r[ground].max() - 1e-3
    assert env.max_reach_ground <= r[ground].max() + 0.05
    st = kin.placements(kin.chain(exc), angles)
    assert env.max_pivot_height >= st.p[:, 3, 2].max() - 1e-9
    assert env.max_dump_height < env.max_pivot_height
    # the boundary polygon holds (nearly) every reachable point
    from matplotlib.path import Path

    area = 0.5 * np.sum(env.radius[:-1] * env.height[1:] - env.radius[1:] * env.height[:-1])
    assert area > 0  # counter-clockwise: matplotlib's positive radius then grows the path
    poly = Path(np.column_stack([env.radius, env.height]))
    inside = poly.contains_points(np.column_stack([r, z]), radius=0.05)  # 2.5 cells
    assert inside.mean() > 0.999
    assert env.radius[0] == env.radius[-1] and env.height[0] == env.height[-1]


def test_envelope_grows_with_the_chain(default, varied):
    a, b = working_range.envelope(default), working_range.envelope(varied)
    d, v = DEFAULT_DESIGN, VARIED
    # varied: boom +0.6 m, arm −0.4 m, tip radius +0.15 m — longer overall
    assert (
        v.boom_length + v.arm_length + v.bucket_tip_radius
        > d.boom_length + d.arm_length + d.bucket_tip_radius
    )
    assert b.max_reach_ground > a.max_reach_ground


def test_envelope_is_swing_invariant_and_cached(default):
    a = working_range.envelope(default, 0.0)
    assert working_range.envelope(default, 0.0) is a
    b = working_range.envelope(default, 1.2)
    assert b.max_reach_ground == pytest.approx(a.max_reach_ground, abs=1e-9)
    assert b.to_dict().keys() == {
        "max_reach_ground_m",
        "max_digging_depth_m",
        "max_dump_height_m",
        "max_cutting_height_m",
        "max_pivot_height_m",
    }
