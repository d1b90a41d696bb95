"""Time stepping of the PD-controlled particle.

Each method is written once, as the one-step map of :mod:`pdlib.steps` (:data:`STEPS`). Every such
map is linear in ``(x, v, x_d, v_d)``, so :func:`update_coefficients` reads its matrix off by
applying the step to unit vectors, and :func:`simulate` advances a whole batch of particles with
those coefficients: the same numbers whatever the method, at the cost of a few array operations
per step. :mod:`pdlib.stability` derives each method's stability from the same coefficients and
gives :func:`simulate` its warning. The step functions are importable from here as well.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np

from . import _validate
from . import steps as _steps
from .stability import instability_message, is_stable_unchecked
from .steps import *  # noqa: F403 - every name of the steps' __all__ is importable from here
from .steps import check_method, update_coefficients


class Trajectory(NamedTuple):
    """Result of :func:`simulate`: times, positions and velocities.

    ``t`` has shape ``(steps + 1,)``; ``x`` and ``v`` have shape ``(steps + 1, *batch)``:
    time is the first axis.
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray


def _target(name, value, steps):
    """A target as a constant, or as an array with one entry per step along its first axis."""
    arr = _validate.real_array(name, value)
    if arr.ndim and arr.shape[0] not in (1, steps):
        raise ValueError(
            f"{name} must be a scalar or an array whose first (time) axis has length 1 or "
            f"steps={steps} (one target per step); got length {arr.shape[0]}"
        )
    return arr


def simulate(m, k, b, x0, v0, dt, steps, method="semi_implicit_euler", x_d=0.0, v_d=0.0):
    """Integrate :math:`m\\ddot x + b(\\dot x - v_d) + k(x - x_d) = 0` with a one-step method.

    Parameters
    ----------
    m, k, b : array_like
        Mass (> 0), stiffness (>= 0) and damping (>= 0).
    x0, v0 : array_like
        Initial position and velocity. ``m, k, b, x0, v0`` broadcast together to the batch
        shape: one call simulates any number of particles.
    dt : float
        Time step (s), > 0.
    steps : int
        Number of steps, >= 1.
    method : str, optional
        One of ``'explicit_euler'``, ``'semi_implicit_euler'`` (default), ``'rk4'``,
        ``'stable_pd'`` and ``'exact'`` (exact whenever the target is constant over a step).
    x_d, v_d : array_like, optional
        Target position and desired velocity. A scalar is constant; an array's first axis is
        time, of length ``steps`` (entry ``n`` is held during step ``n``) or 1 (constant), and
        its other axes broadcast with the batch shape, e.g. ``x_d[None, :]`` for one constant
        target per particle.

    Returns
    -------
    Trajectory
        ``(t, x, v)`` with ``t`` of shape ``(steps + 1,)`` and ``x, v`` of shape
        ``(steps + 1, *batch)``.

    Raises
    ------
    ValueError
        m <= 0, k < 0, b < 0, NaN or infinite inputs, dt <= 0, steps < 1 or not an integer,
        an unknown method, a target array of the wrong length.

    Warns
    -----
    RuntimeWarning
        When the step lies beyond the method's stability limit for some particle (see
        :func:`pdlib.stability.stability_limit`): the simulation then grows without bound.

    Examples
    --------
    >>> t, x, v = simulate(1.0, 4.0, 4.0, x0=1.0, v0=0.0, dt=0.01, steps=100, method="exact")
    >>> x.shape
    (101,)
    """
    method = check_method(method)
    m, k, b = _validate.particle(m, k, b)
    x0 = _validate.real_array("x0", x0)
    v0 = _validate.real_array("v0", v0)
    dt, steps = _validate.time_step(dt), _validate.step_count(steps)
    x_d = _target("x_d", x_d, steps)
    v_d = _target("v_d", v_d, steps)
    m, k, b, x0, v0 = _validate.broadcast(m=m, k=k, b=b, x0=x0, v0=v0)
    _batch_shape(m.shape, x_d, v_d)
    return simulate_unchecked(m, k, b, x0, v0, dt, steps, method, x_d, v_d)


