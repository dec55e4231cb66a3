"""Test models: a user's URDF with other joint names, reversed axes, a continuous swing."""

from __future__ import annotations

import re

from excavator_pin.model.design import DEFAULT_DESIGN
from excavator_pin.model.urdf_writer import urdf_string

#: a design with other lengths, pivot and limits than the default
VARIED = DEFAULT_DESIGN.replace(
    name="varied",
    boom_length=5.6,
    arm_length=2.4,
    bucket_tip_radius=1.45,
    boom_foot=(0.35, 1.05),
    arm_limits=(-2.5, -0.7),
    bucket_limits=(-2.4, 0.5),
)

#: roles of :func:`flipped_urdf`'s joints
ROLES = {"swing": "slew", "boom": "j_boom", "arm": "j_stick", "bucket": "j_bucket"}


def flipped_urdf(path, design=DEFAULT_DESIGN):
    """A user's URDF: other joint names, boom/arm/bucket axes +y (limits negated), continuous
    swing joint, no floating joint."""
    xml = urdf_string(design)
    xml = re.sub(r'<joint name="zero_joint" type="floating">.*?</joint>\s*', "", xml, flags=re.S)
    xml = re.sub(r"<link name=\"ground\"\s*/>\s*", "", xml)
    for old, new in (
        ("swing", "slew"),
        ("boom", "j_boom"),
        ("arm", "j_stick"),
        ("bucket", "j_bucket"),
    ):
        xml = xml.replace(
            f'<joint name="{old}" type="revolute">', f'<joint name="{new}" type="revolute">'
        )

    def flip(match):
        block = match.group(0)
        if 'name="slew"' in block:
            block = block.replace('type="revolute"', 'type="continuous"')
            return re.sub(r'lower="[^"]*" upper="[^"]*" ', "", block)
        block = block.replace('xyz="0 -1 0"', 'xyz="0 1 0"').replace(
            'xyz="0.0 -1.0 0.0"', 'xyz="0.0 1.0 0.0"'
        )
        lo = float(re.search(r'lower="([^"]*)"', block).group(1))
        hi = float(re.search(r'upper="([^"]*)"', block).group(1))
        block = re.sub(r'lower="[^"]*"', f'lower="{-hi}"', block)
        return re.sub(r'upper="[^"]*"', f'upper="{-lo}"', block)

    xml = re.sub(r'<joint name="(slew|j_boom|j_stick|j_bucket)".*?</joint>', flip, xml, flags=re.S)
    path.write_text(xml)
    return path
