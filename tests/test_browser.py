"""The viewer in a real browser: headless Chromium renders the exported HTML, the live page and
the report (``excavator-pin report``: its embedded viewer and every figure).

A scene that did not draw looks like meshcat's empty scene, so every screenshot is compared with
the empty scene (same camera, model hidden); two poses of the cycle must differ as well. Under
CI (CI=true) this module never skips: a missing Chromium is a failure. Elsewhere it skips with
the reason (install it with `apt-get install -y chromium`, as `.ci/run` does).
"""

from __future__ import annotations

import html
import os
import re

import _chromium
import numpy as np
import pytest
from PIL import Image

import excavator_pin
from excavator_pin.cli import main
from excavator_pin.cycle import simulate
from excavator_pin.viewer import Viewer

DRAWN = 0.02  # share of pixels that must change when the model is drawn
MOVED = 0.01  # share of pixels that must change between two poses


@pytest.fixture(scope="module", autouse=True)
def chromium():
    if _chromium.available():
        return
    reason = (
        f"headless Chromium not found at {_chromium.CHROMIUM} "
        f"(apt-get install -y chromium; .ci/run installs it)"
    )
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true and {reason}: the browser test must run under CI")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def exc():
    return excavator_pin.load()


@pytest.fixture(scope="module")
def cycle(exc):
    return simulate(exc)


@pytest.fixture(scope="module")
def pages(exc, cycle, tmp_path_factory):
    """Exported pages: the empty scene, a pose, and the animated cycle."""
    out = tmp_path_factory.mktemp("pages")
    with Viewer(exc) as viewer:
        viewer.show(cycle.q[0])
        viewer.save_html(out / "pose.html")
        viewer.hide_model()
        viewer.save_html(out / "empty.html")
        viewer.hide_model(False)
        viewer.animate(cycle)
        viewer.save_html(out / "cycle.html")
    return out


def _not_blank(img: np.ndarray) -> None:
    # a page whose WebGL failed is one colour; meshcat's sky gradient alone is not
    assert img.shape[0] > 300 and img.shape[1] > 600
    assert img.reshape(-1, 3).std(axis=0).max() > 10


def test_exported_html_shows_the_model(pages):
    empty = _chromium.screenshot((pages / "empty.html").as_uri(), pages / "empty.png")
    pose = _chromium.screenshot((pages / "pose.html").as_uri(), pages / "pose.png")
    _not_blank(empty)
    assert _chromium.changed(empty, pose) > DRAWN


def test_exported_cycle_moves_between_two_times(pages, cycle):
    empty = _chromium.screenshot((pages / "empty.html").as_uri(), pages / "empty.png")
    t_dig = float(cycle.t[np.argmax(np.linalg.norm(cycle.W, axis=1))])
    t_dump = float(cycle.t[np.argmax(cycle.q[:, 0])])  # swung furthest: over the dump
    shots = {}
    for name, t in (("dig", t_dig), ("dump", t_dump)):
        url = (pages / "cycle.html").as_uri() + f"#t={t:.3f}"
        shots[name] = _chromium.screenshot(url, pages / f"cycle_{name}.png")
        assert _chromium.changed(empty, shots[name]) > DRAWN, name
    assert _chromium.changed(shots["dig"], shots["dump"]) > MOVED


def test_live_page_shows_the_model_and_follows_the_poses(exc, cycle, tmp_path):
    with Viewer(exc) as viewer, _chromium.browser(viewer.url):
        viewer.hide_model()
        empty = viewer.image(timeout=60)[..., :3]
        viewer.hide_model(False)
        viewer.show(cycle.q[0])
        first = viewer.image()[..., :3]
        k = int(np.argmax(cycle.q[:, 0]))
        viewer.show(cycle.q[k])
        second = viewer.image()[..., :3]
    for name, img in (("live_empty", empty), ("live_first", first), ("live_second", second)):
        Image.fromarray(img).save(tmp_path / f"{name}.png")
    _not_blank(empty)
    assert _chromium.changed(empty, first) > DRAWN
    assert _chromium.changed(empty, second) > DRAWN
    assert _chromium.changed(first, second) > MOVED


@pytest.fixture(scope="module")
def report(exc, cycle, tmp_path_factory):
    """The report the command writes, and the same page with the viewer's scene emptied (the
    model hidden and the overlays removed, the camera as in the report)."""
    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--out", str(out / "out")]) == 0
    page = out / "out" / "report.html"
    with Viewer(exc) as viewer:
        viewer.animate(cycle)
        viewer.hide_model()
        viewer.clear_overlays()
        empty_scene = html.escape(viewer.static_html(), quote=True)
    text = page.read_text(encoding="utf-8")
    empty = out / "empty.html"
    empty.write_text(
        re.sub(r'srcdoc="[^"]*"', lambda _: f'srcdoc="{empty_scene}"', text), encoding="utf-8"
    )
    return page, empty


def test_report_decodes_every_figure(report):
    page, _ = report
    n = page.read_text(encoding="utf-8").count("data-figure=")
    assert n >= 10
    body = re.search(r"<body[^>]*>", _chromium.dump_dom(page.as_uri())).group(0)
    # set by the page's own script once loaded: images with naturalWidth > 0
    assert f'data-figures="{n}"' in body and f'data-figures-decoded="{n}"' in body, body


def test_report_draws_the_viewer(report):
    page, empty = report
    window = (1100, 1300)  # the viewer is the page's second section
    shots = {
        p.stem: _chromium.screenshot(p.as_uri(), p.with_suffix(".png"), window=window)
        for p in (empty, page)
    }
    img = shots["empty"].astype(int)
    sky = (img[..., 2] - img[..., 0] > 40) & (img[..., 2] > 120)  # meshcat's blue background
    rows, cols = np.nonzero(sky)
    assert rows.size > 0.15 * sky.size, "no 3-D viewer on the report's first screen"
    box = np.s_[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]
    _not_blank(shots["empty"][box])
    assert _chromium.changed(shots["empty"][box], shots["report"][box]) > DRAWN
    outside = np.ones(sky.shape, bool)
    outside[box] = False  # the rest of the page is the same text and tables
    assert _chromium.changed(shots["empty"][outside], shots["report"][outside]) < 0.001
