"""The figures of the chapter on game-engine springs: SmoothDamp and the lerp.

Each function draws what :mod:`pdlib.engines` computes: the error of the engine's rational
decay, runs at several frame rates against the exact step, what the smooth time is and is not,
the overshoot guard, and the two lerps.
"""

from __future__ import annotations

import numpy as np

from .. import engines
from ..analytic import response
from ..settling import time_to_within
from ._style import COLORS, label_axes, new_figure, styled

#: Colours of the frame rates drawn, slowest first.
RATE_COLORS = (COLORS["underdamped"], COLORS["overdamped"], COLORS["reference"])


@styled
def rational_decay_figure(x_max=50.0, smooth_time=0.3, rates=(30, 60, 144)):
    """Relative and absolute error of :func:`pdlib.engines.rational_decay` against ``exp(-x)``.

    Parameters
    ----------
    x_max : float
        Largest ``x = omega dt`` drawn.
    smooth_time : float
        Smooth time (s) whose ``omega dt`` at each of ``rates`` is marked.
    rates : tuple of float
        Frame rates (Hz) marked on both panels.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = rational_decay_figure()
    >>> [ax.get_xscale() for ax in fig.axes]
    ['log', 'log']
    """
    x = np.geomspace(1e-3, x_max, 2000)
    approx, exact = engines.rational_decay(x), np.exp(-x)
    fig, (left, right) = new_figure(1, 2, figsize=(8.4, 3.4))
    left.loglog(x, np.abs(approx / exact - 1.0), color=COLORS["critical"], lw=2)
    right.semilogx(x, approx - exact, color=COLORS["critical"], lw=2)
    for rate, color in zip(rates, RATE_COLORS):
        xr = 2.0 / smooth_time / rate
        for ax in (left, right):
            ax.axvline(xr, color=color, lw=1, ls="--",
                       label=f"{rate:g} Hz, $T_s$ = {smooth_time:g} s")
    left.set_title("relative error: grows like $x^3$ for large x")
    right.set_title("absolute error: small for every x")
    label_axes(left, right, x="x = ω Δt")
    label_axes(left, y="|rational / exp(-x) - 1|")
    label_axes(right, y="rational - exp(-x)")
    left.legend(loc="upper left")
    return fig


@styled
def frame_rate_figure(smooth_time=0.3, rates=(30, 60, 144), t_end=1.5):
    """SmoothDamp from rest to a target 1 away at several frame rates, against the exact flow.

    Top: the positions of each run (markers) over the exact critically damped motion. Bottom:
    each run minus the exact step at the same frames (the exact exponential in the same code).

    Parameters
    ----------
    smooth_time : float
        The smooth time (s).
    rates : tuple of float
        Frame rates (Hz).
    t_end : float
        Length of the runs (s).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = frame_rate_figure(rates=(30,))
    >>> len(fig.axes)
    2
    """
    omega = 2.0 / smooth_time
    fig, (top, bottom) = new_figure(2, 1, figsize=(6.8, 5.6), sharex=True)
    t = np.linspace(0.0, t_end, 600)
    x_exact, _ = response(t, 0.0, 0.0, 1.0, omega**2, 2.0 * omega, 1.0)
    top.plot(t, x_exact, color=COLORS["critical"], lw=1.5, label="exact flow")
    for rate, color in zip(rates, RATE_COLORS):
        dt = 1.0 / rate
        n = int(round(t_end * rate))
        targets = np.ones(n)
        xs, _ = engines.smooth_damp_run(0.0, 0.0, targets, smooth_time, dt)
        xe, _ = engines.smooth_damp_run(0.0, 0.0, targets, smooth_time, dt, decay="exact")
        frames = dt * np.arange(n + 1)
        top.plot(frames, xs, ".", color=color, ms=3, label=f"SmoothDamp at {rate:g} Hz")
        bottom.plot(frames, xs - xe, color=color, lw=1.5, label=f"{rate:g} Hz")
    top.set_title(f"SmoothDamp, smooth time {smooth_time:g} s, from rest")
    label_axes(top, y="position")
    label_axes(bottom, x="time", y="rational minus exact step (m)")
    top.legend(loc="lower right")
    bottom.legend(loc="upper right")
    return fig


@styled
def smooth_time_figure(eps=0.01, throws=(0.0, 1.0, -1.0)):
    """The distance left after a time measured in smooth times, from several initial velocities.

    The particle starts one unit from its target with velocity ``c omega`` towards it, for each
    ``c`` of ``throws`` (in units of ``omega`` times the distance, so that the picture holds for
    every smooth time); the settling time within ``eps`` of each is marked.

    Parameters
    ----------
    eps : float
        Band half-width, as a fraction of the initial distance.
    throws : tuple of float
        Initial velocities towards the target, in units of ``omega`` times the distance.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = smooth_time_figure()
    >>> fig.axes[0].get_yscale()
    'log'
    """
    s = np.linspace(0.0, 6.0, 1201)  # t / smooth_time, so omega t = 2 s
    fig, ax = new_figure(figsize=(6.8, 3.8))
    colors = (COLORS["critical"], COLORS["overdamped"], COLORS["underdamped"])
    for c, color in zip(throws, colors):
        e, _ = response(2.0 * s, 1.0, -c, 1.0, 1.0, 2.0)  # omega = 1 in the time u = omega t
        settle = time_to_within(eps, 1.0, -c, 1.0, 1.0, 2.0) / 2.0
        label = ("from rest" if c == 0 else f"toward it at {c:g} ω × distance" if c > 0
                 else f"away from it at {-c:g} ω × distance")
        ax.semilogy(s, np.abs(e), color=color, lw=2, label=label)
        ax.plot([settle], [eps], "o", color=color)
    ax.axhline(eps, color=COLORS["muted"], lw=1, ls=":")
    ax.axvline(1.0, color=COLORS["muted"], lw=1, ls="--")
    ax.plot([1.0], [3.0 * np.exp(-2.0)], "s", color=COLORS["accent"],
            label="t = smooth time, from rest: 3/e² left")
    ax.set_ylim(1e-4, 2.0)
    ax.set_title(f"dots: settled within {eps:g} of the distance")
    label_axes(ax, x="time / smooth time", y="distance left (fraction)")
    ax.legend(loc="lower left")
    return fig


