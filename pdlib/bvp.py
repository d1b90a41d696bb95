"""PD control as a boundary-value problem: gains that arrive at a given time.

With the error :math:`e = x - x_d` and a critically damped spring, :math:`k = m g^2` and
:math:`b = 2 m g`, the particle :math:`m\\ddot x + b\\dot x + k(x - x_d) = 0` moves as

.. math:: e(t) = e^{-g t}\\bigl(e_0 + (v_0 + g e_0)\\,t\\bigr),

the paper's equation (2). Section 7 of Allen & Faloutsos recalls how Allen, Neff & Faloutsos turn
this initial-value problem into a boundary-value one: pick the exponent :math:`g` so that the
particle is where it should be at the time :math:`T` asked for. Asking for the distance
:math:`\\varepsilon` from :math:`x_d` at :math:`T` and writing

.. math:: u = g T, \\qquad c = 1 + v_0 T / e_0, \\qquad r = \\varepsilon / |e_0|,

the condition :math:`e(T) = \\varepsilon \\operatorname{sign} e_0` is :math:`(c + u) e^{-u} = r`, so

.. math:: u = -c - W_k\\bigl(-r e^{-c}\\bigr)

with the Lambert W function (:mod:`pdlib.lambertw`): branch :math:`W_{-1}` for the solution that
never crosses :math:`x_d`, branch :math:`W_0` for the softer one that crosses it after :math:`T`.
The gains are then :math:`g = u / T`, :math:`k = m g^2`, :math:`b = 2 m g`.

That is :func:`arrival_gains`; :func:`arrival_distance_limit` and :func:`arrival_root_count` say
which requests it can meet. :func:`arrival_gains_with_velocity` finds the gains and the setpoint
(possibly beyond :math:`x_d`) that bring the particle exactly to :math:`x_d` with velocity
:math:`v_d` at :math:`T`, for the :math:`v_d` that :func:`reachable_end_velocities` allows, from
the closed forms :func:`setpoint` and :func:`end_velocity`.

Where :func:`arrival_gains` is written for speed (``benchmarks/bvp_bench.py`` times it):
:func:`_exponent` is the formula above, with W taken from :math:`q = c - 1 - \\ln r` by the kernels
of :mod:`pdlib.lambertw` (:math:`-r e^{-c} = -e^{-1-q}` underflows where :math:`q` does not), each
intermediate written into a row of a scratch array; :func:`arrival_gains` walks the requests in
blocks of :data:`_BLOCK`, reusing one scratch array of :data:`_WORK` + 1 rows that stays in the
processor's cache, and :func:`_gains` writes each block's gains straight into the result. Only
the first failing request is explained, after the loop (:func:`_infeasible_message`). The
chapter "PD control as a boundary-value problem" derives every formula used here; the appendix
"How pdlib computes it" measures the speed and the accuracy.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import elementwise

from . import _validate
from .lambertw import e_lower_unchecked, y_upper_unchecked

#: Accepted values of ``on_infeasible``.
ON_INFEASIBLE = ("raise", "nan")

#: Accepted values of ``solution`` in :func:`arrival_gains_with_velocity`.
SOLUTIONS = ("stiff", "soft")

#: Rows of scratch space that :func:`_exponent` uses.
_WORK = 7

#: Requests are solved in blocks of this many, so that the scratch rows of one block stay in the
#: processor's cache.
_BLOCK = 16384


def _exponent(e0, v0, T, eps, overshoot, work=None):
    """``u = g T`` solving ``(c + u) exp(-u) = r`` on one branch (NaN where there is no real root).

    With ``a = c - 1 = v0 T / e0`` and ``ln r = ln(eps / |e0|)`` the Lambert W argument is
    ``z = -r e^{-c} = -exp(-1 - q)`` with ``q = a - ln r``, which stays finite where ``z``
    itself would underflow. On W_{-1} ``y = -W = c + u`` gives ``u = ln(y / r)``, free of the
    cancellation in ``y - c`` when ``c`` is large (``ln y = log1p(y - 1)``, from ``y - 1`` as the
    Lambert W kernel returns it); on W_0 ``u = y - c`` with ``y <= 1``.

    ``work`` is an optional ``(_WORK, e0.size)`` scratch array (the W_{-1} result is one of
    its rows, so a caller that passes it reads the result before the next call).
    """
    if work is None:
        work = np.empty((_WORK,) + np.shape(e0))
    a = np.multiply(v0, T, out=work[0])
    a /= e0
    log_r = np.abs(e0, out=work[1])
    np.divide(eps, log_r, out=log_r)
    np.log(log_r, out=log_r)
    q = np.subtract(a, log_r, out=work[2])
    if overshoot:
        u = y_upper_unchecked(q)
        u -= 1.0
        u -= a
    else:
        u = e_lower_unchecked(q, out=a, work=work[3:7])
        np.log1p(u, out=u)
        u -= log_r
    return u


def _gains(u, T, m, out=(None, None)):
    """``(k, b) = (m g^2, 2 m g)`` with ``g = u / T`` (into the arrays ``out``, if given)."""
    g = k = np.divide(u, T, out=out[0])
    b = np.multiply(m, g, out=out[1])
    k *= b
    b *= 2.0
    return k, b


def arrival_gains(x0, v0, x_d, T, eps, m=1.0, *, overshoot=False, on_infeasible="raise"):
    """Critically damped gains that put the particle at distance ``eps`` from ``x_d`` at time ``T``.

    The spring is anchored at ``x_d`` with ``b = 2 sqrt(k m)``; starting from ``(x0, v0)`` the
    particle is at ``x_d + eps sign(x0 - x_d)`` at ``t = T``, on the side it started from.

    Parameters
    ----------
    x0, v0 : array_like
        Initial position (m) and velocity (m/s).
    x_d : array_like
        Target (m), the anchor of the spring; ``x0 != x_d``.
    T : array_like
        Arrival time (s), > 0.
    eps : array_like
        Distance from ``x_d`` at ``T`` (m), > 0.
    m : array_like, optional
        Mass (kg), > 0. All arguments broadcast together.
    overshoot : bool, optional
        ``False`` (default): the stiffer solution, whose trajectory never crosses ``x_d``
        (branch W_{-1}). ``True``: the softer solution, which crosses ``x_d`` after ``T``
        (branch W_0); it exists only when the particle moves towards ``x_d`` fast enough (at the
        edge of the feasible set, where the two solutions merge, it only touches).
    on_infeasible : {'raise', 'nan'}, optional
        ``'raise'`` (default): a ValueError for the first infeasible request, naming the
        condition it breaks and the bound that would be feasible. ``'nan'``: NaN gains for
        every infeasible entry (including ``T <= 0``, ``eps <= 0``, ``m <= 0`` and
        ``x0 == x_d``), so that a large sweep runs to the end.

    Returns
    -------
    k, b : ndarray or float
        Stiffness (N/m) and damping (N s/m), ``b = 2 sqrt(k m)``, broadcast over the inputs.

    Raises
    ------
    ValueError
        NaN or infinite inputs; with ``on_infeasible='raise'`` also ``T <= 0``, ``eps <= 0``,
        ``m <= 0``, ``x0 == x_d``, and requests with no solution on the chosen branch (for
        example ``eps`` larger than any critically damped spring can leave the particle at
        ``T``; see :func:`arrival_distance_limit`).

    Examples
    --------
    From rest 1 m away, within 1 cm of the target after 2 s:

    >>> import numpy as np
    >>> k, b = arrival_gains(x0=1.0, v0=0.0, x_d=0.0, T=2.0, eps=0.01)
    >>> round(float(np.sqrt(k) * 2.0), 5)   # g T
    6.63835
    >>> bool(np.isclose(b, 2.0 * np.sqrt(k)))
    True
    """
    on_infeasible = _validate.one_of("on_infeasible", on_infeasible, ON_INFEASIBLE, quote=True)
    if not isinstance(overshoot, (bool, np.bool_)):
        raise ValueError(f"overshoot must be True or False, got {overshoot!r}")
    overshoot = bool(overshoot)
    strict = on_infeasible == "raise"
    x0 = _validate.real_array("x0", x0)
    v0 = _validate.real_array("v0", v0)
    x_d = _validate.real_array("x_d", x_d)
    if strict:
        T = _validate.positive("T", T)
        eps = _validate.positive("eps", eps)
        m = _validate.positive("m", m)
    else:
        T = _validate.real_array("T", T)
        eps = _validate.real_array("eps", eps)
        m = _validate.real_array("m", m)
    x0, v0, x_d, T, eps, m = _validate.broadcast(x0=x0, v0=v0, x_d=x_d, T=T, eps=eps, m=m)
    shape = x0.shape
    x0, v0, x_d, T, eps, m = (np.ravel(a) for a in (x0, v0, x_d, T, eps, m))
    n = x0.size
    k, b = np.empty(n), np.empty(n)
    ok = np.empty(n, dtype=bool)
    work = np.empty((_WORK + 1, min(n, _BLOCK)))  # scratch, reused by every block
    with np.errstate(all="ignore"):
        for lo in range(0, n, _BLOCK):
            blk = slice(lo, lo + _BLOCK)
            w = work[:, :min(_BLOCK, n - lo)]
            e0 = np.subtract(x0[blk], x_d[blk], out=w[_WORK])
            u = _exponent(e0, v0[blk], T[blk], eps[blk], overshoot, w)
            kb, _ = _gains(u, T[blk], m[blk], out=(k[blk], b[blk]))
            good = np.greater(u, 0.0, out=ok[blk])
            good &= np.isfinite(kb)
            if not strict:
                good &= (T[blk] > 0) & (eps[blk] > 0) & (m[blk] > 0) & (e0 != 0)
                np.copyto(k[blk], np.nan, where=~good)
                np.copyto(b[blk], np.nan, where=~good)
    if strict and not ok.all():
        bad = ~ok
        i = int(np.argmax(bad))
        x0i, v0i, x_di, Ti, epsi = (float(a[i]) for a in (x0, v0, x_d, T, eps))
        with np.errstate(all="ignore"):
            ui = float(_exponent(*(np.array([a]) for a in (x0i - x_di, v0i, Ti, epsi)),
                                 overshoot)[0])
        if x0i == x_di:
            msg = ("x0 must differ from x_d: a particle that starts on its target is at "
                   "distance 0, not eps, and no spring anchored there moves it")
            bad = x0 == x_d
        elif ui > 0:  # a solution exists but its stiffness does not fit in a double
            msg = (f"the stiffness for x0 = {x0i:g}, v0 = {v0i:g}, x_d = {x_di:g}, T = {Ti:g}, "
                   f"eps = {epsi:g} overflows a double")
        else:
            msg = _infeasible_message(x0i, v0i, x_di, Ti, epsi, overshoot)
        raise ValueError(msg + _where(bad.reshape(shape)))
    return _validate.unwrap(k.reshape(shape)), _validate.unwrap(b.reshape(shape))


def _where(bad):
    """Which entries of a request broke a rule, for an error message."""
    if bad.ndim == 0:
        return ""
    first = tuple(int(i) for i in np.unravel_index(np.argmax(bad), bad.shape))
    n = int(np.count_nonzero(bad))
    return (f" (entry {first}; {n} of {bad.size} requests fail; on_infeasible='nan' returns "
            "NaN for them instead)")


def _infeasible_message(x0, v0, x_d, T, eps, overshoot):
    """Why the request ``(x0, v0, x_d, T, eps)`` has no solution, with the feasible bound."""
    e0 = x0 - x_d
    a = v0 * T / e0  # c - 1: the drift of the start over T, as a fraction of e0
    alpha = v0 / e0  # 1/s
    rho = eps / abs(e0)
    head = (f"no critically damped spring anchored at x_d = {x_d:g} puts the particle from "
            f"x0 = {x0:g}, v0 = {v0:g} at distance eps = {eps:g} from x_d at T = {T:g}")
    if not overshoot:
        if a >= 0:
            bound = abs(e0) * (1.0 + a)
            why = (f"; not moving towards x_d, it is closer than {bound:.6g} (its distance at T "
                   f"with no spring at all) for every stiffness, so eps must be < {bound:.6g}")
            if alpha > 0:
                return head + why + f" (or, for this eps, T must be > {(rho - 1.0) / alpha:.6g})"
            return head + why + f", its distance |x0 - x_d| = {abs(e0):g} (at rest, for every T)"
        bound = abs(e0) * np.exp(a)
        why = (f"; moving towards x_d, it can be at most |x0 - x_d| exp(v0 T / (x0 - x_d)) = "
               f"{bound:.6g} from x_d at T, whether or not it crosses x_d later (overshoot=True "
               f"cannot help), so eps must be <= {bound:.6g}")
        if rho < 1.0:
            return head + why + f" (or, for this eps, T must be <= {np.log(rho) / alpha:.6g})"
        return head + why + f"; no T works while eps >= |x0 - x_d| = {abs(e0):g}"
    head = head.replace("at T =", "and cross x_d after T =")
    if a >= 0:
        return (head + "; a solution that crosses x_d needs the particle moving towards x_d "
                "(v0 of the sign of x_d - x0); use overshoot=False")
    lower, upper = abs(e0) * max(1.0 + a, 0.0), abs(e0) * np.exp(a)
    message = head + f"; crossing solutions need {lower:.6g} < eps <= {upper:.6g}"
    if rho < 1.0:  # max(1 + alpha T, 0) < rho <= exp(alpha T), solved for T
        message += (f" (or, for this eps, {(1.0 - rho) / -alpha:.6g} < T <= "
                    f"{np.log(rho) / alpha:.6g})")
    return message


class DistanceLimit(NamedTuple):
    """Largest distance from ``x_d`` at ``T`` (on the starting side), and whether it is reached."""

    eps: np.ndarray
    attained: np.ndarray


def arrival_distance_limit(x0, v0, x_d, T) -> DistanceLimit:
    """The largest ``eps`` that :func:`arrival_gains` can meet for these initial conditions.

    With ``a = v0 T / (x0 - x_d)``: when the particle is not moving towards ``x_d``
    (``a >= 0``) any spring leaves it closer than it would drift on its own, so the bound is
    ``|x0 - x_d| (1 + a)``, approached as the stiffness goes to 0 but not reached; when it moves
    towards ``x_d`` the bound is ``|x0 - x_d| exp(a)``, reached by the one spring for which the
    two solutions merge.

    Examples
    --------
    >>> lim = arrival_distance_limit(x0=1.0, v0=-1.0, x_d=0.0, T=1.0)
    >>> round(float(lim.eps), 6), bool(lim.attained)
    (0.367879, True)
    """
    x0, v0, x_d = (_validate.real_array(n, v) for n, v in (("x0", x0), ("v0", v0), ("x_d", x_d)))
    T = _validate.positive("T", T)
    x0, v0, x_d, T = _validate.broadcast(x0=x0, v0=v0, x_d=x_d, T=T)
    e0 = x0 - x_d
    with np.errstate(all="ignore"):
        a = v0 * T / e0
        eps = np.abs(e0) * np.where(a >= 0, 1.0 + a, np.exp(np.minimum(a, 0.0)))
    eps = np.where(e0 == 0, 0.0, eps)
    return DistanceLimit(_validate.unwrap(eps), _validate.unwrap((a < 0) & (e0 != 0), bool))


def arrival_root_count(x0, v0, x_d, T, eps):
    """How many positive exponents ``g`` put the particle at distance ``eps`` at ``T``: 0, 1 or 2.

    Two exactly when the particle moves towards ``x_d`` and
    ``max(1 + a, 0) < eps / |x0 - x_d| < exp(a)`` with ``a = v0 T / (x0 - x_d)``; the larger is
    the W_{-1} (never crossing) solution, the smaller the W_0 (crossing) one. A double root on
    the boundary counts once.

    Examples
    --------
    >>> [int(arrival_root_count(1.0, v0, 0.0, 1.0, 0.2)) for v0 in (0.5, -0.5, -1.2, -3.0)]
    [1, 1, 2, 0]
    """
    x0, v0, x_d, eps = (_validate.real_array(n, v)
                        for n, v in (("x0", x0), ("v0", v0), ("x_d", x_d), ("eps", eps)))
    T = _validate.positive("T", T)
    x0, v0, x_d, T, eps = _validate.broadcast(x0=x0, v0=v0, x_d=x_d, T=T, eps=eps)
    e0 = x0 - x_d
    with np.errstate(all="ignore"):
        a = v0 * T / e0
        r = eps / np.abs(e0)
        q = a - np.log(r)
        none = (q < 0) | ((a >= 0) & (r >= 1.0 + a)) | (eps <= 0) | (e0 == 0)
        two = (a < 0) & (q > 0) & (r > np.maximum(1.0 + a, 0.0))
    return _validate.unwrap(np.where(none, 0, np.where(two, 2, 1)), int)


def _remainder(u):
    """``S(u) = (e^u - 1 - u) / u^2 = sum_{n >= 2} u^(n-2) / n!`` without cancellation or underflow.

    A series below ``u = 1`` (20 terms reach 1e-19 there), ``(expm1(u) - u) / u^2`` above it;
    ``inf`` beyond ``u ~ 709``.
    """
    u = np.asarray(u, dtype=float)
    small = u < 1.0
    us = np.where(small, u, 0.0)
    term = np.full_like(us, 0.5)
    total = term.copy()
    for n in range(3, 23):
        term = term * us / n
        total += term
    ub = np.where(small, 1.0, u)
    with np.errstate(over="ignore", invalid="ignore"):
        big = (np.expm1(ub) - ub) / (ub * ub)
    return np.where(small, total, big)


def _one_minus_decay(u):
    """``h(u) = 1 - (1 + u) e^{-u} = u^2 e^{-u} S(u)``, the lever of the setpoint on ``x(T)``.

    This is ``scipy.special.gammainc(2, u)``, kept by hand for its accuracy: against mpmath on
    3000 points from 1e-150 to 700 it is within 2.5 units in the last place, gammainc within 258
    (45 at the median).
    """
    u = np.asarray(u, dtype=float)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        small = u < 1.0
        us = np.where(small, u, 0.0)
        return np.where(small, us * us * np.exp(-us) * _remainder(us),
                        -np.expm1(-u) - u * np.exp(-u))


def setpoint(g, x0, v0, x_d, T):
    """Where to anchor a critically damped spring of exponent ``g`` so that ``x(T) = x_d``.

    The position at ``T`` is linear in the setpoint ``s``; solving it gives
    ``s = x0 + (D - e^{-u} v0 T) / (1 - (1 + u) e^{-u})`` with ``u = g T`` and ``D = x_d - x0``.

    Examples
    --------
    >>> round(float(setpoint(g=2.0, x0=0.0, v0=0.0, x_d=1.0, T=1.0)), 6)   # 1 / (1 - 3 e^-2)
    1.683518
    """
    u, x0, v0, x_d, T = _exponent_and_state(g, x0, v0, x_d, T)
    return _validate.unwrap(_setpoint(u, x0, v0, x_d, T))


def _exponent_and_state(g, x0, v0, x_d, T):
    """Validate the exponent, start and target of a critically damped motion; ``u = g T``."""
    g = _validate.positive("g", g)
    x0, v0, x_d = (_validate.real_array(n, v) for n, v in (("x0", x0), ("v0", v0), ("x_d", x_d)))
    T = _validate.positive("T", T)
    return g * T, x0, v0, x_d, T


def _setpoint(u, x0, v0, x_d, T):
    with np.errstate(under="ignore"):
        return x0 + (x_d - x0 - np.exp(-u) * v0 * T) / _one_minus_decay(u)


def end_velocity(g, x0, v0, x_d, T):
    """Velocity at ``T`` of the particle that :func:`setpoint` puts at ``x_d`` at ``T``.

    ``v(T) = (A(u) D + B(u) v0 T) / T`` with ``u = g T``, ``D = x_d - x0``,
    ``A = u^2 / (e^u - 1 - u)`` and ``B = e^{-u}(1 - u - A)``. It tends to ``2 D / T - v0`` as
    ``g -> 0`` and to 0 as ``g -> infinity``.

    Examples
    --------
    >>> round(float(end_velocity(g=2.0, x0=0.0, v0=0.0, x_d=1.0, T=1.0)), 6)   # 4 / (e^2 - 3)
    0.911358
    """
    u, x0, v0, x_d, T = _exponent_and_state(g, x0, v0, x_d, T)
    return _validate.unwrap(_end_velocity(u, x0, v0, x_d, T))


def _end_velocity(u, x0, v0, x_d, T):
    """:func:`end_velocity` at ``u = g T``, with ``A = 1 / S(u)`` (:func:`_remainder`)."""
    with np.errstate(over="ignore", under="ignore", divide="ignore"):
        A = 1.0 / _remainder(u)
        B = np.exp(-u) * (1.0 - u - A)
    return (A * (x_d - x0) + B * (v0 * T)) / T


def _extremum_exponent(p):
    """``u* = p + W_0(-p e^{-p})`` for ``p > 1``: where ``d v(T) / du = 0`` (``p = v0 T / D``)."""
    p = np.asarray(p, dtype=float)
    q = p - 1.0 - np.log(p)  # -p e^{-p} = -exp(-1 - q)
    return p - y_upper_unchecked(np.maximum(q, 0.0))


class VelocityRange(NamedTuple):
    """The end velocities :func:`arrival_gains_with_velocity` can meet: from ``low`` to ``high``.

    ``low_closed`` / ``high_closed`` say whether that end is reached (by a finite, positive
    stiffness) or only approached.
    """

    low: np.ndarray
    high: np.ndarray
    low_closed: np.ndarray
    high_closed: np.ndarray


def reachable_end_velocities(x0, v0, x_d, T) -> VelocityRange:
    """End velocities at ``x_d`` at time ``T`` that some critically damped spring and setpoint meet.

    As the exponent runs from 0 to infinity the end velocity runs from ``2 D / T - v0``
    (``D = x_d - x0``) to 0, neither reached. With ``p = v0 T / D`` it is monotone when
    ``p <= 1``; when ``p > 1`` (the particle already moves towards ``x_d`` faster than the mean
    speed ``D / T``) it has one extremum, ``v0 exp(-u*)`` at ``u* = p + W_0(-p e^{-p})``, which is
    reached and widens the range beyond the two limits.

    Examples
    --------
    >>> r = reachable_end_velocities(x0=0.0, v0=0.0, x_d=1.0, T=1.0)
    >>> float(r.low), float(r.high), bool(r.low_closed), bool(r.high_closed)
    (0.0, 2.0, False, False)
    >>> r = reachable_end_velocities(x0=0.0, v0=3.0, x_d=1.0, T=1.0)
    >>> float(r.low), round(float(r.high), 6), bool(r.high_closed)
    (-1.0, 0.178561, True)
    """
    x0, v0, x_d = (_validate.real_array(n, v) for n, v in (("x0", x0), ("v0", v0), ("x_d", x_d)))
    T = _validate.positive("T", T)
    x0, v0, x_d, T = _validate.broadcast(x0=x0, v0=v0, x_d=x_d, T=T)
    kinds = (float, float, bool, bool)
    return VelocityRange(*map(_validate.unwrap, _reachable(x0, v0, x_d, T), kinds))


def _reachable(x0, v0, x_d, T):
    """:func:`reachable_end_velocities` on validated arrays broadcast together."""
    D = x_d - x0
    lim0 = 2.0 * D / T - v0
    with np.errstate(all="ignore"):
        p = np.where(D != 0, v0 * T / np.where(D != 0, D, 1.0), 0.0)
        bend = p > 1.0
        extreme = v0 * np.exp(-_extremum_exponent(np.where(bend, p, 2.0)))
    lo_ends = np.minimum(lim0, 0.0)
    hi_ends = np.maximum(lim0, 0.0)
    low = np.where(bend & (D < 0), extreme, lo_ends)
    high = np.where(bend & (D > 0), extreme, hi_ends)
    return VelocityRange(low, high, bend & (D < 0), bend & (D > 0))


#: Search interval of ln(g T): below e^-690 the end velocity equals its g -> 0 limit to the last
#: digit, above e^9.2 (u = 10^4) e^{-u} underflows and it equals 0.
_LOG_U_MIN, _LOG_U_MAX = -690.0, 9.2

#: Tolerances of the root in ln(g T).
_LOG_U_TOLERANCES = {"xatol": 1e-15, "xrtol": 4 * np.finfo(float).eps}


def _velocity_miss(log_u, x0, v0, x_d, v_d, T):
    """End velocity minus ``v_d`` at the exponent ``u = exp(log_u)``."""
    return _end_velocity(np.exp(log_u), x0, v0, x_d, T) - v_d


def arrival_gains_with_velocity(x0, v0, x_d, v_d, T, m=1.0, *, solution="stiff"):
    """Critically damped gains and setpoint reaching ``x_d`` with velocity ``v_d`` at ``T``.

    For a trial exponent ``g`` the position condition ``x(T) = x_d`` fixes the setpoint in
    closed form (:func:`setpoint`), leaving the one equation ``end_velocity(g) = v_d``. It is
    solved for every request at once by :func:`scipy.optimize.elementwise.find_root` (Chandrupatla's
    method) in ``ln(g T)`` on a bracket that contains exactly one root: the whole half-line when
    the end velocity is monotone in ``g``, otherwise the side of its extremum ``u*``
    (:func:`reachable_end_velocities`) that ``solution`` asks for.

    Parameters
    ----------
    x0, v0 : float or array_like
        Initial position (m) and velocity (m/s).
    x_d, v_d : float or array_like
        Position (m) and velocity (m/s) required at ``T``.
    T : float or array_like
        Arrival time (s), > 0.
    m : float or array_like, optional
        Mass (kg), > 0. Arrays broadcast; each entry is solved on its own.
    solution : {'stiff', 'soft'}, optional
        Where two exponents meet the request (only when ``v0 T / (x_d - x0) > 1``): the larger
        (``'stiff'``, default; it is the continuation of the single solution of the monotone
        case) or the smaller (``'soft'``). Where only one exists it is returned either way.

    Returns
    -------
    k, b, setpoint : ndarray or float
        Stiffness (N/m), damping ``b = 2 sqrt(k m)`` (N s/m) and the spring's anchor (m).

    Raises
    ------
    ValueError
        NaN or infinite inputs, ``T <= 0``, ``m <= 0``, and ``v_d`` outside the reachable range,
        which the message states; also a particle at rest on its target (``x0 == x_d``,
        ``v0 == 0``), for which the gains are not determined. For an array, the first entry
        that breaks a rule is named.

    Examples
    --------
    >>> k, b, s = arrival_gains_with_velocity(x0=0.0, v0=0.0, x_d=1.0, v_d=0.8, T=1.0, m=2.0)
    >>> round(float(k), 4), round(float(b), 4), round(float(s), 6)
    (10.4007, 9.1217, 1.504647)
    """
    solution = _validate.one_of("solution", solution, SOLUTIONS, quote=True)
    x0, v0, x_d, v_d = (_validate.real_array(n, v)
                        for n, v in (("x0", x0), ("v0", v0), ("x_d", x_d), ("v_d", v_d)))
    T = _validate.positive("T", T)
    m = _validate.positive("m", m)
    arrays = _validate.broadcast(x0=x0, v0=v0, x_d=x_d, v_d=v_d, T=T, m=m)
    shape = arrays[0].shape
    x0, v0, x_d, v_d, T, m = (np.ravel(a) for a in arrays)
    args = (x0, v0, x_d, v_d, T)
    D = x_d - x0
    rng = _reachable(x0, v0, x_d, T)
    with np.errstate(all="ignore"):
        rest = (D == 0) & (v0 == 0)
        inside = (np.where(rng.low_closed, rng.low <= v_d, rng.low < v_d)
                  & np.where(rng.high_closed, v_d <= rng.high, v_d < rng.high))
        # one extremum at u* where p > 1: search the side of it that holds the answer
        p = np.where(D != 0, v0 * T / np.where(D != 0, D, 1.0), 0.0)
        bend = p > 1.0
        log_star = np.log(_extremum_exponent(np.where(bend, p, 2.0)))
        f_star = _velocity_miss(log_star, *args)
        f_min = _velocity_miss(np.full_like(x0, _LOG_U_MIN), *args)
        f_max = _velocity_miss(np.full_like(x0, _LOG_U_MAX), *args)
        # u > u* runs from the extremum to 0, u < u* from 2 D / T - v0 to the extremum
        stiff = np.sign(f_max) * np.sign(f_star) < 0
        soft = np.sign(f_min) * np.sign(f_star) < 0
        # v_d is the extremum, to rounding
        near = np.abs(f_star) <= 16 * np.finfo(float).eps * (np.abs(v_d) + np.abs(v0))
        at_star = bend & (near | ~(stiff | soft))
        above = bend & stiff & ((solution == "stiff") | ~soft)  # search u > u*
        below = bend & ~above  # search u < u*
        lo, f_lo = np.where(above, log_star, _LOG_U_MIN), np.where(above, f_star, f_min)
        hi, f_hi = np.where(below, log_star, _LOG_U_MAX), np.where(below, f_star, f_max)
        unresolved = ~at_star & (np.sign(f_lo) * np.sign(f_hi) >= 0)
    bad = rest | ~inside | unresolved
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(_velocity_message(i, x0, v0, x_d, v_d, T, rng, rest[i], inside[i]))
    log_u = log_star.copy()
    solve = ~at_star
    if solve.any():
        res = elementwise.find_root(_velocity_miss, (lo[solve], hi[solve]),
                                    args=tuple(a[solve] for a in args),
                                    tolerances=_LOG_U_TOLERANCES)
        if not np.all(res.success):  # pragma: no cover - a valid bracket always converges
            raise RuntimeError("arrival_gains_with_velocity: root refinement did not converge")
        log_u[solve] = res.x
    u = np.exp(log_u)
    k, b = _gains(u, T, m)
    s = _setpoint(u, x0, v0, x_d, T)
    return tuple(_validate.unwrap(a.reshape(shape)) for a in (k, b, s))


def _velocity_message(i, x0, v0, x_d, v_d, T, rng, rest, inside):
    """Why request ``i`` of :func:`arrival_gains_with_velocity` cannot be met."""
    x0, v0, x_d, v_d, T, low, high = (float(a[i]) for a in (x0, v0, x_d, v_d, T, rng.low,
                                                            rng.high))
    if rest:
        return (f"the particle is at rest on its target (x0 = x_d = {x0:g}, v0 = 0): it stays "
                "there with any spring anchored at x_d, so the request does not determine the "
                "gains")
    span = (f"{'[' if rng.low_closed[i] else '('}{low:.6g}, {high:.6g}"
            f"{']' if rng.high_closed[i] else ')'}")
    if not inside:
        return (f"v_d = {v_d:g} cannot be met at x_d = {x_d:g}, T = {T:g} from x0 = {x0:g}, "
                f"v0 = {v0:g}: the reachable end velocities are {span}")
    return (f"v_d = {v_d:g} lies within rounding of an open end of the reachable range {span}; "
            "no finite, positive stiffness resolves it in double precision")

