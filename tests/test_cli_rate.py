"""``excavator-pin rate``: printed forces, summary.json keys, figures; bad input → exit 2."""

from __future__ import annotations

import json
import shutil

import pytest
from conftest import DEFAULT_URDF

from excavator_pin.cli import main

FAST = ["--grid", "9,9,25"]


@pytest.fixture(scope="module")
def rated(tmp_path_factory):
    out = tmp_path_factory.mktemp("rate") / "out"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["rate", str(DEFAULT_URDF), "--out", str(out), *FAST])
    return code, buf.getvalue(), out


def test_rate_prints_forces_and_writes_summary(rated):
    code, text, out = rated
    assert code == 0
    assert "bucket digging force" in text and "arm    digging force" in text
    summary = json.loads((out / "summary.json").read_text())
    for key in ("iso6015_bucket_force_N", "iso6015_arm_force_N"):
        assert isinstance(summary[key], float) and summary[key] > 0
    chart = summary["lift_capacity"]
    assert len(chart["front"]["rated_kg"]) == len(chart["height_m"])
    assert len(chart["side"]["rated_kg"][0]) == len(chart["radius_m"])
    assert summary["iso6015_bucket"]["limit"].startswith(("hydraulic", "tipping", "slipping"))
    assert f"{summary['iso6015_bucket_force_N'] / 1e3:.1f} kN" in text
    for fig in (
        "lift_chart.png",
        "lift_capacity_map.png",
        "digging_forces.png",
        "digging_force_map.png",
        "cylinders.png",
    ):
        assert (out / "figures" / fig).stat().st_size > 10_000
    assert (out / "lift_capacity.csv").read_text().startswith("direction,height_m,radius_m")


def _run(capsys, args):
    code = main(args)
    err = capsys.readouterr().err
    return code, err


@pytest.mark.parametrize(
    "args, match",
    [
        (["--grid", "3,x,3"], "--grid"),
        (["--radii", "3,a"], "--radii"),
        (["--heights", ""], "--heights"),
        (["--radii", "-2,3"], "radii"),
    ],
)
def test_rate_bad_options_exit_2(capsys, tmp_path, args, match):
    out = tmp_path / "never"
    code, err = _run(capsys, ["rate", str(DEFAULT_URDF), "--out", str(out), *args])
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: ") and match in err
    assert not out.exists()


def test_rate_bad_sidecar_exit_2(capsys, tmp_path):
    urdf = tmp_path / "m.urdf"
    shutil.copy(DEFAULT_URDF, urdf)
    out = tmp_path / "never"
    code, err = _run(capsys, ["rate", str(urdf), "--out", str(out)])
    assert code == 2 and err.count("\n") == 1 and "m.hydraulics.toml" in err
    text = DEFAULT_URDF.with_name("excavator_16t.hydraulics.toml").read_text()
    (tmp_path / "m.hydraulics.toml").write_text(text.replace("bore = 0.105", "bore = -1.0", 1))
    code, err = _run(capsys, ["rate", str(urdf), "--out", str(out)])
    assert code == 2 and err.count("\n") == 1 and "bore = -1.0" in err
    assert not out.exists()


def test_rate_into_a_closed_pipe_exits_quietly(tmp_path):
    """`excavator-pin rate | head -1`: no BrokenPipeError traceback, the files are written."""
    import subprocess
    import sys

    out = tmp_path / "rate"
    proc = subprocess.Popen(
        [sys.executable, "-m", "excavator_pin", "rate", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=300)
    assert "Traceback" not in err, err
    assert (out / "summary.json").is_file()