@styled
def overshoot_guard_figure(smooth_time=0.3, dt=1 / 30, v0=12.0, t_end=1.0, swing=1.0):
    """The overshoot guard: a crossing hidden by a snap, and the velocity jump it costs.

    Left column: a particle thrown at its target (1 away, velocity ``v0`` towards it), with and
    without the guard. Right column: a target swinging as ``sin(swing * 2 pi t)``, where the
    guard fires near each turn of the target. Top row positions, bottom row velocities.

    Parameters
    ----------
    smooth_time, dt : float
        Smooth time and frame (s).
    v0 : float
        Speed of the throw (m/s).
    t_end : float
        Length of the throw's run (s); the swing runs for two periods.
    swing : float
        Frequency of the swinging target (Hz).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = overshoot_guard_figure()
    >>> len(fig.axes)
    4
    """
    fig, axes = new_figure(2, 2, figsize=(9.0, 5.6), sharex="col")
    n = int(round(t_end / dt))
    frames = dt * np.arange(n + 1)
    runs = {guard: engines.smooth_damp_run(0.0, v0, np.ones(n), smooth_time, dt, guard=guard)
            for guard in (False, True)}
    m = int(round(2.0 / swing / dt))
    times = dt * np.arange(m + 1)
    targets = np.sin(2.0 * np.pi * swing * times)
    swings = {guard: engines.smooth_damp_run(0.0, 0.0, targets[1:], smooth_time, dt, guard=guard)
              for guard in (False, True)}
    style = {False: dict(color=COLORS["overdamped"], lw=1.5, label="without the guard"),
             True: dict(color=COLORS["underdamped"], lw=1.5, marker=".", ms=4,
                        label="SmoothDamp (with the guard)")}
    for guard in (False, True):
        axes[0, 0].plot(frames, runs[guard][0], **style[guard])
        axes[1, 0].plot(frames, runs[guard][1], **style[guard])
        axes[0, 1].plot(times, swings[guard][0], **style[guard])
        axes[1, 1].plot(times, swings[guard][1], **style[guard])
    axes[0, 0].axhline(1.0, color=COLORS["reference"], lw=1, ls="--", label="target")
    axes[0, 1].plot(times, targets, color=COLORS["reference"], lw=1, ls="--", label="target")
    axes[0, 0].set_title(f"thrown at the target at {v0:g} m/s")
    axes[0, 1].set_title(f"a target swinging at {swing:g} Hz")
    label_axes(axes[0, 0], axes[0, 1], y="position")
    label_axes(axes[1, 0], axes[1, 1], x="time", y="velocity")
    axes[0, 0].legend(loc="lower right")
    axes[0, 1].legend(loc="lower left")
    return fig


@styled
def lerp_figure(rate_dts=(0.5, 1.0, 1.5, 2.05), frames=20):
    """The explicit Euler lerp ``lerp(x, g, rate dt)`` against the exponential one.

    Each panel starts one unit from the target and takes ``frames`` steps at a given
    ``rate * dt``; the exponential lerp (dashed) takes the same steps with
    ``1 - exp(-rate dt)``.

    Parameters
    ----------
    rate_dts : tuple of float
        Values of ``rate * dt``, one panel each.
    frames : int
        Steps drawn.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = lerp_figure()
    >>> len(fig.axes)
    4
    """
    fig, axes = new_figure(1, len(rate_dts), figsize=(2.4 * len(rate_dts) + 1.0, 3.2),
                           sharey=True)
    axes = np.atleast_1d(axes)
    n = np.arange(frames + 1)
    for ax, r in zip(axes, rate_dts):
        euler = (1.0 - r) ** n
        exp = np.empty(frames + 1)
        exp[0] = 1.0
        for i in range(frames):
            exp[i + 1] = engines.exp_lerp(exp[i], 0.0, r, 1.0)
        ax.plot(n, euler, "o-", color=COLORS["underdamped"], ms=3, label="lerp(x, g, λΔt)")
        ax.plot(n, exp, "--", color=COLORS["critical"], label="lerp(x, g, 1 - exp(-λΔt))")
        ax.axhline(0.0, color=COLORS["muted"], lw=1)
        ax.set_title(f"λΔt = {r:g}")
        ax.set_ylim(-1.6, 1.6)
        label_axes(ax, x="frame n")
    label_axes(axes[0], y="distance to the target")
    axes[0].legend(loc="lower left", fontsize=7)
    return fig


__all__ = ["rational_decay_figure", "frame_rate_figure", "smooth_time_figure",
           "overshoot_guard_figure", "lerp_figure"]
