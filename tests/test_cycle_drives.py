"""Hydraulics and stability in the simulate and sweep outputs: cycle.csv columns after the
contract, re-derived from the file's own columns; pump energy = the cycle's positive energies;
the sweep's stability map."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest
from conftest import DEFAULT_URDF

import excavator_pin
from excavator_pin.cli import main
from excavator_pin.cycle.results import CYCLE_COLUMNS
from excavator_pin.cycle.task_file import load_task
from excavator_pin.drives.cycle_drives import (
    cycle_columns,
    cycle_drives,
    cycle_summary,
    drive_columns,
)
from excavator_pin.drives.hydraulics import CYLINDER_ROLES, drive_states
from excavator_pin.drives.sidecar import load_hydraulics
from excavator_pin.drives.stability import stability
from excavator_pin.drives.stability_map import add_sweep_stability, stability_map
from excavator_pin.errors import GridError
from excavator_pin.model.excavator import JOINT_ROLES
from excavator_pin.workspace.sweep import sweep

DRIVE_COLUMNS = [f"{k}_cyl_{j}" for j in CYLINDER_ROLES for k in ("F", "p", "Q")]


@pytest.fixture(scope="module")
def exc():
    return excavator_pin.load(DEFAULT_URDF)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "out"
    assert main(["simulate", str(DEFAULT_URDF), "--out", str(out)]) == 0
    return pd.read_csv(out / "cycle.csv"), json.loads((out / "summary.json").read_text()), out


def _cols(df, name):
    return df[[f"{name}_{j}" for j in JOINT_ROLES]].to_numpy()


def test_cycle_csv_appends_drive_columns_after_the_contract(run):
    df, _, _ = run
    cols = list(df.columns)
    n = len(CYCLE_COLUMNS)
    assert cols[:n] == list(CYCLE_COLUMNS)
    assert cols[n : n + 10] == DRIVE_COLUMNS + ["stability_margin_m"]


def test_drive_columns_follow_from_the_files_own_columns(exc, run):
    """F, p, Q from q, dq, M_dynamic of the same file; the margin from F_base, M_base."""
    df, _, _ = run
    hyd = load_hydraulics(exc)
    q, dq, M = _cols(df, "q"), _cols(df, "dq"), _cols(df, "M_dynamic")
    st = drive_states(exc, hyd, q, dq, M)
    for c, role in enumerate(CYLINDER_ROLES):
        for name, arr in (("F", st.F), ("p", st.p), ("Q", st.Q)):
            ref = arr[:, c]
            np.testing.assert_allclose(
                df[f"{name}_cyl_{role}"], ref, rtol=1e-8, atol=1e-8 * np.abs(ref).max()
            )
    F = df[["F_base_x", "F_base_y", "F_base_z"]].to_numpy()
    Mb = df[["M_base_x", "M_base_y", "M_base_z"]].to_numpy()
    margin = stability(exc, hyd.footprint, q, F, Mb).margin
    np.testing.assert_allclose(df["stability_margin_m"], margin, rtol=1e-7, atol=1e-9)
    assert (df["stability_margin_m"] > 0).all()
    assert not st.out_of_stroke.any()  # the default cycle stays inside every stroke


def test_cli_columns_are_a_direct_drive_states_call(exc, run):
    """Bit for bit: cycle.csv's drive and stability columns are drive_states() and stability()
    of the cycle simulated afresh, written with every digit (the CLI computes them once and
    passes them to the csv, the summary and the figures)."""
    hyd = load_hydraulics(exc)
    result = excavator_pin.simulate(exc, load_task(None))
    st = drive_states(exc, hyd, result.q, result.dq, result.M_dynamic)
    stab = stability(exc, hyd.footprint, result.q, result.F_base, result.M_base)
    ref = {
        f"{name}_cyl_{role}": arr[:, c]
        for c, role in enumerate(CYLINDER_ROLES)
        for name, arr in (("F", st.F), ("p", st.p), ("Q", st.Q))
    }
    ref |= {
        "p_swing_Pa": st.p_swing,
        "Q_swing_m3_s": st.Q_swing,
        "Q_pump_m3_s": st.Q_pump,
        "P_pump_W": st.P_pump,
        "stability_margin_m": stab.margin,
    }
    in_memory = drive_columns(cycle_drives(exc, result))
    # the python engine parses with float(): exact, whatever pandas' default float precision
    df = pd.read_csv(run[2] / "cycle.csv", usecols=list(ref), engine="python")
    for name, values in ref.items():
        np.testing.assert_array_equal(in_memory[name], values, err_msg=name)
        np.testing.assert_array_equal(df[name].to_numpy(), values, err_msg=name)


def test_pump_power_in_summary_and_energy_balance(exc, run):
    """The pump delivers the drives' positive energy: the cylinders' exactly, the swing's
    divided by the swing motor's two efficiencies."""
    df, s, _ = run
    hyd = load_hydraulics(exc)
    assert s["pump_power_peak_W"] == pytest.approx(df["P_pump_W"].max(), rel=1e-8)
    assert s["pump_power_mean_W"] > 0
    pos = s["energy_positive_J"]
    eta = hyd.swing.mechanical_efficiency * hyd.swing.volumetric_efficiency
    expect = sum(pos[r] for r in CYLINDER_ROLES) + pos["swing"] / eta
    assert s["drives"]["pump_energy_J"] == pytest.approx(expect, rel=1e-9)
    assert s["stability"]["stability_margin_min_m"] == pytest.approx(
        df["stability_margin_m"].min(), rel=1e-8
    )
    assert s["drives"]["over_pump_flow_samples"] == 0
    assert {"cycle_drives.png", "cycle_stability.png"} <= {
        p.name for p in (run[2] / "figures").iterdir()
    }


