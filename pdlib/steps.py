"""The one-step maps of the PD-controlled particle.

Each method is written once, as the one-step map of
:math:`m\\ddot x = -k(x - x_d) - b(\\dot x - v_d)` with the target held constant over the step
(:data:`STEPS`). Every such map is linear in ``(x, v, x_d, v_d)``, so
:func:`update_coefficients` reads its matrix off by applying the step
to unit vectors: :mod:`pdlib.integrators` advances batches of particles with those coefficients
and :mod:`pdlib.stability` derives each method's stability from them.

The exact map is the closed-form flow of :mod:`pdlib.analytic` evaluated at the step, so this
module sits above :mod:`pdlib.analytic` (which imports nothing from here).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _validate
from .analytic import response_unchecked
from .model import pd_force_unchecked


def _accel(x, v, m, k, b, x_d, v_d):
    """Acceleration of the particle under the PD force."""
    return pd_force_unchecked(x, v, x_d, v_d, k, b) / m


def explicit_euler_step(x, v, h, m, k, b, x_d=0.0, v_d=0.0):
    """Forward Euler: position and velocity both advanced with the old state."""
    a = _accel(x, v, m, k, b, x_d, v_d)
    return x + h * v, v + h * a


def semi_implicit_euler_step(x, v, h, m, k, b, x_d=0.0, v_d=0.0):
    """Semi-implicit (symplectic) Euler: velocity first, then position with the new velocity."""
    v_new = v + h * _accel(x, v, m, k, b, x_d, v_d)
    return x + h * v_new, v_new


def rk4_step(x, v, h, m, k, b, x_d=0.0, v_d=0.0):
    """Classical fourth-order Runge-Kutta with the target held over the step."""

    def f(xs, vs):
        return vs, _accel(xs, vs, m, k, b, x_d, v_d)

    k1x, k1v = f(x, v)
    k2x, k2v = f(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
    k3x, k3v = f(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
    k4x, k4v = f(x + h * k3x, v + h * k3v)
    return (
        x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
        v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
    )


def stable_pd_step(x, v, h, m, k, b, x_d=0.0, v_d=0.0):
    """Stable PD (Tan, Liu & Turk 2011) followed by a semi-implicit Euler update.

    The spring acts on the predicted next position ``x + h v`` and the damper is solved
    implicitly, which in 1D gives ``a = (-k (x + h v - x_d) - b (v - v_d)) / (m + b h)``.
    """
    a = (-k * (x + h * v - x_d) - b * (v - v_d)) / (m + b * h)
    v_new = v + h * a
    return x + h * v_new, v_new


def exact_step(x, v, h, m, k, b, x_d=0.0, v_d=0.0):
    """The exact flow over one step (the matrix-exponential discretization)."""
    return response_unchecked(*np.broadcast_arrays(h, x, v, m, k, b, x_d, v_d))


#: The one-step map of each method, by name.
STEPS = {
    "explicit_euler": explicit_euler_step,
    "semi_implicit_euler": semi_implicit_euler_step,
    "rk4": rk4_step,
    "stable_pd": stable_pd_step,
    "exact": exact_step,
}

METHODS = tuple(STEPS)


def check_method(method: str) -> str:
    """Return ``method`` if it names an integrator, else raise a ValueError listing them.

    Examples
    --------
    >>> check_method("rk4")
    'rk4'
    """
    return _validate.one_of("method", method, METHODS)


class UpdateCoefficients(NamedTuple):
    """The affine one-step map ``z' = M z + G (x_d, v_d)`` of a method, entry by entry."""

    xx: np.ndarray
    xv: np.ndarray
    vx: np.ndarray
    vv: np.ndarray
    x_xd: np.ndarray
    x_vd: np.ndarray
    v_xd: np.ndarray
    v_vd: np.ndarray


def update_coefficients(method, m, k, b, dt) -> UpdateCoefficients:
    """Coefficients of a method's one-step map, read off its step function by linearity.

    ``x_{n+1} = xx x_n + xv v_n + x_xd x_d + x_vd v_d`` and likewise for ``v_{n+1}``.
    Arguments are trusted: validated by the caller (an unknown ``method`` still raises the
    ValueError of :func:`check_method`).

    Examples
    --------
    >>> c = update_coefficients("explicit_euler", 1.0, 4.0, 0.0, 0.1)
    >>> float(c.xv), float(c.vx)
    (0.1, -0.4)
    """
    step = STEPS.get(method) if isinstance(method, str) else None
    if step is None:
        check_method(method)  # raises
    m, k, b, dt = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (m, k, b, dt)))
    one, zero = np.ones_like(m), np.zeros_like(m)
    xx, vx = step(one, zero, dt, m, k, b, zero, zero)
    xv, vv = step(zero, one, dt, m, k, b, zero, zero)
    x_xd, v_xd = step(zero, zero, dt, m, k, b, one, zero)
    x_vd, v_vd = step(zero, zero, dt, m, k, b, zero, one)
    return UpdateCoefficients(xx, xv, vx, vv, x_xd, x_vd, v_xd, v_vd)


__all__ = [
    "STEPS",
    "METHODS",
    "check_method",
    "UpdateCoefficients",
    "update_coefficients",
    "explicit_euler_step",
    "semi_implicit_euler_step",
    "rk4_step",
    "stable_pd_step",
    "exact_step",
]
