"""Batched point-load statics against Pinocchio, and stability from the support reaction."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import DEFAULT_URDF, make_massless_beyond

import excavator_pin
from excavator_pin.drives.sidecar import load_hydraulics
from excavator_pin.drives.stability import (
    TIPPING_LINES,
    Footprint,
    centre_of_pressure,
    segment_centres,
    segment_masses,
    stability,
    support_moments,
)
from excavator_pin.model import kinematics as kin
from excavator_pin.ratings.iso6015 import linear_limit
from excavator_pin.workspace.statics import point_force_moments, static_moments


@pytest.fixture(scope="module")
def exc():
    return excavator_pin.load(DEFAULT_URDF)


@pytest.fixture(scope="module")
def footprint(exc):
    return load_hydraulics(exc).footprint


def _angles(exc, n, rng):
    lo = np.where(np.isfinite(exc.lower), exc.lower, -np.pi)
    hi = np.where(np.isfinite(exc.upper), exc.upper, np.pi)
    return rng.uniform(lo, hi, size=(n, 4))


def _rnea_point_force(model, exc, q, point, force, joint):
    """Plain per-pose Pinocchio: rnea(q, 0, 0, fext) with a world force at a world point."""
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    fext = pin.StdVec_Force()
    for _j in range(model.njoints):
        fext.append(pin.Force.Zero())
    fext[joint] = data.oMi[joint].actInv(pin.Force(force, np.cross(point, force)))
    tau = pin.rnea(model, data, q, np.zeros(model.nv), np.zeros(model.nv), fext)
    return tau


def _support(exc, data, tau):
    base = data.oMi[exc.base_joint].rotation
    return base @ tau[:3], base @ tau[3:6]


def test_point_force_moments_equal_rnea_with_fext(exc):
    """A world force at the tip (on the bucket) and at the bucket pivot (on the arm), gravity
    off: the batched moments and support equal rnea with fext, pose by pose, 1e-9."""
    rng = np.random.default_rng(12)
    angles = _angles(exc, 20, rng)
    model = pin.Model(exc.model)
    model.gravity.setZero()
    forces = rng.normal(0, 5e4, (20, 3))
    st = kin.placements(kin.chain(exc), angles)
    for body, points, joint in (
        ("bucket", st.tip, exc.joint_ids[3]),
        ("arm", st.p[:, 3], exc.joint_ids[2]),
    ):
        loads = point_force_moments(exc, angles, points, forces, body)
        for i, a in enumerate(angles):
            q = exc.configuration(a)
            data = model.createData()
            tau = _rnea_point_force(model, exc, q, points[i], forces[i], joint)
            pin.forwardKinematics(model, data, q)
            F, M = _support(exc, data, tau)
            scale = np.abs(tau).max()
            np.testing.assert_allclose(loads.M_static[i], tau[exc.idx_v], atol=1e-9 * scale)
            np.testing.assert_allclose(loads.support[i, :3], F, atol=1e-9 * scale)
            np.testing.assert_allclose(loads.support[i, 3:], M, atol=1e-9 * scale)


def test_segments_carry_the_whole_mass_at_its_centre(exc):
    """Segments 1–5: masses sum to the machine's, first moments to Pinocchio's centre of mass."""
    rng = np.random.default_rng(13)
    angles = _angles(exc, 20, rng)
    masses, _ = segment_masses(exc)
    coms = segment_centres(exc, angles)
    assert masses.sum() == pytest.approx(exc.total_mass, rel=1e-12)
    data = exc.model.createData()
    for a, c in zip(angles, coms, strict=True):
        com = pin.centerOfMass(exc.model, data, exc.configuration(a))
        np.testing.assert_allclose(masses @ c / masses.sum(), com, atol=1e-12)


def test_taking_the_bucket_weight_off_equals_a_massless_bucket(exc):
    """Gravity plus an upward force m_bucket·g at the bucket segment's centre = rnea of the
    model with every body beyond the bucket joint massless (how the lift chart drops it)."""
    rng = np.random.default_rng(14)
    angles = _angles(exc, 10, rng)
    model = pin.Model(exc.model)
    make_massless_beyond(model, exc.joint_ids[3])
    masses, _ = segment_masses(exc)
    g = np.array(exc.model.gravity.linear)
    up = np.broadcast_to(-masses[4] * g, (len(angles), 3))
    off = point_force_moments(exc, angles, segment_centres(exc, angles)[:, 4], up, "bucket")
    tau = static_moments(exc, angles).M_static + off.M_static
    data = model.createData()
    for i, a in enumerate(angles):
        ref = pin.rnea(model, data, exc.configuration(a), np.zeros(model.nv), np.zeros(model.nv))
        np.testing.assert_allclose(tau[i], ref[exc.idx_v], atol=1e-9 * np.abs(ref).max())


def test_linear_limit():
    g = np.array([0.0, 1.0, 5.0, -2.0, 0.0])
    w = np.array([2.0, -1.0, 1.0, 1.0, 0.0])
    out = linear_limit(g, w, -3.0, 4.0)
    np.testing.assert_allclose(out, [2.0, 4.0, 0.0, 6.0, np.inf])


def test_centre_of_pressure_of_a_point_weight():
    """A weight m·g at (x, y, z) is carried at (x, y): the centre of pressure of F = (0, 0, mg),
    M = r × F."""
    r = np.array([[0.7, -0.3, 2.0], [-1.2, 0.4, 0.5]])
    F = np.array([[0.0, 0.0, 1e4], [0.0, 0.0, 2e4]])
    M = np.cross(r, F)
    np.testing.assert_allclose(centre_of_pressure(F, M), r[:, :2], atol=1e-12)
    assert np.isnan(centre_of_pressure(np.array([0.0, 0, -1.0]), np.zeros(3))).all()


def test_support_moment_is_weight_times_distance(footprint):
    r = np.array([[0.3, 0.2, 1.0]])
    F = np.array([[0.0, 0.0, 1e5]])
    S = support_moments(footprint, F, np.cross(r, F))
    h, g = footprint.tumbler_distance / 2, footprint.track_gauge / 2
    np.testing.assert_allclose(S[0], 1e5 * np.array([h - 0.3, h + 0.3, g - 0.2, g + 0.2]))


def test_stability_identities_over_random_poses(exc, footprint):
    """M_stab − M_tip = F_z·d about the critical line; margin = least distance; the ratio is
    above 1 exactly when the margin is positive; a loaded machine can tip."""
    rng = np.random.default_rng(14)
    angles = _angles(exc, 400, rng)
    w = static_moments(exc, angles)
    pivot = kin.placements(kin.chain(exc), angles).p[:, 3]
    g = np.array(exc.model.gravity.linear)
    load = point_force_moments(exc, angles, pivot, np.broadcast_to(g * 6000.0, pivot.shape), "arm")
    total = w.support + load.support
    st = stability(exc, footprint, angles, total[:, :3], total[:, 3:])
    rows = np.arange(len(angles))
    np.testing.assert_allclose(st.M_stab - st.M_tip, total[:, 2] * st.margin, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(st.margin, st.distance.min(axis=1))
    assert np.array_equal(st.ratio > 1, st.margin > 0)
    assert (st.margin < 0).any() and (st.margin > 0).any()
    assert st.critical[rows].max() < 4
    df = st.to_dataframe()
    assert list(df.columns)[:2] == ["stability_margin_m", "stability_ratio"]
    assert set(df.tipping_line) <= set(TIPPING_LINES)
    s = st.summary(np.arange(len(angles)) * 0.1)
    assert s["stability_margin_min_m"] == pytest.approx(st.margin.min())


def test_unloaded_machine_is_stable_everywhere(exc, footprint):
    """The empty 16 t machine does not tip in any pose of its joint ranges."""
    rng = np.random.default_rng(15)
    angles = _angles(exc, 2000, rng)
    w = static_moments(exc, angles).support
    st = stability(exc, footprint, angles, w[:, :3], w[:, 3:])
    assert st.margin.min() > 0 and (st.ratio > 1).all()


def test_footprint_geometry():
    fp = Footprint(
        track_length=4.0, tumbler_distance=3.2, track_gauge=2.0, shoe_width=0.5, friction=0.5
    )
    a, n = fp.tipping_lines()
    assert np.allclose(np.abs(a).sum(axis=1), [1.6, 1.6, 1.0, 1.0])
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    outlines = fp.track_outlines()
    assert np.isclose(outlines[0][:, 1].max(), 1.25) and np.isclose(outlines[1][:, 1].min(), -1.25)
