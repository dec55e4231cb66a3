"""The meshcat viewer without a browser: server life cycle, the scene and animation it sends.

The exported page is decoded command by command (meshcat's msgpack) and every animated value is
checked against Pinocchio's own placements and the result it animates.
"""

from __future__ import annotations

import base64
import json
import os
import re
import subprocess
import sys
import textwrap
import time
import urllib.request
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import psutil
import pytest
import umsgpack

import excavator_pin
from excavator_pin.errors import ViewerError
from excavator_pin.model.working_range import envelope as kin_envelope
from excavator_pin.viewer import Viewer, export_html


def synthetic_cycle(exc, n: int = 801, duration: float = 8.0) -> SimpleNamespace:
    """A cycle-like result (the fields the viewer reads): dig, lift and swing, dump, return."""
    t = np.linspace(0.0, duration, n)
    keys = np.array(
        [
            [0.0, -0.2, -1.0, -0.3],
            [0.0, -0.4, -2.0, -1.6],
            [0.0, 0.6, -1.6, -2.4],
            [1.6, 0.7, -1.2, -2.4],
            [1.6, 0.6, -0.9, 0.3],
            [0.0, -0.2, -1.0, -0.3],
        ]
    )
    kt = np.array([0.0, 2.0, 3.0, 4.5, 5.5, 8.0]) * duration / 8.0
    q = np.column_stack([np.interp(t, kt, keys[:, j]) for j in range(4)])
    dig = t < kt[1]
    W = np.zeros((n, 3))
    W[dig] = np.array([-60e3, 0.0, 25e3]) * np.sin(np.pi * t[dig] / kt[1])[:, None]
    m = np.clip(t / kt[1], 0.0, 1.0) * 1080.0
    m[t > kt[4]] = 0.0
    rng = np.random.default_rng(5)
    M = rng.normal(size=(n, 4)).cumsum(axis=0) * 1e4
    return SimpleNamespace(
        t=t, q=q, W=W, Mw=np.zeros((n, 3)), m_payload=m, M_dynamic=M, M_static=0.8 * M, P=M * 0.1
    )


def commands(page: str) -> list[dict]:
    """The meshcat commands of an exported page, in the order the page runs them."""
    found = re.search(r"var excavatorPinCommands = (\[.*?\]);", page, re.S)
    assert found, "the page does not carry the ordered command list"
    return [umsgpack.unpackb(base64.b64decode(b)) for b in json.loads(found.group(1))]


def tracks(cmds: list[dict]) -> dict[tuple[str, str], dict]:
    anim = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anim) == 1 and cmds[-1] is anim[0], "one animation, run last"
    out = {}
    for clip in anim[0]["animations"]:
        for track in clip["clip"]["tracks"]:
            out[(clip["path"], track["name"])] = track
    return out


def alive(pid: int) -> bool:
    try:
        stat = open(f"/proc/{pid}/stat").read()
    except FileNotFoundError:
        return False
    return stat.rpartition(")")[2].split()[0] != "Z"  # a zombie has ended


@pytest.fixture(scope="module")
def exc():
    return excavator_pin.load()


@pytest.fixture(scope="module")
def cycle(exc):
    return synthetic_cycle(exc)


@pytest.fixture(scope="module")
def animated(exc, cycle):
    """The exported page of the synthetic cycle, coloured by M_dynamic, at 20 fps."""
    with Viewer(exc) as viewer:
        viewer.animate(cycle, fps=20.0, colour_by="M_dynamic")
        return viewer.static_html()


def test_server_lives_with_the_viewer_and_ends_with_it(exc):
    with Viewer(exc) as viewer:
        pid = viewer._server.proc.pid
        assert alive(pid)
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/static/", viewer.url)
        assert not viewer.closed
    assert viewer.closed and not alive(pid)
    viewer.close()  # idempotent


