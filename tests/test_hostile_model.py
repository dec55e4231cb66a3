"""Hostile URDFs (issue 13, classes 1, 5, 6, 7 and the model part of 8): one error line, exit 2.

Every file is built in ``tmp_path`` from the shipped model. A bad model must give exactly one
stderr line ``error: …`` naming the problem, exit 2, no traceback and nothing written; a
loop in the link tree must not take the process down (it used to be SIGSEGV in urdfdom);
``package://`` meshes resolve within the package roots only; big models are refused by their
documented limits before anything expensive runs.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import warnings

import pytest
from conftest import DEFAULT_URDF, REPO

import excavator_pin
from excavator_pin import ExcavatorModelError
from excavator_pin.cli import main
from excavator_pin.errors import ExcavatorModelWarning
from excavator_pin.model.urdf_checks import MAX_INERTIA, MAX_LENGTH, MAX_MASS
from excavator_pin.model.urdf_tree import (
    MAX_GEOMETRIES,
    MAX_LINKS,
    MAX_MOVING_JOINTS,
    MAX_URDF_BYTES,
    MAX_XML_DEPTH,
)

CAB_STL = REPO / "examples" / "my_excavator_description" / "meshes" / "cab.stl"
MASSLESS = "<inertial><mass value='1'/><inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/>"


def _g(value: float) -> str:
    return re.escape(f"{value:g}")


def _urdf(path, tail: str = "", subs=()):
    """The shipped model with ``tail`` before ``</robot>`` and regex substitutions applied."""
    text = DEFAULT_URDF.read_text()
    for pattern, repl in subs:
        text, n = re.subn(pattern, repl, text, count=1, flags=re.S)
        assert n == 1, pattern
    path.write_text(text.replace("</robot>", tail + "</robot>"))
    return path


def _fixed(name, parent, child):
    return (
        f'<joint name="{name}" type="fixed"><parent link="{parent}"/>'
        f'<child link="{child}"/></joint>'
    )


def _revolute(name, parent, child, extra=""):
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{extra}</joint>'
    )


def _link(name):
    return f'<link name="{name}">{MASSLESS}</inertial></link>'


def _assert_one_error_line(capsys, match: str) -> str:
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    assert re.search(match, lines[0]), lines[0]
    return lines[0]


#: case → (tail before </robot>, substitutions, what the error line must say)
BAD_MODELS = {
    # class 1: the link tree (urdfdom used to die on the first two with SIGSEGV)
    "loop_to_upper": (
        _fixed("loop", "bucket_link", "upper"),
        (),
        r"link 'upper' has two parent joints, 'swing' \(from 'undercarriage'\) and 'loop' "
        r"\(from 'bucket_link'\)",
    ),
    "self_loop": (_fixed("s", "upper", "upper"), (), r"joint 's' joins link 'upper' to itself"),
    "loop_to_root": (
        _fixed("back", "bucket_link", "ground"),
        (),
        r"joints 'zero_joint', 'swing', .*'back' form a loop \(links 'ground' → 'undercarriage' "
        r"→ .* → 'bucket_link' → 'ground'\)",
    ),
    "detached_cycle": (
        '<link name="a"/><link name="b"/>' + _fixed("ab", "a", "b") + _fixed("ba", "b", "a"),
        (),
        r"joints 'ab', 'ba' form a loop \(links 'a' → 'b' → 'a'\)",
    ),
    "missing_child": (
        _fixed("m", "upper", "nowhere"),
        (),
        r"joint 'm': child link 'nowhere' is not a <link>",
    ),
    "missing_parent": (
        '<link name="x"/>' + _fixed("m", "nowhere", "x"),
        (),
        r"joint 'm': parent link 'nowhere' is not a <link>",
    ),
    "no_child_element": (
        '<joint name="m" type="fixed"><parent link="upper"/></joint>',
        (),
        r"joint 'm' has no <child link=",
    ),
    "two_roots": ('<link name="lonely"/>', (), r"2 root links .*'ground', 'lonely'"),
    "duplicate_link": ('<link name="upper"/>', (), r"link 'upper' is defined twice"),
    "duplicate_joint": (
        '<link name="x"/>' + _fixed("swing", "upper", "x"),
        (),
        r"joint 'swing' is defined twice",
    ),
    "unknown_joint_type": (
        '<link name="x"/><joint name="j" type="hinge"><parent link="upper"/>'
        '<child link="x"/></joint>',
        (),
        r"joint 'j': type 'hinge' is not a URDF joint type; valid types: revolute",
    ),
    # class 8: accepted when it should not be
    "zero_axis": (
        "",
        [(r'(<joint name="arm" .*?<axis xyz=)"[^"]*"', r'\1"0 0 0"')],
        r"joint 'arm' \(revolute\): <axis xyz='0 0 0'> is zero",
    ),
    "huge_mass": (
        "",
        [(r'(<link name="arm_link">.*?<mass value=)"680.0"', r'\1"1e308"')],
        rf"link 'arm_link': mass 1e\+308 kg exceeds the limit of {_g(MAX_MASS)} kg",
    ),
    "huge_inertia": (
        "",
        [(r'(<link name="arm_link">.*?ixx=)"[\d.]+"', r'\1"1e308"')],
        rf"link 'arm_link': inertia ixx 1e\+308 kg·m² exceeds the limit of {_g(MAX_INERTIA)}",
    ),
    "huge_origin": (
        "",
        [(r'(<joint name="arm" .*?<origin xyz=)"5.0 0.0 0.0"', r'\1"1e300 0 0"')],
        rf"joint 'arm': <origin xyz='1e300 0 0'> exceeds the limit of {_g(MAX_LENGTH)} m",
    ),
    "mimic_of_missing_joint": (
        _link("x") + _revolute("m", "upper", "x", '<mimic joint="nope"/>'),
        (),
        r"joint 'm' mimics joint 'nope', which is not a joint of the URDF",
    ),
    "mimic_of_fixed_joint": (
        _link("x") + _revolute("m", "upper", "x", '<mimic joint="bucket_tip_joint"/>'),
        (),
        r"joint 'm' mimics joint 'bucket_tip_joint' \(fixed\)",
    ),
    # class 7: a name with a line break cannot forge a second error line
    "newline_in_link_name": (
        '<link name="x&#10;error: forged"/><link name="x&#10;error: forged"/>',
        (),
        r"link 'x\\nerror: forged' is defined twice",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_MODELS))
def test_bad_model_is_one_error_line_exit_2_nothing_written(tmp_path, capsys, case):
    tail, subs, match = BAD_MODELS[case]
    path = _urdf(tmp_path / "bad.urdf", tail, subs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning (overflow) on the way
        assert main(["info", str(path)]) == 2
        _assert_one_error_line(capsys, match)
        out = tmp_path / "out"
        assert main(["simulate", str(path), "--out", str(out)]) == 2
        _assert_one_error_line(capsys, match)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.urdf"]


@pytest.mark.parametrize("command", ["info", "simulate", "compare"])
def test_loop_in_a_subprocess_exits_2_not_sigsegv(tmp_path, command):
    path = _urdf(tmp_path / "loop.urdf", _fixed("loop", "bucket_link", "upper"))
    args = [str(path), "--out", str(tmp_path / "out")] if command != "info" else [str(path)]
    if command == "compare":
        args = [str(DEFAULT_URDF), *args]
    res = subprocess.run(
        [sys.executable, "-m", "excavator_pin", command, *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2, (res.returncode, res.stderr)
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and "two parent joints" in lines[0], res.stderr
    assert not (tmp_path / "out").exists()


def test_fixed_joint_as_a_role_says_fixed_and_lists_the_revolute_joints(capsys):
    assert main(["info", str(DEFAULT_URDF), "--roles", "bucket=bucket_tip_joint"]) == 2
    _assert_one_error_line(
        capsys,
        r"role 'bucket': joint 'bucket_tip_joint' is fixed, but a revolute or continuous joint "
        r"is needed; the revolute joints are: 'swing', 'boom', 'arm', 'bucket'",
    )
    assert main(["info", str(DEFAULT_URDF), "--roles", "bucket=bucket_link"]) == 2
    _assert_one_error_line(capsys, r"'bucket_link' is a link, its parent joint is 'bucket'")


def test_newline_in_a_role_name_is_escaped_in_the_one_error_line(tmp_path, capsys):
    forged = (r'"bucket_tip"', '"bucket_tip&#10;error: forged"')
    path = _urdf(tmp_path / "m.urdf", subs=[forged, forged])  # the link and the joint's child
    assert main(["info", str(path)]) == 2
    line = _assert_one_error_line(capsys, r"no frame 'bucket_tip'")
    assert "'bucket_tip\\nerror: forged'" in line


def test_an_error_message_with_line_breaks_is_folded_into_one_line(monkeypatch, capsys):
    import excavator_pin.cli as cli

    def bad_load(*args, **kwargs):
        raise ExcavatorModelError("first\nerror: second\r\n  third")

    monkeypatch.setattr(cli, "load", bad_load)
    assert main(["info"]) == 2
    assert _assert_one_error_line(capsys, "first") == "error: first error: second third"


def test_a_file_that_is_not_a_mesh_is_one_error_line_without_the_hint(tmp_path, capsys):
    (tmp_path / "bad.stl").write_text("this is not a mesh\n")
    path = _urdf(
        tmp_path / "m.urdf",
        subs=[(r'<box size="3.75 0.6 0.85" />', '<mesh filename="bad.stl" />')],
    )
    assert main(["info", str(path)]) == 2
    line = _assert_one_error_line(capsys, r"cannot build the geometry: .*bad\.stl")
    assert "Hint" not in line and "in function" not in line


# -- class 6: package:// within the package roots ------------------------------------------


def _meshy(urdf, filename):
    return _urdf(urdf, subs=[(r'<box size="3.75 0.6 0.85" />', f'<mesh filename="{filename}" />')])


def _mesh_files(exc) -> list[str]:
    return [g.meshPath for g in exc.visual_model.geometryObjects if g.meshPath.endswith(".stl")]


@pytest.mark.parametrize(
    "filename",
    [
        "package://../../secret.stl",
        "package://../secret.stl",
        "package://pkg/../../../secret.stl",
        "package://a/../../secret.stl",
        "package:///secret.stl",
        "package://secret.stl",
    ],
)
def test_package_paths_do_not_escape_the_package_roots(tmp_path, filename):
    shutil.copy(CAB_STL, tmp_path / "secret.stl")
    (tmp_path / "a" / "pkg").mkdir(parents=True)
    urdf = _meshy(tmp_path / "a" / "pkg" / "m.urdf", filename)
    with pytest.warns(ExcavatorModelWarning, match=r"not found in the package roots"):
        exc = excavator_pin.load(urdf)
    assert not any("secret" in m for m in _mesh_files(exc))
    assert (
        len(exc.visual_model.geometryObjects)
        == len(excavator_pin.load().visual_model.geometryObjects) - 1
    )


def test_package_paths_are_not_searched_in_parent_folders(tmp_path, capsys, monkeypatch):
    """A ROS layout pkg/urdf/m.urdf + package://pkg/meshes/cab.stl needs its root passed."""
    (tmp_path / "pkg" / "meshes").mkdir(parents=True)
    (tmp_path / "pkg" / "urdf").mkdir()
    shutil.copy(CAB_STL, tmp_path / "pkg" / "meshes" / "cab.stl")
    urdf = _meshy(tmp_path / "pkg" / "urdf" / "m.urdf", "package://pkg/meshes/cab.stl")
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    with pytest.warns(ExcavatorModelWarning, match=r"'package://pkg/meshes/cab.stl' not found"):
        assert not _mesh_files(excavator_pin.load(urdf))
    want = [str(tmp_path / "pkg" / "meshes" / "cab.stl")]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _mesh_files(excavator_pin.load(urdf, package_dirs=[tmp_path])) == want
        assert main(["info", str(urdf), "--package-dir", str(tmp_path)]) == 0
        monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path))
        assert _mesh_files(excavator_pin.load(urdf)) == want
    assert capsys.readouterr().err == ""


