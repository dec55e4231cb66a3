"""An output folder holds one complete run, and only the tool's files are its business
(excavator_pin.output.commit, .swap): killed at every step of the commit, failing at every
step, a second run at the same time, SIGTERM and SIGINT mid-run, a user's files in
--out/figures/."""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from conftest import DEFAULT_URDF, REPO

from excavator_pin import __version__
from excavator_pin.cli import main
from excavator_pin.output import commit as outputs
from excavator_pin.output import swap as commit
from excavator_pin.output.commit import FAULT_ENV, LOCK, MANIFEST, PREFIX, output_dir
from excavator_pin.output.swap import CURRENT

OLD = ["sweep", str(DEFAULT_URDF), "--resolution", "5"]  # poses and the stability map too
NEW = ["sweep", str(DEFAULT_URDF), "--resolution", "4", "--no-poses"]
USER = {"notes.txt": b"mine", "figures/mine.png": b"not the tool's"}


def _state(folder: Path) -> dict:
    """Every file below ``folder`` → its content (an .npz as its arrays: a zip holds times)."""
    state = {}
    for p in sorted(folder.rglob("*")):
        if p.is_dir():
            continue
        rel = p.relative_to(folder).as_posix()
        if not p.exists():  # a dangling symlink
            state[rel] = ("dangling", os.readlink(p))
        elif p.suffix == ".npz":
            with np.load(p) as z:
                state[rel] = {k: z[k].tobytes() for k in z.files}
        else:
            state[rel] = p.read_bytes()
    return state


def _readable(folder: Path) -> dict:
    """What a reader of ``folder`` sees: :func:`_state` of the names that open (through a
    symlink too), hidden ones but the manifest left out."""
    state = _state(folder)
    return {
        rel: data
        for rel, data in state.items()
        if not (isinstance(data, tuple) and data[0] == "dangling")
        and rel != LOCK  # a killed run's lock file: not a run's output
        and not any(p.startswith(PREFIX) and p != MANIFEST for p in Path(rel).parts)
    }


def _steps(monkeypatch, run) -> tuple[int, int]:
    """Run ``run()`` counting the commit's steps: (how many, the flip's number)."""
    seen = []
    monkeypatch.setattr(commit, "fault_hook", lambda n, what, path: seen.append((what, path)))
    run()
    monkeypatch.setattr(commit, "fault_hook", commit.env_fault)
    flips = [
        k for k, (what, path) in enumerate(seen, 1) if what == "rename" and path.name == CURRENT
    ]
    return len(seen), flips[-1]


def _user_files(folder: Path) -> None:
    for rel, data in USER.items():
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        (folder / rel).write_bytes(data)


def _temporary(folder: Path) -> list[str]:
    return sorted(
        p.name for p in folder.iterdir() if p.name.startswith(PREFIX) and p.name != MANIFEST
    )


