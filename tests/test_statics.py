"""Static driving moments: the batched paths against plain per-pose Pinocchio and identities."""

from __future__ import annotations

import dataclasses
import re
import warnings

import numpy as np
import pinocchio as pin
import pytest

import excavator_pin as ep
from excavator_pin.errors import GridError
from excavator_pin.model.loader import default_model_path
from excavator_pin.workspace.fast_statics import fast_path_unsupported
from excavator_pin.workspace.loads import DiggingForce, WorldWrench
from excavator_pin.workspace.statics import static_moments, static_moments_loop

RTOL = 1e-9  # relative to the largest magnitude of the compared array


def assert_rel(actual, expected, rtol=RTOL):
    actual, expected = np.asarray(actual), np.asarray(expected)
    scale = max(np.max(np.abs(expected)), 1e-300)
    err = np.max(np.abs(actual - expected))
    assert err <= rtol * scale, f"max error {err:.3g} > {rtol:g} × {scale:.3g}"


def _text() -> str:
    return default_model_path().read_text()


def _joint_block(text: str, name: str) -> tuple[int, int]:
    start = text.index(f'<joint name="{name}"')
    return start, text.index("</joint>", start)


def _edit_joint(text: str, name: str, old: str, new: str) -> str:
    a, b = _joint_block(text, name)
    block = text[a:b]
    assert old in block, (name, old)
    return text[:a] + block.replace(old, new) + text[b:]


def variant(kind: str) -> str:
    """URDF text of a model variant that stresses the fast path's generality."""
    t = _text()
    if kind == "flipped":  # pitch axes +y: every sign reversed
        for name in ("boom", "arm", "bucket"):
            a, b = _joint_block(t, name)
            block = t[a:b].replace('xyz="0.0 -1.0 0.0"', 'xyz="0.0 1.0 0.0"')
            lo = float(re.search(r'lower="([^"]+)"', block).group(1))
            hi = float(re.search(r'upper="([^"]+)"', block).group(1))
            block = re.sub(r'lower="[^"]+"', f'lower="{-hi}"', block)
            block = re.sub(r'upper="[^"]+"', f'upper="{-lo}"', block)
            t = t[:a] + block + t[b:]
    elif kind == "extra":  # a moving joint off the chain, on the arm
        t = t.replace(
            "</robot>",
            """  <link name="thumb">
    <inertial><origin xyz="0.3 0.1 -0.2" rpy="0 0 0" /><mass value="95.0" />
      <inertia ixx="2" ixy="0" ixz="0" iyy="3" iyz="0" izz="2" /></inertial>
  </link>
  <joint name="thumb_joint" type="revolute">
    <parent link="arm_link" /><child link="thumb" />
    <origin xyz="2.2 0.0 -0.3" rpy="0.1 0.2 0.3" /><axis xyz="0 1 0" />
    <limit lower="-1" upper="1" effort="1000" velocity="1" />
  </joint>
</robot>""",
        )
    elif kind == "continuous":  # continuous bucket (cos/sin coordinates)
        t = t.replace(
            '<joint name="bucket" type="revolute">', '<joint name="bucket" type="continuous">'
        )
    elif kind == "offset":  # swing pivot off the origin, rotated frames
        t = _edit_joint(t, "swing", 'xyz="0.0 0.0 1.0"', 'xyz="0.15 -0.05 1.0"')
        t = _edit_joint(t, "bucket_tip_joint", 'rpy="0.0 0.0 0.0"', 'rpy="0.3 -0.2 0.1"')
        t = _edit_joint(t, "bucket_payload_joint", 'rpy="0.0 0.0 0.0"', 'rpy="-0.4 0.1 0.7"')
        t = _edit_joint(t, "arm", 'rpy="0.0 0.0 0.0"', 'rpy="0.0 0.25 0.0"')
    else:
        raise ValueError(kind)
    return t


@pytest.fixture(scope="module")
def exc():
    return ep.load()


@pytest.fixture(scope="module")
def variants(tmp_path_factory):
    folder = tmp_path_factory.mktemp("variants")
    out = {}
    for kind in ("flipped", "extra", "continuous", "offset"):
        path = folder / f"{kind}.urdf"
        path.write_text(variant(kind))
        out[kind] = ep.load(path)
    return out


