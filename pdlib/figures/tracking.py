"""The paper's Figure 3 (tracking between samples) and the course's feedforward comparison."""

from __future__ import annotations

import numpy as np

from .. import _validate
from ..model import critical_damping
from ..tracking import FEEDFORWARD, StiffnessSweep, Tracking, frequency_lag, frequency_response
from ._style import COLORS, label_axes, new_figure, styled

#: Colour and line style of each feedforward mode.
MODE_STYLE = {
    "none": dict(color=COLORS["underdamped"], ls="-", marker="o"),
    "velocity": dict(color=COLORS["overdamped"], ls="-", marker="s"),
    "acceleration": dict(color=COLORS["accent"], ls="-", marker="^"),
}


@styled
def tracking_zoom_figure(run, zoom=None):
    """The paper's Figure 3: a tracked trajectory at display rate and between the samples.

    Three panels drawn from one :func:`pdlib.tracking.track` result:

    1. the whole motion as a display shows it, the particle's position at the sample instants
       (one frame per ``sample_dt``) over the reference spline and its keyframes;
    2. the positions in the window ``zoom``: the reference, the held targets (a staircase) and
       the particle at every integration step;
    3. the velocities in the same window.

    Parameters
    ----------
    run : pdlib.tracking.Tracking
        A single tracked particle (``run.x`` one-dimensional).
    zoom : (float, float), optional
        Time window of the lower panels (s); default the three sample intervals in the middle
        of the run.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(run, Tracking):
        raise ValueError(f"run must be a pdlib.tracking.Tracking, got {type(run).__name__}")
    if run.x.ndim != 1:
        raise ValueError(f"run must track a single scalar particle, got x of shape {run.x.shape}")
    t, n_sub = run.t, run.n_sub
    if zoom is None:
        mid = 0.5 * (t[0] + t[-1])
        zoom = (mid - 1.5 * run.sample_dt, mid + 1.5 * run.sample_dt)
    zoom = _validate.real_array("zoom", zoom)
    if zoom.shape != (2,) or not (t[0] <= zoom[0] < zoom[1] <= t[-1]):
        raise ValueError(
            f"zoom must be (start, stop) within [{float(t[0])!r}, "
            f"{float(t[-1])!r}] s, got {zoom.tolist()!r}"
        )
    ref = run.reference
    fine = np.linspace(t[0], t[-1], 1200)
    frames = slice(0, None, n_sub)
    inside = (t >= zoom[0]) & (t <= zoom[1])
    tz = t[inside]

    fig, axes = new_figure(3, 1, figsize=(6.4, 8.0))
    ax = axes[0]
    ax.plot(fine, ref.position(fine), color=COLORS["reference"], lw=2.5, label="reference spline")
    ax.plot(
        ref.times, ref.values, "D", color=COLORS["reference"], ms=7, mfc="white", label="keyframes"
    )
    ax.plot(
        t[frames],
        run.x[frames],
        ".-",
        color=COLORS["critical"],
        lw=1,
        ms=5,
        label=f"particle, one frame per {run.sample_dt:g} s",
    )
    ax.axvspan(*zoom, color=COLORS["muted"], alpha=0.25, lw=0)
    ax.set_title("at display rate (shaded: the window below)")

    ax = axes[1]
    ax.plot(tz, run.x_ref[inside], color=COLORS["reference"], lw=2.5, label="reference spline")
    steps_t = t[:-1][inside[:-1]]
    ax.step(
        steps_t,
        run.x_d[inside[:-1]],
        where="post",
        color=COLORS["muted"],
        lw=1.2,
        label="held target $x_d$",
    )
    keep = (run.t_samples >= zoom[0]) & (run.t_samples <= zoom[1])
    ax.plot(
        run.t_samples[keep],
        ref.position(run.t_samples[keep]),
        "o",
        color=COLORS["muted"],
        ms=6,
        label="samples",
    )
    ax.plot(
        tz, run.x[inside], color=COLORS["critical"], lw=1.8, label=f"particle, every {run.dt:g} s"
    )
    ax.set_title("between frames: position")

    ax = axes[2]
    ax.plot(tz, run.v_ref[inside], color=COLORS["reference"], lw=2.5, label="reference")
    ax.plot(tz, run.v[inside], color=COLORS["critical"], lw=1.8, label="particle")
    ax.set_title("between frames: velocity")
    label_axes(*axes, x="time")
    label_axes(*axes[:2], y="position")
    label_axes(axes[2], y="velocity")
    for ax in axes:
        ax.legend(loc="best")
    for ax in axes[1:]:
        ax.set_xlim(*zoom)
    return fig


@styled
def feedforward_figure(sweep, omega=None):
    """Lag and RMS error against stiffness for each feedforward mode.

    Two panels drawn from a :func:`pdlib.tracking.stiffness_sweep` result, with logarithmic
    stiffness axes. When ``omega`` (rad/s) is given, the predictions of
    :func:`pdlib.tracking.frequency_lag` and :func:`pdlib.tracking.frequency_response` for a
    unit sinusoid of that frequency are drawn as dashed lines, and the shift due to the hold
    alone as a dotted line.

    Parameters
    ----------
    sweep : pdlib.tracking.StiffnessSweep
        From a scalar reference.
    omega : float, optional
        Angular frequency of a sinusoidal reference of unit amplitude (rad/s).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(sweep, StiffnessSweep):
        raise ValueError(
            f"sweep must be a pdlib.tracking.StiffnessSweep, got {type(sweep).__name__}"
        )
    if any(np.ndim(v) != 1 for v in sweep.lag.values()):
        raise ValueError("sweep must come from a scalar reference (one lag per stiffness)")
    k = sweep.k
    fig, (ax_lag, ax_err) = new_figure(2, 1, figsize=(6.4, 6.6), sharex=True)
    fine = np.geomspace(k.min(), k.max(), 200)
    for mode in FEEDFORWARD:
        if mode not in sweep.lag:
            continue
        style = MODE_STYLE[mode]
        ax_lag.plot(
            k,
            1e3 * sweep.lag[mode],
            ls="none",
            marker=style["marker"],
            color=style["color"],
            label=f"{mode}: measured",
        )
        ax_err.plot(
            k,
            sweep.rms[mode],
            ls="none",
            marker=style["marker"],
            color=style["color"],
            label=f"{mode}: measured",
        )
        if omega is not None:
            b = sweep.zeta * critical_damping(sweep.m, fine)
            args = (sweep.m, fine, b, omega, mode, sweep.sample_dt, sweep.sample_at)
            ax_lag.plot(
                fine,
                1e3 * frequency_lag(*args),
                ls="--",
                color=style["color"],
                label=f"{mode}: predicted",
            )
            ax_err.plot(
                fine,
                np.abs(frequency_response(*args) - 1.0) / np.sqrt(2.0),
                ls="--",
                color=style["color"],
                label=f"{mode}: predicted",
            )
    shift = (-0.5 if sweep.sample_at == "end" else 0.5) * sweep.sample_dt
    ax_lag.axhline(
        1e3 * shift, color=COLORS["muted"], ls=":", lw=1.5, label="shift of the hold alone"
    )
    ax_lag.axhline(0.0, color="0.5", lw=0.8)
    ax_lag.set_title("time shift that best aligns particle and reference")
    ax_err.set_yscale("log")
    ax_err.set_title("root-mean-square tracking error")
    label_axes(ax_lag, y="lag (ms)")
    label_axes(ax_err, x="stiffness", y="RMS error (m)")
    for ax in (ax_lag, ax_err):
        ax.set_xscale("log")
        ax.legend(fontsize=7, ncol=2, loc="best")
    return fig


__all__ = ["MODE_STYLE", "tracking_zoom_figure", "feedforward_figure"]