def _run(args: list[str], env: dict | None = None, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "excavator_pin", *args],
        env={**os.environ, "PYTHONPATH": str(REPO), **(env or {})},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The old run (with the user's files) and what the new run writes, each a folder."""
    root = tmp_path_factory.mktemp("runs")
    assert main([*OLD, "--out", str(root / "old")]) == 0
    _user_files(root / "old")
    assert main([*NEW, "--out", str(root / "new")]) == 0
    _user_files(root / "new")
    old, new = _state(root / "old"), _state(root / "new")
    assert set(old) - set(USER) and set(new) - set(USER)
    assert all(old[f] != new[f] for f in set(old) & set(new) - set(USER) - {MANIFEST})
    return root, old, new


def test_manifest_lists_what_the_run_wrote(runs):
    root, old, _ = runs
    manifest = json.loads((root / "old" / MANIFEST).read_bytes())
    assert manifest["command"] == "sweep" and manifest["version"] == __version__
    assert set(manifest["files"]) == set(old) - set(USER) - {MANIFEST}
    assert _temporary(root / "old") == []


def test_killed_at_every_step_leaves_the_old_run_or_the_new_one(runs, tmp_path, monkeypatch):
    """SIGKILL before each step of the commit (k = 1 … n): --out reads exactly the old run or
    exactly the new one at once, and after the next run's recovery holds it with nothing
    temporary, the user's files included."""
    root, old, new = runs
    shutil.copytree(root / "old", tmp_path / "count")
    n, flip = _steps(monkeypatch, lambda: main([*NEW, "--out", str(tmp_path / "count")]))

    def killed_at(k: int) -> tuple[int, Path]:
        out = tmp_path / f"k{k}"
        shutil.copytree(root / "old", out)
        proc = _run([*NEW, "--out", str(out)], env={FAULT_ENV: f"{k}:kill"})
        proc.communicate(timeout=600)
        return proc.returncode, out

    with ThreadPoolExecutor(2) as pool:
        results = list(pool.map(killed_at, range(1, n + 2)))
    seen = []
    for k, (code, out) in enumerate(results, start=1):
        if k == n + 1:  # past the last step: no fault, the run completes
            assert code == 0 and _state(out) == new and _temporary(out) == []
            continue
        assert code == -signal.SIGKILL, (k, code)
        assert _readable(out) == (old if k <= flip else new), k  # before any recovery
        # the next run recovers at its start (this one then stops at its bad argument)
        assert main([*NEW[:2], "--resolution", "0", "--out", str(out)]) == 2
        state = _state(out)
        assert state in (old, new), (k, sorted(state))
        assert _temporary(out) == [], k
        seen.append("old" if state == old else "new")
        if k in (1, 2, flip, flip + 1, n):  # and a run after it goes as usual
            assert main([*NEW, "--out", str(out)]) == 0
            assert _state(out) == new and _temporary(out) == []
    # the old run until the pointer's flip, the new one from then on
    assert seen == ["old"] * flip + ["new"] * (n - flip), seen


def _fake_run(out: Path, files: dict[str, bytes], owned=()) -> None:
    with output_dir(out, owned) as tmp:
        for rel, data in files.items():
            (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
            (tmp / rel).write_bytes(data)


OLD_FILES = {"a.csv": b"old a", "figures/x.png": b"old x", "figures/y.png": b"old y"}
NEW_FILES = {"a.csv": b"new a", "figures/x.png": b"new x", "b/c.json": b"new c"}


@pytest.fixture
def old_out(tmp_path):
    out = tmp_path / "out"
    _fake_run(out, OLD_FILES)
    _user_files(out)
    return out, _state(out)


@pytest.fixture
def fault(monkeypatch):
    """``fault({k: exc})``: raise ``exc`` before the k-th step from now."""

    def set_faults(faults):
        start = commit._steps

        def hook(n, what, path):
            if n - start in faults:
                raise faults[n - start]

        monkeypatch.setattr(commit, "fault_hook", hook)

    return set_faults


@pytest.fixture
def steps(old_out, monkeypatch):
    """(the steps of the commit of NEW_FILES over the old run, the flip's number)."""
    out, _ = old_out
    shutil.copytree(out, out.with_name("count"))
    return _steps(monkeypatch, lambda: _fake_run(out.with_name("count"), NEW_FILES))


def test_a_failure_before_the_flip_rolls_back_at_once(old_out, fault, steps):
    out, before = old_out
    n, flip = steps
    for k in range(1, flip + 1):
        fault({k: OSError(28, "No space left on device")})
        with pytest.raises(outputs.OutputError, match="No space left on device"):
            _fake_run(out, NEW_FILES)
        assert _state(out) == before and _temporary(out) == [], k
        assert not outputs._claims


def test_a_failure_after_the_flip_leaves_the_new_run_for_the_next_to_tidy(
    old_out, fault, steps, tmp_path
):
    out, _ = old_out
    after = _state(out.with_name("count"))
    n, flip = steps
    for k in range(flip + 1, n + 1):
        copy = tmp_path / f"k{k}"
        shutil.copytree(out, copy)
        fault({k: OSError(5, "I/O error")})
        _fake_run(copy, NEW_FILES)  # the new run is in: no error
        assert _readable(copy) == after, k
        fault({})
        outputs.check_out(copy)
        outputs.release_all()
        assert _state(copy) == after and _temporary(copy) == [], k


def test_a_failure_while_rolling_back_is_recovered_by_the_next_run(old_out, fault, steps):
    out, before = old_out
    n, flip = steps
    for k in range(1, flip + 1):  # fails at step k of the commit, then at its rollback's first
        fault({k: OSError(5, "I/O error"), k + 1: OSError(5, "I/O error")})
        with pytest.raises(outputs.OutputError):
            _fake_run(out, NEW_FILES)
        assert _readable(out) == _readable_of(before), k  # the old run, before any recovery
        fault({})
        outputs.check_out(out)
        outputs.release_all()
        assert _state(out) == before and _temporary(out) == [], k


def _readable_of(state: dict) -> dict:
    return {k: v for k, v in state.items() if not k.startswith(PREFIX) or k == MANIFEST}


def test_the_tool_deletes_only_its_own_files(old_out):
    out, _ = old_out
    _fake_run(out, NEW_FILES)
    state = _state(out)
    assert {k: state[k] for k in USER} == USER  # the user's, even in figures/
    assert not (out / "figures" / "y.png").exists()  # the old run's, not written again
    assert json.loads(state[MANIFEST])["files"] == sorted(NEW_FILES)
    _fake_run(out, {"only.txt": b"1"})
    assert sorted(_state(out)) == sorted([MANIFEST, "only.txt", *USER])
    assert not (out / "b").exists()  # the folder the tool made for b/c.json


def test_a_hostile_manifest_cannot_make_it_delete_outside(tmp_path):
    out, victim = tmp_path / "out", tmp_path / "victim.txt"
    out.mkdir()
    victim.write_text("keep")
    (out / MANIFEST).write_text(json.dumps({"files": ["../victim.txt", str(victim), ".."]}))
    _fake_run(out, {"a.txt": b"a"})
    assert victim.read_text() == "keep" and (out / "a.txt").read_bytes() == b"a"


def test_a_folder_without_manifest_counts_the_owned_names_as_the_tools(tmp_path):
    out = tmp_path / "out"
    (out / "figures").mkdir(parents=True)
    for name in ("workspace.npz", "summary.json", "figures/old.png"):
        (out / name).write_text("earlier version")
    _fake_run(out, {"summary.json": b"{}"}, owned=("workspace.npz", "summary.json", "figures"))
    assert not (out / "workspace.npz").exists()
    assert (out / "figures" / "old.png").exists()  # inside a folder: cannot tell, kept


def test_a_second_run_is_refused_naming_the_first(old_out, capsys):
    out, before = old_out
    fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT)  # another run holds the folder
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        os.write(fd, b"4242\n")
        assert main([*NEW, "--out", str(out)]) == 2
        cap = capsys.readouterr()
        assert cap.out == "" and "Traceback" not in cap.err
        (line,) = cap.err.strip().splitlines()
        assert line.startswith("error: --out ") and "another excavator-pin run (pid 4242)" in line
        assert _state(out) == {**before, LOCK: b"4242\n"}
    finally:
        os.close(fd)
    os.unlink(out / LOCK)
    _fake_run(out, NEW_FILES)  # free again
    assert not (out / LOCK).exists()


def test_a_failed_run_leaves_no_folder_it_made(tmp_path, capsys):
    out = tmp_path / "a" / "b"
    assert main([*NEW[:2], "--resolution", "0", "--out", str(out)]) == 2
    assert list(tmp_path.iterdir()) == []


def _wait_for_stage(out: Path, proc: subprocess.Popen) -> None:
    while not (out.is_dir() and any(p.name.startswith(f"{PREFIX}new-") for p in out.iterdir())):
        assert proc.poll() is None, proc.communicate()[1]
        time.sleep(0.01)


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_mid_run_leaves_the_old_run_and_nothing_temporary(signum, code, runs, tmp_path):
    root, old, new = runs
    out = tmp_path / "out"
    shutil.copytree(root / "old", out)
    proc = _run([*NEW, "--out", str(out)])
    _wait_for_stage(out, proc)  # computed, writing its files into the stage
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == code, err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error: "), err
    # the old run, or the new one when the signal came during the commit (which ends first)
    assert _state(out) in (old, new) and _temporary(out) == []


def test_a_first_run_stopped_by_sigterm_leaves_nothing(tmp_path):
    out = tmp_path / "new" / "out"
    proc = _run([*NEW, "--out", str(out)])
    _wait_for_stage(out, proc)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=600)
    assert proc.returncode == 143
    assert list(tmp_path.iterdir()) == [] or _temporary(out) == []  # (or came in the commit)