def random_angles(exc, n, seed):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(exc.lower), exc.lower, -np.pi)
    hi = np.where(np.isfinite(exc.upper), exc.upper, np.pi)
    return rng.uniform(lo, hi, size=(n, 4))


LOADS = {
    "gravity": (0.0, None),
    "payload": (1300.0, None),
    "world_wrench": (0.0, WorldWrench((32e3, -11e3, 47e3), (2.5e3, -4e3, 1.5e3))),
    "payload_world_force": (900.0, WorldWrench((-60e3, 0.0, -25e3))),
    "bucket_digging": (700.0, DiggingForce("bucket", 85e3)),
    "arm_digging": (0.0, DiggingForce("arm", 60e3)),
}


@pytest.mark.parametrize("method", ["fast", "pinocchio"])
@pytest.mark.parametrize("load", list(LOADS))
def test_batched_equals_per_pose_compute_static_torque(exc, method, load):
    payload, tip_load = LOADS[load]
    angles = random_angles(exc, 120, seed=list(LOADS).index(load))
    ref = static_moments_loop(exc, angles, payload=payload, tip_load=tip_load)
    got = static_moments(exc, angles, payload=payload, tip_load=tip_load, method=method)
    assert got.method == method
    assert_rel(got.M_static, ref.M_static)
    assert_rel(got.support, ref.support)
    assert_rel(got.tip, ref.tip)
    assert_rel(got.radius, ref.radius)


@pytest.mark.parametrize("kind", ["flipped", "extra", "continuous", "offset"])
@pytest.mark.parametrize("load", ["payload", "world_wrench", "bucket_digging", "arm_digging"])
def test_fast_path_on_model_variants(variants, kind, load):
    exc = variants[kind]
    payload, tip_load = LOADS[load]
    angles = random_angles(exc, 60, seed=7)
    ref = static_moments_loop(exc, angles, payload=payload, tip_load=tip_load)
    got = static_moments(exc, angles, payload=payload, tip_load=tip_load, method="fast")
    assert_rel(got.M_static, ref.M_static)
    assert_rel(got.support, ref.support)
    assert_rel(got.tip, ref.tip)


def test_reversed_axes_reverse_every_moment_including_digging(exc, variants):
    """The digging sense comes from the model: flip the pitch axes and the physics is the same,
    every pitch moment changes sign, and the digging resistance still opposes the digging."""
    flipped = variants["flipped"]
    angles = random_angles(exc, 80, seed=3)
    mirrored = angles * np.array([1, -1, -1, -1])
    for load in ("payload", "bucket_digging", "arm_digging"):
        payload, tip_load = LOADS[load]
        a = static_moments(exc, angles, payload=payload, tip_load=tip_load)
        b = static_moments(flipped, mirrored, payload=payload, tip_load=tip_load)
        assert_rel(b.tip, a.tip)
        assert_rel(b.M_static[:, 1:], -a.M_static[:, 1:])
        assert_rel(b.support, a.support)


def _frames(exc, q):
    model, data = exc.model, exc.model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return data


def test_tip_wrench_does_virtual_work_by_finite_differences(exc):
    """M_load,i = −(∂r_tip/∂θ_i)·F − ω_i·M_w, with ∂r/∂θ and ω from finite differences of FK."""
    load = WorldWrench((41e3, 17e3, -29e3), (3e3, -6e3, 2e3))
    angles = random_angles(exc, 12, seed=11)
    with_load = static_moments(exc, angles, tip_load=load).M_static
    without = static_moments(exc, angles).M_static
    h = 1e-6
    for p, a in enumerate(angles):
        for i in range(4):
            da = np.zeros(4)
            da[i] = h
            d1 = _frames(exc, exc.configuration(a + da)).oMf[exc.tip_frame]
            d0 = _frames(exc, exc.configuration(a - da)).oMf[exc.tip_frame]
            v = (d1.translation - d0.translation) / (2 * h)
            w = pin.log3(d1.rotation @ d0.rotation.T) / (2 * h)
            expected = -(v @ load.force) - (w @ load.moment)
            assert with_load[p, i] - without[p, i] == pytest.approx(expected, rel=1e-6, abs=1e-3)