def test_package_path_inside_the_urdfs_own_folder_resolves(tmp_path):
    (tmp_path / "desc" / "meshes").mkdir(parents=True)
    shutil.copy(CAB_STL, tmp_path / "desc" / "meshes" / "cab.stl")
    urdf = _meshy(tmp_path / "m.urdf", "package://desc/meshes/cab.stl")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _mesh_files(excavator_pin.load(urdf)) == [str(tmp_path / "desc/meshes/cab.stl")]


# -- class 5: big models are refused up front by documented limits -------------------------


def test_a_file_over_the_size_limit_is_refused_before_it_is_parsed(tmp_path, capsys):
    path = tmp_path / "big.urdf"
    text = DEFAULT_URDF.read_text()
    path.write_text(text.replace("</robot>", "<!--" + "x" * MAX_URDF_BYTES + "--></robot>"))
    assert main(["info", str(path)]) == 2
    _assert_one_error_line(capsys, rf"more than the limit of {MAX_URDF_BYTES:,} bytes")


def test_too_many_links_are_refused(tmp_path, capsys):
    n = MAX_LINKS  # with the model's own links, one too many at least
    tail = "".join(f'<link name="x{i}"/>' + _fixed(f"j{i}", "upper", f"x{i}") for i in range(n))
    path = _urdf(tmp_path / "m.urdf", tail)
    assert path.stat().st_size < MAX_URDF_BYTES
    assert main(["info", str(path)]) == 2
    _assert_one_error_line(capsys, rf"links, more than the limit of {MAX_LINKS:,}")


