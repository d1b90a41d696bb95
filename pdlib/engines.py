"""The springs of game engines: SmoothDamp and the frame-rate-independent lerp.

The smoothing function most game engines ship (Unity's ``Mathf.SmoothDamp``, from Lowe's chapter
in *Game Programming Gems 4*, and its ports) is the critically damped particle of this course
with unit mass, :math:`\\omega = 2/T_s` for the *smooth time* :math:`T_s`, stiffness
:math:`k = \\omega^2` and damping :math:`b = 2\\omega`. In error coordinates
:math:`e = x - g` one call computes

.. math::

    \\tau = (v + \\omega e)\\,\\Delta t, \\qquad
    e' = (e + \\tau)\\,E, \\qquad v' = (v - \\omega\\tau)\\,E,

which is the exact step of :func:`pdlib.steps.exact_step` when :math:`E = e^{-\\omega\\Delta t}`.
The engine replaces the exponential by the rational :func:`rational_decay`, clamps the distance
to the target to ``max_speed * smooth_time``, and, when a step would carry the particle past its
target, puts it on the target with zero velocity (the *overshoot guard*).

:func:`smooth_damp` is one call, step for step as published, elementwise over arrays (as the
engine's scalar version is per component). :func:`smooth_damp_run` repeats it over a target that
may move, optionally with the exact exponential or without the guard, which is how the course
takes the published algorithm apart; :func:`guard_frames` lists the frames of a run at which the
guard acted. :func:`ramp_lag` is the distance by which the particle trails a target moving at
constant speed, in continuous time and per frame. :func:`exp_lerp` is the first-order smoothing
``lerp(x, g, 1 - exp(-rate dt))`` and :func:`euler_lerp_rate_limit` the largest rate its explicit
Euler form ``lerp(x, g, rate dt)`` tolerates. :func:`smooth_time_for_deadline` inverts the
settling time of :mod:`pdlib.settling`.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import elementwise
from scipy.special import lambertw

from . import _validate
from .settling import time_to_within

#: The floor the engine puts under ``smooth_time`` (s), so that ``omega = 2 / smooth_time`` stays
#: finite.
MIN_SMOOTH_TIME = 1e-4

#: Coefficients of the rational decay ``1 / (1 + x + 0.48 x^2 + 0.235 x^3)``, lowest power first.
RATIONAL_COEFFICIENTS = (1.0, 1.0, 0.48, 0.235)

#: The decays :func:`smooth_damp_run` can use: the engine's rational one and the exact exponential.
DECAYS = ("rational", "exact")

#: What :func:`euler_lerp_rate_limit` can return: the largest stable or monotone rate.
LERP_LIMITS = ("stable", "monotone")

#: Points of the grid of smooth times scanned by :func:`smooth_time_for_deadline` with a nonzero
#: initial velocity, before the last crossing is refined by a root solve.
_DEADLINE_GRID = 4001


def rational_decay(x):
    """The engine's stand-in for :math:`e^{-x}`: :math:`1/(1 + x + 0.48x^2 + 0.235x^3)`.

    Parameters
    ----------
    x : array_like
        The decay exponent ``omega * dt``, >= 0.

    Returns
    -------
    ndarray or float
        The rational decay factor, in (0, 1].

    Raises
    ------
    ValueError
        For a negative, NaN or infinite ``x``.

    Examples
    --------
    >>> rational_decay(0.0)
    1.0
    >>> round(rational_decay(1.0), 6)
    0.368324
    """
    x = _validate.nonnegative("x", x)
    return _validate.unwrap(_rational_decay(x))


def _rational_decay(x):
    c0, c1, c2, c3 = RATIONAL_COEFFICIENTS
    return 1.0 / (c0 + x * (c1 + x * (c2 + x * c3)))


def _max_speed(max_speed) -> np.ndarray:
    """``max_speed`` as a float array: >= 0, and +inf allowed (the engine's default)."""
    try:
        arr = np.asarray(max_speed, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"max_speed must be a real number >= 0 (inf allowed), got "
                         f"{max_speed!r}") from exc
    if np.isnan(arr).any() or (arr < 0).any():
        bad = np.isnan(arr) | (arr < 0)
        raise ValueError(f"max_speed must be >= 0 (inf allowed), got "
                         f"{_validate.describe(arr, bad)}")
    return arr


def _step(current, target, velocity, smooth_time, dt, max_speed, decay, guard):
    """One SmoothDamp call on validated, broadcast float arrays."""
    smooth_time = np.maximum(MIN_SMOOTH_TIME, smooth_time)
    omega = 2.0 / smooth_time
    x = omega * dt
    factor = _rational_decay(x) if decay == "rational" else np.exp(-x)
    change = current - target
    original_to = target
    max_change = max_speed * smooth_time
    change = np.clip(change, -max_change, max_change)
    target = current - change
    temp = (velocity + omega * change) * dt
    new_velocity = (velocity - omega * temp) * factor
    output = target + (change + temp) * factor
    if guard:
        past = (original_to - current > 0.0) == (output > original_to)
        output = np.where(past, original_to, output)
        new_velocity = np.where(past, (output - original_to) / dt, new_velocity)
    return output, new_velocity


def smooth_damp(current, target, velocity, smooth_time, dt, max_speed=np.inf):
    """One call of the engine's SmoothDamp, step for step as published (elementwise).

    With ``omega = 2 / max(1e-4, smooth_time)`` and ``x = omega * dt``: the distance to the
    target is clamped to ``max_speed * smooth_time``, the critically damped step of unit mass,
    stiffness ``omega**2`` and damping ``2 omega`` is taken with ``exp(-x)`` replaced by
    :func:`rational_decay`, and a result on the far side of the target is replaced by the target
    itself with zero velocity. Every argument broadcasts elementwise, as the engine's scalar
    function applies to each component (not the vector version, which clamps the vector's
    length); the arithmetic is float64.

    Parameters
    ----------
    current, target, velocity : array_like
        Position, target position and velocity before the call.
    smooth_time : array_like
        The smooth time (s), >= 0; values below :data:`MIN_SMOOTH_TIME` count as that floor.
    dt : array_like
        The frame's time step (s), > 0.
    max_speed : array_like, optional
        Largest speed the clamp allows (>= 0, default ``inf``: no clamp).

    Returns
    -------
    position, velocity : ndarray or float
        The state after the call.

    Raises
    ------
    ValueError
        For a non-positive ``dt``, a negative ``smooth_time`` or ``max_speed``, NaN or infinite
        values (``max_speed`` may be ``inf``), or shapes that do not broadcast.

    Examples
    --------
    From rest one unit away, with the default smooth time of 0.3 s and a 60 Hz frame:

    >>> x, v = smooth_damp(0.0, 1.0, 0.0, 0.3, 1 / 60)
    >>> round(x, 6), round(v, 6)
    (0.005592, 0.662939)
    """
    args = _validated(current, target, velocity, smooth_time, dt, max_speed)
    x, v = _step(*args, decay="rational", guard=True)
    return _validate.unwrap(x), _validate.unwrap(v)


def _validated(current, target, velocity, smooth_time, dt, max_speed):
    current = _validate.real_array("current", current)
    target = _validate.real_array("target", target)
    velocity = _validate.real_array("velocity", velocity)
    smooth_time = _validate.nonnegative("smooth_time", smooth_time)
    dt = _validate.positive("dt", dt)
    max_speed = _max_speed(max_speed)
    return _validate.broadcast(current=current, target=target, velocity=velocity,
                               smooth_time=smooth_time, dt=dt, max_speed=max_speed)


def smooth_damp_run(current, velocity, targets, smooth_time, dt, max_speed=np.inf, *,
                    decay="rational", guard=True):
    """Call SmoothDamp once per frame, towards a target that may move.

    Frame ``n`` (from 1) calls :func:`smooth_damp` with the state of frame ``n - 1`` and the
    target ``targets[n - 1]``, the target as the engine sees it at that frame.

    Parameters
    ----------
    current, velocity : array_like
        Position and velocity at frame 0.
    targets : array_like
        One target per frame, along the first axis (at least one frame); the remaining axes
        broadcast with ``current`` and ``velocity``.
    smooth_time, dt, max_speed : array_like
        As in :func:`smooth_damp`, the same for every frame.
    decay : {'rational', 'exact'}, optional
        The engine's rational decay (default) or the exact exponential ``exp(-omega dt)``.
    guard : bool, optional
        Whether the overshoot guard acts (default True, as published).

    Returns
    -------
    positions, velocities : ndarray
        The state at frames 0 to ``len(targets)``, along the first axis.

    Raises
    ------
    ValueError
        As :func:`smooth_damp`, for ``targets`` with no frame, an unknown ``decay``, or a
        ``guard`` that is not a bool.

    Examples
    --------
    With the exact exponential and no guard, a run is the exact critically damped step:

    >>> x, v = smooth_damp_run(0.0, 0.0, [1.0, 1.0], 0.3, 0.1, decay="exact", guard=False)
    >>> x.shape
    (3,)
    """
    decay = _validate.one_of("decay", decay, DECAYS)
    if not isinstance(guard, (bool, np.bool_)):
        raise ValueError(f"guard must be True or False, got {guard!r}")
    targets = _validate.real_array("targets", targets)
    if targets.ndim == 0 or targets.shape[0] == 0:
        raise ValueError("targets must hold one target per frame along its first axis, "
                         f"at least one; got shape {targets.shape}")
    cur, tgt, vel, st, h, ms = _validated(current, targets[0], velocity, smooth_time, dt,
                                          max_speed)
    xs, vs = [cur], [vel]
    for g in targets:
        cur, vel = _step(cur, np.broadcast_to(g, cur.shape), vel, st, h, ms, decay, bool(guard))
        xs.append(cur)
        vs.append(vel)
    return np.stack(xs), np.stack(vs)


def guard_frames(positions, velocities, targets, smooth_time, dt, max_speed=np.inf, *,
                 decay="rational"):
    """The frames of a run of :func:`smooth_damp_run` at which the overshoot guard acted.

    Frame ``n`` (from 1) is listed when the step from the run's state at frame ``n - 1``,
    taken again with the guard off, does not land on the run's state at frame ``n``: the guard
    changed that step (it put the particle on its target with zero velocity). A step for
    which the guard's test holds but whose result it leaves as it was (at rest on the target)
    is not listed.

    Parameters
    ----------
    positions, velocities : array_like
        The states at frames 0 to N (N >= 1) along the first axis, as :func:`smooth_damp_run`
        returns them; of one shape.
    targets : array_like
        The target of each of the N steps along the first axis, or one target for all of them.
    smooth_time, dt, max_speed : array_like
        As in :func:`smooth_damp_run`.
    decay : {'rational', 'exact'}, optional
        The decay the run used (default the engine's rational one).

    Returns
    -------
    list of int
        The frames, in increasing order; for states with more axes, a frame is listed when
        the guard changed any component.

    Raises
    ------
    ValueError
        For ``positions`` and ``velocities`` of other shapes or with fewer than two frames,
        ``targets`` of another number of frames, an unknown ``decay``, or arguments that
        :func:`smooth_damp` refuses.

    Examples
    --------
    Thrown at the target fast enough to cross it in one frame, the guard stops it on frame 1:

    >>> x, v = smooth_damp_run(0.0, 50.0, [1.0] * 3, 0.3, 1 / 30)
    >>> guard_frames(x, v, 1.0, 0.3, 1 / 30)
    [1]
    """
    decay = _validate.one_of("decay", decay, DECAYS)
    xs = _validate.real_array("positions", positions)
    vs = _validate.real_array("velocities", velocities)
    if xs.shape != vs.shape or xs.ndim == 0 or xs.shape[0] < 2:
        raise ValueError("positions and velocities must be the states of a run at frames 0 to N "
                         f"(N >= 1) along the first axis, of one shape; got shapes {xs.shape} "
                         f"and {vs.shape}")
    steps = xs.shape[0] - 1
    targets = _validate.real_array("targets", targets)
    if targets.ndim == 0:
        targets = np.broadcast_to(targets, (steps,))
    elif targets.shape[0] != steps:
        raise ValueError(f"targets must hold one target per step ({steps}, one fewer than the "
                         f"frames of positions) or be one number; got shape {targets.shape}")
    frames = []
    for n in range(steps):
        cur, tgt, vel, st, h, ms = _validated(xs[n], targets[n], vs[n], smooth_time, dt,
                                              max_speed)
        x, v = _step(cur, tgt, vel, st, h, ms, decay, False)
        if np.any(x != xs[n + 1]) or np.any(v != vs[n + 1]):
            frames.append(n + 1)
    return frames


def ramp_lag(speed, smooth_time, dt=0.0, decay="exact"):
    """How far the particle trails a target that moves at constant speed, once steady.

    In continuous time the lag of the critically damped particle behind a ramp is
    ``speed * b / k = speed * smooth_time`` (the ramp lag of the tracking chapter). Per frame,
    measured against the target of that frame, the steady state of the step
    :math:`e' = (e + \\tau)E,\\ v' = (v - \\omega\\tau)E` gives

    .. math:: L = \\frac{s\\,\\Delta t\\,E\\,(1 + \\omega\\Delta t - E)}{(1 - E)^2},

    with :math:`E` the decay of one frame: ``exp(-omega dt)`` or :func:`rational_decay`.
    For the exponential it is :math:`s\\,(T_s - \\Delta t/2)` up to a term of order
    :math:`\\omega^2\\Delta t^3`. The clamp is assumed not to act.

    Parameters
    ----------
    speed : array_like
        The target's speed (any sign; the lag has its sign).
    smooth_time : array_like
        The smooth time (s), > 0.
    dt : array_like, optional
        The frame's time step (s), >= 0; 0 (default) gives the continuous-time lag.
    decay : {'exact', 'rational'}, optional
        The decay of one frame (ignored when ``dt == 0``).

    Returns
    -------
    ndarray or float
        The lag, in units of length (target minus position).

    Raises
    ------
    ValueError
        For a non-positive ``smooth_time``, a negative ``dt``, NaN or infinite values, shapes
        that do not broadcast, or an unknown ``decay``.

    Examples
    --------
    >>> ramp_lag(2.0, 0.3)
    0.6
    >>> round(ramp_lag(2.0, 0.3, 1 / 60), 4)
    0.5833
    """
    speed = _validate.real_array("speed", speed)
    smooth_time = _validate.positive("smooth_time", smooth_time)
    dt = _validate.nonnegative("dt", dt)
    decay = _validate.one_of("decay", decay, DECAYS)
    speed, smooth_time, dt = _validate.broadcast(speed=speed, smooth_time=smooth_time, dt=dt)
    omega = 2.0 / smooth_time
    x = omega * dt
    factor = _rational_decay(x) if decay == "rational" else np.exp(-x)
    with np.errstate(divide="ignore", invalid="ignore"):
        framed = speed * dt * factor * (1.0 + x - factor) / (1.0 - factor) ** 2
    return _validate.unwrap(np.where(dt > 0, framed, speed * smooth_time))


def exp_lerp(x, g, rate, dt):
    """The frame-rate-independent lerp: ``x + (g - x) * (1 - exp(-rate * dt))``.

    The exact step over ``dt`` of the first-order smoothing :math:`\\dot x = \\lambda (g - x)`
    with the target held over the step, so that two steps of ``dt`` equal one of ``2 dt``.
    For a half-life :math:`h` (the time to halve the distance) the rate is
    :math:`\\lambda = \\ln 2 / h`.

    Parameters
    ----------
    x, g : array_like
        Current value and target.
    rate : array_like
        The rate :math:`\\lambda` (1/s), >= 0.
    dt : array_like
        The time step (s), > 0.

    Returns
    -------
    ndarray or float
        The value after the step.

    Raises
    ------
    ValueError
        For a negative ``rate``, a non-positive ``dt``, NaN or infinite values, or shapes that
        do not broadcast.

    Examples
    --------
    >>> exp_lerp(0.0, 1.0, np.log(2.0) / 0.5, 0.5)  # one half-life: half the way
    0.5
    """
    x = _validate.real_array("x", x)
    g = _validate.real_array("g", g)
    rate = _validate.nonnegative("rate", rate)
    dt = _validate.positive("dt", dt)
    x, g, rate, dt = _validate.broadcast(x=x, g=g, rate=rate, dt=dt)
    return _validate.unwrap(x + (g - x) * -np.expm1(-rate * dt))


def euler_lerp_rate_limit(dt, kind="stable"):
    """The largest rate the explicit Euler lerp ``lerp(x, g, rate * dt)`` tolerates.

    One step multiplies the distance to the target by :math:`1 - \\lambda\\Delta t`. The distance
    shrinks without changing sign (a monotone approach) while :math:`\\lambda\\Delta t \\le 1`,
    and shrinks at all (stability) while :math:`|1 - \\lambda\\Delta t| < 1`, that is
    :math:`\\lambda\\Delta t < 2`.

    Parameters
    ----------
    dt : array_like
        The time step (s), > 0.
    kind : {'stable', 'monotone'}, optional
        Which limit: ``2 / dt`` (the supremum of stable rates, itself not stable) or
        ``1 / dt`` (the largest monotone rate).

    Returns
    -------
    ndarray or float
        The rate limit (1/s).

    Raises
    ------
    ValueError
        For a non-positive, NaN or infinite ``dt``, or an unknown ``kind``.

    Examples
    --------
    >>> euler_lerp_rate_limit(1 / 60), euler_lerp_rate_limit(1 / 60, "monotone")
    (120.0, 60.0)
    """
    dt = _validate.positive("dt", dt)
    kind = _validate.one_of("kind", kind, LERP_LIMITS)
    return _validate.unwrap((2.0 if kind == "stable" else 1.0) / dt)


def smooth_time_for_deadline(T, eps, v0=0.0):
    """The smooth time after which the particle stays within ``eps`` of its target from ``T`` on.

    The particle starts at distance 1 from its target with velocity ``v0`` towards it (a
    negative ``v0`` moves away). Its settling time is :func:`pdlib.settling.time_to_within` of
    the particle with ``m = 1``, ``k = omega**2``, ``b = 2 omega``, ``omega = 2 / smooth_time``.

    - From rest (``v0 == 0``) the settling time is proportional to the smooth time,
      :math:`T_\\varepsilon = u_\\varepsilon\\,T_s / 2` with :math:`u_\\varepsilon` the settling
      time at :math:`\\omega = 1`, so :math:`T_s = 2T/u_\\varepsilon`; it is exact and
      vectorized.
    - With a velocity it is no longer proportional (the initial velocity is measured in units of
      :math:`\\omega` times the distance), and a throw at the target can overshoot by more than
      ``eps`` for soft springs. The answer is then the largest smooth time whose settling time
      is at most ``T`` (the softest spring that meets the deadline): settling times on a
      geometric grid of smooth times bracket the last crossing of ``T``, which a vectorized
      bracketing root solve (:func:`scipy.optimize.elementwise.find_root`) refines. Beyond the
      grid's end, ``max(2 T / min(1, ln(1 / eps)), 2 c / v0)`` with ``c`` the throw
      ``v0 / omega`` whose overshoot equals ``eps``, every settling time exceeds ``T``, so no
      later crossing is missed; one narrower than the grid's spacing could be.

    Parameters
    ----------
    T : array_like
        The deadline (s), > 0.
    eps : array_like
        Half-width of the band, as a fraction of the initial distance: 0 < eps < 1.
    v0 : array_like, optional
        Initial velocity towards the target, in distances per second (default 0).

    Returns
    -------
    ndarray or float
        The smooth time (s).

    Raises
    ------
    ValueError
        For a non-positive ``T``, ``eps`` outside (0, 1), NaN or infinite values, or shapes
        that do not broadcast.

    Examples
    --------
    Within 1 % after one second: the smooth time is a third of a second or so, not one second.

    >>> round(smooth_time_for_deadline(1.0, 0.01), 4)
    0.3013
    """
    T = _validate.positive("T", T)
    eps = _validate.positive("eps", eps)
    if (eps >= 1).any():
        raise ValueError(f"eps must be < 1 (a fraction of the initial distance), got "
                         f"{_validate.describe(eps, eps >= 1)}")
    v0 = _validate.real_array("v0", v0)
    T, eps, v0 = _validate.broadcast(T=T, eps=eps, v0=v0)
    u = time_to_within(eps, 1.0, 0.0, 1.0, 1.0, 2.0)  # settling time at omega = 1, from rest
    out = np.array(2.0 * T / u, dtype=float)
    moving = v0 != 0
    if moving.any():
        out[moving] = _with_velocity(T[moving], eps[moving], v0[moving])
    return _validate.unwrap(out)


def _settling(smooth_time, eps, v0):
    """Settling time of the SmoothDamp particle (distance 1, velocity v0 towards the target)."""
    omega = 2.0 / np.asarray(smooth_time, dtype=float)
    return time_to_within(eps, 1.0, -v0, 1.0, omega**2, 2.0 * omega)


def _deadline_crossing(smooth_time, eps, v0, T):
    """Zero where the settling time of the smooth time ``smooth_time`` equals ``T``."""
    return _settling(smooth_time, eps, v0) - T


def _with_velocity(T, eps, v0):
    """:func:`smooth_time_for_deadline` on flat arrays with ``v0 != 0``, all at once."""
    top = 2.0 * T / np.minimum(1.0, -np.log(eps))  # u >= ln(1 / eps) until a throw turns back
    # a throw c = v0 / omega > 1 crosses and turns back (c - 1) e^{-c/(c-1)} beyond the target;
    # above the c where that equals eps (c - 1 = 1 / W_0(1 / (e eps))) the turn, at
    # omega t = c / (c - 1) > 1, leaves the band, so the settling time exceeds smooth_time / 2
    c = 1.0 + 1.0 / lambertw(1.0 / (np.e * eps)).real
    top = 1.01 * np.where(v0 > 0, np.maximum(top, 2.0 * c / np.where(v0 > 0, v0, 1.0)), top)
    grid = top[:, None] * np.geomspace(1e-9, 1.0, _DEADLINE_GRID)
    meets = _settling(grid, eps[:, None], v0[:, None]) <= T[:, None]
    if not meets.any(axis=1).all() or meets[:, -1].any():  # pragma: no cover - see the bounds
        raise RuntimeError("smooth_time_for_deadline: the grid does not bracket the answer")
    last = meets.shape[1] - 1 - np.argmax(meets[:, ::-1], axis=1)
    rows = np.arange(T.size)
    res = elementwise.find_root(_deadline_crossing, (grid[rows, last], grid[rows, last + 1]),
                                args=(eps, v0, T))
    if not np.all(res.success):  # pragma: no cover - a valid bracket always converges
        raise RuntimeError("smooth_time_for_deadline: the root solve did not converge")
    return res.x


__all__ = ["MIN_SMOOTH_TIME", "RATIONAL_COEFFICIENTS", "DECAYS", "LERP_LIMITS", "rational_decay",
           "smooth_damp", "smooth_damp_run", "guard_frames", "ramp_lag", "exp_lerp",
           "euler_lerp_rate_limit", "smooth_time_for_deadline"]