def test_no_sidecar_no_drive_columns(exc, tmp_path):
    urdf = tmp_path / "bare.urdf"
    shutil.copy(DEFAULT_URDF, urdf)
    bare = excavator_pin.load(urdf)
    result = excavator_pin.simulate(bare)
    assert cycle_columns(bare, result) == {}
    s = cycle_summary(bare, result)
    assert s["drives"] is None and "bare.hydraulics.toml" in s["drives_note"]


@pytest.fixture(scope="module")
def swept(exc):
    return sweep(exc, resolution=9, swing=[0.0, np.pi / 2], payload=1000.0, progress=False)


def test_sweep_stability_map(exc, swept, tmp_path):
    hyd = load_hydraulics(exc)
    smap = stability_map(exc, hyd.footprint, swept)
    ref = stability(exc, hyd.footprint, swept.q, swept.support[:, :3], swept.support[:, 3:])
    np.testing.assert_allclose(smap.margin, ref.margin)
    assert np.nanmin(smap.cell_margin) == pytest.approx(ref.margin.min())
    assert np.isfinite(smap.cell_margin).sum() > 50
    (tmp_path / "summary.json").write_text(json.dumps({"poses": swept.n_poses}))
    add_sweep_stability(exc, swept, tmp_path)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["poses"] == swept.n_poses
    assert s["stability"]["stability_margin_min_m"] == pytest.approx(ref.margin.min())
    assert (tmp_path / "figures" / "stability_margin.png").stat().st_size > 10_000
    with np.load(tmp_path / "stability_map.npz") as z:
        assert z["margin_min_m"].shape == (len(z["height_m"]), len(z["radius_m"]))


def test_sweep_stability_map_in_chunks_is_the_same(exc, swept):
    """The map computes the margin chunk by chunk (bounded memory): any chunk size gives
    stability()'s margins exactly."""
    hyd = load_hydraulics(exc)
    ref = stability(exc, hyd.footprint, swept.q, swept.support[:, :3], swept.support[:, 3:])
    whole = stability_map(exc, hyd.footprint, swept)
    for chunk in (1, 7, 1000):
        part = stability_map(exc, hyd.footprint, swept, chunk=chunk)
        np.testing.assert_array_equal(part.margin, ref.margin)
        np.testing.assert_array_equal(part.cell_margin, whole.cell_margin)
        assert part.min_index == whole.min_index


def test_stability_map_needs_poses(exc):
    hyd = load_hydraulics(exc)
    lean = sweep(exc, resolution=5, keep_poses=False, progress=False)
    with pytest.raises(GridError, match="keep_poses=True"):
        stability_map(exc, hyd.footprint, lean)


def test_stability_map_radius_follows_a_downward_swing_axis(exc, tmp_path):
    """The same machine with its swing axis reversed (z down) and the swing angle negated is
    the same set of poses: its stability map is the same cell by cell, in front of the machine
    (the map's radius is signed by the model's forward direction, not by cos/sin of the angle)."""
    text = DEFAULT_URDF.read_text()
    a = text.index('<joint name="swing"')
    b = text.index("</joint>", a)
    block = text[a:b]
    assert '<axis xyz="0.0 0.0 1.0" />' in block
    urdf = tmp_path / "swing_down.urdf"
    urdf.write_text(
        text[:a]
        + block.replace('<axis xyz="0.0 0.0 1.0" />', '<axis xyz="0.0 0.0 -1.0" />')
        + text[b:]
    )
    shutil.copy(
        DEFAULT_URDF.with_name("excavator_16t.hydraulics.toml"),
        urdf.with_name("swing_down.hydraulics.toml"),
    )
    down = excavator_pin.load(urdf)
    fp = load_hydraulics(exc).footprint
    ref = stability_map(exc, fp, sweep(exc, resolution=5, swing=(1.2,)))
    got = stability_map(down, fp, sweep(down, resolution=5, swing=(-1.2,)))
    np.testing.assert_allclose(got.radius, ref.radius)
    np.testing.assert_allclose(got.height, ref.height)
    np.testing.assert_allclose(got.cell_margin, ref.cell_margin, rtol=1e-9)
    assert ref.radius.max() > 8.0  # the reach is forward: positive radii