@pytest.mark.parametrize("kind", ["visual", "collision"])
def test_too_many_geometries_are_refused(tmp_path, capsys, kind):
    box = f'<{kind}><geometry><box size="0.1 0.1 0.1"/></geometry></{kind}>'
    tail = f'<link name="x">{box * (MAX_GEOMETRIES + 1)}</link>' + _fixed("j", "upper", "x")
    path = _urdf(tmp_path / "m.urdf", tail)
    assert main(["info", str(path)]) == 2
    _assert_one_error_line(capsys, rf"<{kind}> elements, more than the limit of {MAX_GEOMETRIES}")


def _chain(n: int) -> str:
    parts, parent = [], "bucket_link"
    for i in range(n):
        parts += [_link(f"x{i}"), _revolute(f"j{i}", parent, f"x{i}")]
        parent = f"x{i}"
    return "".join(parts)


def test_too_many_moving_joints_are_refused_and_the_limit_itself_loads(tmp_path, capsys):
    own = 5  # the shipped model's floating joint and four revolute joints
    path = _urdf(tmp_path / "m.urdf", _chain(MAX_MOVING_JOINTS - own + 1))
    assert main(["info", str(path)]) == 2
    _assert_one_error_line(capsys, rf"joints that move, more than the limit of {MAX_MOVING_JOINTS}")
    path = _urdf(tmp_path / "m.urdf", _chain(MAX_MOVING_JOINTS - own))
    assert excavator_pin.load(path).model.nv == 6 + MAX_MOVING_JOINTS - 1


