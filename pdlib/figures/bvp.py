"""Figures of the chapter on PD control as a boundary-value problem (section 7 of the paper).

Every gain comes from :mod:`pdlib.bvp` and every trajectory from :func:`pdlib.analytic.response`;
:func:`keyframe_chain_figure` draws the chained arrivals of :func:`pdlib.keyframes.keyframe_chain`.
"""

from __future__ import annotations

import numpy as np

from ..analytic import response
from ..bvp import (
    arrival_distance_limit,
    arrival_gains,
    arrival_gains_with_velocity,
    arrival_root_count,
    end_velocity,
    reachable_end_velocities,
)
from ..keyframes import keyframe_chain
from ._style import COLORS, label_axes, new_figure, styled

_CYCLE = (
    COLORS["overdamped"],
    COLORS["underdamped"],
    COLORS["reference"],
    COLORS["accent"],
    COLORS["critical"],
    COLORS["muted"],
)


@styled
def arrival_figure(
    x0=1.0, x_d=0.0, T=1.0, eps=0.05, v0s=(-2.0, -1.0, 0.0, 1.0, 2.0), m=1.0, t_end=2.0
):
    """Trajectories that all hit the requested (time, distance), one per initial velocity.

    For each ``v0`` of ``v0s`` the critically damped gains of :func:`pdlib.bvp.arrival_gains`
    (no crossing) are computed, and the particle is drawn from ``(x0, v0)`` towards ``x_d``.
    A black dot marks the request ``(T, x_d + eps sign(x0 - x_d))``.

    Parameters
    ----------
    x0, x_d : float
        Start and target (m).
    T, eps : float
        Arrival time (s) and distance from the target at ``T`` (m).
    v0s : sequence of float
        Initial velocities (m/s), one curve each; each must be feasible.
    m : float
        Mass (kg).
    t_end : float
        Length of the time axis (s).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = arrival_figure(v0s=(0.0, 1.0))
    >>> len(fig.axes[0].lines) >= 2
    True
    """
    t = np.linspace(0.0, t_end, 600)
    fig, ax = new_figure(1, 1, figsize=(7.0, 4.0))
    side = np.sign(x0 - x_d)
    for i, v0 in enumerate(v0s):
        k, b = arrival_gains(x0, v0, x_d, T, eps, m)
        x, _ = response(t, x0, v0, m, k, b, x_d=x_d)
        ax.plot(
            t, x, color=_CYCLE[i % len(_CYCLE)], lw=2, label=f"$v_0$ = {v0:g} m/s: k = {k:.3g} N/m"
        )
    ax.axhline(x_d, color="0.5", lw=0.8, ls="--")
    ax.axhspan(x_d - eps, x_d + eps, color=COLORS["muted"], alpha=0.15, lw=0)
    ax.axvline(T, color="0.5", lw=0.8, ls=":")
    ax.plot(
        [T],
        [x_d + side * eps],
        "o",
        color=COLORS["critical"],
        ms=7,
        zorder=5,
        label=f"request: {eps:g} m from $x_d$ at T = {T:g} s",
    )
    label_axes(ax, x="time", y="position")
    ax.set_title("one stiffness per initial velocity, all on time")
    ax.legend()
    return fig


