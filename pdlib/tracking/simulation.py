"""Tracking a reference with a PD controller whose target is sampled and held.

The reference is sampled every ``sample_dt`` (the display rate), each sample is held as the
controller's target for one sample interval, and the particle is integrated at the finer step
``dt`` by one of pdlib's methods. Three control laws differ in how much of the reference they
feed forward; with :math:`r, \\dot r, \\ddot r` the held samples of the reference,

.. math::

    \\text{none:}\\quad & m\\ddot x = k (r - x) - b\\dot x, \\\\
    \\text{velocity:}\\quad & m\\ddot x = k (r - x) + b(\\dot r - \\dot x), \\\\
    \\text{acceleration:}\\quad & m\\ddot x = k (r - x) + b(\\dot r - \\dot x) + m\\ddot r.

The acceleration term is folded into the target, :math:`k (r - x) + m\\ddot r
= k\\big((r + m\\ddot r / k) - x\\big)`, so every law is pdlib's
:math:`m\\ddot x + b(\\dot x - v_d) + k(x - x_d) = 0` with one target per step, which
:func:`pdlib.integrators.simulate_unchecked` integrates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate
from ..integrators import simulate_unchecked
from ..steps import check_method
from .reference import ReferenceMotion, check_reference

#: The feedforward modes of :func:`track`, from none to full.
FEEDFORWARD = ("none", "velocity", "acceleration")

#: Where in each hold interval :func:`track` samples the reference.
SAMPLE_AT = ("end", "start")


@dataclass(frozen=True)
class Tracking:
    """Result of :func:`track`: the simulated particle and the reference on one time grid.

    Attributes
    ----------
    t : ndarray, shape (steps + 1,)
        Times (s), from the reference's first keyframe, every ``dt``.
    x, v : ndarray, shape (steps + 1, *batch)
        Simulated position and velocity.
    x_ref, v_ref : ndarray
        The reference (the spline itself, not its held samples) at the times ``t``: shape
        ``(steps + 1, *value_shape)`` with axes of length 1 inserted after the time axis where
        the batch has more axes, so that ``x - x_ref`` is the tracking error.
    t_samples : ndarray, shape (n_samples,)
        The instants at which the reference was sampled; sample ``j`` is the target during
        hold interval ``j``, the steps ``j * n_sub`` to ``(j + 1) * n_sub - 1`` with
        ``n_sub = sample_dt / dt``.
    x_d, v_d : ndarray, shape (steps, *batch)
        The target position and desired velocity handed to the integrator, one per step (entry
        ``n`` held during step ``n``); with acceleration feedforward ``x_d`` already contains
        ``m a_d / k``.
    reference : ReferenceMotion
        The motion that was tracked.
    feedforward, sample_at, method : str
        The options the run used.
    dt, sample_dt : float
        Integration step and sample interval (s).
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    x_ref: np.ndarray
    v_ref: np.ndarray
    t_samples: np.ndarray
    x_d: np.ndarray
    v_d: np.ndarray
    reference: ReferenceMotion
    feedforward: str
    sample_at: str
    method: str
    dt: float
    sample_dt: float

    @property
    def n_sub(self) -> int:
        """Integration steps per sample interval."""
        return int(round(self.sample_dt / self.dt))

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``x - x_ref`` at every grid time, shape ``(steps + 1, *batch)``."""
        return self.x - self.x_ref


def _counts(reference, dt, sample_dt):
    """Steps per sample interval, and whole sample intervals within the reference."""
    return (int(round(sample_dt / dt)), int(np.floor(reference.duration / sample_dt + 1e-9)))


def check_hold(reference, dt, sample_dt) -> None:
    """Raise unless ``sample_dt`` is a whole multiple of ``dt`` and fits within ``reference``.

    ``dt`` and ``sample_dt`` are floats > 0 (validated by the caller).
    """
    if sample_dt < dt:
        raise ValueError(
            f"sample_dt must be >= dt (the target cannot change more often than the particle is "
            f"integrated); got sample_dt = {sample_dt!r}, dt = {dt!r}"
        )
    ratio = sample_dt / dt
    n_sub, n_samples = _counts(reference, dt, sample_dt)
    if abs(ratio - n_sub) > 1e-9 * ratio:
        raise ValueError(
            f"sample_dt must be a whole number of steps dt; got sample_dt / dt = {ratio!r}"
        )
    if n_samples < 1:
        raise ValueError(
            f"the reference lasts {reference.duration!r} s, less than one sample interval "
            f"sample_dt = {sample_dt!r} s"
        )


def _hold(samples: np.ndarray, n_sub: int, ndim: int) -> np.ndarray:
    """Repeat each sample for ``n_sub`` steps; pad so the value axes right-align in ``ndim``."""
    held = np.repeat(samples, n_sub, axis=0)
    pad = ndim - held.ndim
    return held.reshape(held.shape[:1] + (1,) * pad + held.shape[1:])


def track(
    reference,
    m,
    k,
    b,
    dt,
    sample_dt,
    feedforward="none",
    method="semi_implicit_euler",
    sample_at="end",
    x0=None,
    v0=None,
) -> Tracking:
    """Track a reference motion with a PD controller whose target is sampled and held.

    The reference is sampled every ``sample_dt`` and each sample is held as the target for one
    sample interval; the particle is integrated with ``method`` at step ``dt``, a whole number
    of steps per interval, from the first keyframe for as many whole intervals as fit before
    the last. The control law (see the module docstring) is chosen by ``feedforward``.

    Parameters
    ----------
    reference : ReferenceMotion
        The motion to track.
    m, k, b : array_like
        Mass (> 0), stiffness (>= 0; > 0 for acceleration feedforward) and damping (>= 0). They
        broadcast with the reference's value shape, so ``k`` of shape ``(n, 1)`` tracks an
        ``n_dof`` reference with ``n`` stiffnesses at once.
    dt : float
        Integration step (s), > 0.
    sample_dt : float
        Sample interval of the reference (s), a whole multiple of ``dt``.
    feedforward : {'none', 'velocity', 'acceleration'}, optional
        ``'none'``: spring to the sampled position, damper to rest; ``'velocity'``: the damper
        acts on the velocity error, the desired-velocity term ``b (v_d - v)`` of Misconception
        III; ``'acceleration'``: the reference's acceleration ``m a_d`` is added as well, so the
        error obeys the unforced particle and a continuously sampled reference is tracked
        exactly.
    method : str, optional
        Any of :data:`pdlib.METHODS` (default ``'semi_implicit_euler'``). ``'exact'`` integrates
        the held targets without error, so what remains is the controller's and the hold's.
    sample_at : {'end', 'start'}, optional
        ``'end'`` (default): during each interval the target is the reference at the end of
        that interval, the next frame, as in the paper ("the final position the end keyframe").
        ``'start'``: the reference at its beginning, a causal sample-and-hold (what a tracker of
        a live signal can do).
    x0, v0 : array_like, optional
        Initial state; default: on the reference, ``position(start)`` and ``velocity(start)``.

    Returns
    -------
    Tracking
        Simulated trajectory, reference on the same grid, the sample instants and the targets.

    Raises
    ------
    ValueError
        ``reference`` not a :class:`ReferenceMotion`; invalid ``m, k, b``; ``dt`` or
        ``sample_dt`` not a positive scalar; ``sample_dt < dt`` or not a whole multiple of it;
        a reference shorter than one sample interval; an unknown ``feedforward``, ``method`` or
        ``sample_at``; ``k == 0`` with acceleration feedforward; shapes that do not broadcast.

    Warns
    -----
    RuntimeWarning
        When ``dt`` lies beyond the method's stability limit, as :func:`pdlib.simulate` warns.

    Examples
    --------
    >>> ref = ReferenceMotion([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    >>> run = track(ref, m=1.0, k=400.0, b=40.0, dt=0.001, sample_dt=0.01, method="exact")
    >>> run.x.shape, run.x_ref.shape, run.t_samples.shape
    ((2001,), (2001,), (200,))
    """
    check_reference(reference)
    feedforward = _validate.one_of("feedforward", feedforward, FEEDFORWARD, quote=True)
    sample_at = _validate.one_of("sample_at", sample_at, SAMPLE_AT, quote=True)
    method = check_method(method)
    m, k, b = _validate.particle(m, k, b)
    dt = _validate.time_step(dt)
    sample_dt = _validate.positive_scalar("sample_dt", sample_dt)
    check_hold(reference, dt, sample_dt)
    if feedforward == "acceleration" and np.any(k == 0):
        raise ValueError(
            "k must be > 0 with feedforward='acceleration' (the term m a_d is folded into the "
            "target as m a_d / k), got 0.0"
        )
    value_shape = reference.value_shape
    try:
        np.broadcast_shapes(m.shape, k.shape, b.shape, value_shape)
    except ValueError:
        raise ValueError(
            f"m, k, b (shapes {m.shape}, {k.shape}, {b.shape}) do not broadcast with the "
            f"reference's value shape {value_shape}"
        ) from None
    x0 = _start(reference, 0) if x0 is None else _validate.real_array("x0", x0)
    v0 = _start(reference, 1) if v0 is None else _validate.real_array("v0", v0)
    _validate.broadcast(m=m, k=k, b=b, x0=x0, v0=v0)  # names the arguments that do not fit
    return track_unchecked(
        reference, m, k, b, dt, sample_dt, feedforward, method, sample_at, x0, v0
    )


def _start(reference, nu):
    """The reference's ``nu``-th derivative at its first keyframe."""
    return reference.derivative_unchecked(reference.start, nu)


def track_unchecked(
    reference, m, k, b, dt, sample_dt, feedforward, method, sample_at, x0=None, v0=None
) -> Tracking:
    """:func:`track`; arguments are trusted: validated by the caller.

    ``m, k, b`` are float arrays that broadcast with the reference's value shape, ``dt`` and
    ``sample_dt`` floats that pass :func:`check_hold`, the three options names from
    :data:`FEEDFORWARD`, :data:`pdlib.METHODS` and :data:`SAMPLE_AT` (``k > 0`` with
    acceleration feedforward), and ``x0, v0`` float arrays that broadcast with ``m, k, b``, or
    ``None`` for the reference's start.
    """
    n_sub, n_samples = _counts(reference, dt, sample_dt)
    batch = np.broadcast_shapes(np.shape(m), np.shape(k), np.shape(b), reference.value_shape)
    start = reference.start
    offset = 1 if sample_at == "end" else 0
    t_samples = np.minimum(start + (np.arange(n_samples) + offset) * sample_dt, reference.end)
    ndim = 1 + len(batch)
    x_d = _hold(reference.derivative_unchecked(t_samples, 0), n_sub, ndim)
    v_d = np.zeros((1,) * ndim)
    if feedforward in ("velocity", "acceleration"):
        v_d = _hold(reference.derivative_unchecked(t_samples, 1), n_sub, ndim)
    if feedforward == "acceleration":
        x_d = x_d + (m / k) * _hold(reference.derivative_unchecked(t_samples, 2), n_sub, ndim)
    steps = n_samples * n_sub
    x_d = np.broadcast_to(x_d, (steps,) + batch)
    v_d = np.broadcast_to(v_d, (steps,) + batch)

    x0 = _start(reference, 0) if x0 is None else x0
    v0 = _start(reference, 1) if v0 is None else v0
    traj = simulate_unchecked(*np.broadcast_arrays(m, k, b, x0, v0), dt, steps, method, x_d, v_d)
    t = start + traj.t
    t_ref = np.minimum(t, reference.end)
    x_ref = _hold(reference.derivative_unchecked(t_ref, 0), 1, ndim)
    v_ref = _hold(reference.derivative_unchecked(t_ref, 1), 1, ndim)
    return Tracking(
        t=t,
        x=traj.x,
        v=traj.v,
        x_ref=x_ref,
        v_ref=v_ref,
        t_samples=t_samples,
        x_d=x_d,
        v_d=v_d,
        reference=reference,
        feedforward=feedforward,
        sample_at=sample_at,
        method=method,
        dt=dt,
        sample_dt=sample_dt,
    )


__all__ = ["FEEDFORWARD", "SAMPLE_AT", "Tracking", "check_hold", "track", "track_unchecked"]
