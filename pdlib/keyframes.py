"""Keyframes as a chain of boundary-value solves: one critically damped spring per segment.

Section 7 of Allen and Faloutsos proposes the boundary-value view for keyframed motion: each
segment solves for the gains that bring the particle onto its keyframe at its time, starting
from whatever state the previous segment left it in. :func:`keyframe_chain` strings the exact
arrivals of :func:`pdlib.bvp.arrival_gains` through a list of keyframes.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _validate
from .analytic import response
from .bvp import arrival_gains


class KeyframeChain(NamedTuple):
    """Gains and setpoint of each segment (``n - 1``), and the state at each keyframe (``n``)."""

    k: np.ndarray
    b: np.ndarray
    setpoint: np.ndarray
    x: np.ndarray
    v: np.ndarray


def keyframe_chain(times, positions, v0=0.0, m=1.0, *, beyond=0.25) -> KeyframeChain:
    """Critically damped segments that pass through every keyframe exactly at its time.

    Segment ``i`` starts in the state in which segment ``i - 1`` ended (the first at
    ``positions[0]`` with velocity ``v0``). Its spring is anchored beyond the next keyframe
    ``p = positions[i + 1]``, at ``s = p + beyond (p - positions[i])``, and its gains are the
    no-crossing ones of :func:`pdlib.bvp.arrival_gains` that leave the particle at distance
    ``|s - p|`` from ``s``, that is on ``p``, at ``times[i + 1]``. The velocity there is whatever
    that spring gives: it is an output of the segment and the input of the next.

    Parameters
    ----------
    times, positions : array_like, shape (n,)
        Keyframe times (s), strictly increasing, and positions (m), consecutive ones different;
        ``n >= 2``.
    v0 : float, optional
        Velocity at ``times[0]`` (m/s).
    m : float, optional
        Mass (kg), > 0.
    beyond : float, optional
        How far beyond its keyframe each spring is anchored, as a fraction of the segment's
        travel; > 0.

    Returns
    -------
    KeyframeChain
        ``k`` (N/m), ``b`` (N s/m) and ``setpoint`` (m) of each segment; ``x`` (m) and ``v`` (m/s)
        at each keyframe time, from :func:`pdlib.analytic.response`.

    Raises
    ------
    ValueError
        Keyframes of the wrong shape, times that do not increase, two equal consecutive
        positions, a ``beyond`` or ``m`` that is not > 0, and a segment with no solution (the
        particle reaching a keyframe too fast towards the next one): the message names it.

    Examples
    --------
    >>> chain = keyframe_chain([0.0, 1.0, 2.0], [0.0, 1.0, 0.5])
    >>> bool(np.allclose(chain.x, [0.0, 1.0, 0.5])), chain.k.round(3).tolist()
    (True, [8.966, 10.547])
    """
    times = _validate.real_array("times", times)
    positions = _validate.real_array("positions", positions)
    if times.ndim != 1 or times.size < 2 or positions.shape != times.shape:
        raise ValueError(
            "times and positions must be 1-D arrays of one length >= 2, got shapes "
            f"{times.shape} and {positions.shape}"
        )
    T, travel = np.diff(times), np.diff(positions)
    if np.any(T <= 0) or np.any(travel == 0):
        i = int(np.argmax((T <= 0) | (travel == 0)))
        raise ValueError(
            "times must increase and positions change from each keyframe to the "
            f"next; keyframes {i} and {i + 1} are at times {times[i]:g} and "
            f"{times[i + 1]:g}, positions {positions[i]:g} and {positions[i + 1]:g}"
        )
    v0, m = _validate.real_scalar("v0", v0), _validate.positive_scalar("m", m)
    beyond = _validate.positive_scalar("beyond", beyond)
    s = positions[1:] + beyond * travel
    k, b, x, v = np.empty_like(T), np.empty_like(T), np.empty_like(times), np.empty_like(times)
    x[0], v[0] = positions[0], v0
    for i in range(T.size):
        try:
            k[i], b[i] = arrival_gains(x[i], v[i], s[i], T[i], beyond * abs(travel[i]), m)
        except ValueError as err:
            raise ValueError(f"segment {i} (keyframe {i} to keyframe {i + 1}): {err}") from None
        x[i + 1], v[i + 1] = response(T[i], x[i], v[i], m, k[i], b[i], x_d=s[i])
    return KeyframeChain(k, b, s, x, v)
