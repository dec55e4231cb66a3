"""A swing driven by its motor (issue 10, item 5): the "torque_limited" phase character."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import excavator_pin as ep
from excavator_pin.cli import main
from excavator_pin.cycle.swing_drive import swing_inertia, torque_limited_motion
from excavator_pin.drives.limits import swing_torques
from excavator_pin.errors import TaskError

REPO = Path(__file__).resolve().parents[1]
DEFAULT = (REPO / "tasks" / "default_cycle.toml").read_text(encoding="utf-8")
TRANSFER = "swing = { start = 0.31, end = 0.56, accel = 0.30, decel = 0.30 }"
RETURN = "swing = { start = 0.69, end = 0.96, accel = 0.30, decel = 0.30 }"
LIMITED = 'profile = "torque_limited"'


@pytest.fixture(scope="module")
def exc():
    return ep.load()


def _task(tmp_path, text, name="t.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _limited(text):
    text = text.replace(TRANSFER, f"swing = {{ start = 0.31, end = 0.56, {LIMITED} }}")
    return text.replace(RETURN, f"swing = {{ start = 0.69, end = 0.96, {LIMITED} }}")


@pytest.mark.parametrize("tau_b", [40e3, 53e3])
def test_constant_inertia_closed_form(tau_b):
    """Bang-bang at constant J: T = sqrt(2·θ·J·(1/τa + 1/τb)); 2·sqrt(θJ/τ) when equal."""
    J, theta, tau_a, dt = 9.0e4, 1.5708, 40e3, 1e-3
    n = 6000
    zero = np.zeros(n)
    dyn = (np.full(n, J), zero, zero, zero)
    ang, w, acc, stop = torque_limited_motion(dyn, -theta, dt, (tau_a, tau_b), math.inf, "k")
    closed = math.sqrt(2 * theta * J * (1 / tau_a + 1 / tau_b))
    if tau_b == tau_a:
        assert closed == pytest.approx(2 * math.sqrt(theta * J / tau_a))
    assert stop == pytest.approx(closed, abs=2 * dt)
    assert ang[-1] == pytest.approx(-theta, abs=1e-12)
    moving = np.abs(w) > 0
    assert np.abs(w).max() == pytest.approx(tau_a / J * closed / (1 + tau_a / tau_b), rel=2e-3)
    # accelerating and braking moments J·θ̈ at the given torques (but the switch sample, the
    # mean of both, and the stop's partial step)
    m = np.abs(J * acc[moving][2:-2])
    at = np.isclose(m, tau_a, rtol=2e-3) | np.isclose(m, tau_b, rtol=2e-3)
    assert (~at).sum() <= 1


def test_swing_inertia_against_pinocchio_crba(exc):
    """J = M[swing, swing] of Pinocchio's CRBA + the payload as a point mass m·ρ²."""
    rng = np.random.default_rng(3)
    q = np.column_stack(
        [rng.uniform(lo, hi, 5) for lo, hi in zip(exc.lower, exc.upper, strict=True)]
    )
    m = np.array([0.0, 500.0, 1000.0, 0.0, 250.0])
    J = swing_inertia(exc, q, m)
    model, data = exc.model, exc.model.createData()
    iv, jid = exc.idx_v[0], exc.joint_ids[0]
    for k in range(5):
        qc = exc.configuration(q[k])
        M = pin.crba(model, data, qc)
        pin.computeJointJacobians(model, data, qc)
        pin.updateFramePlacements(model, data)
        a = pin.getJointJacobian(model, data, jid, pin.WORLD)[3:, iv]  # swing axis, world
        r = data.oMf[exc.payload_frame].translation - data.oMi[jid].translation
        rho2 = float(r @ r - (r @ a) ** 2)
        assert J[k] == pytest.approx(M[iv, iv] + m[k] * rho2, rel=1e-9)


