"""Hostile outputs, round 2 (issue 23): an output file's path that is a FIFO or a device,
``simulate --out DIR`` killed at every step of its commit, duplicate models in compare, and a
report that is the same bytes when run twice."""

from __future__ import annotations

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from conftest import DEFAULT_URDF, MODELS, REPO

from excavator_pin.cli import main
from excavator_pin.output import swap as commit
from excavator_pin.output.commit import LOCK
from excavator_pin.output.swap import CURRENT, FAULT_ENV, MANIFEST, PREFIX


def _one_error_line(capsys, *match: str) -> None:
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert "Traceback" not in cap.err
    assert len(lines) == 1 and lines[0].startswith("error: "), cap.err
    assert all(m in lines[0] for m in match), lines[0]


# -- an output file's path that is not a regular file -------------------------------------------

ESTIMATE = ["estimate-inertia", str(DEFAULT_URDF), "--operating-mass", "16000", "--out"]
VIEW = ["view", str(DEFAULT_URDF), "--fps", "2", "--html"]


@pytest.fixture
def fifo(tmp_path) -> Path:
    path = tmp_path / "new.urdf"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("command", [ESTIMATE, VIEW], ids=["estimate-inertia", "view"])
def test_a_fifo_is_not_replaced_by_a_written_file(command, fifo, capsys):
    assert main([*command, str(fifo)]) == 2
    _one_error_line(capsys, str(fifo), "is a FIFO")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert sorted(p.name for p in fifo.parent.iterdir()) == [fifo.name]  # no temporary left


@pytest.mark.parametrize("command", [ESTIMATE, VIEW], ids=["estimate-inertia", "view"])
def test_a_device_is_not_replaced_by_a_written_file(command, capsys):
    # /dev/null is a character device for everyone; root could otherwise replace it
    assert main([*command, "/dev/null"]) == 2
    _one_error_line(capsys, "/dev/null", "is a character device")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_a_symlink_to_a_fifo_is_refused_too(fifo, capsys):
    link = fifo.with_name("link.urdf")
    link.symlink_to(fifo.name)
    assert main([*ESTIMATE, str(link)]) == 2
    _one_error_line(capsys, "is a FIFO")
    assert link.is_symlink() and stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_a_regular_file_is_still_replaced(tmp_path, capsys):
    out = tmp_path / "new.urdf"
    out.write_text("an older estimate")
    assert main([*ESTIMATE, str(out)]) == 0
    assert "<robot" in out.read_text() and sorted(os.listdir(tmp_path)) == ["new.urdf"]


@pytest.mark.parametrize("option", ["--out", "--cache"])
def test_an_output_folder_that_is_a_fifo_is_refused(option, fifo, tmp_path, capsys):
    study = tmp_path / "study.toml"
    study.write_text("")  # never read: the path check comes first
    args = ["study", str(study), "--workers", "0"]
    if option == "--out":
        assert main([*args, "--out", str(fifo)]) == 2
    else:
        assert main([*args, "--out", str(tmp_path / "out"), "--cache", str(fifo)]) == 2
    _one_error_line(capsys, f"{option} {fifo}", "not a directory")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_simulate_out_a_fifo_is_refused(fifo, capsys):
    assert main(["simulate", str(DEFAULT_URDF), "--out", str(fifo)]) == 2
    _one_error_line(capsys, f"--out {fifo}", "not a directory")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


# -- simulate --out DIR killed at every step of its commit --------------------------------------

ANY_TASK = str(REPO / "tasks" / "any_machine.toml")
SIM_OLD = ["simulate", str(DEFAULT_URDF)]  # with the drives: two figures more
SIM_NEW = ["simulate", str(DEFAULT_URDF), "--task", ANY_TASK, "--hydraulics", "none"]
MINE = {"notes.txt": b"my notes", "figures/mine.png": b"my own figure"}


def _reader_view(folder: Path) -> dict[str, bytes]:
    """What a reader of ``folder`` can open (through symlinks too), hidden names but the
    manifest left out."""
    view = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        hidden = any(part.startswith(PREFIX) and part != MANIFEST for part in Path(rel).parts)
        if not hidden and rel != LOCK and p.is_file():
            view[rel] = p.read_bytes()
    return view


def _one_whole_run(view: dict[str, bytes]) -> None:
    """cycle.csv, summary.json, the figures and the manifest are of one run."""
    summary = json.loads(view["summary.json"])
    rows = view["cycle.csv"].count(b"\n") - 1
    assert rows == summary["samples"], (rows, summary["samples"])
    listed = json.loads(view[MANIFEST])["files"]
    assert sorted(set(view) - set(MINE) - {MANIFEST}) == listed
    drives = summary.get("drives") is not None and "figures/cycle_drives.png" in listed
    assert drives == (summary["task"] != ANY_TASK)


@pytest.fixture(scope="module")
def sim_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("sim")
    for name, args in (("old", SIM_OLD), ("new", SIM_NEW)):
        assert main([*args, "--out", str(root / name)]) == 0
        for rel, data in MINE.items():
            (root / name / rel).write_bytes(data)
    old, new = _reader_view(root / "old"), _reader_view(root / "new")
    assert set(old) - set(new) == {"figures/cycle_drives.png", "figures/cycle_stability.png"}
    assert old["cycle.csv"] != new["cycle.csv"] and old["summary.json"] != new["summary.json"]
    return root, old, new


