"""The command line's background job (figures drawn in a forked child): its value comes back,
its error is raised here as it is, and without fork it runs in this process."""

from __future__ import annotations

import os

import pytest

from excavator_pin.pipeline.background import Background, can_fork


def test_value_comes_back_from_the_child(tmp_path):
    assert can_fork()  # Linux, one thread: the command forks
    path = tmp_path / "written.txt"

    def job():
        path.write_text(str(os.getpid()))
        return [path, 42]

    bg = Background(job)
    assert bg.result() == [path, 42]
    assert int(path.read_text()) != os.getpid()  # written by the child


def test_an_error_in_the_child_is_raised_here():
    def job():
        raise ValueError("bad figure")

    bg = Background(job)
    with pytest.raises(ValueError, match="bad figure"):
        bg.result()


def test_without_fork_the_job_runs_at_once(monkeypatch):
    monkeypatch.setenv("EXCAVATOR_PIN_NO_FORK", "1")
    assert not can_fork()
    bg = Background(os.getpid)
    assert bg.result() == os.getpid()


def test_a_failing_caller_stops_the_child():
    with pytest.raises(RuntimeError), Background(lambda: __import__("time").sleep(30)) as bg:
        raise RuntimeError("the command failed")
    assert bg._pid is None  # reaped
