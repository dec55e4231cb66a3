"""Hostile inputs (issue 13, classes 3, 4 and 8): one ``error:`` line, exit 2, nothing written.

Requests too large for memory are run in a subprocess under a 4 GB address-space cap (``ulimit
-v``): they must be refused by the memory budget (exit 2), not die of a MemoryError.
"""

from __future__ import annotations

import json
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from excavator_pin._budget import ENV, check_memory, memory_budget
from excavator_pin._json import dumps
from excavator_pin._toml import MAX_DEPTH, nesting
from excavator_pin.cli import main
from excavator_pin.cycle.task_file import default_task_path
from excavator_pin.errors import ExcavatorPinError, GridError

DATA = Path(__file__).resolve().parents[1] / "excavator_pin" / "data"
CAP = 4 << 30  # bytes of address space the capped runs get


def one_error(capsys, rc: int, match: str) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err and re.search(match, lines[0]), lines[0]
    return lines[0]


@pytest.fixture
def work(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def task_with(tmp_path: Path, extra: str) -> Path:
    path = tmp_path / "task.toml"
    path.write_text(default_task_path().read_text() + extra)
    return path


# -- TOML nesting -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "extra, match",
    [
        ("\n[soil2]\nx = " + "[" * 5000 + "]" * 5000 + "\n", r"nested 5000 levels deep \(line"),
        ("\n[soil2]\nx = " + "{a = " * 3000 + "1" + "}" * 3000 + "\n", r"nested 3000 levels"),
        ("\n" + ".".join(["a"] * 200) + " = 1\n", r"tables nested more than 32 levels"),
    ],
    ids=["arrays", "inline-tables", "dotted-keys"],
)
def test_deep_toml_task_is_one_error(work, capsys, extra, match):
    task = task_with(work, extra)
    rc = main(["simulate", "--task", str(task), "--out", "out"])
    one_error(capsys, rc, match + f".*at most {MAX_DEPTH} levels")
    assert not (work / "out").exists()


def test_deep_toml_sidecar_is_one_error(work, capsys):
    side = work / "h.toml"
    side.write_text((DATA / "excavator_16t.hydraulics.toml").read_text() + "x = " + "[" * 900)
    rc = main(["simulate", "--hydraulics", str(side), "--out", "out"])
    one_error(capsys, rc, r"h\.toml: arrays or inline tables nested 900 .* hydraulic sidecar")
    assert not (work / "out").exists()


def test_nesting_ignores_brackets_in_strings_and_comments():
    text = 'a = "[[[["\nb = \'{{{\'\nc = """\n[[[\n"""\n# [[[[[[\nd = [[1], [2]]\n'
    assert nesting(text) == (2, 7)
    assert nesting(default_task_path().read_text())[0] <= 3


# -- sidecar values ---------------------------------------------------------------------------
@pytest.mark.parametrize("count", [10**12, 5, 0])
def test_cylinder_count_is_bounded(work, capsys, count):
    text = (DATA / "excavator_16t.hydraulics.toml").read_text()
    text, n = re.subn(r"(?m)^count = 2 ", f"count = {count} ", text)
    assert n == 1
    (work / "h.toml").write_text(text)
    rc = main(["simulate", "--hydraulics", "h.toml", "--out", "out"])
    one_error(capsys, rc, rf"count = {count} must be an integer from 1 to 4")
    assert not (work / "out").exists()


# -- loads and joints of a sweep --------------------------------------------------------------
@pytest.mark.parametrize(
    "args, match",
    [
        (["--payload", "1e308"], r"payload 1e\+308 kg is larger than the 1e\+06 kg"),
        (["--tip-force", "1e308,0,0"], r"tip force \[N\] \[1e\+308, 0.0, 0.0\] is larger"),
        (["--tip-force", "bucket:1e308"], r"digging force 1e\+308 N is larger"),
        (["--resolution", "100000", "--no-poses"], r"gives 1e\+15 poses .* 1e\+10"),
        (["--swing", "0:6:100000000"], r"--swing: COUNT must be from 1 to 3,600"),
    ],
)
def test_sweep_loads_and_sizes_are_bounded(work, capsys, args, match):
    rc = main(["sweep", "--resolution", "3", *args, "--out", "out"])  # the last --resolution wins
    one_error(capsys, rc, match)
    assert not (work / "out").exists()


@pytest.mark.parametrize(
    "old, new, match",
    [
        ('lower="-0.95" upper="1.05"', 'lower="-1e300" upper="1e300"', r"limits \[-1e\+300"),
        # refused by the loader already (model/urdf_checks.py), the sweep's check is a fallback
        ('<axis xyz="0.0 -1.0 0.0" />', '<axis xyz="0 0 0" />', r"<axis xyz='0 0 0'> is zero"),
    ],
    ids=["limits-1e300", "zero-axis"],
)
def test_sweep_refuses_joints_it_cannot_span(work, capsys, old, new, match):
    text = (DATA / "excavator_16t.urdf").read_text()
    assert old in text
    (work / "m.urdf").write_text(text.replace(old, new, 1))
    rc = main(["sweep", "m.urdf", "--resolution", "5", "--hydraulics", "none", "--out", "out"])
    one_error(capsys, rc, match)
    assert not (work / "out").exists()


