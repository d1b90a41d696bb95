"""What a moving target asks of the controller: the lag it leaves, and the target that removes it.

Under the law with no desired velocity, :math:`m\\ddot x + b\\dot x + k(x - x_d) = 0`, a target
that moves keeps the particle behind it. For the ramp :math:`x_d = c\\,t` the particle settles
to the same speed a fixed distance behind, :func:`ramp_lag`: with :math:`x = c\\,t - L` the
equation leaves :math:`b c - k L = 0`, so :math:`L = (b/k)\\,c`, the lag time :math:`b/k` of the
tracking chapter times the speed.

To follow a reference :math:`r(t)` exactly the target must run ahead of it by what the spring
has to supply, :func:`feedforward_target`: putting :math:`x = r` in the equation gives
:math:`x_d = r + (b\\dot r + m\\ddot r)/k`. It is the acceleration law of
:func:`pdlib.tracking.track` (target :math:`r + m\\ddot r / k` with desired velocity
:math:`\\dot r`) with its desired-velocity term folded into the target as well: both apply the
force :math:`k r + b\\dot r + m\\ddot r - k x - b\\dot x`.
"""

from __future__ import annotations

from .. import _validate


def ramp_lag(m, k, b, speed):
    """Steady-state lag ``x_d(t) - x(t)`` behind the target ``x_d = speed * t``.

    The particle obeys :math:`m\\ddot x + b\\dot x + k(x - x_d) = 0` (no desired velocity).
    Once the start-up has died out it moves at ``speed`` a distance :math:`(b/k)\\,c` behind the
    target, whatever its mass and initial state.

    Parameters
    ----------
    m : array_like
        Mass, > 0 (it sets how fast the lag is reached, not its size).
    k : array_like
        Stiffness, > 0.
    b : array_like
        Damping, > 0 (without it the particle oscillates about the target for ever).
    speed : array_like
        Speed of the target (signed).

    Returns
    -------
    ndarray or float
        The lag ``b * speed / k``, positive when the particle trails a target moving towards +x.

    Raises
    ------
    ValueError
        For m, k or b <= 0, NaN or infinite arguments, shapes that do not broadcast.

    Examples
    --------
    A critically damped spring trails by the distance the target covers in ``2 / omega_0``:

    >>> ramp_lag(m=1.0, k=4.0, b=4.0, speed=0.5)
    0.5
    """
    m = _validate.positive("m", m)
    k = _validate.positive("k", k)
    b = _validate.positive("b", b)
    speed = _validate.real_array("speed", speed)
    m, k, b, speed = _validate.broadcast(m=m, k=k, b=b, speed=speed)
    return _validate.unwrap(b * speed / k)


def feedforward_target(r, r_dot, r_ddot, m, k, b):
    """The target that makes :math:`m\\ddot x + b\\dot x + k(x - x_d) = 0` follow ``r`` exactly.

    With :math:`x_d = r + (b\\dot r + m\\ddot r)/k` the reference :math:`x = r` solves the
    equation, so a particle that starts on the reference stays on it. The same force as the
    acceleration law of :func:`pdlib.tracking.track`, which feeds :math:`\\dot r` forward as a
    desired velocity instead (see the module docstring).

    Parameters
    ----------
    r, r_dot, r_ddot : array_like
        The reference's position, velocity and acceleration (e.g. at a series of times).
    m : array_like
        Mass, > 0.
    k : array_like
        Stiffness, > 0.
    b : array_like
        Damping, >= 0.

    Returns
    -------
    ndarray or float
        The target position, broadcast over the inputs.

    Raises
    ------
    ValueError
        For m <= 0, k <= 0, b < 0, NaN or infinite arguments, shapes that do not broadcast.

    Examples
    --------
    >>> feedforward_target([0.0, 1.0], [1.0, 1.0], [0.0, -2.0], m=1.0, k=4.0, b=4.0).tolist()
    [1.0, 1.5]
    """
    r, r_dot, r_ddot = (
        _validate.real_array(name, value)
        for name, value in (("r", r), ("r_dot", r_dot), ("r_ddot", r_ddot))
    )
    m, k, b = _validate.positive("m", m), _validate.positive("k", k), _validate.nonnegative("b", b)
    r, r_dot, r_ddot, m, k, b = _validate.broadcast(r=r, r_dot=r_dot, r_ddot=r_ddot, m=m, k=k, b=b)
    return _validate.unwrap(r + (b * r_dot + m * r_ddot) / k)


__all__ = ["ramp_lag", "feedforward_target"]
