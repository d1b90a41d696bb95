"""The paper's particle: a mass on a damped linear spring.

The equation of motion throughout pdlib is

.. math:: m \\ddot x + b (\\dot x - v_d) + k (x - x_d) = 0,

with mass ``m > 0``, stiffness ``k >= 0``, damping ``b >= 0``, target position ``x_d`` and the
"desired velocity" ``v_d`` of the paper's Misconception III. The functions here are the
quantities that describe such a particle; all accept numpy arrays and broadcast.
"""

from __future__ import annotations

import numpy as np

from . import _validate

#: Relative tolerance within which a damping ratio counts as critical.
CRITICAL_RTOL = 1e-9

REGIMES = ("overdamped", "critical", "underdamped")


def natural_frequency(m, k):
    """Undamped natural frequency :math:`\\omega_0 = \\sqrt{k/m}` in rad/s.

    Parameters
    ----------
    m : array_like
        Mass, > 0.
    k : array_like
        Stiffness, >= 0.

    Returns
    -------
    ndarray or float
        ``sqrt(k / m)``, broadcast over the inputs.

    Examples
    --------
    >>> natural_frequency(2.0, 8.0)
    2.0
    """
    m = _validate.positive("m", m)
    k = _validate.nonnegative("k", k)
    return _validate.unwrap(np.sqrt(k / m))


def critical_damping(m, k):
    """The damping :math:`b_c = 2\\sqrt{k m}` at which the particle is critically damped.

    Examples
    --------
    >>> critical_damping(1.0, 4.0)
    4.0
    """
    m = _validate.positive("m", m)
    k = _validate.nonnegative("k", k)
    return _validate.unwrap(critical_damping_unchecked(m, k))


def critical_damping_unchecked(m, k):
    """:func:`critical_damping` ``2 sqrt(k m)``; arguments are trusted: validated by the caller."""
    return 2.0 * np.sqrt(k * m)


def damping_ratio(m, k, b):
    """Damping ratio :math:`\\zeta = b / (2\\sqrt{k m})` (dimensionless).

    Infinite where ``k == 0`` and ``b > 0`` (a damper with no spring); NaN would be meaningless, so
    ``k == 0`` and ``b == 0`` is reported as 0 (an undamped free particle).

    Examples
    --------
    >>> damping_ratio(1.0, 4.0, 2.0)
    0.5
    """
    m, k, b = _validate.particle(m, k, b)
    return _validate.unwrap(damping_ratio_unchecked(m, k, b))


def damping_ratio_unchecked(m, k, b):
    """:func:`damping_ratio` (inf for a damper alone, 0 for a free particle).

    Arguments are trusted: validated by the caller.
    """
    bc = critical_damping_unchecked(m, k)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(bc > 0, b / np.where(bc > 0, bc, 1.0), np.where(b > 0, np.inf, 0.0))


def is_critical(m, k, b, rtol=CRITICAL_RTOL):
    """Whether the damping ``b`` is critical: within relative ``rtol`` of :math:`2\\sqrt{k m}`.

    The one home of the critical-damping rule, :math:`|b - 2\\sqrt{k m}| \\le`
    ``rtol`` :math:`\\cdot 2\\sqrt{k m}`; :func:`regime`, :func:`pdlib.settling.crossing_time` and
    the exercise checks all decide with it. Arguments are trusted (the callers validate them);
    arrays broadcast and give an array of booleans. Without a spring (``k == 0``) no damping is
    critical but ``b == 0``.

    Parameters
    ----------
    m, k, b : float or array_like
        Mass, stiffness and damping.
    rtol : float, optional
        The relative band; :data:`CRITICAL_RTOL` by default (a wider one describes a mistake).

    Returns
    -------
    bool or numpy.ndarray of bool

    Examples
    --------
    >>> is_critical(1.0, 4.0, 4.0), is_critical(1.0, 4.0, 4.0 * (1 + 1e-8))
    (True, False)
    >>> bool(is_critical(1.0, 4.0, 4.0 * (1 + 1e-8), rtol=1e-7))
    True
    """
    bc = critical_damping_unchecked(m, k)
    out = np.abs(np.asarray(b, dtype=float) - bc) <= rtol * np.maximum(bc, np.finfo(float).tiny)
    return bool(out) if np.ndim(out) == 0 else out


def regime(m, k, b):
    """Which of the three cases of the paper's Figure 1 the particle is in.

    Returns ``'critical'`` when ``b`` equals ``2 sqrt(k m)`` to relative :data:`CRITICAL_RTOL`,
    ``'overdamped'`` when it is larger, ``'underdamped'`` when smaller. Array inputs give an
    array of strings.

    Examples
    --------
    >>> regime(1.0, 1.0, 2.0), regime(1.0, 1.0, 3.0), regime(1.0, 1.0, 0.5)
    ('critical', 'overdamped', 'underdamped')
    """
    m, k, b = _validate.particle(m, k, b)
    bc = critical_damping_unchecked(m, k)
    out = np.where(is_critical(m, k, b), "critical", np.where(b > bc, "overdamped", "underdamped"))
    return _validate.unwrap(out, str)


def steady_state(m, k, b, x_d, v_d=0.0):
    """Resting position of :math:`m\\ddot x + b(\\dot x - v_d) + k(x - x_d) = 0`.

    Setting :math:`\\ddot x = \\dot x = 0` leaves :math:`-b v_d + k (x - x_d) = 0`, so the particle
    comes to rest at :math:`x_\\infty = x_d + (b/k) v_d`: the desired velocity moves the resting
    point, it does not make the particle keep moving. (The paper prints ``b/m`` here, which has
    the wrong units.) The mass does not enter, but is validated so that the signature matches the
    rest of pdlib.

    Raises
    ------
    ValueError
        If ``k == 0`` while ``b * v_d != 0``: with no spring the particle never rests, it keeps
        moving at ``v_d``.

    Examples
    --------
    >>> steady_state(1.0, 4.0, 4.0, x_d=0.0, v_d=-1.0)
    -1.0
    """
    m, k, b = _validate.particle(m, k, b)
    x_d = _validate.real_array("x_d", x_d)
    v_d = _validate.real_array("v_d", v_d)
    m, k, b, x_d, v_d = _validate.broadcast(m=m, k=k, b=b, x_d=x_d, v_d=v_d)
    drift = (k == 0) & (b * v_d != 0)
    if drift.any():
        raise ValueError(
            "k must be > 0 when b * v_d != 0: with no spring the particle never comes to rest, "
            "it keeps moving at v_d"
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        offset = np.where(k > 0, b * v_d / np.where(k > 0, k, 1.0), 0.0)
    return _validate.unwrap(x_d + offset)


def pd_force(x, v, x_d, v_d, k, b):
    """The PD force :math:`k (x_d - x) + b (v_d - v)` with a desired-velocity term.

    The same force, divided by the mass, drives every integrator in :mod:`pdlib.integrators`.

    Examples
    --------
    >>> pd_force(x=1.0, v=0.0, x_d=0.0, v_d=-1.0, k=4.0, b=2.0)
    -6.0
    """
    x, v = _validate.real_array("x", x), _validate.real_array("v", v)
    x_d, v_d = _validate.real_array("x_d", x_d), _validate.real_array("v_d", v_d)
    k, b = _validate.nonnegative("k", k), _validate.nonnegative("b", b)
    return _validate.unwrap(pd_force_unchecked(x, v, x_d, v_d, k, b))


def pd_force_unchecked(x, v, x_d, v_d, k, b):
    """:func:`pd_force` for the one-step maps; arguments are trusted: validated by the caller."""
    return k * (x_d - x) + b * (v_d - v)

