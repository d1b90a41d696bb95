"""The figure functions draw what pdlib computes, with labelled axes, in the course's style."""

import io
import os
from importlib import resources

import matplotlib as mpl
import numpy as np
import pytest
from matplotlib.animation import Animation
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from PIL import Image

import pdlib
import pdlib.figures as pf
from pdlib import arm as pa
from pdlib import tracking as tr
from pdlib.figures import regimes_figure


def test_regimes_figure_draws_the_closed_form():
    fig = regimes_figure(m=1.0, k=4.0, zetas=(2.0, 1.0, 0.2))
    axes = fig.axes
    assert len(axes) == 3
    for ax, zeta in zip(axes, (2.0, 1.0, 0.2)):
        t, x = ax.lines[0].get_data()
        expected, _ = pdlib.response(t, 1.0, 0.0, 1.0, 4.0, zeta * 4.0)
        np.testing.assert_allclose(x, expected)
        assert "(m)" in ax.get_ylabel()
    assert "(s)" in axes[-1].get_xlabel()


# Every figure is drawn in the course's style sheet: opaque and light, so that it reads on the
# book's dark theme too, and without changing the caller's rcParams.

#: What pdlib.figures exports that does not return a figure.
NOT_FIGURES = {"new_figure", "style", "animation_html", "stiffness_table"}


def _tracked():
    ref = tr.ReferenceMotion([0.0, 0.5, 1.0, 1.5, 2.0], [0.0, 1.0, 0.5, 1.0, 0.0])
    return tr.track(ref, 1.0, 400.0, 40.0, 0.01, 0.1)


def _sweep():
    t = np.linspace(0.0, 4.0, 33)
    ref = tr.ReferenceMotion(t, np.sin(np.pi * t))
    return tr.stiffness_sweep(
        ref, 1.0, [50.0, 500.0], 0.005, 0.02, max_lag=0.4, start=1.0, stop=3.0
    )


def _arm_runs():
    arm, pose = pa.TwoLinkArm(), [0.2, 0.3]
    run = pa.simulate(arm, pa.independent_pd(pose, 40.0, 5.0), [0.0, 0.0], [0.0, 0.0], 0.01, 30)
    return arm, {"independent PD": run}, pose


#: Small arguments for each figure function of pdlib.figures.
FIGURE_CALLS = {
    "regimes_figure": lambda: pf.regimes_figure(),
    "target_offset_figure": lambda: pf.target_offset_figure(),
    "log_distance_figure": lambda: pf.log_distance_figure(eps=1e-2),
    "settling_gains_map": lambda: pf.settling_gains_map(shape=(8, 6)),
    "settling_states_map": lambda: pf.settling_states_map(shape=(8, 6)),
    "stiff_spring_figure": lambda: pf.stiff_spring_figure(arrival_times=(0.5,)),
    "simulated_settling_figure": lambda: pf.simulated_settling_figure(n=50),
    "desired_velocity_figure": lambda: pf.desired_velocity_figure(),
    "ramp_target_figure": lambda: pf.ramp_target_figure(),
    "stability_regions_figure": lambda: pf.stability_regions_figure(n_u=11, n_zeta=7),
    "boundary_runs_figure": lambda: pf.boundary_runs_figure(steps=200),
    "effective_damping_figure": lambda: pf.effective_damping_figure(n=20),
    "stable_pd_gains_figure": lambda: pf.stable_pd_gains_figure(n=11),
    "tracking_zoom_figure": lambda: pf.tracking_zoom_figure(_tracked()),
    "feedforward_figure": lambda: pf.feedforward_figure(_sweep(), omega=np.pi),
    "tracking_error_figure": lambda: pf.tracking_error_figure(*_arm_runs()[1:]),
    "arm_poses_figure": lambda: pf.arm_poses_figure(*_arm_runs(), times=[0.0, 0.2]),
    "arm_animation": lambda: pf.arm_animation(*_arm_runs(), frames=2),
    "arrival_figure": lambda: pf.arrival_figure(v0s=(0.0,)),
    "two_solutions_figure": lambda: pf.two_solutions_figure(),
    "feasible_region_figure": lambda: pf.feasible_region_figure(v0s=(0.0,), n=11),
    "end_velocity_figure": lambda: pf.end_velocity_figure(v0s=(0.0,), v0s_range=(0.0,)),
    "velocity_arrival_figure": lambda: pf.velocity_arrival_figure(v_ds=(0.5,)),
    "keyframe_chain_figure": lambda: pf.keyframe_chain_figure(
        times=(0.0, 1.0, 2.0), positions=(0.0, 1.0, 0.5)
    ),
}