def test_deep_xml_is_refused_without_recursion(tmp_path, capsys):
    deep = "<a>" * 5000 + "</a>" * 5000
    path = _urdf(tmp_path / "m.urdf", f"<gazebo>{deep}</gazebo>")
    assert main(["info", str(path)]) == 2
    _assert_one_error_line(capsys, rf"nested {MAX_XML_DEPTH + 1} elements deep, more than")


def test_not_a_regular_file_is_refused(capsys):
    assert main(["info", "/dev/null"]) == 2
    _assert_one_error_line(capsys, r"/dev/null is not a regular file")


# -- mimic joints are built as mimic joints (not ignored) ----------------------------------


def test_mimic_joint_follows_its_leader_and_the_sweep_falls_back_with_a_warning(tmp_path):
    path = _urdf(
        tmp_path / "m.urdf",
        _link("x") + _revolute("m", "bucket_link", "x", '<mimic joint="bucket"/>'),
    )
    exc = excavator_pin.load(path)
    shortnames = [j.shortname() for j in exc.model.joints]
    assert "JointModelMimic" in shortnames
    assert exc.model.nv == excavator_pin.load().model.nv  # follows: no coordinate of its own
    from excavator_pin.workspace.fast_statics import fast_path_unsupported

    assert "mimic joints ['m']" in fast_path_unsupported(exc)
