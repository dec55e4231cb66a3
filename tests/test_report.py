"""``excavator-pin report``: one self-contained HTML page with every figure and the model's numbers.

The page is written once by the command; its tables are read back from their ``data-value``
attributes and compared with the model, its figures are decoded from their ``data:`` URIs and
compared with what ``simulate`` and ``rate`` write. The browser's view of it is in
test_browser.py.
"""

from __future__ import annotations

import base64
import html
import io
import re

import pytest
from PIL import Image
from test_viewer import commands, tracks

import excavator_pin
from excavator_pin.cli import main
from excavator_pin.cycle.task_file import load_task
from excavator_pin.model.working_range import envelope
from excavator_pin.viewer.report import CAPTIONS

CYCLE_FIGURES = {
    "fig2a_poses.png",
    "fig2b_speeds.png",
    "fig2b_characters.png",
    "fig2c_moments.png",
    "fig2d_power.png",
    "cycle_drives.png",
    "cycle_stability.png",
}
RATE_FIGURES = {
    "lift_chart.png",
    "lift_capacity_map.png",
    "digging_forces.png",
    "digging_force_map.png",
    "cylinders.png",
}
# a reference that the browser would fetch: src= / href= / url( to a scheme other than data:
_EXTERNAL = re.compile(
    r"""(?:\bsrc|\bhref)\s*=\s*["']?\s*(?!data:|#)[a-z][a-z0-9+.-]*:|(?:\bsrc|\bhref)\s*=\s*["']?//"""
    r"""|url\(\s*["']?(?!data:)[a-z]+:""",
    re.I,
)


@pytest.fixture(scope="module")
def exc():
    return excavator_pin.load()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "out"
    assert main(["report", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def page(report) -> str:
    return (report / "report.html").read_text(encoding="utf-8")


def _values(page: str) -> dict[str, float]:
    return {k: float(v) for k, v in re.findall(r'data-key="([^"]+)" data-value="([^"]+)"', page)}


def _scene(page: str) -> str:
    found = re.findall(r'<iframe[^>]*srcdoc="([^"]*)"', page)
    assert len(found) == 1, "one embedded viewer"
    return html.unescape(found[0])


def test_writes_one_file(report, capsys):
    # and the hidden list of the files the run wrote (output.commit)
    assert sorted(p.name for p in report.iterdir()) == [
        ".excavator-pin-manifest.json",
        "report.html",
    ]


def test_page_is_self_contained(page):
    scene = _scene(page)
    outer = re.sub(r'srcdoc="[^"]*"', 'srcdoc=""', page)  # the report without the scene
    for text, where in ((outer, "report"), (scene, "viewer")):
        assert not _EXTERNAL.findall(text), where
        assert not re.search(r"<link\b", text, re.I), where
        assert not re.search(r"<script[^>]*\bsrc\s*=", text, re.I), where
        assert not re.search(r"<iframe[^>]*\bsrc\s*=", text, re.I), where
    # the viewer is the animated cycle, run in order (animation last), as view --html writes it
    assert len(tracks(commands(scene))) > 10


def test_every_figure_is_embedded_as_the_command_writes_it(page, tmp_path):
    figures = {
        name: base64.b64decode(data)
        for data, name in re.findall(
            r'<img src="data:image/png;base64,([^"]+)"[^>]*data-figure="([^"]+)"', page
        )
    }
    assert set(figures) == CYCLE_FIGURES | RATE_FIGURES
    assert set(figures) <= set(CAPTIONS)
    assert page.count("<img ") == len(figures)
    # the same images the commands write (same code, same sizes)
    assert main(["simulate", "--out", str(tmp_path / "sim")]) == 0
    assert main(["rate", "--out", str(tmp_path / "rate"), "--grid", "3,3,3"]) == 0
    for name, png in figures.items():
        img = Image.open(io.BytesIO(png))
        img.verify()
        folder = tmp_path / ("sim" if name in CYCLE_FIGURES else "rate") / "figures"
        assert Image.open(io.BytesIO(png)).size == Image.open(folder / name).size, name
        if name in CYCLE_FIGURES:  # same data and code: the same bytes
            assert png == (folder / name).read_bytes(), name


def test_segment_table_is_the_models(page, exc):
    values = _values(page)
    for s in exc.segments():
        k = f"L{s.index}"
        assert values[f"{k}.m"] == s.m
        for c, x in zip("xyz", s.s, strict=True):
            assert values[f"{k}.s{c}"] == x
        for c, x in zip("xyz", s.t, strict=True):
            assert values[f"{k}.t{c}"] == x
        for i, c in enumerate("xyz"):
            assert values[f"{k}.J{c}{c}"] == s.J[i, i]
        assert values[f"{k}.length"] == pytest.approx(sum(x * x for x in s.s) ** 0.5, rel=1e-15)
    assert sum(values[f"L{i}.m"] for i in range(1, 6)) == pytest.approx(exc.total_mass)


def test_working_range_is_the_envelopes(page, exc):
    env = envelope(exc, load_task(None).dig.swing)
    values = _values(page)
    for key, value in env.to_dict().items():
        assert values[key.removesuffix("_m")] == value


def test_tables_carry_units(page):
    heads = re.findall(r"<th>([^<]*(?:<su[bp]>[^<]*</su[bp]>[^<]*)*)</th>", page)
    numeric = [h for h in heads if h not in {"role", "URDF joint", "joint", "segment", "tool"}]
    for want in ("m [kg]", "peak force [kN]", "digging force [kN]", "value [m]", "bore [mm]"):
        assert want in numeric, want
    for section in ("Segment table", "Working range", "ISO 6015", "ISO 10567", "3-D viewer"):
        assert section in page, section


def test_without_hydraulics_drives_and_ratings_are_left_out(tmp_path):
    out = tmp_path / "out"
    assert main(["report", "--out", str(out), "--hydraulics", "none", "--no-viewer"]) == 0
    page = (out / "report.html").read_text(encoding="utf-8")
    names = set(re.findall(r'data-figure="([^"]+)"', page))
    assert names == CYCLE_FIGURES - {"cycle_drives.png", "cycle_stability.png"}
    assert "--hydraulics none" in page and "<iframe" not in page
    assert 'id="ratings"' not in page and 'id="drives"' not in page


def test_unusable_out_is_one_error_line_and_earlier_results_stay(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["report", "--out", str(blocker)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "not a directory" in err
    assert blocker.read_text() == "x"
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.html").write_text("earlier")
    assert main(["report", "--out", str(out), "--hydraulics", str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "none.toml" in err
    assert (out / "report.html").read_text() == "earlier"