def test_payload_adds_exactly_its_point_mass_gravity_moment(exc):
    angles = random_angles(exc, 40, seed=5)
    mass = 1250.0
    g = np.array(exc.model.gravity.linear)
    for method in ("fast", "pinocchio"):
        dm = (
            static_moments(exc, angles, payload=mass, method=method).M_static
            - static_moments(exc, angles, method=method).M_static
        )
        for p, a in enumerate(angles):
            data = _frames(exc, exc.configuration(a))
            r = data.oMf[exc.payload_frame].translation
            for i, jid in enumerate(exc.joint_ids):
                axis = np.asarray(data.joints[jid].S).reshape(6, -1)[3:6, 0]
                e = data.oMi[jid].rotation @ axis
                expected = -e @ np.cross(r - data.oMi[jid].translation, mass * g)
                assert dm[p, i] == pytest.approx(expected, rel=1e-9, abs=1e-6)


def test_support_reaction_balances_every_load(exc):
    """Equilibrium of the whole machine: support = −(weights + soil wrench) about the origin."""
    angles = random_angles(exc, 30, seed=8)
    payload = 800.0
    for tip_load in (LOADS["world_wrench"][1], LOADS["bucket_digging"][1]):
        res = static_moments(exc, angles, payload=payload, tip_load=tip_load)
        ref = static_moments_loop(exc, angles, payload=payload, tip_load=tip_load)
        g = np.array(exc.model.gravity.linear)
        for p, a in enumerate(angles):
            q = exc.configuration(a)
            data = exc.model.createData()
            com = pin.centerOfMass(exc.model, data, q)
            data = _frames(exc, q)
            r_pay = data.oMf[exc.payload_frame].translation
            r_tip = data.oMf[exc.tip_frame].translation
            if isinstance(tip_load, WorldWrench):
                w, mw = tip_load.force, tip_load.moment
            else:  # the soil force, read off the reference loop's support change
                w = -(ref.support[p, :3] + (exc.total_mass + payload) * g)
                mw = np.zeros(3)
                assert np.linalg.norm(w) == pytest.approx(tip_load.force, rel=1e-9)
            force = -(exc.total_mass + payload) * g - w
            moment = -(
                np.cross(com, exc.total_mass * g)
                + np.cross(r_pay, payload * g)
                + np.cross(r_tip, w)
                + mw
            )
            assert_rel(res.support[p], np.concatenate([force, moment]))


@pytest.mark.parametrize("joint", ["bucket", "arm"])
def test_digging_force_opposes_the_digging_motion(exc, joint):
    """|W| = F, W ∥ −(tip velocity of the digging joint moving in its digging sense), and the
    digging joint's extra moment is F times the tip's distance from its axis, in that sense.
    For the default model the digging sense is negative (bucket curls, arm pulls in)."""
    force = 70e3
    angles = random_angles(exc, 50, seed=13)
    loaded = static_moments(exc, angles, tip_load=DiggingForce(joint, force))
    bare = static_moments(exc, angles)
    d = ["swing", "boom", "arm", "bucket"].index(joint)
    jid = exc.joint_ids[d]
    for p, a in enumerate(angles):
        w = -(loaded.support[p, :3] - bare.support[p, :3])
        assert np.linalg.norm(w) == pytest.approx(force, rel=1e-9)
        q = exc.configuration(a)
        data = exc.model.createData()
        jac = pin.computeFrameJacobian(exc.model, data, q, exc.tip_frame, pin.LOCAL_WORLD_ALIGNED)
        v = jac[:3, exc.idx_v[d]]  # tip velocity per unit joint rate
        assert w @ v == pytest.approx(np.linalg.norm(w) * np.linalg.norm(v), rel=1e-9)
        dm = loaded.M_static[p, d] - bare.M_static[p, d]
        lever = np.linalg.norm(
            np.cross(
                data.oMi[jid].rotation @ np.asarray(data.joints[jid].S).reshape(6, -1)[3:6, 0],
                data.oMf[exc.tip_frame].translation - data.oMi[jid].translation,
            )
        )
        assert dm == pytest.approx(-force * lever, rel=1e-9)


