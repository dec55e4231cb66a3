"""ISO 6015 digging forces and ISO 10567 lift capacity: each limit checked by an independent
Pinocchio call at the limiting load, and the default machine against real 14–18 t machines."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import DEFAULT_URDF, USER_ROLES, make_massless_beyond

import excavator_pin
from excavator_pin.drives.hydraulics import CYLINDER_ROLES, drive_states
from excavator_pin.drives.sidecar import load_hydraulics
from excavator_pin.drives.stability import support_moments
from excavator_pin.errors import GridError, HydraulicsError
from excavator_pin.model.excavator import JOINT_ROLES
from excavator_pin.ratings.iso6015 import iso6015, max_radius_bucket_angle
from excavator_pin.ratings.iso10567 import (
    HYDRAULIC_FACTOR,
    TIPPING_FACTOR,
    lift_capacity,
    load_point_pose,
)

#: Doosan DX140LCR (14.7 t): bucket 103 kN, arm 55.9 kN (reference data). A 16 t machine is
#: heavier and the brief's class is bucket ≈ 100 kN, arm 55–75 kN: the accepted bands.
BUCKET_BAND = (0.85 * 103e3, 1.2 * 103e3)
ARM_BAND = (55e3, 75e3)


@pytest.fixture(scope="module")
def exc():
    return excavator_pin.load(DEFAULT_URDF)


@pytest.fixture(scope="module")
def hyd(exc):
    return load_hydraulics(exc)


@pytest.fixture(scope="module")
def bucket(exc, hyd):
    return iso6015(exc, hyd, "bucket", grid=(13, 13, 49))


@pytest.fixture(scope="module")
def arm(exc, hyd):
    return iso6015(exc, hyd, "arm", grid=(31, 31, 1))


@pytest.fixture(scope="module")
def chart(exc, hyd):
    return lift_capacity(exc, hyd)


def _static(exc, angles, W=None, load=None, gravity=True, drop_bucket=False):
    """Plain Pinocchio at one pose: role-joint moments and support wrench with the soil's
    force W on the bucket at the tip and/or a hanging mass ``load`` [kg] at the bucket pivot."""
    model = pin.Model(exc.model)
    if not gravity:
        model.gravity.setZero()
    data = model.createData()
    q = exc.configuration(angles)
    pin.framesForwardKinematics(model, data, q)
    if drop_bucket:
        make_massless_beyond(model, exc.joint_ids[3])
        data = model.createData()
        pin.framesForwardKinematics(model, data, q)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    if W is not None:
        tip = data.oMf[exc.tip_frame].translation
        j = model.frames[exc.tip_frame].parentJoint
        fext[j] = fext[j] + data.oMi[j].actInv(pin.Force(W, np.cross(tip, W)))
    if load is not None:
        p = data.oMi[exc.joint_ids[3]].translation
        f = load * np.array(exc.model.gravity.linear)
        j = exc.joint_ids[2]
        fext[j] = fext[j] + data.oMi[j].actInv(pin.Force(f, np.cross(p, f)))
    tau = pin.rnea(model, data, q, np.zeros(model.nv), np.zeros(model.nv), fext)
    R = data.oMi[exc.base_joint].rotation
    return tau[exc.idx_v], R @ tau[:3], R @ tau[3:6]


def _pressures(exc, hyd, angles, moments):
    return drive_states(exc, hyd, angles[None], np.zeros((1, 4)), moments[None]).p[0]


# -- ISO 6015 -----------------------------------------------------------------------------------
def test_default_iso6015_forces_within_real_machines(bucket, arm):
    assert BUCKET_BAND[0] <= bucket.max_force <= BUCKET_BAND[1]
    assert ARM_BAND[0] <= arm.max_force <= ARM_BAND[1]
    assert bucket.max_limit.startswith("hydraulic") and arm.max_limit.startswith("hydraulic")
    assert bucket.max_force <= bucket.hydraulic_max * (1 + 1e-12)


@pytest.mark.parametrize("kind", ["bucket", "arm"])
def test_acting_cylinder_at_relief_gives_the_hydraulic_force(exc, hyd, bucket, arm, kind):
    """Weights excluded (ISO 6015 calculation): with the soil's reaction −F·u at the edge,
    the acting cylinder's working pressure is exactly its relief pressure."""
    tf = bucket if kind == "bucket" else arm
    rng = np.random.default_rng(21)
    for i in rng.choice(len(tf.force), 15, replace=False):
        W = -tf.hydraulic[i] * tf.direction[i]
        tau, _, _ = _static(exc, tf.angles[i], W=W, gravity=False)
        p = _pressures(exc, hyd, tf.angles[i], tau)
        c = CYLINDER_ROLES.index(kind)
        assert p[c] == pytest.approx(hyd.cylinder(kind).relief_pressure, rel=1e-9)
        st = drive_states(exc, hyd, tf.angles[i][None], np.zeros((1, 4)), tau[None])
        assert st.head[0, c]  # digging is the head side (the cylinder extends)


