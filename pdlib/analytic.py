"""Closed-form motion of the PD-controlled particle.

For :math:`m\\ddot x + b(\\dot x - v_d) + k(x - x_d) = 0` with constant ``x_d`` and ``v_d`` the
error :math:`e = x - x_\\infty` about the resting point :math:`x_\\infty = x_d + (b/k) v_d`
obeys the homogeneous equation of the paper's (1), whose flow is

.. math::

    \\begin{pmatrix} e(t) \\\\ v(t) \\end{pmatrix}
    = e^{\\sigma t}\\Big[C(t)\\,I + S(t)\\,(A - \\sigma I)\\Big]
      \\begin{pmatrix} e_0 \\\\ v_0 \\end{pmatrix},
    \\qquad A = \\begin{pmatrix} 0 & 1 \\\\ -k/m & -b/m \\end{pmatrix},

with :math:`\\sigma = -b/(2m)`, :math:`\\delta^2 = \\sigma^2 - k/m`, :math:`C = \\cosh(\\delta t)`
and :math:`S = \\sinh(\\delta t)/\\delta`. Both :math:`C` and :math:`S` are entire functions of
:math:`q = \\delta^2 t^2` (cos and sin for :math:`q < 0`, the underdamped case; 1 and ``t`` at
:math:`q = 0`, the critically damped case), so one formula covers the three regimes and is
continuous across critical damping with no cancellation. When :math:`q > 1` (well overdamped)
the two real exponentials are used directly so that nothing overflows.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.special import exprel

from . import _validate


class Modes(NamedTuple):
    """The regime quantities of ``m x'' + b x' + k x = 0``, from :func:`modes`.

    ``sigma = -b / (2 m)`` is the decay rate of the envelope and ``d2 = (b^2 - 4 k m) / (4 m^2)``
    the discriminant :math:`\\delta^2` (> 0 overdamped, 0 critical, < 0 underdamped). Where
    ``d2 > 0`` the characteristic roots are real: ``slow = sigma + delta`` and
    ``fast = sigma - delta``; both are NaN where ``d2 <= 0``.
    """

    sigma: np.ndarray
    d2: np.ndarray
    slow: np.ndarray
    fast: np.ndarray


def modes(m, k, b) -> Modes:
    """Decay rate, discriminant and real characteristic roots of the particle.

    The slow root is computed as ``-(k/m) / (-sigma + delta)``, which equals ``sigma + delta``
    without the cancellation of that sum when ``delta`` is close to ``-sigma`` (a well
    overdamped particle). Arguments are trusted: validated by the caller (float arrays, or
    floats, that broadcast).

    Examples
    --------
    >>> md = modes(1.0, 2.0, 3.0)  # roots of s^2 + 3 s + 2: -1 and -2
    >>> float(md.sigma), float(md.d2), float(md.slow), float(md.fast)
    (-1.5, 0.25, -1.0, -2.0)
    """
    sigma = -b / (2.0 * m)
    d2 = (b * b - 4.0 * k * m) / (4.0 * m * m)
    with np.errstate(invalid="ignore", divide="ignore"):
        delta = np.sqrt(np.where(d2 > 0, d2, np.nan))
        slow = -(k / m) / (-sigma + delta)  # sigma + delta without cancellation
        fast = sigma - delta
    return Modes(sigma, d2, slow, fast)


def _arrays(t, m, k, b):
    """``t, m, k, b`` as float arrays broadcast together."""
    return np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (t, m, k, b)))


def flow(t, m, k, b):
    """The state-transition matrix :math:`\\Phi(t) = e^{A t}` of the unforced particle.

    Parameters
    ----------
    t : array_like
        Times (s), any sign, broadcast against the parameters.
    m, k, b : array_like
        Mass (> 0), stiffness (>= 0) and damping (>= 0). Arguments are trusted: validated by
        the caller (call through :func:`response` or validate first).

    Returns
    -------
    phi00, phi01, phi10, phi11 : ndarray
        The entries of :math:`\\Phi(t)`, so that ``x(t) = phi00 x0 + phi01 v0`` and
        ``v(t) = phi10 x0 + phi11 v0`` for ``m x'' + b x' + k x = 0``.

    Examples
    --------
    Half a period of the undamped spring reverses the state:

    >>> import numpy as np
    >>> [round(float(p), 12) + 0.0 for p in flow(np.pi, 1.0, 1.0, 0.0)]
    [-1.0, 0.0, 0.0, -1.0]
    """
    t, m, k, b = _arrays(t, m, k, b)
    return _flow(t, m, k, modes(m, k, b))


def _flow(t, m, k, md):
    """:func:`flow` on broadcast float arrays, given the particle's :func:`modes`."""
    sigma, d2 = md.sigma, md.d2
    w2 = k / m
    q = d2 * t * t
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        # |q| <= 1, or any q < 0: e^{sigma t} times bounded C and S
        root = np.sqrt(np.abs(q))
        c = np.where(q >= 0, np.cosh(np.minimum(root, 1.0)), np.cos(root))
        sinc_h = np.where(
            root > 0, np.sinh(np.minimum(root, 1.0)) / np.where(root > 0, root, 1.0), 1.0
        )
        s_over_t = np.where(q >= 0, sinc_h, np.sinc(root / np.pi))
        e = np.exp(sigma * t)
        es, s = e * c, e * s_over_t * t  # e^{sigma t} C and e^{sigma t} S
        p00 = es - sigma * s
        p01 = s
        p11 = es + sigma * s
        # q > 1: two well-separated real exponentials, written without overflow
        big = q > 1.0
        if big.any():
            slow, fast = md.slow, md.fast
            e_s, e_f = np.exp(slow * t), np.exp(fast * t)
            two_delta = 2.0 * np.sqrt(np.where(big, d2, 1.0))
            p00 = np.where(big, (-fast * e_s + slow * e_f) / two_delta, p00)
            p01 = np.where(big, (e_s - e_f) / two_delta, p01)
            p11 = np.where(big, (slow * e_s - fast * e_f) / two_delta, p11)
    p10 = -w2 * p01
    return p00, p01, p10, p11


