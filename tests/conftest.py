"""Shared fixtures: the default model, a varied design, a URDF written the way users write them."""

from __future__ import annotations

import re
from pathlib import Path

import pinocchio as pin
import pytest

import excavator_pin
from excavator_pin.model.design import DEFAULT_DESIGN
from excavator_pin.model.urdf_writer import write_urdf

REPO = Path(__file__).resolve().parents[1]
MODELS = REPO / "models"
DEFAULT_URDF = MODELS / "excavator_16t.urdf"

#: roles of examples/my_excavator.urdf, which names its joints its own way (docs/guide/compare.md)
EXAMPLE_ROLES = {
    "swing": "slew",
    "boom": "boom_joint",
    "arm": "stick_joint",
    "bucket": "bucket_joint",
    "tip": "edge",
    "payload": "soil_centroid",
}

#: roles of the "user" URDF written by :func:`make_user_urdf`
USER_ROLES = {
    "swing": "slew_joint",
    "boom": "boom_joint",
    "arm": "stick_joint",
    "bucket": "bucket_joint",
    "tip": "edge",
    "payload": "soil_centroid",
}


def make_user_urdf(path: Path, source: Path = DEFAULT_URDF, flip_boom: bool = False) -> Path:
    """The default model as a user might write it: other joint and frame names, a continuous
    swing joint, no floating joint (the root link is the undercarriage), an extra fixed link,
    and optionally the boom axis the other way round (limits negated and swapped)."""
    text = source.read_text()
    text = re.sub(r'<link name="ground" />\s*', "", text)
    text = re.sub(r'<joint name="zero_joint".*?</joint>\s*', "", text, flags=re.S)
    for old, new in (
        ("swing", "slew_joint"),
        ("boom", "boom_joint"),
        ("arm", "stick_joint"),
        ("bucket", "bucket_joint"),
    ):
        text = text.replace(f'<joint name="{old}" ', f'<joint name="{new}" ')
    text = text.replace('name="bucket_tip"', 'name="edge"').replace(
        'link="bucket_tip"', 'link="edge"'
    )
    text = text.replace('name="bucket_payload"', 'name="soil_centroid"').replace(
        'link="bucket_payload"', 'link="soil_centroid"'
    )
    text = re.sub(r'(<joint name="slew_joint") type="revolute"', r'\1 type="continuous"', text)
    if flip_boom:

        def flip(m):
            block = m.group(0).replace('<axis xyz="0.0 -1.0 0.0" />', '<axis xyz="0.0 1.0 0.0" />')
            lo, hi = re.search(r'lower="([-\d.]+)" upper="([-\d.]+)"', block).groups()
            return block.replace(
                f'lower="{lo}" upper="{hi}"', f'lower="{-float(hi)}" upper="{-float(lo)}"'
            )

        text = re.sub(r'<joint name="boom_joint".*?</joint>', flip, text, flags=re.S)
    extra = (
        '  <link name="camera_mount" />\n  <joint name="camera_fixed" type="fixed">\n'
        '    <parent link="upper" />\n    <child link="camera_mount" />\n'
        '    <origin xyz="0.5 0.7 1.9" rpy="0 0 0" />\n  </joint>\n</robot>'
    )
    text = text.replace("</robot>", extra)
    path.write_text(text)
    return path


@pytest.fixture(scope="session")
def default_excavator():
    return excavator_pin.load()


@pytest.fixture(scope="session")
def varied_urdf(tmp_path_factory) -> Path:
    """A design far from the default: longer boom and arm, heavier parts, other limits."""
    design = DEFAULT_DESIGN.replace(
        name="varied",
        boom_length=5.6,
        arm_length=3.3,
        bucket_tip_radius=1.45,
        boom_mass=1500.0,
        arm_mass=820.0,
        bucket_mass=610.0,
        counterweight_mass=3600.0,
        boom_foot=(0.35, 0.95),
        boom_knee=(2.6, 0.8),
        boom_limits=(-1.1, 1.2),
        arm_limits=(-2.6, -0.4),
        bucket_limits=(-2.4, 0.8),
    )
    return write_urdf(tmp_path_factory.mktemp("varied") / "varied.urdf", design)


@pytest.fixture(scope="session")
def user_urdf(tmp_path_factory) -> Path:
    return make_user_urdf(tmp_path_factory.mktemp("user") / "user_excavator.urdf")


def make_massless_beyond(model, joint_id: int) -> None:
    """Zero the inertia of every body at or beyond ``joint_id`` in ``model`` (a copy!)."""
    for j in range(model.njoints):
        jj = j
        while jj not in (0, joint_id):
            jj = model.parents[jj]
        if jj == joint_id:
            model.inertias[j] = pin.Inertia.Zero()


#: tests/slow_tests.txt: the node ids of the tests `make test-fast` leaves out
SLOW_TESTS = frozenset(
    line.strip()
    for line in (REPO / "tests" / "slow_tests.txt").read_text().splitlines()
    if line.strip() and not line.startswith("#")
)


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "slow: over 3 s on a 2-core machine (tests/slow_tests.txt); make test-fast skips"
    )


def pytest_collection_modifyitems(config, items):
    """Mark the tests listed in tests/slow_tests.txt (a name without [parameters] marks every
    case) ``slow``: ``make test-fast`` is ``pytest -m 'not slow'``."""
    for item in items:
        nodeid = item.nodeid
        if (
            nodeid in SLOW_TESTS
            or nodeid.split("[", 1)[0] in SLOW_TESTS
            or any(
                s.startswith(nodeid.split("[", 1)[0] + "[") and nodeid.startswith(s)
                for s in SLOW_TESTS
            )
        ):  # pytest --durations cuts a parameter id at its first space: a prefix then
            item.add_marker(pytest.mark.slow)