@styled
def two_solutions_figure(x0=1.0, v0=-1.5, x_d=0.0, T=1.0, eps=0.1, m=1.0, t_end=3.0):
    """The two springs of a two-root request, side by side.

    Left: the stiffer solution (branch W_{-1}), which never crosses ``x_d``. Right: the softer one
    (branch W_0), which is at the requested distance at ``T`` on its way through the target and
    crosses it later, at the time marked.

    Parameters
    ----------
    x0, v0, x_d, T, eps, m : float
        A request with two solutions (see :func:`pdlib.bvp.arrival_root_count`).
    t_end : float
        Length of the time axis (s).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = two_solutions_figure()
    >>> len(fig.axes)
    2
    """
    t = np.linspace(0.0, t_end, 800)
    side = np.sign(x0 - x_d)
    fig, axes = new_figure(1, 2, figsize=(9.0, 3.6), sharey=True)
    for ax, overshoot, name in zip(axes, (False, True), ("critical", "underdamped")):
        k, b = arrival_gains(x0, v0, x_d, T, eps, m, overshoot=overshoot)
        x, _ = response(t, x0, v0, m, k, b, x_d=x_d)
        ax.plot(t, x, color=COLORS[name], lw=2)
        ax.axhline(x_d, color="0.5", lw=0.8, ls="--")
        ax.axvline(T, color="0.5", lw=0.8, ls=":")
        ax.plot([T], [x_d + side * eps], "o", color=COLORS["critical"], ms=7, zorder=5)
        g = np.sqrt(k / m)
        crossing = -(x0 - x_d) / (v0 + g * (x0 - x_d))
        if overshoot:
            ax.plot([crossing], [x_d], "x", color=COLORS["critical"], ms=9, mew=2)
            ax.annotate(
                f"crosses at {crossing:.2f} s",
                (crossing, x_d),
                xytext=(8, 10),
                textcoords="offset points",
                fontsize=8,
            )
        branch = "$W_0$: crosses after T" if overshoot else "$W_{-1}$: never crosses"
        ax.set_title(f"{branch}, k = {k:.3g} N/m")
    label_axes(*axes, x="time")
    label_axes(axes[0], y="position")
    return fig


@styled
def feasible_region_figure(x0=1.0, x_d=0.0, v0s=(-1.0, 0.0, 1.0), T_max=3.0, eps_max=2.5, n=241):
    """Where the arrival request ``(T, eps)`` has none, one or two solutions, per initial velocity.

    Each panel is one initial velocity; the shading is :func:`pdlib.bvp.arrival_root_count` on a
    grid of arrival times and distances, the black curve the largest reachable distance
    :func:`pdlib.bvp.arrival_distance_limit` (solid where it is reached, dashed where it is only
    approached as the stiffness goes to zero).

    Parameters
    ----------
    x0, x_d : float
        Start and target (m).
    v0s : sequence of float
        Initial velocities (m/s), one panel each.
    T_max, eps_max : float
        Extent of the time (s) and distance (m) axes.
    n : int
        Grid points per axis.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = feasible_region_figure(v0s=(0.0, 1.0), n=21)
    >>> len(fig.axes)
    2
    """
    from matplotlib.colors import ListedColormap

    Ts = np.linspace(T_max / n, T_max, n)
    epss = np.linspace(eps_max / n, eps_max, n)
    cmap = ListedColormap(["#FFFFFF", "#9ECAE1", "#F4A582"])
    fig, axes = new_figure(1, len(v0s), figsize=(3.4 * len(v0s), 3.4), sharey=True, squeeze=False)
    axes = axes[0]
    for ax, v0 in zip(axes, v0s):
        count = arrival_root_count(x0, v0, x_d, Ts[None, :], epss[:, None])
        ax.pcolormesh(Ts, epss, count, cmap=cmap, vmin=-0.5, vmax=2.5, shading="nearest")
        lim = arrival_distance_limit(x0, v0, x_d, Ts)
        ax.plot(
            Ts, lim.eps, color=COLORS["critical"], lw=1.8, ls="-" if np.all(lim.attained) else "--"
        )
        ax.axhline(abs(x0 - x_d), color="0.5", lw=0.8, ls=":")
        ax.set_xlim(0.0, T_max)
        ax.set_ylim(0.0, eps_max)
        ax.set_title(f"$v_0$ = {v0:g} m/s")
        ax.grid(False, which="both")
    label_axes(*axes, x="arrival time")
    label_axes(axes[0], y="distance at T, eps (m)")
    handles = [
        _patch(cmap(i), label)
        for i, label in enumerate(("no solution", "one solution", "two solutions"))
    ]
    axes[-1].legend(handles=handles, loc="upper right")
    return fig


def _patch(color, label):
    from matplotlib.patches import Patch

    return Patch(facecolor=color, edgecolor="0.4", label=label)