@pytest.mark.parametrize("kind", ["bucket", "arm"])
def test_each_limit_holds_exactly_at_its_force(exc, hyd, bucket, arm, kind):
    """At the limiting force of a pose (weights included): a holding cylinder reaches its
    relief, or the support's centre of pressure reaches a tipping line, or the support's
    horizontal force reaches friction × vertical force — checked with plain Pinocchio."""
    tf = bucket if kind == "bucket" else arm
    fp = hyd.footprint
    seen = set()
    for limit in np.unique(tf.limit):
        idx = np.flatnonzero(tf.limit == limit)[:5]
        for i in idx:
            F = tf.force[i]
            tau, Fs, Ms = _static(exc, tf.angles[i], W=-F * tf.direction[i])
            if limit == "tipping":
                S = support_moments(fp, Fs[None], Ms[None])[0]
                assert S.min() == pytest.approx(0.0, abs=1e-9 * np.abs(S).max())
                cop = np.array([-Ms[1], Ms[0]]) / Fs[2]
                a, n = fp.tipping_lines()
                k = int(np.argmin(S))
                assert n[k] @ (cop - a[k]) == pytest.approx(0.0, abs=1e-9)  # on the line
            elif limit == "slipping":
                assert np.hypot(Fs[0], Fs[1]) == pytest.approx(fp.friction * Fs[2], rel=1e-9)
            elif limit != f"hydraulic:{kind}":
                role = limit.split(":")[1]
                p = _pressures(exc, hyd, tf.angles[i], tau)
                assert p[CYLINDER_ROLES.index(role)] == pytest.approx(
                    hyd.cylinder(role).relief_pressure, rel=1e-9
                )
            seen.add(limit)
    assert f"hydraulic:{kind}" in seen and len(seen) >= 3


def test_force_is_the_least_limit(bucket):
    allf = np.column_stack([bucket.hydraulic, bucket.holding, bucket.tipping, bucket.slipping])
    np.testing.assert_allclose(bucket.force, allf.min(axis=1))
    assert bucket.force[bucket.best] == bucket.force.max()
    df = bucket.to_dataframe()
    assert len(df) == len(bucket.force) and "limit" in df and "F_tipping_N" in df


def test_arm_force_uses_the_farthest_bucket_position(exc, arm):
    """The arm force's bucket angle puts the edge at its largest distance from the arm pivot;
    for the default model that is the bucket in line with the arm."""
    assert np.all(arm.angles[:, 3] == arm.angles[0, 3])
    assert max_radius_bucket_angle(exc) == pytest.approx(0.0, abs=3e-3)


def test_iso6015_on_a_users_urdf_matches(exc, hyd, tmp_path):
    import shutil

    from conftest import make_user_urdf

    from excavator_pin.drives.sidecar import sidecar_path

    urdf = make_user_urdf(tmp_path / "user.urdf", flip_boom=True)
    shutil.copy(DEFAULT_URDF.with_name("excavator_16t.hydraulics.toml"), sidecar_path(urdf))
    user = excavator_pin.load(urdf, USER_ROLES)
    uh = load_hydraulics(user)
    a = iso6015(exc, hyd, "arm", grid=(9, 9, 1))
    b = iso6015(user, uh, "arm", grid=(9, 9, 1))
    np.testing.assert_allclose(np.sort(b.force), np.sort(a.force), rtol=1e-9)
    la = lift_capacity(exc, hyd, (4.5, 6.0), (1.5, 0.0))
    lb = lift_capacity(user, uh, (4.5, 6.0), (1.5, 0.0))
    np.testing.assert_allclose(lb.rated, la.rated, rtol=1e-9)


def test_iso6015_bad_input(exc, hyd):
    with pytest.raises(HydraulicsError, match="'stick'; valid: bucket, arm"):
        iso6015(exc, hyd, "stick")
    with pytest.raises(HydraulicsError, match="grid"):
        iso6015(exc, hyd, "bucket", grid=(3, 0, 3))


# -- ISO 10567 ----------------------------------------------------------------------------------
def test_rated_is_the_lesser_of_its_two_limits(chart):
    ok = np.isfinite(chart.rated)
    assert ok.sum() > 20
    expect = np.minimum(TIPPING_FACTOR * chart.tipping, HYDRAULIC_FACTOR * chart.hydraulic)
    np.testing.assert_allclose(chart.rated[ok], expect[ok], rtol=1e-12)
    tip = TIPPING_FACTOR * chart.tipping <= HYDRAULIC_FACTOR * chart.hydraulic
    assert np.array_equal(chart.limit[ok] == "tipping", tip[ok])
    assert {"tipping", "hydraulic"} <= set(chart.limit[ok])