def response(t, x0, v0, m, k, b, x_d=0.0, v_d=0.0):
    """Closed-form position and velocity of :math:`m\\ddot x + b(\\dot x - v_d) + k(x - x_d) = 0`.

    Valid in all three regimes (overdamped, critically damped, underdamped), and for ``k = 0``
    (a damper alone, which drifts towards velocity ``v_d``). Vectorized: every argument
    broadcasts against every other, so ``t[:, None]`` with parameter arrays of shape ``(n,)``
    gives results of shape ``(len(t), n)``.

    Parameters
    ----------
    t : array_like
        Times (s) since the initial state.
    x0, v0 : array_like
        Initial position and velocity.
    m, k, b : array_like
        Mass (> 0), stiffness (>= 0), damping (>= 0).
    x_d, v_d : array_like, optional
        Constant target position and desired velocity (default 0).

    Returns
    -------
    x, v : ndarray or float
        Position and velocity at the times ``t``.

    Raises
    ------
    ValueError
        For m <= 0, k < 0, b < 0, or any NaN or infinite argument.

    Examples
    --------
    The critically damped particle of the paper's equation (2), ``x = e^{-gt}(x0 + (v0 + g x0) t)``:

    >>> import numpy as np
    >>> x, v = response(1.0, x0=1.0, v0=0.0, m=1.0, k=4.0, b=4.0)
    >>> bool(np.isclose(x, np.exp(-2.0) * (1.0 + 2.0)))
    True
    """
    t = _validate.real_array("t", t)
    x0 = _validate.real_array("x0", x0)
    v0 = _validate.real_array("v0", v0)
    m, k, b = _validate.particle(m, k, b)
    x_d = _validate.real_array("x_d", x_d)
    v_d = _validate.real_array("v_d", v_d)
    t, x0, v0, m, k, b, x_d, v_d = _validate.broadcast(
        t=t, x0=x0, v0=v0, m=m, k=k, b=b, x_d=x_d, v_d=v_d
    )
    x, v = response_unchecked(t, x0, v0, m, k, b, x_d, v_d)
    return _validate.unwrap(x), _validate.unwrap(v)


def forced(t, m, k, b):
    """Position reached from rest under a unit constant force per unit mass.

    :math:`I(t) = \\int_0^t \\Phi_{01}(s)\\,ds` solves :math:`I'' + (b/m) I' + (k/m) I = 1`,
    :math:`I(0) = I'(0) = 0`. The constant target and desired velocity act on the particle as
    the force :math:`k x_d + b v_d`, so they enter the motion only through ``I`` and
    :math:`\\Phi_{01} = I'`. Computed without cancellation for every ``k >= 0``, including
    ``k = 0`` and stiffnesses so small that :math:`1 - \\Phi_{00}` would lose every digit:
    a power series where :math:`(k/m)t^2` is small and the exponentials are mild, a divided
    difference of ``exprel`` over the two real modes where they are well separated, and
    :math:`m (1 - \\Phi_{00}) / k` elsewhere.

    Parameters
    ----------
    t, m, k, b : array_like
        As in :func:`flow`; arguments are trusted: validated by the caller.

    Returns
    -------
    ndarray
        :math:`I(t)`, broadcast over the inputs.
    """
    t, m, k, b = _arrays(t, m, k, b)
    md = modes(m, k, b)
    return _forced(t, m, k, b, md, _flow(t, m, k, md)[0])


def _forced(t, m, k, b, md, p00):
    """:func:`forced` on broadcast float arrays, given :func:`modes` and :math:`\\Phi_{00}(t)`."""
    alpha, w2 = b / m, k / m
    q = md.d2 * t * t
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        out = (1.0 - p00) / w2
        big = q > 1.0
        if big.any():
            slow, fast = md.slow, md.fast
            split = t * (exprel(fast * t) - exprel(slow * t)) / (fast - slow)
            out = np.where(big, split, out)
    small = (w2 * t * t < 1e-2) & ~big
    if small.any():
        ts, a_t, w_t2 = t[small], alpha[small] * t[small], w2[small] * t[small] ** 2
        prev, cur = np.zeros_like(ts), 0.5 * ts * ts  # terms c_1 t, c_2 t^2
        total = cur.copy()
        for n in range(1, 40):  # c_{n+2} (n+2)(n+1) = -alpha (n+1) c_{n+1} - w2 c_n
            prev, cur = cur, (-a_t * (n + 1) * cur - w_t2 * prev) / ((n + 2) * (n + 1))
            total += cur
        out = np.array(out, dtype=float)
        out[small] = total
    return out


def response_unchecked(t, x0, v0, m, k, b, x_d, v_d):
    """:func:`response` on broadcast float arrays; the arguments are trusted (caller-validated)."""
    t, m, k, b = _arrays(t, m, k, b)
    md = modes(m, k, b)
    p00, p01, p10, p11 = _flow(t, m, k, md)
    force = (k * x_d + b * v_d) / m  # the target and desired velocity act as a constant force
    x = p00 * x0 + p01 * v0 + force * _forced(t, m, k, b, md, p00)
    v = p10 * x0 + p11 * v0 + force * p01
    return x, v


__all__ = ["Modes", "modes", "flow", "forced", "response", "response_unchecked"]