@styled
def end_velocity_figure(
    x0=0.0, x_d=1.0, T=1.0, v0s=(-1.0, 0.0, 1.0, 2.0, 3.0), T_range=(0.2, 3.0), v0s_range=(0.0, 1.5)
):
    """The end velocity a setpoint-and-stiffness pair can give, and its reachable range.

    Left: for ``x(T) = x_d`` held by :func:`pdlib.bvp.setpoint`, the velocity at ``T``
    (:func:`pdlib.bvp.end_velocity`) as a function of the exponent ``g``, one curve per initial
    velocity, with the extremum dotted where there is one. Right: the reachable range of
    :func:`pdlib.bvp.reachable_end_velocities` as a function of ``T``, for the initial velocities
    ``v0s_range``, with the ``g -> 0`` limit ``2 (x_d - x0) / T - v0`` dashed.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = end_velocity_figure(v0s=(0.0,), v0s_range=(0.0,))
    >>> len(fig.axes)
    2
    """
    g = np.geomspace(1e-2, 50.0, 500) / T
    fig, (left, right) = new_figure(1, 2, figsize=(10.0, 3.8))
    for i, v0 in enumerate(v0s):
        color = _CYCLE[i % len(_CYCLE)]
        left.plot(
            g, end_velocity(g, x0, v0, x_d, T), color=color, lw=2, label=f"$v_0$ = {v0:g} m/s"
        )
        rng = reachable_end_velocities(x0, v0, x_d, T)
        if rng.high_closed or rng.low_closed:
            left.axhline(rng.high if rng.high_closed else rng.low, color=color, lw=0.8, ls=":")
    left.axhline(0.0, color="0.5", lw=0.8)
    left.set_xscale("log")
    label_axes(left, x="exponent g = sqrt(k/m) (1/s)", y="velocity at T, v(T) (m/s)")
    left.set_title(f"x(T) = x_d held by the setpoint, T = {T:g} s")
    Ts = np.linspace(*T_range, 300)
    for i, v0 in enumerate(v0s_range):
        color = _CYCLE[i % len(_CYCLE)]
        rng = reachable_end_velocities(x0, v0, x_d, Ts)
        right.fill_between(
            Ts,
            rng.low,
            rng.high,
            color=color,
            alpha=0.3,
            lw=0,
            label=f"reachable, $v_0$ = {v0:g} m/s",
        )
        right.plot(Ts, rng.high, color=color, lw=1.5)
        right.plot(Ts, rng.low, color=color, lw=1.5)
        right.plot(Ts, 2.0 * (x_d - x0) / Ts - v0, color=color, lw=1.0, ls="--")
    right.axhline(0.0, color="0.5", lw=0.8)
    right.set_ylim(-1.5, 4.0)
    label_axes(right, x="arrival time", y="end velocity v_d (m/s)")
    right.set_title("reachable end velocities")
    left.legend()
    right.legend()
    return fig


@styled
def velocity_arrival_figure(
    x0=0.0, v0=0.0, x_d=1.0, T=1.0, v_ds=(0.25, 0.8, 1.5), m=1.0, t_end=1.6
):
    """Trajectories that are exactly at ``x_d`` with velocity ``v_d`` at ``T``, one per ``v_d``.

    Gains and setpoint from :func:`pdlib.bvp.arrival_gains_with_velocity`. Left: position, with
    each setpoint dotted; right: velocity. Black dots mark the request.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = velocity_arrival_figure(v_ds=(0.5,))
    >>> len(fig.axes)
    2
    """
    t = np.linspace(0.0, t_end, 600)
    fig, (left, right) = new_figure(1, 2, figsize=(10.0, 3.8))
    for i, v_d in enumerate(v_ds):
        color = _CYCLE[i % len(_CYCLE)]
        k, b, s = arrival_gains_with_velocity(x0, v0, x_d, v_d, T, m)
        x, v = response(t, x0, v0, m, k, b, x_d=s)
        left.plot(t, x, color=color, lw=2, label=f"$v_d$ = {v_d:g} m/s: setpoint {s:.3g} m")
        left.axhline(s, color=color, lw=0.8, ls=":")
        right.plot(t, v, color=color, lw=2, label=f"$v_d$ = {v_d:g} m/s: k = {k:.3g} N/m")
        right.plot([T], [v_d], "o", color=COLORS["critical"], ms=6, zorder=5)
    left.plot([T], [x_d], "o", color=COLORS["critical"], ms=7, zorder=5)
    for ax in (left, right):
        ax.axvline(T, color="0.5", lw=0.8, ls=":")
        ax.legend()
    label_axes(left, right, x="time")
    label_axes(left, y="position")
    label_axes(right, y="velocity")
    left.set_title(f"at $x_d$ = {x_d:g} m at T = {T:g} s")
    right.set_title("with the velocity asked for")
    return fig