def composite_bucket(exc):
    """The same machine rebuilt with its bucket joint wrapped in a JointModelComposite."""
    src = exc.model
    model = pin.Model()
    model.gravity, model.name = src.gravity, src.name
    data = src.createData()
    pin.forwardKinematics(src, data, pin.neutral(src))
    for j in range(1, src.njoints):
        joint = src.joints[j]
        if j == exc.joint_ids[3]:
            axis = np.asarray(data.joints[j].S).reshape(6, -1)[3:6, 0]
            joint = pin.JointModelComposite(pin.JointModelRevoluteUnaligned(axis))
        jid = model.addJoint(src.parents[j], joint, src.jointPlacements[j], src.names[j])
        model.appendBodyToJoint(jid, src.inertias[j], pin.SE3.Identity())
    for frame in list(src.frames)[1:]:
        model.addFrame(pin.Frame(frame), False)
    return dataclasses.replace(exc, model=model, data=model.createData())


def test_fallback_is_chosen_and_announced_when_the_fast_path_cannot(exc):
    odd = composite_bucket(exc)
    assert "JointModelComposite" in fast_path_unsupported(odd)
    assert fast_path_unsupported(exc) is None
    angles = random_angles(exc, 20, seed=2)
    for load in ("payload_world_force", "bucket_digging"):
        payload, tip_load = LOADS[load]
        with pytest.warns(RuntimeWarning, match="fast path cannot"):
            res = static_moments(odd, angles, payload=payload, tip_load=tip_load)
        assert res.method == "pinocchio"
        ref = static_moments_loop(exc, angles, payload=payload, tip_load=tip_load)
        assert_rel(res.M_static, ref.M_static)
        assert_rel(res.support, ref.support)
    with pytest.raises(GridError, match="fast path cannot"):
        static_moments(odd, angles, method="fast")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        static_moments(exc, angles)  # the default model: no warning


@pytest.mark.parametrize(
    "bad, match",
    [
        (dict(payload=-1.0), "payload"),
        (dict(payload=float("nan")), "payload"),
        (dict(method="magic"), "method"),
        (dict(tip_load=(1.0, 2.0, 3.0)), "tip_load"),
    ],
)
def test_bad_loads_raise_grid_error(exc, bad, match):
    with pytest.raises(GridError, match=match):
        static_moments(exc, np.zeros((2, 4)), **bad)


def test_bad_tip_loads_and_angles_raise_grid_error(exc):
    with pytest.raises(GridError, match="'boom'"):
        DiggingForce("boom", 1e3)
    with pytest.raises(GridError, match="-5"):
        DiggingForce("bucket", -5.0)
    with pytest.raises(GridError, match="finite"):
        WorldWrench((1.0, float("nan"), 0.0))
    with pytest.raises(GridError, match="3 numbers"):
        WorldWrench((1.0, 2.0))
    with pytest.raises(GridError, match="N×4"):
        static_moments(exc, np.zeros((3, 3)))
    with pytest.raises(GridError, match="NaN"):
        static_moments(exc, np.full((1, 4), np.nan))


def test_fast_path_on_the_foundations_user_and_varied_urdfs(user_urdf, varied_urdf, tmp_path):
    """Other names, no floating joint, a continuous swing (RUBZ), a flipped boom axis, a
    different design: the fast path still equals computeStaticTorque pose by pose."""
    from conftest import USER_ROLES, make_user_urdf

    flipped = make_user_urdf(tmp_path / "flipped.urdf", flip_boom=True)
    models = [ep.load(user_urdf, USER_ROLES), ep.load(flipped, USER_ROLES), ep.load(varied_urdf)]
    assert models[0].continuous[0]
    for exc in models:
        for load in ("payload_world_force", "bucket_digging", "arm_digging"):
            payload, tip_load = LOADS[load]
            angles = random_angles(exc, 40, seed=21)
            ref = static_moments_loop(exc, angles, payload=payload, tip_load=tip_load)
            got = static_moments(exc, angles, payload=payload, tip_load=tip_load)
            assert got.method == "fast"
            assert_rel(got.M_static, ref.M_static)
            assert_rel(got.support, ref.support)
