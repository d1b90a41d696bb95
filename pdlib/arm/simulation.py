"""Time stepping of the two-link arm under a torque law.

Two fixed-step methods, chosen by name:

- ``'rk4'`` (default): classical fourth-order Runge-Kutta on the state ``(q, qd)``. The torque
  law is evaluated at every stage, so the simulation converges (with error of order ``dt**4``) to
  the continuous-time closed loop, the same system ``scipy.integrate.solve_ivp`` would solve.
- ``'semi_implicit_euler'``: the update of most game and animation physics engines. The torque
  is computed once per step from the state at its start and held; the rates are advanced first,
  then the angles with the new rates (first order).
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np

from .. import _validate
from .dynamics import TwoLinkArm, joints

#: Integrators of :func:`simulate`.
ARM_METHODS = ("rk4", "semi_implicit_euler")


class ArmTrajectory(NamedTuple):
    """Result of :func:`simulate`, time first.

    ``t`` has shape ``(steps + 1,)``; ``q`` (rad), ``qd`` (rad/s) and ``tau`` (N m, the
    controller's torque at each sample) have shape ``(steps + 1, *batch, 2)``.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray


def simulate(arm, controller, q0, qd0, dt, steps, method="rk4") -> ArmTrajectory:
    """Integrate :math:`M(q)\\ddot q + C(q,\\dot q)\\dot q + G(q) = \\tau(t, q, \\dot q)`.

    Parameters
    ----------
    arm : TwoLinkArm
        The simulated arm.
    controller : callable
        ``tau = controller(t, q, qd)`` (see :mod:`pdlib.arm.control`).
    q0, qd0 : array_like, last axis of length 2
        Initial joint angles (rad) and rates (rad/s). Leading axes are a batch of arms.
    dt : float
        Time step (s), > 0.
    steps : int
        Number of steps, >= 1.
    method : {'rk4', 'semi_implicit_euler'}
        The integrator (see the module docstring).

    Returns
    -------
    ArmTrajectory
        ``(t, q, qd, tau)``, time first.

    Raises
    ------
    ValueError
        For an arm that is not a :class:`TwoLinkArm`, a controller that is not callable or
        returns torques of the wrong shape, non-finite or mis-shaped initial states,
        ``dt <= 0``, ``steps`` not an integer >= 1, or an unknown method.

    Warns
    -----
    RuntimeWarning
        If the state stops being finite (the step is too large for the gains).

    Examples
    --------
    The free arm released from rest, horizontal and straight, falls:

    >>> from pdlib.arm import TwoLinkArm, no_torque
    >>> run = simulate(TwoLinkArm(), no_torque, [0.0, 0.0], [0.0, 0.0], dt=0.01, steps=10)
    >>> run.q.shape, bool(run.q[-1, 0] < 0)
    ((11, 2), True)
    """
    if not isinstance(arm, TwoLinkArm):
        raise ValueError(f"arm must be a TwoLinkArm, got {type(arm).__name__}")
    if not callable(controller):
        raise ValueError(f"controller must be callable as controller(t, q, qd), got {controller!r}")
    _validate.one_of("method", method, ARM_METHODS)
    q0, qd0 = joints("q0", q0), joints("qd0", qd0)
    dt, steps = _validate.time_step(dt), _validate.step_count(steps)
    q0, qd0 = _validate.broadcast(q0=q0, qd0=qd0)
    h = dt

    tau0 = np.asarray(controller(0.0, q0, qd0), dtype=float)
    if tau0.shape != q0.shape:
        raise ValueError(
            f"controller must return torques of the state's shape {q0.shape}, "
            f"got shape {tau0.shape}"
        )

    t = np.arange(steps + 1) * h
    q = np.empty((steps + 1,) + q0.shape)
    qd = np.empty_like(q)
    tau = np.empty_like(q)
    q[0], qd[0], tau[0] = q0, qd0, tau0
    accel = arm.forward_dynamics_unchecked
    with np.errstate(over="ignore", invalid="ignore"):
        if method == "rk4":

            def f(tn, qn, qdn):
                return qdn, accel(qn, qdn, controller(tn, qn, qdn))

            for n in range(steps):
                tn, qn, qdn = t[n], q[n], qd[n]
                k1q, k1v = qdn, accel(qn, qdn, tau[n])
                k2q, k2v = f(tn + h / 2, qn + h / 2 * k1q, qdn + h / 2 * k1v)
                k3q, k3v = f(tn + h / 2, qn + h / 2 * k2q, qdn + h / 2 * k2v)
                k4q, k4v = f(tn + h, qn + h * k3q, qdn + h * k3v)
                q[n + 1] = qn + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
                qd[n + 1] = qdn + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
                tau[n + 1] = controller(t[n + 1], q[n + 1], qd[n + 1])
        else:
            for n in range(steps):
                qd[n + 1] = qd[n] + h * accel(q[n], qd[n], tau[n])
                q[n + 1] = q[n] + h * qd[n + 1]
                tau[n + 1] = controller(t[n + 1], q[n + 1], qd[n + 1])
    bad = ~(np.isfinite(q).all(axis=tuple(range(1, q.ndim))))
    if bad.any():
        warnings.warn(
            f"the arm's state stopped being finite at t = {t[np.argmax(bad)]:g} s: the "
            f"step dt = {h:g} s is too large for this controller",
            RuntimeWarning,
            stacklevel=2,
        )
    return ArmTrajectory(t, q, qd, tau)
