"""The three control laws over a range of stiffnesses: track each, measure each."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import _validate
from ..model import critical_damping_unchecked
from ..steps import check_method
from .metrics import LAG_GRID, lag_unchecked, max_error_unchecked, rms_error_unchecked
from .reference import check_reference
from .simulation import FEEDFORWARD, SAMPLE_AT, check_hold, track_unchecked


class StiffnessSweep(NamedTuple):
    """Result of :func:`stiffness_sweep`.

    ``lag``, ``rms`` and ``max`` map each feedforward mode to an array of shape
    ``(len(k), *value_shape)``; the other fields record the run's settings.
    """

    k: np.ndarray
    b: np.ndarray
    m: float
    zeta: float
    sample_dt: float
    sample_at: str
    lag: dict
    rms: dict
    max: dict


def stiffness_sweep(
    reference,
    m,
    stiffnesses,
    dt,
    sample_dt,
    zeta=1.0,
    feedforward=FEEDFORWARD,
    method="exact",
    sample_at="end",
    max_lag=None,
    start=None,
    stop=None,
):
    """Lag, RMS and maximum error of each feedforward mode for a range of stiffnesses.

    Every stiffness gets the damping ``b = zeta * 2 sqrt(k m)`` (critical by default); all of
    them are tracked in one batched run per mode (as :func:`pdlib.tracking.track` tracks), and
    measured as :func:`pdlib.tracking.lag`, :func:`pdlib.tracking.rms_error` and
    :func:`pdlib.tracking.max_error` measure, over the same window.

    Parameters
    ----------
    reference : ReferenceMotion
    m : float
        Mass (kg), > 0.
    stiffnesses : array_like, shape (n,)
        Stiffnesses (N/m), > 0.
    dt, sample_dt : float
        As in :func:`pdlib.tracking.track`.
    zeta : float, optional
        Damping ratio, >= 0 (default 1).
    feedforward : sequence of str, optional
        Modes to run (default all three).
    method, sample_at : str, optional
        As in :func:`pdlib.tracking.track`; ``method`` defaults to ``'exact'``.
    max_lag, start, stop : float, optional
        As in :func:`pdlib.tracking.lag`; ``start`` and ``stop`` also bound the error window.

    Returns
    -------
    StiffnessSweep

    Examples
    --------
    >>> import numpy as np
    >>> from pdlib.tracking import ReferenceMotion
    >>> ref = ReferenceMotion(np.linspace(0, 3, 13), np.sin(np.linspace(0, 3, 13)))
    >>> s = stiffness_sweep(ref, 1.0, [50.0, 200.0], 0.005, 0.02, max_lag=0.5, start=1.0)
    >>> bool(np.all(s.lag["none"] > s.lag["velocity"]))
    True
    """
    m = _validate.positive_scalar("m", m)
    k = _validate.positive("stiffnesses", stiffnesses)
    if k.ndim != 1 or k.size < 1:
        raise ValueError(
            f"stiffnesses must be a 1-D array of at least one value, got shape {k.shape}"
        )
    zeta = _validate.nonnegative_scalar("zeta", zeta)
    modes = (feedforward,) if isinstance(feedforward, str) else tuple(feedforward)
    if not modes:
        raise ValueError("feedforward must name at least one mode")
    for mode in modes:
        _validate.one_of("feedforward", mode, FEEDFORWARD, quote=True)
    check_reference(reference)
    sample_at = _validate.one_of("sample_at", sample_at, SAMPLE_AT, quote=True)
    method = check_method(method)
    dt = _validate.time_step(dt)
    sample_dt = _validate.positive_scalar("sample_dt", sample_dt)
    check_hold(reference, dt, sample_dt)
    if max_lag is not None:
        max_lag = _validate.positive_scalar("max_lag", max_lag)
    start = None if start is None else _validate.real_scalar("start", start)
    stop = None if stop is None else _validate.real_scalar("stop", stop)

    b = zeta * critical_damping_unchecked(m, k)
    kk = k.reshape(k.shape + (1,) * len(reference.value_shape))
    bb = b.reshape(kk.shape)
    m_arr = np.asarray(m)
    lags, rms, peak = {}, {}, {}
    for mode in modes:
        run = track_unchecked(reference, m_arr, kk, bb, dt, sample_dt, mode, method, sample_at)
        lags[mode] = np.asarray(lag_unchecked(run, max_lag, start, stop, LAG_GRID))
        rms[mode] = np.asarray(rms_error_unchecked(run, start, stop))
        peak[mode] = np.asarray(max_error_unchecked(run, start, stop))
    return StiffnessSweep(
        k=k,
        b=b,
        m=m,
        zeta=zeta,
        sample_dt=sample_dt,
        sample_at=sample_at,
        lag=lags,
        rms=rms,
        max=peak,
    )


__all__ = ["StiffnessSweep", "stiffness_sweep"]
