"""Portable tasks ("curled"/"open", radius_fraction, boom assist), fit-task, any_machine.toml."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import tomllib
from machines import write_machines

from excavator_pin.cli import main
from excavator_pin.cycle import portable
from excavator_pin.cycle.fit import fit_task, task_toml
from excavator_pin.cycle.joint_trajectory import trajectory
from excavator_pin.cycle.task_file import load_task, parse_task
from excavator_pin.errors import TaskError, UnreachableError
from excavator_pin.model import kinematics as kin
from excavator_pin.model.loader import load
from excavator_pin.model.working_range import envelope

REPO = Path(__file__).resolve().parents[1]
ANY = REPO / "tasks" / "any_machine.toml"


@pytest.fixture(scope="module")
def exc():
    return load()


@pytest.fixture(scope="module")
def machines(tmp_path_factory):
    folder = tmp_path_factory.mktemp("machines")
    paths = {"default": None, "long_arm": str(REPO / "models" / "excavator_16t_long_arm.urdf")}
    paths.update(write_machines(folder))
    return {k: load(p) for k, p in paths.items()}


def _data(path=None):
    return tomllib.loads((path or REPO / "tasks" / "default_cycle.toml").read_text())


def test_curled_and_open_are_the_bucket_limits_less_the_margin(exc):
    ch = kin.chain(exc)
    lo, hi = ch.lower[3], ch.upper[3]
    assert portable.bucket_joint(exc, "open", 0.05, "k") == pytest.approx(hi - 0.05)
    assert portable.bucket_joint(exc, "curled", 0.1, "k") == pytest.approx(lo + 0.1)
    with pytest.raises(TaskError, match="dig.bucket_margin_rad = 4"):
        portable.bucket_joint(exc, "open", 4.0, "dig.bucket_margin_rad")


def test_curled_end_of_cut_holds_the_bucket_at_its_limit(exc):
    data = _data()
    data["dig"]["end_cutting_angle_rad"] = "curled"
    data["unload"]["cutting_angle_rad"] = "open"
    data["unload"]["bucket_margin_rad"] = 0.2
    tr = trajectory(exc, parse_task(data))
    ch = kin.chain(exc)
    assert tr.poses["end_of_cut"][3] == pytest.approx(ch.lower[3] + 0.05, abs=1e-12)
    end = tr.poses["end_of_discharge"]
    assert end[3] == pytest.approx(ch.upper[3] - 0.2, abs=1e-9)
    r, z, _ = kin.outer_coordinates(exc, end)  # the tip still where the task puts it
    assert (float(r), float(z)) == pytest.approx((5.5, 3.0), abs=1e-6)


def test_bad_portable_values_name_the_key(exc):
    data = _data()
    data["dig"]["end_cutting_angle_rad"] = "closed"
    with pytest.raises(TaskError, match="dig.end_cutting_angle_rad = 'closed'.*'curled'"):
        parse_task(data)
    data = _data()
    data["dig"]["end_cutting_angle_rad"] = "curled"
    data["dig"]["bucket_margin_rad"] = 6.0  # in its range, beyond the bucket's span
    with pytest.raises(TaskError, match="dig.bucket_margin_rad = 6 rad lies outside"):
        trajectory(exc, parse_task(data))
    data = _data()
    data["dig"]["radius_fraction"] = 0.7
    with pytest.raises(TaskError, match="exactly one of dig.radius_m and dig.radius_fraction"):
        parse_task(data)
    del data["dig"]["radius_m"]
    data["dig"]["radius_fraction"] = 1.2
    with pytest.raises(TaskError, match=r"dig.radius_fraction = 1.2 must be in \(0, 1\]"):
        parse_task(data)


def test_radius_fraction_is_of_the_reach_on_the_surface(exc):
    data = _data()
    del data["dig"]["radius_m"]
    data["dig"]["radius_fraction"] = 0.75
    tr = trajectory(exc, parse_task(data))
    r = float(kin.outer_coordinates(exc, tr.poses["start_of_cut"])[0])
    assert r == pytest.approx(0.75 * envelope(exc, 0.0).max_reach_ground, abs=1e-6)
    assert tr.task.dig.radius == pytest.approx(r, abs=1e-6)


def test_default_task_keeps_its_trajectory_bit_for_bit(exc):
    task = load_task()
    a = trajectory(exc, task)
    b = trajectory(exc, task.replace(dig=replace(task.dig, boom_assist=True)))
    # the default cut reaches its depth with the boom held: the assist changes nothing
    assert np.array_equal(a.q, b.q) and np.array_equal(a.ddq, b.ddq)


def test_unreachable_depth_names_key_and_nearest_value(machines):
    exc = machines["excavator_20t"]
    with pytest.raises(UnreachableError, match="dig.depth_m = 0.3 m cannot be reached") as err:
        trajectory(exc, load_task())
    assert err.value.key == "dig.depth_m"
    fitted, changes = fit_task(exc, load_task())
    assert changes and changes[0].startswith("dig.depth_m: 0.3 → ")
    assert fitted.dig.depth < 0.3
    tr = trajectory(exc, fitted)
    z = kin.outer_of_state(kin.chain(exc), kin.placements(kin.chain(exc), tr.q))[1]
    assert -z.min() == pytest.approx(fitted.dig.depth, abs=1e-3)  # solved on 150 samples


def test_boom_assist_reaches_the_depth_and_returns(machines):
    exc = machines["excavator_20t"]
    task = load_task()
    tr = trajectory(exc, task.replace(dig=replace(task.dig, boom_assist=True)))
    ch = kin.chain(exc)
    z = kin.outer_of_state(ch, kin.placements(ch, tr.q))[1]
    dig = tr.mask("digging")
    assert -z[dig].min() == pytest.approx(0.3, abs=2e-3)  # the path sampled more finely
    boom = tr.q[:, 1]
    assert boom[dig].min() < boom[0] - 1e-3  # lowered during the cut
    assert boom[dig][-1] == pytest.approx(boom[0], abs=1e-12)  # and back at its end
    # dq, ddq are the derivatives of q (central differences)
    h = 1 / tr.rate
    dq = np.gradient(boom, h)
    assert np.allclose(dq[2:-2], tr.dq[2:-2, 1], atol=5e-3)
    assert np.isfinite(tr.ddq).all()


def test_any_machine_runs_on_four_machines(machines):
    task = load_task(ANY)
    for label, exc in machines.items():
        tr = trajectory(exc, task)
        ch = kin.chain(exc)
        z = kin.outer_of_state(ch, kin.placements(ch, tr.q))[1]
        assert -z[tr.mask("digging")].min() == pytest.approx(0.27, abs=2e-3), label


def test_task_toml_reads_back_equal(tmp_path, exc):
    task = fit_task(exc, load_task(ANY))[0]
    path = tmp_path / "t.toml"
    path.write_text(task_toml(task, "a comment"))
    back = load_task(path)
    assert back == task.replace(source=str(path))


def test_simulate_fit_task_writes_the_fitted_task(tmp_path, machines, capsys):
    urdf = str(machines["excavator_20t"].path)
    assert main(["simulate", urdf, "--hydraulics", "none", "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "dig.depth_m = 0.3 m cannot be reached" in err and "nearest feasible" in err
    out = tmp_path / "b"
    assert main(["simulate", urdf, "--hydraulics", "none", "--out", str(out), "--fit-task"]) == 0
    assert "fit-task: dig.depth_m: 0.3 → " in capsys.readouterr().out
    fitted = load_task(out / "fitted_task.toml")
    assert fitted.dig.depth < 0.3
