"""Hostile output paths, round 2 (issue 23): an output file's path that is a FIFO or a device,
duplicate models in compare, and a report that is the same bytes when run twice."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest
from conftest import DEFAULT_URDF

from excavator_pin.cli import main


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
