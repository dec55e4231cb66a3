"""Every figure the commands write, rendered and checked for what an engineer reads at a glance:
axis labels with units, colour ranges from the data, text and legends that neither overlap
nor leave the figure, markers that do not hide one another, a flat map that says it is flat,
and models with equal results that stay distinguishable."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from conftest import DEFAULT_URDF
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PathCollection
from matplotlib.colorbar import Colorbar
from matplotlib.legend import Legend
from matplotlib.text import Text

import excavator_pin
from excavator_pin.compare import figures as compare_figures
from excavator_pin.compare import run_models
from excavator_pin.cycle import figures as cycle_figures
from excavator_pin.drives import drive_figures
from excavator_pin.drives.cycle_drives import cycle_drives
from excavator_pin.drives.sidecar import load_hydraulics
from excavator_pin.drives.stability import segment_masses
from excavator_pin.drives.stability_map import FLAT_MARGIN, flat_note, stability_map
from excavator_pin.model import kinematics as kin
from excavator_pin.ratings import figures as rating_figures
from excavator_pin.ratings.iso6015 import iso6015
from excavator_pin.ratings.iso10567 import lift_capacity, load_point_pose
from excavator_pin.workspace import figures as workspace_figures

UNIT = re.compile(r"\[[^\]]+\]")


# -- checks ---------------------------------------------------------------------------------
def _renderer(fig):
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _in_legend(artist, legends) -> bool:
    return any(artist in leg.get_texts() or artist is leg.get_title() for leg in legends)


def text_boxes(fig) -> list[tuple[str, object]]:
    """(name, display box) of every visible, non-empty text and every legend (as one box)."""
    r = _renderer(fig)
    legends = [leg for leg in fig.findobj(Legend) if leg.get_visible()]
    boxes = [(f"legend {[t.get_text() for t in leg.get_texts()]}", leg) for leg in legends]
    # tick labels: only those drawn (matplotlib keeps labels of ticks beyond the view)
    all_ticks, drawn = set(), []
    for ax in fig.axes:
        for axis in ax._axis_map.values():
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                all_ticks |= {id(tick.label1), id(tick.label2)}
            if ax.get_visible() and ax.axison and axis.get_visible():
                drawn += [t for tick in axis._update_ticks() for t in (tick.label1, tick.label2)]
    texts = [t for t in fig.findobj(Text) if id(t) not in all_ticks] + drawn
    boxes += [
        (repr(t.get_text()), t)
        for t in texts
        if t.get_visible() and t.get_text().strip() and not _in_legend(t, legends)
    ]
    return [(name, a.get_window_extent(r)) for name, a in boxes]


def assert_text_clear(fig) -> None:
    """No two text boxes overlap, and every one lies inside the figure."""
    boxes = text_boxes(fig)
    frame = fig.bbox
    outside = [
        n
        for n, b in boxes
        if b.x0 < frame.x0 - 0.5
        or b.y0 < frame.y0 - 0.5
        or b.x1 > frame.x1 + 0.5
        or b.y1 > frame.y1 + 0.5
    ]
    assert not outside, f"outside the figure: {outside}"
    hits = [
        (n1, n2)
        for (n1, b1), (n2, b2) in itertools.combinations(boxes, 2)
        if b1.width > 0 and b2.width > 0 and b1.overlaps(b2)
    ]
    assert not hits, f"overlapping texts: {hits}"


def assert_units(fig) -> None:
    """Every non-empty axis label (colour bars included) names its unit in brackets; a figure
    without axis labels (bar charts titled by their quantity) names them in the titles."""
    labels = [
        lab
        for ax in fig.axes
        for lab in (ax.get_xlabel(), ax.get_ylabel())
        if ax.get_visible() and lab.strip()
    ]
    if not labels:
        labels = [ax.get_title() for ax in fig.axes if ax.get_title().strip()]
    assert labels, "no axis label at all"
    missing = [lab for lab in labels if not UNIT.search(lab)]
    assert not missing, f"axis labels without a unit: {missing}"


def colorbars(fig) -> list[Colorbar]:
    return [ax._colorbar for ax in fig.axes if getattr(ax, "_colorbar", None) is not None]


def check(fig) -> None:
    assert_units(fig)
    assert_text_clear(fig)


# -- data -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def exc():
    return excavator_pin.load(DEFAULT_URDF)


@pytest.fixture(scope="module")
def hyd(exc):
    return load_hydraulics(exc)


@pytest.fixture(scope="module")
def cycle(exc):
    return excavator_pin.simulate(exc)


@pytest.fixture(scope="module")
def drives(exc, cycle):
    return cycle_drives(exc, cycle)


@pytest.fixture(scope="module")
def forces(exc, hyd):
    grid = (11, 11, 17)
    return iso6015(exc, hyd, "bucket", grid=grid), iso6015(exc, hyd, "arm", grid=grid)


@pytest.fixture(scope="module")
def swept(exc):
    return excavator_pin.sweep(exc, resolution=15, swing=[0.0], progress=False)


@pytest.fixture(scope="module")
def swept_turning(exc):
    return excavator_pin.sweep(
        exc, resolution=11, swing=[0.0, np.pi / 2], payload=1500.0, progress=False
    )


# -- cycle (figure 2 a-d) -------------------------------------------------------------------
def test_cycle_figures(exc, cycle):
    from excavator_pin.cycle.joint_trajectory import compare_characters
    from excavator_pin.model.working_range import envelope

    env = envelope(exc, 0.0)
    figs = [
        cycle_figures.poses_figure(cycle, env),
        cycle_figures.speeds_figure(cycle),
        cycle_figures.moments_figure(cycle),
        cycle_figures.power_figure(cycle),
        cycle_figures.characters_figure(compare_characters(exc, None)),
    ]
    for fig in figs:
        check(fig)


# -- drives over the cycle ------------------------------------------------------------------
def test_cycle_drives_figure(drives):
    fig = drive_figures.cycle_drives_figure(drives.t, drives.states, drives.hydraulics, "excavator")
    check(fig)
    # the relief labels sit below the top of the pressure axes, not on its frame
    ax = fig.axes[0]
    assert (
        ax.get_ylim()[1]
        > max(c.relief_pressure for c in drives.hydraulics.cylinders.values()) / 1e6
    )


def test_cycle_stability_has_margin_and_ratio_on_their_own_axes(drives):
    st = drives.stability
    fig = drive_figures.stability_figure(drives.t, st, drives.hydraulics.footprint, "excavator")
    check(fig)
    margin_ax = next(ax for ax in fig.axes if ax.get_ylabel().startswith("stability margin"))
    ratio_ax = next(ax for ax in fig.axes if "stabilising / tipping" in ax.get_ylabel())
    assert margin_ax is not ratio_ax
    assert margin_ax.get_position().bounds != ratio_ax.get_position().bounds  # not twins
    assert "[m]" in margin_ax.get_ylabel() and margin_ax.get_yscale() == "linear"
    assert "[-]" in ratio_ax.get_ylabel() and ratio_ax.get_yscale() == "log"

    def hlines(ax):
        return [
            line.get_ydata()[0]
            for line in ax.get_lines()
            if len(set(np.atleast_1d(line.get_ydata()))) == 1 and len(line.get_ydata()) == 2
        ]

    assert hlines(margin_ax) == [0.0]  # margin 0: on the tipping line
    assert hlines(ratio_ax) == [1.0]  # ratio 1: stabilising = tipping
    # the ratio is drawn capped, and the cap is said on its axis
    (curve,) = [line for line in ratio_ax.get_lines() if len(line.get_ydata()) == len(st.ratio)]
    assert np.nanmax(curve.get_ydata()) <= drive_figures.RATIO_CAP
    assert f"{drive_figures.RATIO_CAP:g}" in ratio_ax.get_ylabel()


# -- stability map --------------------------------------------------------------------------
def test_flat_stability_map_says_it_is_flat(exc, hyd, swept):
    """At swing 0 the centre of pressure moves parallel to the side tipping lines: the
    margin is the same at every pose, and the figure says so instead of a flat colour."""
    smap = stability_map(exc, hyd.footprint, swept)
    assert smap.flat and set(smap.lines) <= {"left", "right"}
    assert np.nanmax(smap.cell_margin) - np.nanmin(smap.cell_margin) < FLAT_MARGIN
    note = flat_note(smap, hyd.footprint, swept.grid.swing)
    assert "side tipping lines" in note and "0 rad" in note
    fig = drive_figures.stability_map_figure(
        smap.radius, smap.height, smap.cell_margin, "flat", swept.envelope, note=note
    )
    check(fig)
    texts = " ".join(t.get_text() for t in fig.findobj(Text))
    lo = np.nanmin(smap.cell_margin)
    assert f"margin {lo:.2f} m everywhere" in texts
    assert "no variation over the swept poses" in texts
    assert not colorbars(fig)  # no scale to read rounding from


def test_stability_map_colours_span_the_data(exc, hyd, swept_turning):
    smap = stability_map(exc, hyd.footprint, swept_turning)
    assert not smap.flat  # turned by 90°, the front line and the load's moment matter
    fig = drive_figures.stability_map_figure(
        smap.radius, smap.height, smap.cell_margin, "turning", swept_turning.envelope
    )
    check(fig)
    (cb,) = colorbars(fig)
    lo, hi = np.nanmin(smap.cell_margin), np.nanmax(smap.cell_margin)
    assert cb.norm.vmin == pytest.approx(lo) and cb.norm.vmax == pytest.approx(hi)
    assert "everywhere" not in " ".join(t.get_text() for t in fig.findobj(Text))


def test_stability_map_with_tipping_cells_centres_on_zero():
    r, h = np.arange(5) * 0.5, np.arange(4) * 0.5
    margin = np.linspace(-0.3, 0.9, 20).reshape(4, 5)
    fig = drive_figures.stability_map_figure(r, h, margin, "tips")
    check(fig)
    (cb,) = colorbars(fig)
    assert (cb.norm.vmin, cb.norm.vcenter, cb.norm.vmax) == pytest.approx((-0.3, 0.0, 0.9))


# -- ratings --------------------------------------------------------------------------------
def test_lift_chart_figure(exc, hyd):
    lc = lift_capacity(exc, hyd, [3.0, 4.5, 6.0, 7.5], [6.0, 3.0, 0.0, -3.0])
    fig = rating_figures.lift_chart_figure(lc, "chart", float(segment_masses(exc)[0][4]))
    assert_text_clear(fig)


def test_lift_map_labels_clear_and_colours_from_the_data(exc, hyd):
    fine = lift_capacity(exc, hyd, np.arange(1.0, 10.01, 0.25), np.arange(-7.0, 9.01, 0.25))
    pose = load_point_pose(exc, 6.0, 1.5)
    boom = kin.placements(kin.chain(exc), pose[None, :]).p[0][1:4][:, [0, 2]]
    fig = rating_figures.lift_map_figure(fine, hyd.footprint, "map", boom)
    check(fig)
    (cb,) = colorbars(fig)
    vmax = np.nanmax(fine.rated)
    step = np.diff(cb.boundaries)[0]  # the documented rounding: bands of 1,000 kg or 5,000 kg
    assert cb.norm.vmin == 0.0 and cb.norm.vmax - step < vmax <= cb.norm.vmax


def test_digging_force_figure(forces):
    check(rating_figures.digging_force_figure(*forces, "forces"))


def test_digging_force_map_markers_do_not_overlap(forces):
    fig = rating_figures.digging_force_map_figure(*forces, "map")
    check(fig)
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            continue
        assert ax.get_xlabel().startswith("cutting-edge radius") and "[m]" in ax.get_xlabel()
        assert "height" in ax.get_ylabel() and "[m]" in ax.get_ylabel()
        centres, sizes = [], []
        for coll in ax.findobj(PathCollection):
            xy = ax.transData.transform(coll.get_offsets())
            centres.append(xy)
            sizes.append(np.broadcast_to(np.sqrt(coll.get_sizes()) * fig.dpi / 72, len(xy)))
        xy, d = np.concatenate(centres), np.concatenate(sizes)
        assert len(xy) > 20
        gap = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        need = 0.5 * (d[:, None] + d[None, :])
        np.fill_diagonal(gap, np.inf)
        assert (gap >= need).all(), "markers overlap"
    for cb, tf in zip(colorbars(fig), forces, strict=True):
        assert cb.norm.vmin == 0.0 and cb.norm.vmax == pytest.approx(tf.max_force / 1e3)


def test_cylinder_figure(exc, hyd):
    check(rating_figures.cylinder_figure(hyd, exc.lower, exc.upper, "cylinders"))


# -- moment maps ----------------------------------------------------------------------------
def test_moment_maps_colours_from_the_data(swept):
    for joint in workspace_figures.MAP_JOINTS:
        fig = workspace_figures.moment_map_figure(swept, joint)
        check(fig)
        (cb,) = colorbars(fig)
        k = swept.joints.index(joint)
        vmax = np.nanmax(swept.maps.max_abs[k]) / 1e3
        bounds = cb.norm.boundaries  # bands rounded up to a 1-2-2.5-5 step
        assert bounds[0] == 0.0 and bounds[-2] < vmax <= bounds[-1]
    check(workspace_figures.moments_overview_figure(swept))


# -- compare --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def twins():
    return run_models({"a": DEFAULT_URDF, "b": DEFAULT_URDF})


def test_compare_models_with_equal_results_stay_visible(twins):
    figs = compare_figures(twins)
    assert list(figs) == ["moments", "power", "peaks", "envelopes"]
    for fig in figs.values():
        check(fig)
    for stem in ("moments", "power"):
        for ax in figs[stem].axes:
            lines = [
                ln for ln in ax.get_lines() if ln.get_label().startswith(("a ", "b ", "a", "b"))
            ]
            solid = [ln for ln in lines if ln.get_linestyle() == "-"]
            assert len(solid) == 2
            (a, b) = solid
            np.testing.assert_array_equal(a.get_ydata(), b.get_ydata())  # equal results
            assert a.get_marker() != b.get_marker()
            assert a.get_color() != b.get_color()
            assert a.get_linewidth() > b.get_linewidth()  # the first drawn below, wider
            dashed = [ln for ln in lines if ln.get_linestyle() not in ("-", "None")]
            if stem == "moments":
                (sa, sb) = dashed
                assert sa._dash_pattern[0] != sb._dash_pattern[0]  # dashes interleaved
    bars = figs["peaks"].axes[1].patches
    assert len({p.get_hatch() for p in bars}) == 2
    env = [ln for ln in figs["envelopes"].axes[0].get_lines() if ln.get_label()[:2] in ("a:", "b:")]
    assert len({ln.get_marker() for ln in env}) == 2
