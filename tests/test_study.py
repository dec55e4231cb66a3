"""Design studies: the study file, one variant against the plain pipeline, the Dask runner
(a killed worker, a resumed run, any number of workers: the same table), optimize."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import excavator_pin
from excavator_pin.cli import main
from excavator_pin.drives.sidecar import load_hydraulics
from excavator_pin.errors import StudyError
from excavator_pin.model.design import DEFAULT_DESIGN
from excavator_pin.model.urdf_writer import hydraulics_toml, urdf_string
from excavator_pin.ratings.iso6015 import iso6015
from excavator_pin.study.evaluate import evaluate
from excavator_pin.study.parameters import apply_design, design_parameters
from excavator_pin.study.run import jobs, run
from excavator_pin.study.spec import parse_study

REPO = Path(__file__).resolve().parents[1]
TASK = str(REPO / "tasks" / "default_cycle.toml")
SMALL = {
    "include": ["cycle", "sweep", "iso6015", "lift", "working_range"],
    "sweep": {"resolution": 7},
    "iso6015": {"grid": [5, 5, 9]},
}


def small_study(variables: dict, method: str = "grid", **extra) -> dict:
    return {
        "name": "t",
        "base": {"design": "excavator_16t"},
        "tasks": {"files": [TASK], "rate_hz": 20.0},
        "sampling": {"method": method, **extra},
        "variables": variables,
        "outputs": SMALL,
    }


SIX = small_study(
    {"boom_length": {"values": [4.8, 5.0, 5.2]}, "boom_cyl.bore": {"values": [0.1, 0.11]}}
)


def test_unknown_names_list_the_valid_ones():
    with pytest.raises(StudyError, match="boom_lenght.*valid design parameters: .*boom_length"):
        parse_study(small_study({"boom_lenght": [4.0, 5.0]}))
    bad = {**SIX, "outputs": {"include": ["cycle", "fuel"]}}
    with pytest.raises(StudyError, match="fuel.*valid: cycle, sweep"):
        parse_study(bad)
    with pytest.raises(StudyError, match="'halton'; valid: grid, lhs, sobol, list"):
        parse_study(small_study({"boom_length": [4.0, 5.0]}, method="halton"))
    with pytest.raises(StudyError, match="unknown key.*'varables'"):
        parse_study({**SIX, "varables": {}})


def test_samplings_cover_the_ranges():
    grid = parse_study(small_study({"boom_length": [4.8, 5.2], "arm_length": [2.6, 3.0]}, levels=3))
    assert len(grid.variants) == 9
    assert {v["boom_length"] for v in grid.variants} == {4.8, 5.0, 5.2}
    lhs = parse_study(small_study({"boom_length": [4.8, 5.2]}, method="lhs", n=10, seed=3))
    x = np.sort([v["boom_length"] for v in lhs.variants])
    # a Latin hypercube: one sample in each of the 10 equal strata
    np.testing.assert_array_equal(np.floor((x - 4.8) / 0.04 + 1e-12), np.arange(10))
    sob = parse_study(
        small_study({"boom_length": [4.8, 5.2], "arm_length": [2.6, 3.0]}, method="sobol", n=8)
    )
    assert len(sob.variants) == 8 * (2 + 2)  # Saltelli without second order: N (d + 2)


def test_design_parameters_change_the_design_and_its_sidecar():
    assert "boom_cyl.bore" in design_parameters() and "boom_cyl_rod.x" in design_parameters()
    same = apply_design(DEFAULT_DESIGN, {"boom_length": 5.0, "boom_cyl_rod.x": 2.24})
    assert urdf_string(same) == urdf_string(DEFAULT_DESIGN)
    d = apply_design(DEFAULT_DESIGN, {"boom_cyl.bore": 0.12, "boom_cyl_rod.z": 0.3})
    assert d.boom_cyl[1] == 0.12 and d.boom_cyl_rod == (2.24, 0.3)
    assert "bore = 0.12" in hydraulics_toml(d)


def exc_of_row():
    return excavator_pin.load(REPO / "models" / "excavator_16t.urdf")


def test_a_row_equals_the_plain_pipeline():
    """The base design's row against the shipped model run directly (no study code)."""
    study = parse_study({**small_study({}), "variables": {}})
    (job,) = jobs(study)
    row = evaluate(job)
    assert row["status"] == "ok", row["message"]
    assert row["hydraulic_warnings"] == len(load_hydraulics(exc_of_row()).check(exc_of_row()))
    exc = excavator_pin.load(REPO / "models" / "excavator_16t.urdf")
    hyd = load_hydraulics(exc)
    task = excavator_pin.load_task(TASK)
    import dataclasses

    res = excavator_pin.simulate(exc, dataclasses.replace(task, rate=20.0))
    assert row["pump_power_peak_W"] == pytest.approx(float(np.max(res.to_dataframe()["P_pump_W"])))
    assert row["energy_positive_total_J"] == pytest.approx(
        sum(res.summary.energy_positive.values())
    )
    assert row["iso6015_bucket_force_N"] == pytest.approx(
        iso6015(exc, hyd, "bucket", grid=(5, 5, 9)).max_force
    )
    assert row["max_reach_ground_m"] == pytest.approx(excavator_pin.envelope(exc).max_reach_ground)
    sw = excavator_pin.sweep(exc, resolution=7, payload=1080.0)
    assert row["sweep_M_static_max_boom_Nm"] == pytest.approx(float(sw.M_max.value[1]))


