"""A single pendulum under a joint torque: the smallest body whose PD gains feel its dynamics.

A point mass ``m`` at distance ``l`` from the pivot, angle ``q`` measured from the downward
vertical, gravity ``g``:

.. math:: m l^2 \\ddot q + m g l \\sin q = \\tau .

Computed-torque (inverse-dynamics) control chooses

.. math::

   \\tau = m l^2 \\bigl(\\ddot q_r + k_d (\\dot q_r - \\dot q) + k_p (q_r - q)\\bigr)
   + m g l \\sin q,

which cancels the model and leaves the angle error :math:`e = q_r - q` with
:math:`\\ddot e + k_d \\dot e + k_p e = 0`: the particle of the earlier chapters, with unit mass.

Plain joint PD, :math:`\\tau = k_p (q_r - q) - k_d \\dot q`, cancels nothing: held at a constant
reference the pendulum comes to rest where the spring carries the weight,
:math:`k_p (q_r - q) = m g l \\sin q` (:func:`rest_angle`).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import elementwise

from .. import _validate


def inverse_dynamics(q, qdd, m, length, g):
    """Torque for the angular acceleration ``qdd`` at angle ``q``: ``m l^2 qdd + m g l sin q``."""
    return m * length * length * qdd + m * g * length * np.sin(q)


def computed_torque(q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g):
    """Computed-torque law for the pendulum (see the module docstring).

    Parameters
    ----------
    q, qd : array_like
        Current angle (rad) and angular velocity (rad/s).
    q_ref, qd_ref, qdd_ref : array_like
        Reference angle, angular velocity and angular acceleration.
    kp, kd : array_like
        Gains of the error dynamics ``e'' + kd e' + kp e = 0`` (1/s^2 and 1/s), >= 0.
    m, length : array_like
        Mass (kg) and length :math:`l` (m), > 0.
    g : array_like
        Gravitational acceleration (m/s^2), >= 0.

    Returns
    -------
    float or ndarray
        Joint torque (N m).

    Examples
    --------
    Holding the pendulum still at 90 degrees takes the full weight times the lever arm:

    >>> round(computed_torque(np.pi / 2, 0, np.pi / 2, 0, 0, 10, 6, m=2.0, length=0.5, g=9.81), 6)
    9.81
    """
    q, qd = _validate.real_array("q", q), _validate.real_array("qd", qd)
    q_ref, qd_ref = _validate.real_array("q_ref", q_ref), _validate.real_array("qd_ref", qd_ref)
    qdd_ref = _validate.real_array("qdd_ref", qdd_ref)
    kp, kd = _validate.nonnegative("kp", kp), _validate.nonnegative("kd", kd)
    m, length = _validate.positive("m", m), _validate.positive("length", length)
    g = _validate.nonnegative("g", g)
    qdd = qdd_ref + kd * (qd_ref - qd) + kp * (q_ref - q)
    return _validate.unwrap(inverse_dynamics(q, qdd, m, length, g))


def _rest_residual(q, q_ref, kp, weight):
    """Net torque at rest at the angle ``q``: the spring's pull minus the weight's."""
    return kp * (q_ref - q) - weight * np.sin(q)


def rest_angle(q_ref, kp, m, length, g):
    """The angle at which the pendulum under plain joint PD comes to rest, held at ``q_ref``.

    With :math:`\\tau = k_p (q_r - q) - k_d \\dot q` (any ``kd > 0``: the damper only decides how
    fast) the pendulum rests where :math:`k_p (q_r - q) = m g l \\sin q`, short of its reference
    on the side of the downward vertical: the spring must stretch to carry the weight, as a
    constant force moves a spring's resting point by ``F / k``. With ``kp > m g l`` the net
    torque falls strictly with ``q``, so the resting angle is unique; it lies within
    ``m g l / kp`` of ``q_ref`` and is found there by a bracketing root solve
    (:func:`scipy.optimize.elementwise.find_root`). Vectorized: all arguments broadcast.

    Parameters
    ----------
    q_ref : array_like
        Reference angle (rad), measured from the downward vertical.
    kp : array_like
        Joint stiffness (N m/rad), > ``m g l``.
    m, length : array_like
        Mass (kg) and length :math:`l` (m), > 0.
    g : array_like
        Gravitational acceleration (m/s^2), >= 0.

    Returns
    -------
    ndarray or float
        The resting angle (rad).

    Raises
    ------
    ValueError
        For NaN or infinite arguments, m, length or kp <= 0, g < 0, ``kp <= m g l`` (the pendulum
        could rest at more than one angle), or shapes that do not broadcast.

    Examples
    --------
    Held horizontal with a spring four times the weight's torque, the pendulum sags by a
    quarter radian and a little less:

    >>> import numpy as np
    >>> q = rest_angle(np.pi / 2, kp=4 * 9.81, m=1.0, length=1.0, g=9.81)
    >>> round(float(np.pi / 2 - q), 6)
    0.242675
    >>> bool(np.isclose(4 * (np.pi / 2 - q), np.sin(q)))
    True
    """
    q_ref = _validate.real_array("q_ref", q_ref)
    kp = _validate.positive("kp", kp)
    m, length = _validate.positive("m", m), _validate.positive("length", length)
    g = _validate.nonnegative("g", g)
    q_ref, kp, m, length, g = _validate.broadcast(q_ref=q_ref, kp=kp, m=m, length=length, g=g)
    weight = m * g * length
    soft = kp <= weight
    if soft.any():
        raise ValueError(
            f"kp must be > m g l (the weight's largest torque per radian), got kp = "
            f"{_validate.describe(kp, soft)} with m g l = {_validate.describe(weight, soft)}; "
            f"a softer spring can hold the pendulum at more than one angle"
        )
    reach = weight / kp  # |sin q| <= 1: the root lies within this of q_ref
    out = np.array(q_ref, dtype=float, copy=True)
    loaded = reach > 0
    if loaded.any():
        args = (q_ref[loaded], kp[loaded], weight[loaded])
        res = elementwise.find_root(
            _rest_residual, (args[0] - reach[loaded], args[0] + reach[loaded]), args=args
        )
        out[loaded] = res.x
    return _validate.unwrap(out)
