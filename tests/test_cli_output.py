"""Every command's ``--out`` (and view's ``--html``): an unusable place is one ``error:`` line,
exit 2, no traceback, checked before any computation; a rerun into the same folder leaves no
stale file of the earlier run beside the new ones, and keeps the user's own files
(tests/test_cli_commit.py: the commit, the lock, signals)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from conftest import DEFAULT_URDF

from excavator_pin.cli import main

TINY_SWEEP = ["--resolution", "5"]

COMMANDS = {
    "simulate": ["simulate", str(DEFAULT_URDF)],
    "sweep": ["sweep", str(DEFAULT_URDF), *TINY_SWEEP],
    "rate": ["rate", str(DEFAULT_URDF)],
    "compare": ["compare", str(DEFAULT_URDF)],
}


def _one_error_line(capsys, match: str) -> str:
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert "Traceback" not in cap.err
    assert len(lines) == 1 and lines[0].startswith("error: ") and match in lines[0], cap.err
    return cap.out


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_out_under_a_file_is_one_error_line_before_any_work(command, tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    assert main([*COMMANDS[command], "--out", str(blocker / "sub")]) == 2
    out = _one_error_line(capsys, "is not a directory")
    assert out == ""  # nothing computed and printed before the error
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_out_an_existing_file_fails_before_any_work(command, tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    assert main([*COMMANDS[command], "--out", str(blocker)]) == 2
    assert _one_error_line(capsys, "exists and is not a directory") == ""
    assert blocker.read_text() == "not a folder"


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux /proc")
def test_out_where_no_folder_can_be_made_is_one_error_line(capsys):
    # /proc refuses new entries even to root (a read-only folder does not stop root)
    assert main([*COMMANDS["sweep"], "--out", "/proc/excavator-pin-test-out"]) == 2
    _one_error_line(capsys, "--out /proc/excavator-pin-test-out")


def test_view_html_under_a_file_is_one_error_line(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    assert main(["view", str(DEFAULT_URDF), "--html", str(blocker / "x.html"), "--fps", "2"]) == 2
    _one_error_line(capsys, "cannot write the scene")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_view_html_a_directory_says_so(tmp_path, capsys):
    assert main(["view", str(DEFAULT_URDF), "--html", str(tmp_path), "--fps", "2"]) == 2
    _one_error_line(capsys, "is a directory")


def test_rerun_leaves_no_stale_outputs(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main([*COMMANDS["sweep"], "--out", str(out)]) == 0
    assert (out / "workspace.npz").is_file() and (out / "stability_map.npz").is_file()
    (out / "notes.txt").write_text("mine")  # not the command's: kept
    (out / "figures" / "mine.png").write_text("mine")  # even among its figures
    assert main([*COMMANDS["sweep"], "--no-poses", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["files"]["poses"] is None
    assert not (out / "workspace.npz").exists()  # the first run's poses would not match
    assert not (out / "stability_map.npz").exists()
    assert not (out / "figures" / "stability_margin.png").exists()
    assert (out / "maps.npz").is_file() and (out / "notes.txt").read_text() == "mine"
    assert (out / "figures" / "mine.png").read_text() == "mine"
    hidden = sorted(p.name for p in out.iterdir() if p.name.startswith("."))
    assert hidden == [".excavator-pin-manifest.json"] and list(tmp_path.iterdir()) == [out]


def test_nested_command_folders_survive_a_parent_run(tmp_path):
    """`make demo` writes simulate into out/ and sweep into out/sweep: simulate keeps it."""
    out = tmp_path / "out"
    assert main([*COMMANDS["sweep"], "--out", str(out / "sweep")]) == 0
    assert main([*COMMANDS["simulate"], "--out", str(out)]) == 0
    assert (out / "sweep" / "summary.json").is_file()
    assert Path(out / "cycle.csv").is_file()


@pytest.mark.parametrize(
    "args, match",
    [
        (lambda d: ["info", str(d)], "is a directory; give the .urdf file"),
        (
            lambda d: ["simulate", "--task", str(d), "--out", str(d / "o")],
            "is a directory; give the .toml file",
        ),
    ],
)
def test_a_directory_given_as_a_file_says_so(args, match, tmp_path, capsys):
    assert main(args(tmp_path)) == 2
    _one_error_line(capsys, match)
    assert list(tmp_path.iterdir()) == []
