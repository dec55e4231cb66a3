"""Headless Chromium for the browser tests (Debian's package; flags of shared/reference/VIEWER.md).

``screenshot`` renders a page to an RGB array; ``browser`` keeps a page open (for the live
meshcat server) and ends the browser's whole process group afterwards, whatever happens.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from PIL import Image

CHROMIUM = Path("/usr/lib/chromium/chromium")  # the binary, not the /usr/bin wrapper
FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    "--disable-dev-shm-usage",
    "--window-size=800,600",
)


def available() -> bool:
    return CHROMIUM.is_file() and os.access(CHROMIUM, os.X_OK)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
    with contextlib.suppress(ProcessLookupError):  # helpers left in the group
        os.killpg(proc.pid, signal.SIGKILL)


def _flags(window: tuple[int, int] | None) -> list[str]:
    if window is None:
        return list(FLAGS)
    return [f for f in FLAGS if not f.startswith("--window-size")] + [
        f"--window-size={window[0]},{window[1]}"
    ]


def screenshot(
    url: str, out: Path, timeout: float = 90.0, window: tuple[int, int] | None = None
) -> np.ndarray:
    """Render ``url`` in a fresh headless Chromium (``window``: width, height [px]; default
    800 × 600); the PNG goes to ``out``; returns RGB."""
    profile = tempfile.mkdtemp(prefix="chromium-")
    proc = subprocess.Popen(
        [str(CHROMIUM), *_flags(window), f"--user-data-dir={profile}", f"--screenshot={out}", url],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        _, err = proc.communicate(timeout=timeout)
    finally:
        _stop(proc)
        shutil.rmtree(profile, ignore_errors=True)
    if not out.is_file():
        raise RuntimeError(f"chromium wrote no screenshot of {url}: {err.decode()[-2000:]}")
    return np.asarray(Image.open(out).convert("RGB"))


def dump_dom(url: str, timeout: float = 90.0) -> str:
    """The DOM of ``url`` after it has loaded (its load handlers run), as HTML text."""
    profile = tempfile.mkdtemp(prefix="chromium-")
    proc = subprocess.Popen(
        [str(CHROMIUM), *FLAGS, f"--user-data-dir={profile}", "--dump-dom", url],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    finally:
        _stop(proc)
        shutil.rmtree(profile, ignore_errors=True)
    if not out:
        raise RuntimeError(f"chromium dumped no DOM of {url}: {err.decode()[-2000:]}")
    return out.decode("utf-8", "replace")


@contextlib.contextmanager
def browser(url: str) -> Iterator[subprocess.Popen]:
    """A headless Chromium showing ``url`` for the duration of the block."""
    profile = tempfile.mkdtemp(prefix="chromium-")
    proc = subprocess.Popen(
        [str(CHROMIUM), *FLAGS, f"--user-data-dir={profile}", url],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        yield proc
    finally:
        _stop(proc)
        shutil.rmtree(profile, ignore_errors=True)


def changed(a: np.ndarray, b: np.ndarray, tol: int = 24) -> float:
    """Share of pixels whose colour differs by more than ``tol`` (0–255) in any channel."""
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(
        (np.abs(a[..., :3].astype(int) - b[..., :3].astype(int)).max(axis=-1) > tol).mean()
    )
