"""Figures of the chapters on a non-zero target and on the paper's Misconceptions I, II and III.

Every curve is drawn from :func:`pdlib.analytic.response`, :func:`pdlib.simulate` or
:func:`pdlib.settling.time_to_within`, and every heat map from one batched call of the latter.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..analytic import modes, response
from ..integrators import simulate
from ..model import REGIMES, critical_damping, regime, steady_state
from ..settling import steps_to_settle, time_to_within
from ..stability import stability_limit
from ._style import COLORS, label_axes, new_figure, regime_label, styled


@styled
def target_offset_figure(m=1.0, k=4.0, d0=1.5, v0=0.0, x_ds=(0.0, 1.0, -1.0), t_end=5.0):
    """A constant target only shifts the motion (section 2.1 of the paper).

    The critically damped particle released at the distance ``d0`` from each target of
    ``x_ds`` (so ``x0 = x_d + d0``) with velocity ``v0``. Left: the positions, one curve per
    target. Right: the same runs drawn as ``x - x_d``, which fall on one curve: the motion
    towards the target 0 from ``(d0, v0)``.

    Parameters
    ----------
    m, k : float
        Mass (kg) and stiffness (N/m); the damping is critical.
    d0, v0 : float
        Initial distance to the target (m) and velocity (m/s), the same for every run.
    x_ds : sequence of float
        Target positions (m), one run each.
    t_end : float
        Length of the time axis (s).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = target_offset_figure(x_ds=(0.0, 2.0))
    >>> len(fig.axes[1].lines)
    3
    """
    t = np.linspace(0.0, t_end, 500)
    b = critical_damping(m, k)
    colors = (COLORS["critical"], COLORS["overdamped"], COLORS["underdamped"], COLORS["reference"])
    styles = ("-", "--", ":", "-.")
    widths = (5.0, 2.5, 2.0, 1.5)
    fig, (left, right) = new_figure(1, 2, figsize=(9.0, 3.6))
    for i, x_d in enumerate(x_ds):
        x, _ = response(t, x_d + d0, v0, m, k, b, x_d=x_d)
        c, ls, lw = colors[i % 4], styles[i % 4], widths[i % 4]
        alpha = 0.45 if i == 0 else 1.0
        left.plot(t, x, color=c, ls=ls, lw=2, label=f"target $x_d$ = {x_d:g} m")
        left.axhline(x_d, color=c, lw=0.8, ls=(0, (2, 4)))
        right.plot(t, x - x_d, color=c, ls=ls, lw=lw, alpha=alpha, label=f"$x_d$ = {x_d:g} m")
    right.axhline(0.0, color="0.5", lw=0.8, ls="--")
    left.set_title(f"position, released {d0:g} m from each target")
    right.set_title("distance to the target: one curve")
    label_axes(left, y="position")
    label_axes(right, y="distance to target x - x_d (m)")
    label_axes(left, right, x="time")
    left.legend()
    right.legend()
    return fig


def _leading_term(t, e0, v0, m, k, b):
    """The part of ``|e(t)|`` that dominates as t grows: a straight line on a log axis.

    Overdamped: the slow mode; critically damped: ``|v0 + g e0| t e^{-g t}`` (or ``|e0| e^{-gt}``
    when that vanishes); underdamped: the envelope ``A e^{-b t / 2m}``. The regime is the one
    :func:`pdlib.model.regime` names, so a damping critical to rounding gets the critical term.
    """
    sigma, d2, slow, fast = modes(m, k, b)
    kind = regime(m, k, b)
    if kind == "overdamped":
        return np.abs((v0 - fast * e0) / (slow - fast)) * np.exp(slow * t)
    if kind == "critical":
        c = v0 - sigma * e0
        return np.abs(c) * t * np.exp(sigma * t) if c != 0 else np.abs(e0) * np.exp(sigma * t)
    wd = np.sqrt(-d2)
    return np.hypot(e0, (v0 - sigma * e0) / wd) * np.exp(sigma * t)


@styled
def log_distance_figure(m=1.0, k=4.0, zetas=(2.0, 1.0, 0.2), x0=1.0, v0=0.0, eps=1e-3,
                        t_end=None):
    """The distance to the target on a logarithmic axis, for the three regimes (Misconception I).

    Top: :math:`|x - x_d|` with the term that dominates it at large times (dashed), the band
    half-width ``eps`` and the settling time of each regime (dots, from
    :func:`pdlib.settling.time_to_within`). Bottom: the distance of the *state* from rest at
    the target, :math:`\\sqrt{(x - x_d)^2 + (v/\\omega_0)^2}`, which stays positive in every
    regime: even where the underdamped particle passes through the target, it is moving.

    Parameters
    ----------
    m, k : float
        Mass (kg) and stiffness (N/m).
    zetas : tuple of three floats
        Damping ratios of the overdamped, critically damped and underdamped particles.
    x0, v0 : float
        Initial distance to the target (m) and velocity (m/s); the target is 0.
    eps : float
        Band half-width (m) drawn as a horizontal line.
    t_end : float, optional
        Length of the time axis (s); by default 20 % past the latest settling time.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = log_distance_figure(eps=1e-2)
    >>> fig.axes[0].get_yscale()
    'log'
    """
    dampings = [zeta * critical_damping(m, k) for zeta in zetas]
    settles = [time_to_within(eps, x0, v0, m, k, b) for b in dampings]
    if t_end is None:
        t_end = 1.2 * max(settles)
    t = np.linspace(0.0, t_end, 2401)
    omega = np.sqrt(k / m)
    fig, (top, bottom) = new_figure(2, 1, figsize=(6.8, 6.4), sharex=True)
    floor = np.inf
    for name, zeta, b, settle in zip(REGIMES, zetas, dampings, settles):
        x, v = response(t, x0, v0, m, k, b)
        c = COLORS[name]
        lead = _leading_term(t[1:], x0, v0, m, k, b)
        floor = min(floor, lead[-1])
        top.semilogy(t, np.abs(x), color=c, lw=2,
                     label=f"{regime_label(name)}, $\\zeta$ = {zeta:g}")
        top.semilogy(t[1:], lead, color=c, lw=1, ls="--")
        top.plot([settle], [eps], "o", color=c, ms=6)
        bottom.semilogy(t, np.hypot(x, v / omega), color=c, lw=2, label=regime_label(name))
    top.axhline(eps, color=COLORS["muted"], lw=1, ls=":")
    top.annotate(f"band half-width $\\varepsilon$ = {eps:g} m", (0.0, eps), xytext=(2, -11),
                 textcoords="offset points", ha="left", fontsize=8, color="0.3")
    top.set_ylim(max(1e-4 * eps, 0.1 * floor), 3.0 * np.hypot(x0, v0 / omega))
    top.set_title("solid: |x - x_d|; dashed: its dominant term; dots: settling time")
    label_axes(top, y="distance to target |x - x_d| (m)")
    label_axes(bottom, x="time",
               y="distance of the state from rest\n$\\sqrt{(x-x_d)^2 + (v/\\omega_0)^2}$ (m)")
    top.legend(loc="lower left")
    bottom.legend(loc="lower left")
    return fig


def _settling_times_map(x, y, times, eps, **mesh):
    """A new figure with the heat map of the settling times ``times[j, i]`` at ``(x[i], y[j])``."""
    fig, ax = new_figure(1, 1, figsize=(6.8, 4.4))
    drawn = ax.pcolormesh(x, y, times, shading="nearest", cmap="viridis", **mesh)
    fig.colorbar(drawn, ax=ax, label=f"time to stay within {eps:g} m of the target (s)")
    ax.grid(False, which="both")
    return fig, ax


@styled
def settling_gains_map(x0=1.0, v0=0.0, m=1.0, eps=0.01, k_range=(1.0, 1000.0),
                       zeta_range=(0.1, 3.0), shape=(161, 117)):
    """Heat map of the settling time over stiffness and damping ratio (Misconception II).

    One batched call of :func:`pdlib.settling.time_to_within` on a grid of ``shape[0]``
    stiffnesses (log-spaced over ``k_range``) by ``shape[1]`` damping ratios, for one initial
    state. White dashes mark critical damping; the dotted curve joins the fastest damping ratio
    of each stiffness.

    Parameters
    ----------
    x0, v0 : float
        Initial distance to the target (m) and velocity (m/s).
    m : float
        Mass (kg).
    eps : float
        Band half-width (m).
    k_range, zeta_range : tuple of two floats
        Extent of the stiffness (N/m) and damping-ratio axes.
    shape : tuple of two ints
        Grid size (stiffnesses, damping ratios).

    Returns
    -------
    matplotlib.figure.Figure
        The heat map is ``fig.axes[0].collections[0]``; its array holds the settling times.

    Examples
    --------
    >>> fig = settling_gains_map(shape=(20, 15))
    >>> fig.axes[0].collections[0].get_array().shape
    (15, 20)
    """
    from matplotlib.colors import LogNorm

    k = np.geomspace(*k_range, shape[0])
    zeta = np.linspace(*zeta_range, shape[1])
    b = zeta[:, None] * critical_damping(m, k[None, :])
    times = time_to_within(eps, x0, v0, m, k[None, :], b)
    fig, ax = _settling_times_map(k, zeta, times, eps,
                                  norm=LogNorm(vmin=times.min(), vmax=times.max()))
    ax.axhline(1.0, color="white", lw=1.2, ls="--")
    ax.plot(k, zeta[np.argmin(times, axis=0)], color="white", lw=1.5, ls=":")
    ax.set_xscale("log")
    label_axes(ax, x="stiffness", y="damping ratio $\\zeta$ (1)")
    ax.set_title(f"start x0 = {x0:g} m, v0 = {v0:g} m/s, m = {m:g} kg; "
                 "dashed: $\\zeta$ = 1, dotted: fastest $\\zeta$", fontsize=9)
    return fig


@styled
def settling_states_map(m=1.0, k=4.0, zeta=1.0, eps=0.01, x0_range=(-2.0, 2.0),
                        v0_range=(-8.0, 8.0), shape=(201, 201)):
    """Heat map of the settling time over the initial state, for fixed gains (Misconception II).

    One batched call of :func:`pdlib.settling.time_to_within` on a grid of initial positions
    by initial velocities, target 0. For a critically damped particle the dashed line
    :math:`v_0 = -\\sqrt{k/m}\\,x_0` is drawn: beyond it the particle is thrown at the target fast
    enough to cross it.

    Parameters
    ----------
    m, k : float
        Mass (kg) and stiffness (N/m).
    zeta : float
        Damping ratio (1).
    eps : float
        Band half-width (m).
    x0_range, v0_range : tuple of two floats
        Extent of the initial-position (m) and initial-velocity (m/s) axes.
    shape : tuple of two ints
        Grid size (positions, velocities).

    Returns
    -------
    matplotlib.figure.Figure
        The heat map is ``fig.axes[0].collections[0]``; its array holds the settling times.

    Examples
    --------
    >>> fig = settling_states_map(shape=(21, 21))
    >>> fig.axes[0].collections[0].get_array().shape
    (21, 21)
    """
    x0 = np.linspace(*x0_range, shape[0])
    v0 = np.linspace(*v0_range, shape[1])
    b = zeta * critical_damping(m, k)
    times = time_to_within(eps, x0[None, :], v0[:, None], m, k, b)
    fig, ax = _settling_times_map(x0, v0, times, eps)
    if zeta == 1.0:
        ax.plot(x0, -np.sqrt(k / m) * x0, color="white", lw=1.2, ls="--")
        ax.set_ylim(*v0_range)
    label_axes(ax, x="initial position x0 (m)", y="initial velocity v0 (m/s)")
    ax.set_title(f"m = {m:g} kg, k = {k:g} N/m, $\\zeta$ = {zeta:g}, target 0"
                 + ("; dashed: $v_0 = -\\sqrt{k/m}\\,x_0$" if zeta == 1.0 else ""), fontsize=9)
    return fig


@styled
def stiff_spring_figure(m=1.0, x0=1.0, ratio=0.01, dt=1.0 / 60.0, arrival_times=(0.5, 0.2, 0.13),
                        method="semi_implicit_euler"):
    """What a stiff spring costs: the integrator's stability limit and the force spike.

    For each requested arrival time ``T`` the critically damped spring is chosen so that the
    particle, released from rest at ``x0``, settles within ``ratio * |x0|`` of the target 0 at
    exactly ``T`` (its natural frequency is ``g = gT / T`` with ``gT`` the settling time of the
    unit-frequency particle). Left: those particles simulated with ``method`` at step ``dt``
    (markers) against the exact motion (lines). Right: the initial spring force ``k |x0|``
    against ``T``, with the shortest ``T`` that ``method`` can simulate stably at ``dt``.

    Parameters
    ----------
    m : float
        Mass (kg).
    x0 : float
        Initial position (m), released from rest.
    ratio : float
        Band half-width as a fraction of ``|x0|`` (1).
    dt : float
        Simulation step (s).
    arrival_times : sequence of float
        Requested settling times (s), one simulated particle each.
    method : str
        Integrator of :func:`pdlib.simulate`.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = stiff_spring_figure(arrival_times=(0.5,))
    >>> len(fig.axes)
    2
    """
    g_t = time_to_within(ratio, 1.0, 0.0, 1.0, 1.0, 2.0)  # g T for the unit-frequency particle
    limit = stability_limit(method, 1.0)  # largest stable dt * g at critical damping
    t_min = g_t * dt / limit
    fig, (left, right) = new_figure(1, 2, figsize=(9.6, 3.8))
    colors = (COLORS["critical"], COLORS["overdamped"], COLORS["underdamped"], COLORS["accent"])
    t_show = 1.6 * max(arrival_times)
    steps = int(np.ceil(t_show / dt))
    for i, arrival in enumerate(arrival_times):
        g = g_t / arrival
        k, b = m * g * g, 2.0 * m * g
        c = colors[i % len(colors)]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # the unstable run is the point
            run = simulate(m, k, b, x0, 0.0, dt, steps, method=method)
        t_fine = np.linspace(0.0, t_show, 600)
        left.plot(t_fine, response(t_fine, x0, 0.0, m, k, b)[0], color=c, lw=1.5,
                  label=f"T = {arrival:g} s, $h\\,\\omega_0$ = {dt * g:.2f}")
        left.plot(run.t, run.x, "o", color=c, ms=3, mfc="none")
    left.axhspan(-ratio * abs(x0), ratio * abs(x0), color=COLORS["muted"], alpha=0.25, lw=0)
    left.set_ylim(-1.5 * abs(x0), 1.5 * abs(x0))
    label_axes(left, x="time", y="position")
    left.set_title(f"lines: exact; circles: {method.replace('_', ' ')}, h = {dt:.4g} s",
                   fontsize=9)
    left.legend()
    arrivals = np.geomspace(0.02, 2.0, 200)
    right.loglog(arrivals, m * (g_t / arrivals) ** 2 * abs(x0), color=COLORS["critical"], lw=2)
    right.axvspan(arrivals[0], t_min, color=COLORS["underdamped"], alpha=0.2, lw=0)
    right.axvline(t_min, color=COLORS["underdamped"], lw=1.2, ls="--")
    right.annotate(f"unstable for\nh = {dt:.4g} s", (t_min, right.get_ylim()[0]), xytext=(-6, 8),
                   textcoords="offset points", ha="right", fontsize=8, color=COLORS["underdamped"])
    label_axes(right, x="requested arrival time T (s)", y="initial spring force k |x0| (N)")
    right.set_title("force grows as 1/T$^2$", fontsize=9)
    return fig


@styled
def simulated_settling_figure(ratio=0.01, zeta=1.0, method="semi_implicit_euler", n=40001,
                              h_omega_min=0.01, upto=0.999):
    """Settling time of the simulated particle against that of the exact motion, over the step.

    The particle released from rest at 1 (the band is ``ratio`` of the initial distance) is
    simulated with ``method`` at each dimensionless step :math:`h\\omega_0` of a grid of ``n``
    points from ``h_omega_min`` to ``upto`` times the method's stability limit. Left: the
    number of steps after which every sample stays in the band
    (:func:`pdlib.settling.steps_to_settle`, solid) and the exact motion's settling time in
    steps, :math:`T_\\varepsilon / h` (from :func:`pdlib.settling.time_to_within`, dashed),
    with the fewest steps on the grid (dot) and the stability limit (vertical line). Right:
    the same two settling times in units of :math:`1/\\omega_0` (linear axis, cut at three
    times the exact one). Both depend on the step only through :math:`h\\omega_0`, so the
    figure holds for every stiffness and mass.

    Parameters
    ----------
    ratio : float
        Band half-width as a fraction of the initial distance (1).
    zeta : float
        Damping ratio (1).
    method : str
        Integrator of :func:`pdlib.simulate`.
    n : int
        Number of steps :math:`h\\omega_0` on the grid.
    h_omega_min : float
        Smallest step on the grid (rad).
    upto : float
        Largest step on the grid, as a fraction of the stability limit (< 1).

    Returns
    -------
    matplotlib.figure.Figure
        ``fig.axes[0].lines`` are, in order, the simulated count, the exact ``T / h``, the
        fewest-steps dot and the stability limit.

    Examples
    --------
    >>> fig = simulated_settling_figure(n=200)
    >>> [len(ax.lines) for ax in fig.axes]
    [4, 4]
    """
    limit = stability_limit(method, zeta)
    u = np.linspace(h_omega_min, upto * limit, n)
    counts = steps_to_settle(ratio, 1.0, 0.0, 1.0, 1.0, 2.0 * zeta, u, method=method)
    exact = time_to_within(ratio, 1.0, 0.0, 1.0, 1.0, 2.0 * zeta)  # T * omega_0
    best = int(np.argmin(counts))
    fig, (left, right) = new_figure(1, 2, figsize=(9.6, 3.8))
    sim_label = f"simulated ({method.replace('_', ' ')})"
    for ax, scale in ((left, np.ones_like(u)), (right, u)):
        ax.plot(u, counts * scale, color=COLORS["underdamped"], lw=1.5, label=sim_label)
        ax.plot(u, exact / u * scale, color=COLORS["critical"], lw=1.5, ls="--",
                    label="exact motion")
        ax.plot([u[best]], [counts[best] * scale[best]], "o",
                color=COLORS["underdamped"], ms=6,
                label=f"fewest: {counts[best]:.0f} steps at $h\\omega_0$ = {u[best]:.4f}")
        ax.axvline(limit, color=COLORS["muted"], lw=1.2, ls=":",
                   label=f"stability limit {limit:.4f}")
        ax.set_xlim(0.0, 1.02 * limit)
    left.set_yscale("log")
    left.set_ylim(0.5 * counts[best], 2.0 * exact / h_omega_min)
    right.set_ylim(0.0, 3.0 * exact)  # the simulated time leaves the top near the limit
    label_axes(left, right, x="step")
    label_axes(left, y="steps to stay in the band (1)")
    label_axes(right, y="settling time $\\times\\,\\omega_0$ (rad)")
    left.set_title(f"released from rest, band {100 * ratio:g} %, $\\zeta$ = {zeta:g}", fontsize=9)
    right.set_title("the same, in units of $1/\\omega_0$", fontsize=9)
    left.legend(loc="upper center")
    return fig


@styled
def desired_velocity_figure(m=1.0, k=1.0, x0=1.0, v0=0.0, x_d=0.0, v_ds=(0.0, -1.0), t_end=10.0):
    """The paper's Figure 2: a desired-velocity term offsets the resting position.

    The critically damped particle of :math:`m\\ddot x + b(\\dot x - v_d) + k(x - x_d) = 0`
    released from ``(x0, v0)``, once for each ``v_d`` of ``v_ds``: solid black for the first,
    dashed blue for the second (as in the paper). Thin dotted lines mark each resting position
    :func:`pdlib.steady_state`, and an arrow the steady-state error :math:`(b/k)\\,v_d` of the
    second run.

    Parameters
    ----------
    m, k : float
        Mass (kg) and stiffness (N/m); the damping is critical.
    x0, v0 : float
        Initial position (m) and velocity (m/s).
    x_d : float
        Target position (m).
    v_ds : tuple of two floats
        The desired velocities (m/s) of the two runs.
    t_end : float
        Length of the time axis (s).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = desired_velocity_figure()
    >>> len(fig.axes[0].get_lines()) >= 2
    True
    """
    t = np.linspace(0.0, t_end, 600)
    b = critical_damping(m, k)
    fig, ax = new_figure(1, 1, figsize=(6.4, 3.8))
    looks = ((COLORS["critical"], "-"), (COLORS["overdamped"], "--"))
    for (c, ls), v_d in zip(looks, v_ds):
        x, _ = response(t, x0, v0, m, k, b, x_d=x_d, v_d=v_d)
        label = f"target ($x_d$, $v_d$) = ({x_d:g} m, {v_d:g} m/s)"
        ax.plot(t, x, color=c, ls=ls, lw=2, label=label)
        ax.axhline(steady_state(m, k, b, x_d, v_d), color=c, lw=0.8, ls=":")
    rest = steady_state(m, k, b, x_d, v_ds[1])
    t_arrow = 0.85 * t_end
    ax.annotate("", xy=(t_arrow, rest), xytext=(t_arrow, x_d),
                arrowprops=dict(arrowstyle="<->", color=COLORS["underdamped"], lw=1.5))
    ax.annotate(f"steady-state error\n(b/k) $v_d$ = {rest - x_d:g} m",
                (t_arrow, 0.5 * (x_d + rest)),
                xytext=(-8, 0), textcoords="offset points", ha="right", va="center", fontsize=8,
                color=COLORS["underdamped"])
    label_axes(ax, x="time", y="position")
    ax.set_title(f"critically damped, m = {m:g} kg, k = {k:g} N/m, b = {b:g} N s/m", fontsize=9)
    ax.legend()
    return fig


def _ramp_response(t, x0, v0, m, k, b, speed, v_d):
    """Motion under :math:`m\\ddot x + b(\\dot x - v_d) + k(x - s t) = 0`, the target ``s t``.

    The error :math:`e = x - s t` obeys the constant-target equation with target 0 and desired
    velocity :math:`v_d - s`, so the closed form of :func:`pdlib.analytic.response` applies.
    """
    e, de = response(t, x0, v0 - speed, m, k, b, x_d=0.0, v_d=v_d - speed)
    return speed * t + e, speed + de


@styled
def ramp_target_figure(m=1.0, k=4.0, x0=0.0, v0=0.0, speed=1.0, t_end=6.0):
    """The velocity term as feedforward: tracking the moving target :math:`x_d(t) = s\\,t`.

    Critically damped particle, with :math:`v_d = 0` (it lags behind the target by
    :math:`(b/k)\\,s`) and with :math:`v_d = s`, the target's own velocity (no lag). Left:
    positions; right: the tracking error :math:`x - x_d(t)`.

    Parameters
    ----------
    m, k : float
        Mass (kg) and stiffness (N/m); the damping is critical.
    x0, v0 : float
        Initial position (m) and velocity (m/s).
    speed : float
        Speed of the target (m/s).
    t_end : float
        Length of the time axis (s).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = ramp_target_figure()
    >>> len(fig.axes)
    2
    """
    t = np.linspace(0.0, t_end, 600)
    b = critical_damping(m, k)
    fig, (left, right) = new_figure(1, 2, figsize=(9.6, 3.6))
    left.plot(t, speed * t, color=COLORS["muted"], lw=3, alpha=0.7, label="target $x_d(t) = s\\,t$")
    looks = ((0.0, COLORS["critical"], "-", "$v_d$ = 0"),
             (speed, COLORS["overdamped"], "--", f"$v_d$ = s = {speed:g} m/s"))
    for v_d, c, ls, label in looks:
        x, _ = _ramp_response(t, x0, v0, m, k, b, speed, v_d)
        left.plot(t, x, color=c, ls=ls, lw=2, label=label)
        right.plot(t, x - speed * t, color=c, ls=ls, lw=2, label=label)
    right.axhline(-b * speed / k, color=COLORS["critical"], lw=0.8, ls=":")
    right.annotate(f"lag (b/k) s = {b * speed / k:g} m", (t_end, -b * speed / k), xytext=(-4, 5),
                   textcoords="offset points", ha="right", fontsize=8)
    right.axhline(0.0, color="0.5", lw=0.8, ls="--")
    label_axes(left, y="position")
    label_axes(right, y="tracking error x - x_d(t) (m)")
    label_axes(left, right, x="time")
    left.set_title(f"critically damped, m = {m:g} kg, k = {k:g} N/m", fontsize=9)
    right.set_title("the velocity term removes the lag", fontsize=9)
    left.legend()
    right.legend()
    return fig


__all__ = [
    "target_offset_figure",
    "log_distance_figure",
    "settling_gains_map",
    "settling_states_map",
    "stiff_spring_figure",
    "simulated_settling_figure",
    "desired_velocity_figure",
    "ramp_target_figure",
]
