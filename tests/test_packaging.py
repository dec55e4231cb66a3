"""A plain `pip install .` carries the default model (and task) as package data."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from conftest import REPO


def test_installed_package_works_outside_the_repo(tmp_path):
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--target",
            str(target),
            str(REPO),
        ],
        check=True,
        capture_output=True,
    )
    installed = target / "excavator_pin" / "data"
    assert (installed / "excavator_16t.urdf").is_file()
    env = dict(os.environ, PYTHONPATH=str(target))
    code = (
        "import excavator_pin, pathlib; e = excavator_pin.load(); "
        "print(pathlib.Path(excavator_pin.__file__).parent); print(round(e.total_mass))"
    )
    res = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    where, mass = res.stdout.split()
    assert Path(where) == target / "excavator_pin"  # not the repo's copy
    assert mass == "16000"