def test_sigterm_during_the_commit_waits_for_its_end(runs, tmp_path):
    root, _, new = runs
    out = tmp_path / "out"
    shutil.copytree(root / "old", out)
    proc = _run([*NEW, "--out", str(out)], env={FAULT_ENV: "4:term"})
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 143 and "terminated (SIGTERM)" in err
    assert _state(out) == new and _temporary(out) == []


def test_view_html_removes_partial_pages_of_killed_runs(tmp_path):
    from excavator_pin.viewer.page import write_page

    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    stale = tmp_path / f".cycle.html.{int(dead.stdout)}.part"
    stale.write_text("half a page")
    write_page("<html></html>", tmp_path / "cycle.html")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cycle.html"]


def test_a_hostile_commit_record_cannot_make_it_delete_outside(tmp_path):
    out, victim = tmp_path / "out", tmp_path / "victim"
    out.mkdir()
    victim.mkdir()
    (victim / "keep.txt").write_text("keep")
    (out / commit.CURRENT).symlink_to("../victim")
    record = {"old": "..", "new": "../victim", "old_files": [], "new_files": [], "dirs": []}
    (out / commit.RECORD).write_text(json.dumps(record))
    with pytest.raises(outputs.OutputError, match="outside the folder"):
        outputs.check_out(out)
    outputs.release_all()
    assert (victim / "keep.txt").read_text() == "keep" and (out / commit.CURRENT).is_symlink()


def test_without_symlinks_the_files_are_renamed_in_one_by_one(old_out, monkeypatch):
    """The fallback where no symlink can be made: the same end state, the user's files kept."""
    out, _ = old_out
    shutil.copytree(out, out.with_name("usual"))
    _fake_run(out.with_name("usual"), NEW_FILES)
    monkeypatch.setattr(commit, "can_symlink", lambda folder: False)
    _fake_run(out, NEW_FILES)
    assert _state(out) == _state(out.with_name("usual")) and _temporary(out) == []