def test_cycle_swing_at_its_relief_moments(exc, tmp_path):
    """The full dynamics (other joints moving, payload) keep the swing moment at relief."""
    hyd = ep.load_hydraulics(exc)
    result = ep.simulate(exc, _task(tmp_path, _limited(DEFAULT)))
    tau_a, tau_b = swing_torques(hyd)
    m, w = result.M_dynamic[:, 0], result.dq[:, 0]
    for ph in (p for p in result.trajectory.phases if p.segment == "swing"):
        sign = math.copysign(1.0, ph.q_end - ph.q_start)
        acc = (result.t > ph.start + 0.01) & (result.t < ph.accel_end - 0.01)
        brk = (result.t > ph.decel_start + 0.01) & (result.t < ph.end - 0.01)
        assert np.allclose(sign * m[acc], tau_a, rtol=3e-3)
        assert np.allclose(sign * m[brk], -tau_b, rtol=3e-3)
        after = (result.t > ph.end + 1e-3) & (result.t < ph.end + 0.5)
        assert np.all(w[after] == 0)
        i = np.searchsorted(result.t, ph.end + 1e-3)
        assert result.q[i, 0] == pytest.approx(ph.q_end, abs=1e-12)
    # the swing limits are then met (the drive at relief, within the integration's 0.3 %)
    drives = ep.drive_states(exc, hyd, result.q, result.dq, result.M_dynamic)
    assert drives.p_swing.max() / hyd.swing.relief_pressure == pytest.approx(1.0, abs=3e-3)


def test_without_a_sidecar_the_key_is_named(exc, tmp_path, capsys):
    path = _task(tmp_path, _limited(DEFAULT))
    with pytest.raises(TaskError, match=r"phases\.transfer\.swing\.profile = 'torque_limited'"):
        ep.simulate(exc, path, hydraulics="none")
    out = tmp_path / "out"
    assert main(["simulate", "--task", str(path), "--hydraulics", "none", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "phases.transfer.swing.profile" in err[0] and not out.exists()


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            "bucket = { start = 0.56, end = 0.68, accel = 0.25, decel = 0.25 }",
            f"bucket = {{ start = 0.56, end = 0.68, {LIMITED} }}",
            "is for the swing only",
        ),
        (TRANSFER, 'swing = { start = 0.31, end = 0.56, profile = "fast" }', "valid: 'torque"),
        (TRANSFER, "swing = { start = 0.31, end = 0.56, profile = 3 }", "must be a string"),
        (TRANSFER, f"swing = {{ start = 0.31, end = 0.36, {LIMITED} }}", "needs more than"),
        (TRANSFER, f"swing = {{ start = 0.31, end = 0.48, {LIMITED} }}", "needs more than"),
    ],
)
def test_bad_torque_limited_phases(exc, tmp_path, old, new, message):
    assert old in DEFAULT
    path = _task(tmp_path, DEFAULT.replace(old, new))
    with pytest.raises(TaskError, match=message):
        ep.simulate(exc, path)


def test_a_swing_alone_in_a_cycle_takes_the_closed_form_time(exc, tmp_path):
    """Boom and arm lift first, then the loaded swing turns alone: J is constant over it."""
    text = DEFAULT.replace(
        "boom = { start = 0.31, end = 0.52, accel = 0.25, decel = 0.30 }",
        "boom = { start = 0.31, end = 0.36, accel = 0.25, decel = 0.30 }",
    ).replace(
        "arm = { start = 0.32, end = 0.54, accel = 0.25, decel = 0.25 }",
        "arm = { start = 0.32, end = 0.36, accel = 0.25, decel = 0.25 }",
    )
    text = text.replace(TRANSFER, f"swing = {{ start = 0.36, end = 0.56, {LIMITED} }}")
    result = ep.simulate(exc, _task(tmp_path, text))
    (ph,) = [
        p for p in result.trajectory.phases if p.operation == "transfer" and p.segment == "swing"
    ]
    i = np.searchsorted(result.t, ph.start + 0.5)
    J = swing_inertia(exc, result.q[i : i + 1], result.m_payload[i : i + 1])[0]
    assert result.m_payload[i] > 500  # loaded
    tau_a, tau_b = swing_torques(ep.load_hydraulics(exc))
    closed = math.sqrt(2 * abs(ph.q_end - ph.q_start) * J * (1 / tau_a + 1 / tau_b))
    assert ph.end - ph.start == pytest.approx(closed, abs=2e-3)