def test_an_unreachable_variant_is_a_row():
    study = parse_study(small_study({"arm_length": {"values": [1.2, 2.8]}}))
    table = run(study, workers=0, progress=False).table
    assert list(table["status"]) == ["unreachable", "ok"]
    assert "cannot be reached" in table["message"][0] or "reach" in table["message"][0]
    assert np.isfinite(table["max_reach_ground_m"]).all()  # task-free outputs still given
    assert np.isnan(table["pump_energy_J"][0])


def test_killed_worker_resume_and_any_worker_count_give_the_serial_table(tmp_path):
    study = parse_study(SIX)
    serial = run(study, workers=0, progress=False).table
    assert len(serial) == 6 and (serial["status"] == "ok").all()
    killed = []

    def kill_one(done: int, row: dict) -> None:
        if killed:
            return
        from distributed import default_client

        client = default_client()
        busy = [w for w, keys in client.processing().items() if keys]
        pids = client.run(os.getpid, workers=busy[:1] or None)
        pid = next(iter(pids.values()))
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    cache = tmp_path / "cache"
    dask_run = run(study, workers=2, cache=cache, progress=False, on_result=kill_one)
    assert killed and dask_run.computed == 6
    pd.testing.assert_frame_equal(dask_run.table, serial, check_exact=True)
    # a rerun computes nothing; one with two rows lost computes those two
    again = run(study, workers=0, cache=cache, progress=False)
    assert (again.computed, again.cached) == (0, 6)
    for p in sorted(cache.glob("*.json"))[:2]:
        p.unlink()
    resumed = run(study, workers=0, cache=cache, progress=False)
    assert (resumed.computed, resumed.cached) == (2, 4)
    pd.testing.assert_frame_equal(resumed.table, serial, check_exact=True)