def listening(pid: int) -> set[tuple[str, int]]:
    """(address, port) of every socket the process ``pid`` listens on."""
    conns = psutil.Process(pid).net_connections(kind="inet")
    return {(c.laddr.ip, c.laddr.port) for c in conns if c.status == psutil.CONN_LISTEN}


def test_server_listens_on_the_loopback_only(exc):
    with Viewer(exc) as viewer:
        sockets = listening(viewer._server.proc.pid)
        port = int(re.search(r":(\d+)/", viewer.url).group(1))
        assert port in {p for _, p in sockets}  # the page, and the zmq socket
        assert len(sockets) == 2 and {ip for ip, _ in sockets} == {"127.0.0.1"}


def test_server_listens_on_the_host_asked_for(exc):
    with Viewer(exc, host="::1") as viewer:
        assert re.fullmatch(r"http://\[::1\]:\d+/static/", viewer.url)
        sockets = listening(viewer._server.proc.pid)
        port = int(re.search(r":(\d+)/", viewer.url).group(1))
        assert ("::1", port) in sockets  # the page on the address asked for
        assert {ip for ip, p in sockets if p != port} == {"127.0.0.1"}  # zmq: loopback always
        assert "main.min.js" in urllib.request.urlopen(viewer.url, timeout=30).read().decode()


@pytest.mark.parametrize("host", ["192.0.2.1", "no such host.invalid", 7000])
def test_host_it_cannot_listen_on_is_a_viewer_error(host):
    with pytest.raises(ViewerError, match="host"):
        Viewer(excavator_pin.load(), host=host)


def test_server_ends_when_the_block_raises(exc):
    with pytest.raises(ZeroDivisionError), Viewer(exc) as viewer:
        pid = viewer._server.proc.pid
        raise ZeroDivisionError
    assert not alive(pid)
    with pytest.raises(ViewerError, match="closed"):
        viewer.show(np.zeros(4))