def test_load_point_pose_reaches_the_load_point(exc):
    rng = np.random.default_rng(22)
    r, h = rng.uniform(2, 8, 200), rng.uniform(-5, 7, 200)
    pose = load_point_pose(exc, r, h)
    ok = np.isfinite(pose[:, 1])
    assert 50 < ok.sum() < 200
    model, data = exc.model, exc.model.createData()
    for a, rr, hh in zip(pose[ok], r[ok], h[ok], strict=True):
        pin.forwardKinematics(model, data, exc.configuration(a))
        p = data.oMi[exc.joint_ids[3]].translation
        assert np.hypot(p[0], p[1]) == pytest.approx(rr, abs=1e-9)
        assert p[2] == pytest.approx(hh, abs=1e-9)
        assert np.all(a[1:3] >= exc.lower[1:3]) and np.all(a[1:3] <= exc.upper[1:3])


def test_tipping_load_puts_the_centre_of_pressure_on_the_tipping_line(exc, hyd, chart):
    """At the tipping load (bucket counted as load, so dropped from the machine) the support
    reaction's centre of pressure lies on the front (over the front) or the left (over the
    side) tipping line, from plain Pinocchio."""
    fp = hyd.footprint
    a, n = fp.tipping_lines()
    line = {0: 0, 1: 2}  # front → front line, side (swung left) → left line
    checked = 0
    for d in (0, 1):
        for i, j in zip(*np.nonzero(np.isfinite(chart.tipping[d])), strict=True):
            T = chart.tipping[d, i, j]
            _, F, M = _static(exc, chart.angles[d, i, j], load=T, drop_bucket=True)
            cop = np.array([-M[1], M[0]]) / F[2]
            k = line[d]
            assert n[k] @ (cop - a[k]) == pytest.approx(0.0, abs=1e-9)
            S = support_moments(fp, F[None], M[None])[0]
            assert S.min() >= -1e-9 * np.abs(S).max()
            checked += 1
    assert checked > 30


def test_hydraulic_capacity_puts_a_cylinder_at_relief(exc, hyd, chart):
    checked = 0
    for d in (0, 1):
        for i, j in zip(*np.nonzero(np.isfinite(chart.hydraulic[d])), strict=True):
            H = chart.hydraulic[d, i, j]
            pose = chart.angles[d, i, j]
            tau, _, _ = _static(exc, pose, load=H, drop_bucket=True)
            p = _pressures(exc, hyd, pose, tau)
            role = chart.hydraulic_limit[d, i, j]
            c = CYLINDER_ROLES.index(role)
            assert p[c] == pytest.approx(hyd.cylinder(role).relief_pressure, rel=1e-9)
            assert p[1 - c] <= hyd.cylinder(CYLINDER_ROLES[1 - c]).relief_pressure * (1 + 1e-9)
            checked += 1
    assert checked > 30


def test_lift_chart_shape_like_a_brochure(chart):
    """Capacities fall with the radius at each height where the tipping limit governs, and the
    side (narrow gauge) never rates above the front (longer tumbler base)."""
    for d in (0, 1):
        for i in range(len(chart.height)):
            row = chart.rated[d, i]
            tip = (chart.limit[d, i] == "tipping") & np.isfinite(row)
            v = row[tip]
            assert np.all(np.diff(v) < 0)
    ok = np.isfinite(chart.rated[0])
    assert np.all(chart.rated[1][ok] <= chart.rated[0][ok] * (1 + 1e-12))
    t = chart.table()
    assert t["radius_m"] == list(chart.radius) and len(t["front"]["rated_kg"]) == len(chart.height)


def test_lift_chart_bad_grid(exc, hyd):
    with pytest.raises(GridError, match="radii"):
        lift_capacity(exc, hyd, (-1.0, 3.0))
    with pytest.raises(GridError, match="heights"):
        lift_capacity(exc, hyd, (3.0,), (np.nan,))


def test_role_order_is_the_packages(hyd):
    assert list(hyd.cylinders) == list(CYLINDER_ROLES) == list(JOINT_ROLES[1:])


def test_slip_limit_is_the_first_slip_with_the_machine_still_on_the_ground():
    """Brute force over F: the slip limit is the first F > 0 where |H| ≥ μ·V with V > 0."""
    from excavator_pin.ratings.iso6015 import _slip_limit

    rng = np.random.default_rng(4)
    mu = 0.5
    G = np.column_stack(
        [rng.normal(0, 2e4, 200), rng.normal(0, 2e4, 200), rng.uniform(1e5, 2e5, 200)]
    )
    W = rng.normal(0, 1.0, (200, 3))
    W[:100, 2] = -np.abs(W[:100, 2]) * 8  # half of them lift the machine off quickly
    got = _slip_limit(G, W, mu)
    F = np.linspace(0, 1e6, 400_001)
    for g, w, f_slip in zip(G, W, got, strict=True):
        H = np.hypot(g[0] + F * w[0], g[1] + F * w[1])
        V = g[2] + F * w[2]
        slips = (H >= mu * V) & (V > 0)
        expected = F[np.argmax(slips)] if slips.any() else np.inf
        if np.isinf(expected):
            assert np.isinf(f_slip) or f_slip > 1e6
        else:
            assert abs(f_slip - expected) <= 2 * (F[1] - F[0]), (g, w)