def _sheet():
    with resources.as_file(pf.STYLE_SHEET) as path:
        return mpl.rc_params_from_file(path, use_default_template=False)


def test_style_sheet_ships_with_the_package():
    sheet = resources.files("pdlib.figures").joinpath("pdlib.mplstyle")
    assert sheet.is_file()
    assert pf.STYLE_SHEET == sheet
    rc = _sheet()
    assert rc["savefig.transparent"] is False
    for key in ("figure.facecolor", "axes.facecolor", "savefig.facecolor"):
        assert to_rgba(rc[key]) == (1.0, 1.0, 1.0, 1.0), key


def test_every_figure_function_is_checked():
    functions = {name for name in pf.__all__ if callable(getattr(pf, name))}
    assert set(FIGURE_CALLS) == functions - NOT_FIGURES


def _opaque_and_light(color):
    r, g, b, a = to_rgba(color)
    return a == 1.0 and min(r, g, b) >= 0.9


@pytest.mark.parametrize("name", sorted(FIGURE_CALLS))
def test_figure_is_opaque_and_light(name):
    fig = FIGURE_CALLS[name]()
    if isinstance(fig, Animation):
        pf.animation_html(fig)  # an animation is made to be rendered
        fig = fig._fig
    assert isinstance(fig, Figure)
    assert _opaque_and_light(fig.get_facecolor())
    for ax in fig.axes:
        assert _opaque_and_light(ax.get_facecolor()), ax
    # what a page shows: the saved image, corner pixel included, is opaque and light
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=20)
    pixels = np.asarray(Image.open(buffer).convert("RGBA"))
    assert np.all(pixels[..., 3] == 255)
    assert np.all(pixels[0, 0, :3] >= 230)


def test_figures_leave_the_callers_rcparams_alone():
    sheet = _sheet()
    before = {key: mpl.rcParams[key] for key in sheet}
    with mpl.rc_context({"axes.titlelocation": "right", "legend.fontsize": 14}):
        fig = pf.target_offset_figure()
        assert mpl.rcParams["axes.titlelocation"] == "right"
        assert mpl.rcParams["legend.fontsize"] == 14
    assert {key: mpl.rcParams[key] for key in sheet} == before
    # and the figure is drawn in the sheet's style all the same
    left, right = fig.axes
    assert left.get_title(loc="left") and not left.get_title(loc="center")
    assert left.get_legend().get_texts()[0].get_fontsize() == sheet["legend.fontsize"]
    fig.canvas.draw()  # ticks made while drawing copy the first tick's style
    grid = left.xaxis.get_gridlines()
    assert len(grid) > 1 and all(line.get_visible() for line in grid)
    assert {line.get_alpha() for line in grid} == {sheet["grid.alpha"]}


def test_new_figure_alone_has_the_style():
    fig, ax = pf.new_figure()
    ax.plot([0.0, 1.0], [0.0, 1.0])
    fig.canvas.draw()
    assert _opaque_and_light(fig.get_facecolor()) and _opaque_and_light(ax.get_facecolor())
    assert fig.get_layout_engine() is not None
    assert all(line.get_alpha() == 0.3 and line.get_visible() for line in ax.yaxis.get_gridlines())


def test_every_figure_of_a_notebook_is_shown(tmp_path):
    """Drawing in the style sheet must leave Jupyter's inline backend showing later figures too."""
    nbformat = pytest.importorskip("nbformat")
    from nbclient import NotebookClient

    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("import pdlib.figures as F\nfig = F.regimes_figure()"),
        nbformat.v4.new_code_cell("fig = F.regimes_figure()"),
        nbformat.v4.new_code_cell("import matplotlib.pyplot as plt\n_ = plt.plot([0, 1])"),
    ]
    env = {
        k: v for k, v in os.environ.items() if k != "MPLBACKEND"
    }  # the kernel's own inline backend
    NotebookClient(
        nb, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute(env=env)
    shown = [any("image/png" in out.get("data", {}) for out in cell.outputs) for cell in nb.cells]
    assert shown == [True, True, True]