def _batch_shape(shape, x_d, v_d):
    """The batch shape: the particles' ``shape`` broadcast with the targets' non-time axes."""
    xd_row = x_d[0] if x_d.ndim else x_d
    vd_row = v_d[0] if v_d.ndim else v_d
    try:
        return np.broadcast_shapes(shape, xd_row.shape, vd_row.shape)
    except ValueError:
        raise ValueError(
            f"the targets' non-time axes {xd_row.shape}, {vd_row.shape} do not broadcast with "
            f"the particles' shape {shape}"
        ) from None


def simulate_unchecked(m, k, b, x0, v0, dt, steps, method, x_d, v_d):
    """:func:`simulate` on validated arguments; arguments are trusted: validated by the caller.

    ``m, k, b, x0, v0`` are float arrays broadcast together, ``dt`` a float, ``steps`` an int,
    ``method`` a name of :data:`METHODS`, and ``x_d, v_d`` float arrays as :func:`simulate`
    accepts them (0-d, or with a first axis of length 1 or ``steps``). Warns about instability
    as :func:`simulate` does, attributing the warning to the caller of the function that called
    this one.
    """
    batch = _batch_shape(m.shape, x_d, v_d)
    xd_moves = x_d.ndim > 0 and x_d.shape[0] == steps
    vd_moves = v_d.ndim > 0 and v_d.shape[0] == steps
    xd_row = x_d[0] if x_d.ndim else x_d
    vd_row = v_d[0] if v_d.ndim else v_d

    unstable = ~is_stable_unchecked(method, m, k, b, dt)
    if unstable.any():
        warnings.warn(
            instability_message(method, m, k, b, dt, unstable), RuntimeWarning, stacklevel=3
        )

    c = update_coefficients(method, m, k, b, dt)
    if xd_moves or vd_moves:
        xd_t = np.broadcast_to(x_d, (steps,) + batch) if x_d.ndim else x_d
        vd_t = np.broadcast_to(v_d, (steps,) + batch) if v_d.ndim else v_d
        drive_x = np.broadcast_to(c.x_xd * xd_t + c.x_vd * vd_t, (steps,) + batch)
        drive_v = np.broadcast_to(c.v_xd * xd_t + c.v_vd * vd_t, (steps,) + batch)
    else:
        drive_x = np.broadcast_to(c.x_xd * xd_row + c.x_vd * vd_row, (1,) + batch)
        drive_v = np.broadcast_to(c.v_xd * xd_row + c.v_vd * vd_row, (1,) + batch)
    moving = xd_moves or vd_moves
    n = int(np.prod(batch))
    flat = [np.broadcast_to(a, batch).reshape(n) for a in (c.xx, c.xv, c.vx, c.vv)]
    drives = [np.ascontiguousarray(d).reshape(d.shape[0], n) for d in (drive_x, drive_v)]
    x0f = np.broadcast_to(x0, batch).reshape(n)
    v0f = np.broadcast_to(v0, batch).reshape(n)
    with np.errstate(over="ignore", invalid="ignore"):  # unstable runs were warned about above
        x, v = _run(flat, x0f, v0f, *drives, moving, steps)
    shape = (steps + 1,) + batch
    return Trajectory(np.arange(steps + 1) * dt, x.reshape(shape), v.reshape(shape))


def _run(coef, x0, v0, drive_x, drive_v, moving, steps):
    """Advance the affine recurrence in place, one row (of all particles) per step."""
    xx, xv, vx, vv = coef
    x = np.empty((steps + 1, x0.size))
    v = np.empty((steps + 1, x0.size))
    x[0], v[0] = x0, v0
    tmp = np.empty(x0.size)
    for n in range(steps):
        xn, vn, xn1, vn1 = x[n], v[n], x[n + 1], v[n + 1]
        j = n if moving else 0
        np.multiply(xx, xn, out=xn1)
        np.multiply(xv, vn, out=tmp)
        xn1 += tmp
        xn1 += drive_x[j]
        np.multiply(vx, xn, out=vn1)
        np.multiply(vv, vn, out=tmp)
        vn1 += tmp
        vn1 += drive_v[j]
    return x, v


__all__ = [*_steps.__all__, "Trajectory", "simulate", "simulate_unchecked"]
