"""Ratings on the real circuits (issue 11): each holding circuit's own (port) relief in ISO 6015
and ISO 10567, and `rate` reporting the brochure-comparable and the limit-aware figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import tomllib
from conftest import DEFAULT_URDF

import excavator_pin
from excavator_pin.cli import main
from excavator_pin.drives.sidecar import hydraulics_from_mapping
from excavator_pin.errors import HydraulicsError
from excavator_pin.ratings.iso6015 import iso6015
from excavator_pin.ratings.iso10567 import lift_capacity

SIDECAR = Path(DEFAULT_URDF).parent / "excavator_16t.hydraulics.toml"
GRID = (7, 7, 13)


@pytest.fixture(scope="module")
def exc():
    return excavator_pin.load(DEFAULT_URDF)


def _hyd(exc, **holding):
    with open(SIDECAR, "rb") as f:
        data = tomllib.load(f)
    for role, p in holding.items():
        data["cylinders"][role]["holding_relief_pressure"] = p
    return hydraulics_from_mapping(exc, data)


def test_holding_relief_defaults_to_the_relief(exc):
    hyd = _hyd(exc)
    for cyl in hyd.cylinders.values():
        assert cyl.holding_relief_pressure is None
        assert cyl.holding_force_limits() == cyl.force_limits()


def test_a_weak_holding_circuit_limits_iso6015(exc):
    base = iso6015(exc, _hyd(exc), "bucket", grid=GRID)
    weak = iso6015(exc, _hyd(exc, arm=4e6, boom=4e6), "bucket", grid=GRID)
    # the acting cylinder (the brochure figure) does not care; the limit-aware one does
    assert weak.hydraulic_max == base.hydraulic_max
    assert weak.max_force < base.max_force
    assert weak.max_limit in ("hydraulic:arm", "hydraulic:boom")
    # the holding limit scales with the port relief: linear statics, the weights aside
    arm = iso6015(exc, _hyd(exc, arm=8e6, boom=8e6), "bucket", grid=GRID)
    assert np.all(arm.holding[:, :2][np.isfinite(arm.holding[:, :2])] >= 0)
    assert arm.max_force > weak.max_force


def test_a_weak_arm_port_relief_lowers_the_lift_chart(exc):
    radii, heights = [4.5, 6.0], [0.0, 1.5]
    base = lift_capacity(exc, _hyd(exc), radii, heights)
    weak = lift_capacity(exc, _hyd(exc, arm=3e6), radii, heights)
    a, b = base.hydraulic, weak.hydraulic
    ok = np.isfinite(a) & np.isfinite(b)
    assert ok.any()
    assert np.all(b[ok] <= a[ok] + 1e-9) and np.any(b[ok] < a[ok])


def test_holding_relief_is_checked(exc):
    with pytest.raises(HydraulicsError, match="holding_relief_pressure"):
        _hyd(exc, arm=-1.0)


def test_rate_prints_both_iso6015_figures(tmp_path, capsys):
    out = tmp_path / "rate"
    assert main(["rate", "--grid", "7,7,13", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.count("brochure-comparable") == 2 and text.count("limit-aware") == 2
    s = json.loads((out / "summary.json").read_text())
    assert s["iso6015_bucket_force_brochure_N"] >= s["iso6015_bucket_force_N"] * 0.9
    assert s["iso6015_bucket_force_brochure_N"] == s["iso6015_bucket"]["hydraulic_max_N"]