# -- names too long ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "--out", "a" * 300],
        ["simulate", "--out", "d/" + "a" * 256],  # a folder inside --out too long
        ["view", "--html", "b" * 300 + ".html"],
    ],
    ids=["out", "out-nested", "html"],
)
def test_name_longer_than_the_file_system_allows(work, capsys, args):
    rc = main(args)
    one_error(capsys, rc, r"the name '.*' is \d+ bytes long; the file system allows \d+")
    assert list(work.iterdir()) == []


# -- memory: under a 4 GB cap -----------------------------------------------------------------
def _capped(args: list[str], cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (CAP, CAP))

    return subprocess.run(
        [sys.executable, "-m", "excavator_pin", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
        preexec_fn=cap,
        env=env,
    )


def _fast_task(tmp_path: Path, rate_hz: float) -> Path:
    text, n = re.subn(
        r"(?m)^rate_hz = [\d.]+", f"rate_hz = {rate_hz}", default_task_path().read_text()
    )
    assert n == 1
    path = tmp_path / f"t{rate_hz:g}.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "case, match",
    [
        ("samples", r"a cycle of 1,920,001 samples \(16 s at time.rate_hz = 120000\) needs"),
        ("max-samples", r"a cycle of 2,000,001 samples"),
        ("kept-poses", r"a sweep of 8,000,000,000 poses, .* the per-pose arrays kept needs"),
        ("cells", r"a sweep of 27 poses, [\d,]+ map cells needs .* larger cell"),
        ("rating-grid", r"an ISO 6015 grid of 3,000 x 3,000 x 3,000 = 27,000,000,000 poses"),
        ("frames", r"an animation of 16,000,001 frames \(16 s at 1e\+06 fps\)"),
    ],
)
def test_too_large_for_memory_is_refused_before_allocating(tmp_path, case, match):
    args = {
        "samples": ["simulate", "--task", str(_fast_task(tmp_path, 120000.0))],
        "max-samples": ["simulate", "--task", str(_fast_task(tmp_path, 125000.0))],
        "kept-poses": ["sweep", "--resolution", "2000"],
        "cells": ["sweep", "--resolution", "3", "--cell", "1e-6", "--no-poses"],
        "rating-grid": ["rate", "--grid", "3000,3000,3000"],
        "frames": ["view", "--fps", "1e6", "--html", "x.html"],
    }[case]
    if case != "frames":
        args += ["--out", "out"]
    res = _capped(args, tmp_path)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2, res.stderr[-2000:]
    assert len(lines) == 1 and re.search(match, lines[0]), lines
    assert "memory budget of" in lines[0] and ENV in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix != ".toml") == []


def test_the_budget_is_overridable(tmp_path, monkeypatch):
    monkeypatch.setenv(ENV, "2k")
    assert memory_budget() == (2000.0, f"{ENV}=2k")
    with pytest.raises(GridError, match=rf"needs about 0.0 MB, .* budget of 0.0 MB \({ENV}=2k\)"):
        check_memory(3000, "this", GridError, "ask for less")
    monkeypatch.setenv(ENV, "16G")
    check_memory(10e9, "this", GridError, "ask for less")  # fits the raised budget
    monkeypatch.setenv(ENV, "lots")
    with pytest.raises(ExcavatorPinError, match=f"{ENV}='lots' is not a number of bytes"):
        memory_budget()
    monkeypatch.delenv(ENV)
    budget, source = memory_budget()
    assert 0 < budget < float("inf") and "of this machine's memory" in source


def test_a_small_budget_refuses_the_default_cycle(work, capsys, monkeypatch):
    monkeypatch.setenv(ENV, "1M")
    rc = main(["simulate", "--out", "out"])
    one_error(capsys, rc, rf"a cycle of 16,001 samples .* \({ENV}=1M\)")
    assert not (work / "out").exists()


# -- JSON -------------------------------------------------------------------------------------
def _strict(text: str):
    def refuse(name):
        raise AssertionError(f"{name} is not JSON")

    return json.loads(text, parse_constant=refuse)


def test_json_has_no_nan_or_infinity():
    import numpy as np

    value = {"a": -np.inf, "b": [np.nan, 1.5, np.float32(2)], "c": np.arange(2), "d": np.bool_(1)}
    assert _strict(dumps(value)) == {"a": None, "b": [None, 1.5, 2.0], "c": [0, 1], "d": True}


def test_summaries_are_strict_json(work, capsys):
    # a bucket at the ground never: the reach at ground level is -inf in memory, null on disk
    assert main(["sweep", "--resolution", "3", "--out", "sw"]) == 0
    assert main(["rate", "--grid", "3,3,3", "--out", "ra"]) == 0
    for path in [work / "sw" / "summary.json", work / "ra" / "summary.json"]:
        _strict(path.read_text())


# -- Ctrl-C while starting --------------------------------------------------------------------
def _loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.parametrize("library", ["pinocchio", "matplotlib"])
def test_ctrl_c_while_starting_is_one_line_exit_130(tmp_path, library):
    """SIGINT once the package has begun to import (Pinocchio's library is mapped, or
    matplotlib's, which the command line loads later): before that it is Python's own start."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "excavator_pin", "simulate", "--out", "out"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    try:
        deadline = time.monotonic() + 120
        while not _loaded(proc.pid, library) and proc.poll() is None:
            assert time.monotonic() < deadline, f"{library} never loaded"
            time.sleep(0.002)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert err == "error: interrupted\n"
    assert not (tmp_path / "out").exists()


def test_importing_the_package_keeps_pythons_ctrl_c():
    code = "import signal, excavator_pin; print(signal.getsignal(signal.SIGINT).__name__)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.stdout.strip() == "default_int_handler", res.stderr