def test_cli_study_writes_the_table_and_figures(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(
        f"""name = "tiny"
[base]
design = "excavator_16t"
[tasks]
files = [{json.dumps(TASK)}]
rate_hz = 20.0
[sampling]
method = "sobol"
n = 2
[variables]
boom_length = [4.8, 5.2]
[outputs]
include = ["cycle", "iso6015", "working_range"]
[outputs.iso6015]
grid = [5, 5, 9]
"""
    )
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "0", "--no-progress"]) == 0
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 2 * (1 + 2) and list(table.columns[-2:]) == ["status", "message"]
    assert list(table["variant"]) == sorted(table["variant"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rows"] == 6 and "default_cycle" in summary["sensitivity"]
    for f in ("pareto.png", "parallel_default_cycle.png", "sensitivity_default_cycle.png"):
        assert (out / "figures" / f).stat().st_size > 10_000
    assert (out / ".study-cache").is_dir()
    path.write_text(path.read_text().replace("boom_length", "boom_lenght"))
    capsys.readouterr()
    assert main(["study", str(path), "--out", str(out), "--workers", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "boom_lenght" in err and err.count("\n") == 1
    assert (out / "results.parquet").is_file()  # the previous run's outputs left whole


def test_optimize_pareto_machines_load_and_simulate(tmp_path):
    from excavator_pin.study.optimization import optimize

    spec = {
        **small_study({"boom_length": [4.8, 5.2], "boom_cyl.bore": [0.095, 0.12]}),
        "outputs": {
            "include": ["cycle", "iso6015", "working_range"],
            "iso6015": {"grid": [5, 5, 9]},
        },
        "objective": {"minimize": ["pump_energy_J"], "maximize": ["max_reach_ground_m"]},
        "constraints": {"iso6015_arm_force_N": {"min": 60e3}},
        "optimize": {"population": 4, "generations": 2, "seed": 1},
    }
    opt = optimize(parse_study(spec), tmp_path, workers=0)
    assert len(opt.pareto) >= 1 and len(opt.machines) == len(opt.pareto)
    assert (opt.pareto["iso6015_arm_force_N"] >= 60e3).all()  # the constraint holds
    e, r = opt.pareto["pump_energy_J"].to_numpy(), opt.pareto["max_reach_ground_m"].to_numpy()
    for i in range(len(e)):  # no optimum dominates another
        assert not np.any((e <= e[i]) & (r >= r[i]) & ((e < e[i]) | (r > r[i])))
    for urdf, (_, row) in zip(opt.machines, opt.pareto.iterrows(), strict=True):
        exc = excavator_pin.load(urdf)
        assert load_hydraulics(exc).cylinders["boom"].bore == pytest.approx(row["boom_cyl.bore"])
        task = excavator_pin.load_task(TASK)
        import dataclasses

        res = excavator_pin.simulate(exc, dataclasses.replace(task, rate=20.0))
        assert "P_pump_W" in res.to_dataframe()
        assert excavator_pin.envelope(exc).max_reach_ground == pytest.approx(
            row["max_reach_ground_m"]
        )


def test_sidecar_parameters_on_a_urdf_base_and_a_list_of_urdfs():
    """A sidecar key varied on a URDF base: the row's digging force is the one computed from
    the sidecar with that key changed; a list of URDFs: each file a variant."""
    import tomllib

    from excavator_pin.drives.sidecar import hydraulics_from_mapping

    urdf = REPO / "models" / "excavator_16t.urdf"
    spec = {
        **small_study({"sidecar.cylinders.bucket.bore": {"values": [0.095, 0.115]}}),
        "base": {"urdf": str(urdf)},
        "outputs": {"include": ["iso6015"], "iso6015": {"grid": [5, 5, 9]}},
    }
    table = run(parse_study(spec), workers=0, progress=False).table
    assert list(table.columns[4:5]) == ["sidecar_cylinders_bucket_bore_m"]
    exc = excavator_pin.load(urdf)
    data = tomllib.loads(urdf.with_name("excavator_16t.hydraulics.toml").read_text())
    for bore, force in zip([0.095, 0.115], table["iso6015_bucket_force_N"], strict=True):
        data["cylinders"]["bucket"]["bore"] = bore
        hyd = hydraulics_from_mapping(exc, data)
        assert force == iso6015(exc, hyd, "bucket", grid=(5, 5, 9)).max_force
    with pytest.raises(StudyError, match="sidecar.cylinders.bucket.bor'.*valid: .*bucket.bore"):
        jobs(parse_study({**spec, "variables": {"sidecar.cylinders.bucket.bor": [0.1, 0.2]}}))
    both = {**spec, "variables": {}, "base": {"urdfs": [str(urdf), str(MODELS_LONG)]}}
    table = run(parse_study(both), workers=0, progress=False).table
    assert [Path(m).stem for m in table["model"]] == ["excavator_16t", "excavator_16t_long_arm"]
    assert (table["status"] == "ok").all()


MODELS_LONG = REPO / "models" / "excavator_16t_long_arm.urdf"


def test_a_study_whose_figures_name_a_missing_output_still_writes_its_rows(tmp_path, capsys):
    """Without iso6015 the default Pareto pair has no bucket force: the table and the summary
    are written all the same, with one warning line and the reason in ``analysis_note``."""
    path = tmp_path / "s.toml"
    path.write_text(
        f"""name = "no_force"
[base]
design = "excavator_16t"
[tasks]
files = [{json.dumps(TASK)}]
rate_hz = 20.0
[sampling]
method = "grid"
[variables]
boom_length = {{ values = [4.9, 5.1] }}
[outputs]
include = ["cycle"]
"""
    )
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "0", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert err.count("warning: ") == 1 and "iso6015_bucket_force_N" in err
    assert len(pd.read_parquet(out / "results.parquet")) == 2
    summary = json.loads((out / "summary.json").read_text())
    assert "iso6015_bucket_force_N" in summary["analysis_note"] and summary["figures"] == []
    bad = path.read_text().replace('method = "grid"', 'method = "grid"\nseed = "abc"')
    path.write_text(bad)
    assert main(["study", str(path), "--out", str(out), "--workers", "0"]) == 2
    assert capsys.readouterr().err.startswith("error: [sampling] seed = 'abc'")