#: The keyframes of the chapter's chained motion: times (s) and positions (m).
KEYFRAMES = ((0.0, 0.8, 1.6, 2.4, 3.4, 4.2), (0.0, 1.0, 0.3, 0.9, 1.2, 0.0))


@styled
def keyframe_chain_figure(
    times=KEYFRAMES[0], positions=KEYFRAMES[1], v0=0.0, m=1.0, beyond=0.25, n=200
):
    """A keyframed motion as a chain of critically damped segments, one spring per segment.

    The chain is :func:`pdlib.keyframes.keyframe_chain`; each segment is drawn from
    :func:`pdlib.analytic.response`, in its own colour. Left: position, with the keyframes as
    black dots and each segment's setpoint dotted over the segment. Right: velocity, with the
    velocity each keyframe is passed with marked.

    Parameters
    ----------
    times, positions, v0, m, beyond
        As in :func:`pdlib.keyframes.keyframe_chain`.
    n : int
        Points per segment.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = keyframe_chain_figure(times=(0.0, 1.0, 2.0), positions=(0.0, 1.0, 0.5))
    >>> len(fig.axes), len(fig.axes[0].lines) >= 2
    (2, True)
    """
    chain = keyframe_chain(times, positions, v0, m, beyond=beyond)
    times = np.asarray(times, dtype=float)
    fig, (left, right) = new_figure(1, 2, figsize=(10.0, 3.8))
    for i, (k, b, s) in enumerate(zip(chain.k, chain.b, chain.setpoint)):
        color = _CYCLE[i % len(_CYCLE)]
        t = np.linspace(0.0, times[i + 1] - times[i], n)
        x, v = response(t, chain.x[i], chain.v[i], m, k, b, x_d=s)
        left.plot(
            times[i] + t, x, color=color, lw=2, label=f"keyframe {i} to {i + 1}: k = {k:.3g} N/m"
        )
        left.plot(times[i : i + 2], [s, s], color=color, lw=0.9, ls=":")
        right.plot(times[i] + t, v, color=color, lw=2)
    left.plot(times, positions, "o", color=COLORS["critical"], ms=6, zorder=5, label="keyframes")
    right.plot(
        times,
        chain.v,
        "o",
        color=COLORS["critical"],
        ms=5,
        zorder=5,
        label="velocity at each keyframe",
    )
    right.axhline(0.0, color="0.5", lw=0.8)
    lo, hi = min(chain.setpoint.min(), min(positions)), max(chain.setpoint.max(), max(positions))
    left.set_ylim(lo - 0.05 * (hi - lo), hi + 0.6 * (hi - lo))  # room for the legend on top
    for ax in (left, right):
        for t_key in times:
            ax.axvline(t_key, color="0.5", lw=0.6, ls=":")
    left.legend(loc="upper center", ncol=2)
    right.legend(loc="lower left")
    label_axes(left, right, x="time")
    label_axes(left, y="position")
    label_axes(right, y="velocity")
    left.set_title("one spring per segment, on every keyframe")
    right.set_title("velocities at the keyframes come out of the solve")
    return fig