def test_server_ends_when_its_python_is_killed():
    code = textwrap.dedent("""
        import os, signal, excavator_pin
        from excavator_pin.viewer import Viewer
        v = Viewer(excavator_pin.load())
        print(v._server.proc.pid, flush=True)
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == -9, res.stderr
    pid = int(res.stdout.split()[0])
    deadline = time.monotonic() + 15
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive(pid), "the meshcat server outlived the Python that started it"


def test_atexit_ends_a_viewer_left_open():
    code = textwrap.dedent("""
        import excavator_pin
        from excavator_pin.viewer import Viewer
        v = Viewer(excavator_pin.load())
        print(v._server.proc.pid, flush=True)
    """)  # exits without close()
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert not alive(int(res.stdout.split()[0]))


def test_image_without_a_browser_fails_fast_and_leaves_the_viewer_usable(exc):
    with Viewer(exc) as viewer:
        with pytest.raises(ViewerError, match="no browser"):
            viewer.image(timeout=0.3)
        viewer.show([0.3, 0.2, -1.0, -0.5])  # the connection still answers
        assert "excavatorPinCommands" in viewer.static_html()
        with pytest.raises(ViewerError, match="wedges"):
            viewer._vis.wait()  # meshcat's trap, disarmed


def test_pose_is_pinocchios_placements_and_camera_frames_the_machine(exc, tmp_path):
    angles = np.array([0.4, 0.3, -1.2, -0.8])
    path = export_html(exc, tmp_path / "pose.html", angles=angles)
    page = path.read_text()
    assert "fetch(" not in page.split("var viewer")[1]  # commands run in order, synchronously
    cmds = commands(page)
    shift = [c for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat"][-1]
    shift = np.array(shift["matrix"]).reshape(4, 4).T
    data = exc.model.createData()
    gdata = exc.visual_model.createData()
    pin.forwardKinematics(exc.model, data, exc.configuration(angles))
    pin.updateGeometryPlacements(exc.model, data, exc.visual_model, gdata)
    corners = []
    for gid, geom in enumerate(exc.visual_model.geometryObjects):
        node = f"/meshcat/excavator/visuals/{geom.name}"
        sent = [c for c in cmds if c["type"] == "set_transform" and c["path"] == node][-1]
        np.testing.assert_allclose(
            np.array(sent["matrix"]).reshape(4, 4).T, gdata.oMg[gid].homogeneous, atol=1e-12
        )
        assert any(c["type"] == "set_object" and c["path"] == node for c in cmds)
        geom.geometry.computeLocalAABB()
        box = zip(geom.geometry.aabb_local.min_, geom.geometry.aabb_local.max_, strict=True)
        for c in np.array(np.meshgrid(*box)).T.reshape(-1, 3):
            corners.append(gdata.oMg[gid].act(c))
    env = kin_envelope(exc, 0.0)  # the camera frames the working range too
    reach = np.column_stack([env.radius, np.zeros_like(env.radius), env.height])
    points = np.vstack([corners, reach]) + shift[:3, 3]  # the scene as the camera sees it
    cam = [
        c
        for c in cmds
        if c["type"] == "set_property" and c["path"] == "/Cameras/default/rotated/<object>"
    ][-1]["value"]
    camera = np.array([cam[0], -cam[2], cam[1]])  # three.js (x, y, z) = world (x, z, -y)
    camera_obj = [
        c for c in cmds if c["type"] == "set_object" and c["path"] == "/Cameras/default/rotated"
    ][-1]["object"]["object"]
    assert camera[1] < points[:, 1].min() and abs(camera[0]) < 1e-12  # right side, level
    # every point inside the view cone (vertical fov, and the horizontal one at 4:3)
    rel = points - camera
    tan_v = np.tan(np.radians(camera_obj["fov"]) / 2)
    elev = np.arctan2(camera[2], -camera[1])
    up = rel[:, 2] * np.cos(elev) + rel[:, 1] * np.sin(elev)
    fwd = rel[:, 1] * np.cos(elev) - rel[:, 2] * np.sin(elev)
    assert np.all(np.abs(up) < tan_v * fwd)
    assert np.all(np.abs(rel[:, 0]) < 4 / 3 * tan_v * fwd)
    # and they fill most of it (the scene is not a dot in the distance)
    assert max(np.ptp(rel[:, 0] / fwd) / (4 / 3 * 2 * tan_v), np.ptp(up / fwd) / (2 * tan_v)) > 0.7


def test_animation_replays_the_cycle_at_the_requested_rate(exc, cycle, animated):
    cmds = commands(animated)
    tr = tracks(cmds)
    fps = 20.0
    n_frames = int(np.floor(cycle.t[-1] * fps + 1e-9)) + 1
    frame_times = np.arange(n_frames) / fps
    idx = np.minimum(np.searchsorted(cycle.t, frame_times - 1e-12), cycle.t.size - 1)
    data = exc.model.createData()
    gdata = exc.visual_model.createData()
    boom = exc.visual_model.getGeometryId("boom_link_0")
    node = "/meshcat/excavator/visuals/boom_link_0"
    pos = tr[(node, ".position")]
    quat = tr[(node, ".quaternion")]
    assert [k["time"] for k in pos["keys"]] == list(range(n_frames))
    anim = [c for c in cmds if c["type"] == "set_animation"][0]
    assert all(clip["clip"]["fps"] == fps for clip in anim["animations"])
    tips = []
    for k, i in enumerate(idx):
        pin.forwardKinematics(exc.model, data, exc.configuration(cycle.q[i]))
        pin.updateFramePlacements(exc.model, data)
        pin.updateGeometryPlacements(exc.model, data, exc.visual_model, gdata)
        m = gdata.oMg[boom]
        np.testing.assert_allclose(pos["keys"][k]["value"], m.translation, atol=1e-9)
        x, y, z, w = quat["keys"][k]["value"]
        np.testing.assert_allclose(pin.Quaternion(w, x, y, z).matrix(), m.rotation, atol=1e-9)
        tips.append(data.oMf[exc.tip_frame].translation.copy())
    tips = np.array(tips)
    # the undercarriage never moves: not animated
    assert not any(path.endswith("undercarriage_0") for path, _ in tr)
    # tip path: the tip's positions, frame by frame
    line = [
        c
        for c in cmds
        if c["type"] == "set_object" and c["path"] == "/meshcat/excavator_pin/tip_path"
    ][0]["object"]
    assert line["object"]["type"] == "Line"
    pts = np.frombuffer(
        line["geometries"][0]["data"]["attributes"]["position"]["array"].data, dtype=np.float32
    ).reshape(-1, 3)
    np.testing.assert_allclose(pts, tips, atol=1e-5)
    # force arrow: at the tip, along W, shaft length ∝ |W|, hidden where W = 0
    W = cycle.W[idx]
    mag = np.linalg.norm(W, axis=1)
    force = "/meshcat/excavator_pin/force"
    fpos = np.array([k["value"] for k in tr[(force, ".position")]["keys"]])
    np.testing.assert_allclose(fpos, tips, atol=1e-9)
    fq = [k["value"] for k in tr[(force, ".quaternion")]["keys"]]
    visible = [k["value"] for k in tr[(force, ".visible")]["keys"]]
    assert visible == list(mag > 1e-6 * mag.max())
    scale = np.array([k["value"][1] for k in tr[(force + "/shaft", ".scale")]["keys"]])
    shown = np.array(visible)
    np.testing.assert_allclose(scale[shown], 2.5 * mag[shown] / mag.max(), rtol=1e-9)
    for k in np.flatnonzero(shown):
        x, y, z, w = fq[k]
        axis = pin.Quaternion(w, x, y, z).matrix()[:, 1]
        np.testing.assert_allclose(axis, W[k] / mag[k], atol=1e-9)
    # payload: a sphere at the payload frame, volume ∝ m_payload
    pay = "/meshcat/excavator_pin/payload"
    s = np.array([k["value"][0] for k in tr[(pay, ".scale")]["keys"]])
    full = cycle.m_payload[idx] > 0
    np.testing.assert_allclose(
        s[full] ** 3, cycle.m_payload[idx][full] / cycle.m_payload.max(), rtol=1e-9
    )
    assert [k["value"] for k in tr[(pay, ".visible")]["keys"]] == list(s > 1e-3)


def test_segments_coloured_by_their_moments_share(exc, cycle, animated):
    from matplotlib import colormaps

    tr = tracks(commands(animated))
    idx = np.minimum(np.searchsorted(cycle.t, np.arange(161) / 20.0 - 1e-12), cycle.t.size - 1)
    cmap = colormaps["YlOrRd"]
    for j, geom in ((1, "boom_link_1"), (2, "arm_link_0"), (3, "bucket_link_2"), (0, "upper_0")):
        keys = tr[(f"/meshcat/excavator/visuals/{geom}/<object>", ".material.color")]["keys"]
        share = np.abs(cycle.M_dynamic[idx, j]) / np.abs(cycle.M_dynamic[:, j]).max()
        np.testing.assert_allclose(
            [k["value"] for k in keys], [cmap(0.15 + 0.85 * s)[:3] for s in share], atol=1e-12
        )
    assert not any("undercarriage" in path for path, _ in tr)


def test_envelope_drawn_in_the_digging_plane(exc, cycle, animated):
    cmds = commands(animated)
    line = [
        c
        for c in cmds
        if c["type"] == "set_object" and c["path"] == "/meshcat/excavator_pin/envelope"
    ][0]["object"]
    pts = np.frombuffer(
        line["geometries"][0]["data"]["attributes"]["position"]["array"].data, dtype=np.float32
    ).reshape(-1, 3)
    swing = cycle.q[np.argmax(np.linalg.norm(cycle.W, axis=1)), 0]
    env = kin_envelope(exc, swing)
    np.testing.assert_allclose(pts[:, 0], env.radius * np.cos(swing), atol=1e-5)
    np.testing.assert_allclose(pts[:, 1], env.radius * np.sin(swing), atol=1e-5)
    np.testing.assert_allclose(pts[:, 2], env.height, atol=1e-5)


def test_exported_page_is_self_contained_and_small(exc, cycle, tmp_path):
    page = export_html(exc, tmp_path / "cycle.html", cycle, fps=25.0).read_text()
    assert "<script src" not in page and "http" not in page.split("var viewer")[1]
    assert "MeshCat.Viewer" in page  # meshcat's bundle inlined
    assert len(page) < 4_000_000  # 8 s at 25 fps: a file one can mail


def test_notebook_output_embeds_the_page(exc):
    with Viewer(exc) as viewer:
        out = viewer.notebook(height=300)
        assert "srcdoc=" in out.data and "300px" in out.data
        assert "excavatorPinCommands" in viewer._repr_html_()
        assert f'src="{viewer.url}"' in viewer.notebook(live=True).data


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda v, c: v.show([0.0, 0.1, 0.2]), "4 finite angles"),
        (lambda v, c: v.show([0.0, np.nan, 0.2, 0.0]), "4 finite angles"),
        (lambda v, c: v.animate(c, fps=0), "fps"),
        (lambda v, c: v.animate(c, colour_by="torque"), "M_dynamic, M_static, P"),
        (lambda v, c: v.animate(SimpleNamespace(t=c.t, q=c.q[:, :3])), r"q \(N, 4\)"),
        (lambda v, c: v.draw_envelope(np.zeros((5, 3))), r"\(M, 2\)"),
        (lambda v, c: v.save_html("/nonexistent/dir/x.html"), "cannot write"),
    ],
)
def test_bad_input_raises_viewer_error(exc, cycle, call, match):
    with Viewer(exc) as viewer, pytest.raises(ViewerError, match=match):
        call(viewer, cycle)


def test_bad_timeout():
    with pytest.raises(ViewerError, match="timeout"):
        Viewer(excavator_pin.load(), timeout=-1)


def servers_of(parent: int) -> list[int]:
    """meshcat servers started by the viewer for the Python with pid ``parent``, still alive."""
    found = []
    for p in filter(str.isdigit, os.listdir("/proc")):
        try:
            args = [a for a in open(f"/proc/{p}/cmdline").read().split("\0") if a]
        except OSError:
            continue
        if (
            args[-1:] == [str(parent)]
            and "meshcat.servers.zmqserver" in " ".join(args)
            and alive(int(p))
        ):
            found.append(int(p))
    return found


def test_no_server_left_behind_by_this_module():
    assert servers_of(os.getpid()) == []


def test_users_urdf_with_roles_animates_like_the_default(exc, cycle, animated, user_urdf):
    """The default machine renamed (continuous swing, no floating joint): same scene motion."""
    from conftest import USER_ROLES

    user = excavator_pin.load(user_urdf, USER_ROLES)
    with Viewer(user) as viewer:
        viewer.animate(cycle, fps=20.0, colour_by="M_dynamic")
        mine = tracks(commands(viewer.static_html()))
    ref = tracks(commands(animated))
    for geom in ("boom_link_0", "arm_link_1", "bucket_link_3", "upper_2"):
        for prop in (".position", ".quaternion"):
            key = (f"/meshcat/excavator/visuals/{geom}", prop)
            np.testing.assert_allclose(
                [k["value"] for k in mine[key]["keys"]],
                [k["value"] for k in ref[key]["keys"]],
                atol=1e-9,
            )
    for prop in (".position", ".quaternion"):
        key = ("/meshcat/excavator_pin/force", prop)
        np.testing.assert_allclose(
            [k["value"] for k in mine[key]["keys"]],
            [k["value"] for k in ref[key]["keys"]],
            atol=1e-9,
        )