def test_simulate_killed_at_every_step_of_its_commit_leaves_one_whole_run(
    sim_runs, tmp_path, monkeypatch
):
    """``simulate --out DIR`` over a previous run, SIGKILLed before each step of the commit in
    turn: DIR reads, at once, exactly the old run or exactly the new one (the old one until the
    pointer flips), each whole, and the user's own files are there."""
    root, old, new = sim_runs
    seen = []
    monkeypatch.setattr(commit, "fault_hook", lambda n, what, path: seen.append((what, path)))
    shutil.copytree(root / "old", tmp_path / "count")
    assert main([*SIM_NEW, "--out", str(tmp_path / "count")]) == 0
    monkeypatch.setattr(commit, "fault_hook", commit.env_fault)
    n = len(seen)
    flip = max(k for k, (w, p) in enumerate(seen, 1) if w == "rename" and p.name == CURRENT)
    assert n > 2 * len(new) > 0  # a rename in and one out for every file, at least

    def killed_at(k: int) -> tuple[int, str, Path]:
        out = tmp_path / f"k{k}"
        shutil.copytree(root / "old", out)
        proc = subprocess.run(
            [sys.executable, "-m", "excavator_pin", *SIM_NEW, "--out", str(out)],
            env={**os.environ, "PYTHONPATH": str(REPO), FAULT_ENV: f"{k}:kill"},
            capture_output=True,
            text=True,
            timeout=600,
        )
        return proc.returncode, proc.stderr, out

    with ThreadPoolExecutor(2) as pool:
        results = list(pool.map(killed_at, range(1, n + 2)))
    for k, (code, err, out) in enumerate(results, start=1):
        assert code == (0 if k == n + 1 else -signal.SIGKILL), (k, code, err)
        view = _reader_view(out)
        assert view == (old if k <= flip else new), (k, sorted(set(view) ^ set(old)))
        _one_whole_run(view)
        assert {rel: view[rel] for rel in MINE} == MINE, k


# -- compare: each model once, and as many as the memory budget holds ---------------------------


def test_compare_refuses_the_same_model_twice(tmp_path, capsys):
    link = tmp_path / "again.urdf"
    link.symlink_to(DEFAULT_URDF)
    hard = tmp_path / "hard.urdf"
    shutil.copy(DEFAULT_URDF, tmp_path / "copy.urdf")
    os.link(tmp_path / "copy.urdf", hard)
    out = tmp_path / "out"
    for models, pair in (
        ([DEFAULT_URDF, MODELS / "excavator_16t_long_arm.urdf", DEFAULT_URDF], "1 and 3"),
        ([DEFAULT_URDF, f"{MODELS}/../models/excavator_16t.urdf"], "1 and 2"),
        ([DEFAULT_URDF, link], "1 and 2"),  # a symlink to it
        ([tmp_path / "copy.urdf", hard], "1 and 2"),  # a hard link: the same file
    ):
        assert main(["compare", *map(str, models), "--out", str(out)]) == 2
        _one_error_line(capsys, f"models {pair} are the same file", "give each model once")
    assert not out.exists()


def test_compare_puts_the_number_of_models_under_the_memory_budget(tmp_path, capsys, monkeypatch):
    models = []
    for k in range(60):  # 60 distinct files, copies of one machine
        models.append(tmp_path / f"m{k}.urdf")
        shutil.copy(DEFAULT_URDF, models[-1])
    monkeypatch.setenv("EXCAVATOR_PIN_MEMORY", "1G")
    assert main(["compare", *map(str, models), "--out", str(tmp_path / "out")]) == 2
    _one_error_line(
        capsys, "comparing 60 models", "memory budget of 1.0 GB", "compare fewer models"
    )
    assert not (tmp_path / "out").exists()


# -- report: the same bytes twice under SOURCE_DATE_EPOCH ---------------------------------------


def test_report_is_the_same_bytes_twice_under_source_date_epoch(tmp_path):
    """Two ``report`` processes (their own clocks, hash seeds and meshcat ids) with one
    SOURCE_DATE_EPOCH write byte-identical pages, stamped with that time in UTC."""
    env = {**os.environ, "PYTHONPATH": str(REPO), "SOURCE_DATE_EPOCH": "1700000000"}

    def report(name: str) -> bytes:
        out = tmp_path / name
        args = ["report", str(DEFAULT_URDF), "--task", ANY_TASK, "--out", str(out)]
        proc = subprocess.run(
            [sys.executable, "-m", "excavator_pin", *args],
            env={**env, "PYTHONHASHSEED": str(len(name))},
            capture_output=True,
            text=True,
            timeout=900,
        )
        assert proc.returncode == 0, proc.stderr
        return (out / "report.html").read_bytes()

    with ThreadPoolExecutor(2) as pool:
        first, second = pool.map(report, ["a", "bb"])
    assert b"2023-11-14 22:13 UTC" in first
    assert b"excavatorPinCommands" in first  # the 3-D scene is in it
    assert first == second


def test_a_bad_source_date_epoch_is_one_error_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "yesterday")
    assert main(["report", str(DEFAULT_URDF), "--out", str(tmp_path / "out")]) == 2
    _one_error_line(capsys, "SOURCE_DATE_EPOCH='yesterday'", "whole seconds")
    assert not (tmp_path / "out").exists()
