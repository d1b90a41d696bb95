"""Measures of a tracked run: its lag behind the reference, its RMS and its largest error.

Every mean is a time average over a window of the integration grid by the trapezoid rule
(:func:`scipy.integrate.trapezoid`). Each public function validates its arguments and calls
its ``*_unchecked`` kernel, which :func:`pdlib.tracking.stiffness_sweep` calls directly.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import trapezoid
from scipy.optimize import minimize_scalar

from .. import _validate
from .reference import SPAN_RTOL
from .simulation import Tracking

#: Shifts of the coarse search of :func:`lag`, by default.
LAG_GRID = 201


def _check_tracking(tracking):
    if not isinstance(tracking, Tracking):
        raise ValueError(
            f"tracking must be a pdlib.tracking.Tracking, got {type(tracking).__name__}"
        )


def _bounds(start, stop):
    """``start`` and ``stop`` as floats, or ``None`` where not given."""
    return tuple(
        None if value is None else _validate.real_scalar(name, value)
        for name, value in (("start", start), ("stop", stop))
    )


def _window(t, start, stop, lo, hi):
    """The grid times in ``[start, stop]``, which must lie within ``[lo, hi]``.

    ``start`` and ``stop`` are floats, or ``None`` for ``lo`` and ``hi``.
    """
    start = lo if start is None else start
    stop = hi if stop is None else stop
    slack = SPAN_RTOL * max(hi - lo, 1.0)
    if start < lo - slack or stop > hi + slack:
        raise ValueError(
            f"start and stop must lie within [{lo!r}, {hi!r}] s; got start = {start!r}, "
            f"stop = {stop!r}"
        )
    sel = (t >= start - slack) & (t <= stop + slack)
    if start >= stop or np.count_nonzero(sel) < 3:
        raise ValueError(
            f"the window [start, stop] = [{start!r}, {stop!r}] s must hold at least 3 grid times"
        )
    return sel


def _run_window(tracking, start, stop):
    return _window(tracking.t, start, stop, float(tracking.t[0]), float(tracking.t[-1]))


def _time_average(values, t):
    """Time average of ``values`` (time first) over the uniform grid ``t`` (trapezoid rule).

    The spacing cancels: the trapezoid sum at unit spacing over the ``t.size - 1`` intervals.
    Exact for a sinusoid sampled over whole periods, so that the lag of a sinusoid is its phase
    delay with no bias from the ends of the window.
    """
    return trapezoid(values, axis=0) / (t.size - 1)


def rms_error(tracking, start=None, stop=None):
    """Root-mean-square tracking error ``x - x_ref`` over the grid times in ``[start, stop]``.

    The mean is the time average over the window (trapezoid rule on the integration grid).

    Parameters
    ----------
    tracking : Tracking
        A result of :func:`pdlib.tracking.track`.
    start, stop : float, optional
        Window (s); default the whole run. Use ``start`` to leave out an initial transient.

    Returns
    -------
    float or ndarray
        One value per simulated particle (the batch shape).

    Examples
    --------
    >>> from pdlib.tracking import ReferenceMotion, track
    >>> ref = ReferenceMotion([0.0, 1.0], [0.0, 1.0])
    >>> run = track(ref, 1.0, 100.0, 20.0, 0.001, 0.001, feedforward="acceleration")
    >>> bool(rms_error(run) < 1e-3)
    True
    """
    _check_tracking(tracking)
    return rms_error_unchecked(tracking, *_bounds(start, stop))


def rms_error_unchecked(tracking, start, stop):
    """:func:`rms_error`; arguments are trusted: validated by the caller (floats or ``None``)."""
    sel = _run_window(tracking, start, stop)
    return _validate.unwrap(np.sqrt(_time_average(tracking.error[sel] ** 2, tracking.t[sel])))


def max_error(tracking, start=None, stop=None):
    """Largest absolute tracking error over the grid times in ``[start, stop]``.

    Parameters and returns as for :func:`rms_error`.

    Examples
    --------
    >>> from pdlib.tracking import ReferenceMotion, track
    >>> ref = ReferenceMotion([0.0, 1.0], [0.0, 1.0])
    >>> run = track(ref, 1.0, 100.0, 20.0, 0.001, 0.01)
    >>> bool(max_error(run) >= rms_error(run))
    True
    """
    _check_tracking(tracking)
    return max_error_unchecked(tracking, *_bounds(start, stop))


def max_error_unchecked(tracking, start, stop):
    """:func:`max_error`; arguments are trusted: validated by the caller (floats or ``None``)."""
    sel = _run_window(tracking, start, stop)
    return _validate.unwrap(np.max(np.abs(tracking.error[sel]), axis=0))


def lag(tracking, max_lag=None, start=None, stop=None, grid=LAG_GRID):
    """The time shift that best aligns the simulated motion with the reference (s).

    Minimises the time average (trapezoid rule) of :math:`(x(t) - r(t - \\tau))^2` over the grid
    times ``t`` in ``[start, stop]`` and shifts :math:`|\\tau| \\le` ``max_lag``: first on a grid
    of ``grid`` shifts, then by bounded Brent minimisation between the neighbours of the best
    one. Positive when the particle trails the reference, negative when it leads.

    Parameters
    ----------
    tracking : Tracking
        A result of :func:`pdlib.tracking.track`.
    max_lag : float, optional
        Largest shift tried (s), > 0; default a tenth of the run. Keep it below half the period
        of a periodic reference, whose shifts by one period align it equally well.
    start, stop : float, optional
        Window (s). The shifted reference must stay within the keyframes, so the window must
        lie within ``[reference.start + max_lag, reference.end - max_lag]``; that interval,
        cut to the run, is the default.
    grid : int, optional
        Number of shifts of the coarse search (>= 3, default 201).

    Returns
    -------
    float or ndarray
        One lag per simulated particle (the batch shape).

    Examples
    --------
    A critically damped controller without feedforward trailing a unit-frequency swing, against
    the prediction of :func:`pdlib.tracking.frequency_lag` (two whole periods in the window):

    >>> import numpy as np
    >>> from pdlib.tracking import ReferenceMotion, frequency_lag, track
    >>> keys = np.linspace(0.0, 4 * np.pi, 65)
    >>> run = track(ReferenceMotion(keys, np.sin(keys)), 1.0, 100.0, 20.0, 0.002, 0.002,
    ...             method="exact")
    >>> measured = lag(run, max_lag=1.0, start=np.pi, stop=3 * np.pi)
    >>> bool(abs(measured - frequency_lag(1.0, 100.0, 20.0, 1.0, sample_dt=0.002)) < 1e-4)
    True
    """
    _check_tracking(tracking)
    if max_lag is not None:
        max_lag = _validate.positive_scalar("max_lag", max_lag)
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 3:
        raise ValueError(f"grid must be an integer >= 3, got {grid!r}")
    return lag_unchecked(tracking, max_lag, *_bounds(start, stop), int(grid))


def lag_unchecked(tracking, max_lag, start, stop, grid):
    """:func:`lag`; arguments are trusted: validated by the caller.

    ``max_lag``, ``start`` and ``stop`` are floats or ``None`` (the defaults of :func:`lag`),
    ``grid`` an int >= 3.
    """
    t, ref = tracking.t, tracking.reference
    if max_lag is None:
        max_lag = 0.1 * float(t[-1] - t[0])
    lo, hi = ref.start + max_lag, min(ref.end - max_lag, float(t[-1]))
    if lo >= hi:
        raise ValueError(
            f"max_lag = {max_lag!r} s leaves no window: the shifted reference must stay within "
            f"the keyframes [{ref.start!r}, {ref.end!r}] s"
        )
    sel = _window(t, start, stop, lo, hi)
    ts = t[sel]
    xs = tracking.x[sel]
    batch = xs.shape[1:]
    xs = xs.reshape(ts.size, -1)
    n_values = int(np.prod(ref.value_shape, dtype=int))
    column = np.broadcast_to(np.arange(n_values).reshape(ref.value_shape), batch).reshape(-1)

    def shifted(tau):
        times = np.clip(ts - tau, ref.start, ref.end)
        return ref.derivative_unchecked(times, 0).reshape(ts.size, n_values)

    taus = np.linspace(-max_lag, max_lag, grid)
    cost = np.empty((taus.size, xs.shape[1]))
    for i, tau in enumerate(taus):
        cost[i] = _time_average((xs - shifted(tau)[:, column]) ** 2, ts)
    best = np.argmin(cost, axis=0)
    out = np.empty(xs.shape[1])
    for n, i in enumerate(best):
        a, c = taus[max(i - 1, 0)], taus[min(i + 1, taus.size - 1)]

        def cost_n(tau, n=n):
            return _time_average((xs[:, n] - shifted(tau)[:, column[n]]) ** 2, ts)

        res = minimize_scalar(
            cost_n, bounds=(a, c), method="bounded", options={"xatol": 1e-10 * max(max_lag, 1e-3)}
        )
        out[n] = res.x if res.fun <= cost[i, n] else taus[i]
    return _validate.unwrap(out.reshape(batch))


__all__ = [
    "LAG_GRID",
    "rms_error",
    "max_error",
    "lag",
    "rms_error_unchecked",
    "max_error_unchecked",
    "lag_unchecked",
]
