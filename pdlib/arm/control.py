"""Torque laws for the two-link arm, and the reference motions they track.

A controller is a function ``tau = controller(t, q, qd)`` of time (s), joint angles (rad) and
joint rates (rad/s), arrays with a last axis of length 2, returning joint torques (N m). The
laws here share one reference motion :math:`q_d(t)` and the tracking error
:math:`e = q_d - q`:

- :func:`independent_pd`: :math:`\\tau = K_p e + K_d \\dot e`, each joint its own spring
  (gains in N m/rad and N m s/rad);
- :func:`gravity_compensated_pd`: the same plus the model's gravity torque :math:`G(q)`;
- :func:`inertia_scaled_pd`: PD whose gains follow the pose,
  :math:`\\tau_i = M_{ii}(q)\\,(\\omega^2 e_i + 2\\zeta\\omega\\,\\dot e_i)`, so that each joint,
  alone, keeps the damping ratio ``zeta`` and frequency ``omega`` in every pose;
- :func:`computed_torque`: :math:`\\tau = M(q)(\\ddot q_d + K_p e + K_d \\dot e) + C\\dot q + G`,
  which with an exact model leaves :math:`\\ddot e + K_d \\dot e + K_p e = 0` at each joint
  (gains per unit inertia, in 1/s^2 and 1/s).

A reference is a :class:`pdlib.tracking.ReferenceMotion` through joint-angle keyframes, a
``scipy.interpolate.CubicSpline`` (or any ``PPoly``) of the joint angles, or a constant pose
of shape ``(2,)`` (see :func:`as_reference`).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .. import _validate
from ..model import critical_damping_unchecked
from .dynamics import TwoLinkArm, joints

#: ``tau = controller(t, q, qd)``
Controller = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


def as_reference(reference) -> Callable:
    """A function ``t -> (q_d, qd_d, qdd_d)``, each with a last axis of length 2.

    Parameters
    ----------
    reference : ReferenceMotion, CubicSpline, PPoly, or array_like of shape (2,)
        A :class:`pdlib.tracking.ReferenceMotion` through joint-angle keyframes of shape
        ``(n_keys, 2)`` (anything with ``position``, ``velocity`` and ``acceleration``
        methods), a spline of the joint angles (its first and second derivatives give the
        reference rates and accelerations), or a constant pose (zero rate and acceleration).

    Raises
    ------
    ValueError
        For a reference that does not give two joint angles, or is none of the above.

    Examples
    --------
    >>> from pdlib.tracking import ReferenceMotion
    >>> ref = as_reference(ReferenceMotion([0.0, 1.0], [[0.0, 0.0], [1.0, 2.0]], bc_type="clamped"))
    >>> [a.round(6).tolist() for a in ref(0.5)]
    [[0.5, 1.0], [1.5, 3.0], [0.0, 0.0]]
    """
    if all(
        callable(getattr(reference, name, None))
        for name in ("position", "velocity", "acceleration")
    ):
        _check_dims(
            np.shape(reference.position(reference.start if hasattr(reference, "start") else 0.0))
        )
        return _last_time_memo(
            lambda t: (reference.position(t), reference.velocity(t), reference.acceleration(t))
        )
    if callable(reference) and hasattr(reference, "derivative"):
        _check_dims(np.shape(reference(reference.x[0] if hasattr(reference, "x") else 0.0)))
        return lambda t: (reference(t), reference(t, 1), reference(t, 2))
    if callable(reference):
        raise ValueError(
            "reference must be a ReferenceMotion or a spline of the joint angles (CubicSpline, "
            "PPoly), or a constant pose of shape (2,); got a plain callable"
        )
    pose = joints("reference", reference)
    _check_dims(pose.shape)
    zero = np.zeros(2)
    return lambda t: (
        np.broadcast_to(pose, np.shape(t) + (2,)),
        np.broadcast_to(zero, np.shape(t) + (2,)),
        np.broadcast_to(zero, np.shape(t) + (2,)),
    )


def _last_time_memo(evaluate):
    """Remember the reference at the last scalar time asked for.

    A Runge-Kutta step asks for the reference twice at its midpoint and again at its end (the
    recorded torque); the memo saves those repeated spline evaluations.
    """
    last = [None, None]

    def cached(t):
        if np.ndim(t) == 0:
            t = float(t)
            if last[0] != t:
                last[0], last[1] = t, evaluate(t)
            return last[1]
        return evaluate(t)

    return cached


def _check_dims(shape):
    if tuple(shape) != (2,):
        raise ValueError(
            f"the reference must give 2 joint angles at a time (shape (2,)), "
            f"gives shape {tuple(shape)}"
        )


def _gains(kp, kd):
    kp = _validate.nonnegative("kp", kp)
    kd = _validate.nonnegative("kd", kd)
    for name, value in (("kp", kp), ("kd", kd)):
        if value.shape not in ((), (2,)):
            raise ValueError(
                f"{name} must be a scalar or one gain per joint (shape (2,)), "
                f"got shape {value.shape}"
            )
    return np.broadcast_to(kp, (2,)).copy(), np.broadcast_to(kd, (2,)).copy()


def _model(model, name="model"):
    if not isinstance(model, TwoLinkArm):
        raise ValueError(f"{name} must be a TwoLinkArm, got {type(model).__name__}")
    return model


def _frequency_and_ratio(omega, zeta):
    omega = _validate.positive("omega", omega)
    zeta = _validate.nonnegative("zeta", zeta)
    for name, value in (("omega", omega), ("zeta", zeta)):
        if value.shape not in ((), (2,)):
            raise ValueError(
                f"{name} must be a scalar or one value per joint (shape (2,)), "
                f"got shape {value.shape}"
            )
    return omega, zeta


def _pose_gains(model, q, omega, zeta):
    """:func:`joint_gains` of validated arguments: the gains of the diagonal inertias at ``q``."""
    inertia = np.diagonal(model.mass_matrix_unchecked(q), axis1=-2, axis2=-1)
    return inertia_scaled_gains_unchecked(inertia, zeta, omega)


def joint_gains(arm, q, omega, zeta=1.0):
    """Per-joint PD gains that make each joint, alone, a 1D spring of frequency ``omega``.

    Each joint is treated the way an animator tunes it: as the particle of the earlier
    chapters with mass equal to its own inertia :math:`M_{ii}(q)` at the pose ``q``, stiffness
    :math:`k_i = M_{ii}\\,\\omega^2` and damping :math:`b_i = \\zeta\\, 2\\sqrt{k_i M_{ii}}`
    (:func:`inertia_scaled_gains`). The coupling terms :math:`M_{ij}` and the bias
    :math:`C\\dot q + G` are what this leaves out. :func:`inertia_scaled_pd` recomputes these
    gains at every pose the arm passes through.

    Parameters
    ----------
    arm : TwoLinkArm
    q : array_like of shape (..., 2)
        The pose (rad) whose inertias the gains are tuned for, or a batch of poses.
    omega : float or array_like of shape (2,)
        Natural frequency per joint (rad/s), > 0.
    zeta : float or array_like of shape (2,), optional
        Damping ratio per joint, >= 0 (default 1, critical).

    Returns
    -------
    kp, kd : ndarray of shape (..., 2)
        Stiffness (N m/rad) and damping (N m s/rad) per joint (and per pose of a batch).

    Examples
    --------
    >>> arm = TwoLinkArm(links="point", m1=1.0, m2=1.0, l1=1.0, l2=1.0)
    >>> [g.tolist() for g in joint_gains(arm, [0.0, 0.0], omega=2.0)]  # M_11 = 5, M_22 = 1
    [[20.0, 4.0], [20.0, 4.0]]
    """
    model = _model(arm, "arm")
    q = joints("q", q)
    omega, zeta = _frequency_and_ratio(omega, zeta)
    return _pose_gains(model, q, omega, zeta)


def inertia_scaled_gains(inertia, zeta, omega):
    """PD gains giving a joint of this inertia the damping ratio ``zeta`` and frequency ``omega``.

    The joint is the particle of the earlier chapters with mass :math:`I`: its natural
    frequency :math:`\\sqrt{k/I}` is ``omega`` for :math:`k = I\\omega^2`, and its damping ratio
    :math:`b / (2\\sqrt{k I})` is ``zeta`` for :math:`b = 2\\zeta\\sqrt{k I} = 2\\zeta\\omega I`.
    Both gains scale with the inertia: the same ``(k, b)`` on a heavier joint is slower and
    less damped. :func:`joint_gains` applies it to each joint's own inertia :math:`M_{ii}(q)`.

    Parameters
    ----------
    inertia : array_like
        The joint's (effective) inertia, kg m^2 (or the mass, kg, of a particle), > 0.
    zeta : array_like
        Damping ratio, >= 0.
    omega : array_like
        Natural frequency (rad/s), > 0. The three arguments broadcast together.

    Returns
    -------
    k, b : ndarray or float
        Stiffness (N m/rad) and damping (N m s/rad).

    Examples
    --------
    >>> inertia_scaled_gains(inertia=0.5, zeta=1.0, omega=4.0)
    (8.0, 4.0)
    """
    inertia = _validate.positive("inertia", inertia)
    zeta = _validate.nonnegative("zeta", zeta)
    omega = _validate.positive("omega", omega)
    inertia, zeta, omega = _validate.broadcast(inertia=inertia, zeta=zeta, omega=omega)
    k, b = inertia_scaled_gains_unchecked(inertia, zeta, omega)
    return _validate.unwrap(k), _validate.unwrap(b)


def inertia_scaled_gains_unchecked(inertia, zeta, omega):
    """:func:`inertia_scaled_gains`; arguments are trusted: validated by the caller."""
    k = inertia * omega**2
    return k, zeta * critical_damping_unchecked(inertia, k)


def independent_pd(reference, kp, kd) -> Controller:
    """Each joint its own PD spring: :math:`\\tau = K_p (q_d - q) + K_d (\\dot q_d - \\dot q)`.

    Parameters
    ----------
    reference : see :func:`as_reference`
    kp : float or array_like of shape (2,)
        Stiffness per joint (N m/rad), >= 0.
    kd : float or array_like of shape (2,)
        Damping per joint (N m s/rad), >= 0.

    Examples
    --------
    >>> ctrl = independent_pd([0.5, 0.0], kp=[10.0, 4.0], kd=1.0)
    >>> ctrl(0.0, np.array([0.0, 0.0]), np.array([0.0, 1.0])).tolist()
    [5.0, -1.0]
    """
    ref = as_reference(reference)
    kp, kd = _gains(kp, kd)

    def controller(t, q, qd):
        q_d, qd_d, _ = ref(t)
        return kp * (q_d - q) + kd * (qd_d - qd)

    return controller


def inertia_scaled_pd(model, reference, omega, zeta=1.0) -> Controller:
    """PD with gains rescaled by each joint's inertia in the current pose.

    :math:`\\tau_i = k_i(q)\\,e_i + b_i(q)\\,\\dot e_i` with :math:`k_i(q) = \\omega^2 M_{ii}(q)`
    and :math:`b_i(q) = 2\\zeta\\omega M_{ii}(q)`: the gains of :func:`joint_gains`, recomputed at
    every call for the pose ``q`` the arm is in. Each joint, taken alone with the inertia
    :math:`M_{ii}(q)`, is then a spring of damping ratio ``zeta`` and natural frequency ``omega``
    in every pose. No gravity torque and no feedforward are added: the coupling through
    :math:`M_{ij}`, the velocity torques :math:`C\\dot q` and gravity :math:`G` act on the arm
    as they do under :func:`independent_pd`.

    Parameters
    ----------
    model : TwoLinkArm
        The arm whose mass matrix scales the gains.
    reference : see :func:`as_reference`
    omega : float or array_like of shape (2,)
        Natural frequency per joint (rad/s), > 0.
    zeta : float or array_like of shape (2,), optional
        Damping ratio per joint, >= 0 (default 1, critical).

    Examples
    --------
    With point masses and unit links, the shoulder carries :math:`M_{11} = 3 + 2\\cos q_2`:
    5 with the arm straight, 3 with the elbow at a right angle. An error of 0.1 rad at the
    shoulder then takes five or three times :math:`\\omega^2 \\cdot 0.1`:

    >>> arm = TwoLinkArm(links="point", m1=1.0, m2=1.0, l1=1.0, l2=1.0)
    >>> ctrl = inertia_scaled_pd(arm, [0.1, 0.0], omega=2.0)
    >>> ctrl(0.0, np.array([0.0, 0.0]), np.zeros(2)).round(12).tolist()
    [2.0, 0.0]
    >>> ctrl = inertia_scaled_pd(arm, [0.1, np.pi / 2], omega=2.0)
    >>> ctrl(0.0, np.array([0.0, np.pi / 2]), np.zeros(2)).round(12).tolist()
    [1.2, 0.0]
    """
    model = _model(model)
    ref = as_reference(reference)
    omega, zeta = _frequency_and_ratio(omega, zeta)

    def controller(t, q, qd):
        q_d, qd_d, _ = ref(t)
        kp, kd = _pose_gains(model, q, omega, zeta)
        return kp * (q_d - q) + kd * (qd_d - qd)

    return controller


def gravity_compensated_pd(model, reference, kp, kd) -> Controller:
    """Independent PD plus the model's gravity torque: :math:`\\tau = K_p e + K_d \\dot e + G(q)`.

    Parameters
    ----------
    model : TwoLinkArm
        The arm the controller believes it drives (its gravity term is added).
    reference, kp, kd
        As in :func:`independent_pd`.

    Examples
    --------
    >>> arm = TwoLinkArm()
    >>> ctrl = gravity_compensated_pd(arm, [0.2, 0.3], kp=10.0, kd=1.0)
    >>> q = np.array([0.2, 0.3])
    >>> bool(np.allclose(ctrl(0.0, q, np.zeros(2)), arm.gravity_torque(q)))  # on target: holds
    True
    """
    model = _model(model)
    pd = independent_pd(reference, kp, kd)

    def controller(t, q, qd):
        return pd(t, q, qd) + model.gravity_torque_unchecked(q)

    return controller


def computed_torque(model, reference, kp, kd) -> Controller:
    """Inverse-dynamics control,
    :math:`\\tau = M(q)(\\ddot q_d + K_p e + K_d \\dot e) + C\\dot q + G`.

    With ``model`` equal to the simulated arm, each joint's error :math:`e = q_d - q` obeys
    :math:`\\ddot e + K_d \\dot e + K_p e = 0`, the particle of the earlier chapters with unit
    mass, stiffness ``kp`` and damping ``kd``, whatever the other joint does.

    Parameters
    ----------
    model : TwoLinkArm
        The arm model used to cancel the dynamics.
    reference : see :func:`as_reference`
    kp : float or array_like of shape (2,)
        Stiffness of the error dynamics per unit inertia (1/s^2), >= 0.
    kd : float or array_like of shape (2,)
        Damping of the error dynamics per unit inertia (1/s), >= 0.

    Examples
    --------
    On target and at rest, computed torque asks for exactly the gravity torque:

    >>> arm = TwoLinkArm()
    >>> ctrl = computed_torque(arm, [0.2, 0.3], kp=100.0, kd=20.0)
    >>> q = np.array([0.2, 0.3])
    >>> bool(np.allclose(ctrl(0.0, q, np.zeros(2)), arm.gravity_torque(q)))
    True
    """
    model = _model(model)
    ref = as_reference(reference)
    kp, kd = _gains(kp, kd)

    def controller(t, q, qd):
        q_d, qd_d, qdd_d = ref(t)
        accel = qdd_d + kp * (q_d - q) + kd * (qd_d - qd)
        return model.inverse_dynamics_unchecked(q, qd, accel)

    return controller


def no_torque(t, q, qd):
    """The free arm: zero torque at both joints.

    Examples
    --------
    >>> no_torque(0.0, np.zeros(2), np.zeros(2)).tolist()
    [0.0, 0.0]
    """
    return np.zeros(np.broadcast_shapes(np.shape(q), np.shape(qd)))


def tracking_error(reference, t, q):
    """The error :math:`e = q_d(t) - q` (rad) of angles ``q`` sampled at times ``t``.

    Parameters
    ----------
    reference : see :func:`as_reference`
    t : array_like of shape (T,)
        Sample times (s), e.g. ``trajectory.t``.
    q : array_like of shape (T, ..., 2)
        Joint angles at those times, time first (``trajectory.q``).

    Examples
    --------
    >>> tracking_error([1.0, 2.0], [0.0, 1.0], [[0.0, 0.0], [1.0, 1.5]]).tolist()
    [[1.0, 2.0], [0.0, 0.5]]
    """
    ref = as_reference(reference)
    t = _validate.real_array("t", t)
    q = joints("q", q)
    if t.ndim != 1 or q.shape[0] != t.shape[0]:
        raise ValueError(
            f"q must have one row per time in t (time first); got t of shape "
            f"{t.shape} and q of shape {q.shape}"
        )
    q_d = np.asarray(ref(t)[0], float)
    q_d = q_d.reshape(q_d.shape[:1] + (1,) * (q.ndim - 2) + (2,))
    return q_d - q
