"""A single pendulum under a joint torque: the smallest body whose PD gains feel its dynamics.

A point mass ``m`` at distance ``l`` from the pivot, angle ``q`` measured from the downward
vertical, gravity ``g``:

.. math:: m l^2 \\ddot q + m g l \\sin q = \\tau .

Computed-torque (inverse-dynamics) control chooses

.. math:: \\tau = m l^2 \\bigl(\\ddot q_r + k_d (\\dot q_r - \\dot q) + k_p (q_r - q)\\bigr) + m g l \\sin q,

which cancels the model and leaves the angle error :math:`e = q_r - q` with
:math:`\\ddot e + k_d \\dot e + k_p e = 0`: the particle of the earlier chapters, with unit mass.
"""

from __future__ import annotations

import numpy as np

from .. import _validate


def inverse_dynamics(q, qdd, m, l, g):
    """Torque that gives the angular acceleration ``qdd`` at angle ``q``: ``m l^2 qdd + m g l sin q``."""
    return m * l * l * qdd + m * g * l * np.sin(q)


def computed_torque(q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g):
    """Computed-torque law for the pendulum (see the module docstring).

    Parameters
    ----------
    q, qd : array_like
        Current angle (rad) and angular velocity (rad/s).
    q_ref, qd_ref, qdd_ref : array_like
        Reference angle, angular velocity and angular acceleration.
    kp, kd : array_like
        Gains of the error dynamics ``e'' + kd e' + kp e = 0`` (1/s^2 and 1/s), >= 0.
    m, l : array_like
        Mass (kg) and length (m), > 0.
    g : array_like
        Gravitational acceleration (m/s^2), >= 0.

    Returns
    -------
    float or ndarray
        Joint torque (N m).

    Examples
    --------
    Holding the pendulum still at 90 degrees takes the full weight times the lever arm:

    >>> round(computed_torque(np.pi / 2, 0, np.pi / 2, 0, 0, 10, 6, m=2.0, l=0.5, g=9.81), 6)
    9.81
    """
    q, qd = _validate.real_array("q", q), _validate.real_array("qd", qd)
    q_ref, qd_ref = _validate.real_array("q_ref", q_ref), _validate.real_array("qd_ref", qd_ref)
    qdd_ref = _validate.real_array("qdd_ref", qdd_ref)
    kp, kd = _validate.nonnegative("kp", kp), _validate.nonnegative("kd", kd)
    m, l = _validate.positive("m", m), _validate.positive("l", l)
    g = _validate.nonnegative("g", g)
    qdd = qdd_ref + kd * (qd_ref - qd) + kp * (q_ref - q)
    return _validate.unwrap(inverse_dynamics(q, qdd, m, l, g))
