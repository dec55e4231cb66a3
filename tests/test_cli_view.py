"""``excavator-pin view``: --html writes the animated cycle; live mode stops cleanly on signals."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest
from test_viewer import alive, commands, listening, servers_of, tracks

from excavator_pin.cycle.task_file import default_task_path


@pytest.fixture(scope="module")
def short_task(tmp_path_factory):
    """The default cycle sampled at 100 Hz (the same motion, fewer samples)."""
    text = default_task_path().read_text()
    text, n = re.subn(r"(?m)^rate_hz = [\d.]+", "rate_hz = 100.0", text)
    assert n == 1
    path = tmp_path_factory.mktemp("task") / "short.toml"
    path.write_text(text)
    return path


def cli(*args, timeout=180, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "excavator_pin", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
    )


def test_html_holds_the_tasks_cycle_animated(short_task, tmp_path):
    out = tmp_path / "cycle.html"
    res = cli("view", "--task", str(short_task), "--html", str(out), "--fps", "20")
    assert res.returncode == 0, res.stderr
    assert str(out) in res.stdout
    cmds = commands(out.read_text())
    tr = tracks(cmds)
    keys = tr[("/meshcat/excavator/visuals/boom_link_0", ".position")]["keys"]
    from excavator_pin.cycle.task_file import load_task

    cycle_s = load_task(short_task).cycle_seconds
    assert len(keys) == int(np.floor(cycle_s * 20 + 1e-9)) + 1
    assert ("/meshcat/excavator_pin/force", ".visible") in tr
    assert any(c["type"] == "set_object" and c["path"].endswith("/tip_path") for c in cmds)


def _serve(args):
    proc = subprocess.Popen(
        [sys.executable, "-m", "excavator_pin", "view", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    url = None
    deadline = time.monotonic() + 120
    lines = []
    while url is None and time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        m = re.search(r"(http://\S+)", line)
        url = m.group(1) if m else None
    assert url, f"no URL printed: {lines} {proc.stderr.read() if proc.poll() else ''}"
    return proc, url


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_live_viewer_serves_and_stops_cleanly(short_task, sig):
    proc, url = _serve(["--task", str(short_task)])
    try:
        servers = servers_of(proc.pid)
        assert len(servers) == 1
        sockets = listening(servers[0])
        page = urllib.request.urlopen(url, timeout=30).read().decode()
        assert "main.min.js" in page  # meshcat's page is served
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert url.startswith("http://127.0.0.1:")
    assert {ip for ip, _ in sockets} == {"127.0.0.1"}  # nothing open to the network
    assert "Traceback" not in err and "viewer stopped" in err
    assert not any(alive(pid) for pid in servers)


@pytest.mark.parametrize(
    "args, match",
    [
        (["--fps", "0"], "--fps"),
        (["--task", "/nonexistent/task.toml"], "task file not found"),
        (["--html", "/nonexistent/dir/cycle.html"], "cannot write"),
        (["/nonexistent/model.urdf", "--html", "x.html"], "URDF file not found"),
        (["--colour-by", "torque"], "colour-by"),
        (["--host", "192.0.2.1"], "--host: cannot listen on host '192.0.2.1'"),
    ],
)
def test_bad_input_one_error_line_exit_2(args, match, short_task, tmp_path):
    if "--task" not in args:
        args = [*args, "--task", str(short_task)]
    res = cli("view", *args, cwd=tmp_path)
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and re.search(match, lines[0])
    assert list(tmp_path.iterdir()) == []
