"""``simulate(method="pinocchio")`` (issue 10, item 8): pin.rnea sample by sample equals the
vectorised recursion to 1e-9 of the moment scale, on every shipped model and task."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import EXAMPLE_ROLES

import excavator_pin as ep
from excavator_pin.cli import main
from excavator_pin.cycle.ground import Ground

REPO = Path(__file__).resolve().parents[1]
USER_ROLES = EXAMPLE_ROLES
MODELS = sorted(REPO.glob("models/*.urdf")) + [REPO / "examples" / "my_excavator.urdf"]
TASKS = sorted(REPO.glob("tasks/*.toml")) + [REPO / "examples" / "my_cycle.toml"]
VECTORS = "M_static M_dynamic P F_base M_base F_joint M_joint W Mw".split()
OTHERS = "m_payload E_kin E_pot P_resistance h V_cut chain_radius chain_height".split()


def _load(path):
    return ep.load(path, USER_ROLES if path.parent.name == "examples" else None)


def _agree(a, b):
    scale = np.abs(a.M_dynamic).max()
    for f in VECTORS:
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-9 * scale)
    for f in OTHERS:
        x, y = getattr(a, f), getattr(b, f)
        np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-9 * max(np.abs(x).max(), 1.0))
    da, db = a.summary.to_dict(), b.summary.to_dict()
    assert da.keys() == db.keys()
    assert da["cut"]["fill_check"] == db["cut"]["fill_check"]


@pytest.mark.parametrize("model", MODELS, ids=lambda p: p.stem)
@pytest.mark.parametrize("task_path", TASKS, ids=lambda p: p.stem)
def test_pinocchio_equals_the_recursion(model, task_path):
    exc = _load(model)
    task = ep.load_task(task_path).replace(rate=50.0)  # every sample checked, few of them
    _agree(ep.cycle.simulate(exc, task), ep.cycle.simulate(exc, task, method="pinocchio"))


def test_pinocchio_on_a_slope_turns_the_base_not_gravity():
    """The recursion tilts gravity into the undercarriage frame; Pinocchio turns its floating
    base and keeps gravity vertical: the same moments, reactions and energies."""
    exc = ep.load()
    task = ep.load_task().replace(rate=50.0, ground=Ground(8.0, -11.0))
    _agree(ep.cycle.simulate(exc, task), ep.cycle.simulate(exc, task, method="pinocchio"))


def test_top_level_simulate_and_cli_method(tmp_path, capsys):
    exc = ep.load()
    task = ep.load_task().replace(rate=50.0)
    a = ep.simulate(exc, task)
    b = ep.simulate(exc, task, method="pinocchio")
    assert list(a.extra_columns) == list(b.extra_columns)
    np.testing.assert_allclose(
        b.extra_columns["stability_margin_m"], a.extra_columns["stability_margin_m"], atol=1e-9
    )
    with pytest.raises(ep.ExcavatorPinError, match=r"method = 'rk4'; valid: fast, pinocchio"):
        ep.simulate(exc, task, method="rk4")
    out = tmp_path / "pin"
    small = tmp_path / "small.toml"
    text = (REPO / "tasks" / "default_cycle.toml").read_text()
    small.write_text(text.replace("rate_hz = 1000.0", "rate_hz = 50.0"))
    assert main(["simulate", "--task", str(small), "--method", "pinocchio", "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["method"] == "pinocchio"
    assert main(["simulate", "--method", "rk4", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invalid choice: 'rk4'" in err[0]
