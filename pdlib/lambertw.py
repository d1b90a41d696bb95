"""The two real branches of the Lambert W function, vectorized in pure numpy.

:math:`W(z)` solves :math:`w e^w = z`. On the real line it has two branches that meet at the
branch point :math:`z = -1/e`, :math:`w = -1`:

- :math:`W_0` on :math:`[-1/e, \\infty)`, with :math:`w \\ge -1`;
- :math:`W_{-1}` on :math:`[-1/e, 0)`, with :math:`w \\le -1`.

:func:`scipy.special.lambertw` evaluates the complex function by Halley's iteration on
:math:`w e^w - z`; this module evaluates the two real branches only, from an explicit starting
value that is already good to a few parts in :math:`10^4`, followed by a fixed number of steps on
the logarithmic form of the equation: one quartically convergent Fritsch step on :math:`W_{-1}`,
two Halley steps on :math:`W_0` (so there is no branching and no convergence loop: every entry
costs the same few array operations). Near the branch point the argument enters through
its distance from :math:`-1/e`, computed in two-word arithmetic, which keeps the result accurate
to a few units in the last place where a direct evaluation loses half of its digits.

Measured reasons for not calling :func:`scipy.special.lambertw` (scipy 1.17, numpy 2.4, one
million arguments ``z = -exp(-1 - q)`` with ``q`` uniform on [0, 30]):

- speed: on :math:`W_{-1}` scipy takes 278 ms, :func:`lambertw` 38 ms and :func:`lambertw_negexp`
  20 ms; the kernel :func:`e_lower_unchecked` that :mod:`pdlib.bvp` calls runs at about 40 million
  arguments per second. On :math:`W_0` :func:`lambertw` and scipy both take about 105 ms;
- accuracy next to the branch point: at ``z = -1/e + 1e-10`` scipy's relative error is 2e-5 on
  :math:`W_{-1}` and 2e-12 on :math:`W_0` (3e-7 and 3e-10 at ``1e-14``); here it is below 1.2e-16;
- underflow: for ``q > 744`` the argument ``z`` rounds to 0 and scipy returns ``-inf`` on
  :math:`W_{-1}`, while ``lambertw_negexp(800.0)`` is ``-807.694...``.

On the negative axis both branches are written :math:`w = -y` with :math:`y > 0` solving

.. math:: y - 1 - \\ln y = q, \\qquad z = -e^{-1-q}, \\quad q \\ge 0,

with :math:`y \\ge 1` on :math:`W_{-1}` and :math:`y \\le 1` on :math:`W_0`. :func:`lambertw_negexp`
takes :math:`q` itself, which is how the boundary-value solve of :mod:`pdlib.bvp` meets the
function: there :math:`q` is known in closed form while :math:`z` itself may underflow.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial.polynomial import polyval

from . import _validate

#: 1/e as a two-word sum ``_INV_E_HI + _INV_E_LO`` (``_INV_E_HI`` is the double nearest 1/e).
_INV_E_HI = 0.36787944117144233
_INV_E_LO = -1.2428753672788363e-17

#: The double nearest the branch point -1/e. It lies 1.2e-17 *below* -1/e, outside the real
#: domain; it is accepted and mapped to W = -1, the value at the true branch point.
BRANCH_POINT = -_INV_E_HI

#: Coefficients of y = 1 + sum_n a_n s^n solving y - 1 - ln y = s^2 / 2 (s = +sqrt(2q) on
#: W_{-1}, -sqrt(2q) on W_0); derived with sympy in tests/test_lambertw.py.
_SERIES_S = (
    1.0,
    1.0 / 3.0,
    1.0 / 36.0,
    -1.0 / 270.0,
    1.0 / 4320.0,
    1.0 / 17010.0,
    -139.0 / 5443200.0,
    1.0 / 204120.0,
)

#: Coefficients n^(n-1) / n! of -W_0(-t) = sum_n c_n t^n (n = 1..8).
_SERIES_T = (1.0, 1.0, 1.5, 8.0 / 3.0, 125.0 / 24.0, 54.0 / 5.0, 16807.0 / 720.0, 16384.0 / 315.0)

#: Barry et al.'s (2000) starting value for W_{-1}, relative error below 2.6e-4.
_M1, _M2, _M3 = 0.3361, -0.0042, -0.0201
_LOG_M2 = float(np.log(-_M2 / np.sqrt(2.0)))  # ln(|M2| / sqrt 2), folded into the exponential

#: Guard added to divisors that vanish only at the branch point itself.
_TINY = 1e-300


def _halley(y, residual, lower, d=None, den=None):
    """One Halley step on ``f(y) = y - ln y - (1 + q)``, in place, given the residual ``f(y)``.

    With ``f' = (y - 1) / y`` and ``f'' = 1 / y^2`` Halley's update is
    ``y - f y / ((y - 1) - f / (2 (y - 1)))``. ``lower`` says which branch: on W_{-1}
    (``y >= 1``) the guard is added to ``y - 1``, on W_0 (``y <= 1``) subtracted, so that the
    update is 0 (not 0/0) at the branch point. ``residual`` is overwritten; ``d`` and ``den``
    are optional work arrays.
    """
    d = np.subtract(y, 1.0, out=d)
    d += _TINY if lower else -_TINY
    den = np.multiply(residual, 0.5, out=den)
    den /= d
    np.subtract(d, den, out=den)
    residual *= y
    residual /= den
    y -= residual
    return y


def _flat(func):
    """Run an array kernel on a 1-d view of its first argument (in-place steps need arrays)."""

    def wrapper(q, *args, **kw):
        q = np.asarray(q, dtype=float)
        t = kw.get("t")
        if t is not None:
            kw["t"] = np.asarray(t, dtype=float).reshape(-1)
        return func(q.reshape(-1), *args, **kw).reshape(q.shape)

    wrapper.__doc__, wrapper.__name__ = func.__doc__, func.__name__
    return wrapper


def e_lower_unchecked(q, out=None, work=None):
    """``e = y - 1 >= 0`` with ``y = -W_{-1}(-exp(-1 - q))``, for ``q >= 0``.

    Arguments are trusted: validated by the caller (``q`` a 1-d float array).

    Barry et al.'s starting value, written for ``e`` (so that it keeps its digits next to the
    branch point, where ``y`` rounds to 1), then one Fritsch step (Fritsch, Shafer & Crowley
    1973). On ``w e^w = z`` with ``w = -y`` that step is ``y <- y (1 + delta)``,
    ``delta = (f / d) (Q - f) / (Q - 2f)`` with the residual ``f = y - ln y - (1 + q)``,
    ``d = 1 - y`` and ``Q = 2 d (d + 2f/3)``; in terms of ``e``, ``w = f / e`` and ``v = f / e^2``
    it is ``e <- e - (1 + e) w (1 - 2w/3 - v/2) / (1 - 2w/3 - v)``. It converges quartically:
    from the start's relative error of 2.6e-4 it leaves below 5e-17 (in exact arithmetic).
    ``w`` and ``v`` stay small as ``e -> 0``: there ``f`` is of order ``e`` times the start's
    error, itself of order ``e^2``.

    Rounding in ``f`` (of order eps ``e``) leaves ``e`` accurate to a few eps ``y`` in absolute
    terms, which is the precision of ``y`` and of ``ln y = log1p(e)``; below ``e ~ 1e-16``, where
    ``y`` rounds to 1, ``e`` itself is only good to some tens of percent.

    ``out`` (shaped like ``q``) receives the result; ``work`` is an optional ``(4, q.size)``
    scratch array (or four such arrays), so that a blocked caller allocates nothing per block.
    """
    if work is None:
        work = np.empty((4,) + q.shape)
    r, x, w, t = work
    np.sqrt(q, out=r)
    # Barry et al.: y = 1 + q + (2/M1) (1 - 1/(1 + M1 sqrt(q/2) / (1 + M2 q exp(M3 sqrt q)))),
    # i.e. e = q + r / (1/sqrt2 + (M1/2) r + (M2/sqrt2) q exp(M3 r)); relative error < 2.6e-4
    np.multiply(r, _M3, out=x)
    x += _LOG_M2
    np.exp(x, out=x)
    x *= q
    e = np.multiply(r, 0.5 * _M1, out=out)
    e += np.sqrt(0.5)
    e -= x  # M2 < 0
    np.divide(r, e, out=e)
    e += q
    # one Fritsch step, e <- e - (f + w) R with (1 + e) w = f + w and, multiplying by e / 2
    # (v e = w), R = (e - 2f/3 - w/2) / (e - 2f/3 - w)
    f = np.log1p(e, out=x)
    np.subtract(e, f, out=f)
    f -= q  # residual
    num = np.add(e, _TINY, out=r)  # e, kept away from 0 (where f = 0 too: q = 0)
    np.divide(f, num, out=w)
    num -= np.multiply(f, 2.0 / 3.0, out=t)
    f += w
    half_w = np.multiply(w, 0.5, out=w)
    num -= half_w
    den = np.subtract(num, half_w, out=t)
    num /= den
    f *= num
    e -= f
    return e


@_flat
def _y_lower(q):
    """``y = -W_{-1}(-exp(-1 - q)) >= 1`` for ``q >= 0`` (validated 1-d arrays)."""
    y = e_lower_unchecked(q)
    y += 1.0
    return y


@_flat
def y_upper_unchecked(q, t=None):
    """``y = -W_0(-exp(-1 - q))`` in ``(0, 1]`` for ``q >= 0``.

    Arguments are trusted: validated by the caller (``q`` a float array of any shape).
    ``t`` is the argument ``-z = exp(-1 - q)`` when the caller knows it exactly; otherwise it is
    formed from ``q``. Away from the branch point the residual is formed from ``t``, which keeps
    the result accurate to a few eps for every ``q`` (``y - 1 - ln y - q`` would cancel to eps q).
    """
    s = np.sqrt(2.0 * q)
    near = ~(s >= 1.5)  # NaN (q < 0, no real W) goes with the series, which keeps it NaN
    y_near = 1.0 + polyval(-s, (0.0,) + _SERIES_S)
    # exp(-q) / e, not exp(-1 - q): rounding 1 + q would cost a relative error of eps q
    tt = np.exp(-q) * _INV_E_HI if t is None else t
    y = np.where(near, y_near, polyval(tt, (0.0,) + _SERIES_T))
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(2):
            # away from the branch point y - 1 - ln y - q cancels to ~eps q; ln(t / y) + y does not
            res = np.where(near, (y - 1.0) - np.log(y) - q, y + np.log(tt / y))
            y = _halley(y, res, lower=False)
    # for q > 744 the answer, about exp(-1 - q), is below the smallest double
    return np.where(tt > 0, y, 0.0)


@_flat
def _w_positive(z):
    """``W_0(z)`` for ``z > 0`` (Winitzki's starting value, then two Halley steps)."""
    lg = np.log1p(z)
    w = lg * (1.0 - np.log1p(lg) / (2.0 + lg))
    for _ in range(2):
        f = w + np.log(w / z)  # w + ln w - ln z
        wp1 = w + 1.0
        w = w - 2.0 * f * w * wp1 / (2.0 * wp1 * wp1 + f)
    return w


@_flat
def _q_of(z):
    """``q = -ln(-e z) >= 0`` for ``-1/e <= z < 0``, exact to rounding near the branch point."""
    d = (z + _INV_E_HI) + _INV_E_LO  # z + 1/e in two-word arithmetic (exact near -1/e)
    d *= np.e  # 1 + e z
    np.maximum(d, 0.0, out=d)
    with np.errstate(divide="ignore"):
        return np.where(d < 0.5, -np.log1p(-d), -np.log(-z) - 1.0)


def _check_branch(branch):
    if isinstance(branch, bool) or branch not in (0, -1):
        raise ValueError(f"branch must be 0 or -1 (the two real branches), got {branch!r}")
    return int(branch)


def lambertw(z, branch=0):
    """Real Lambert W: the solution ``w`` of ``w exp(w) = z`` on branch 0 or -1.

    Parameters
    ----------
    z : array_like
        Argument. ``z >= -1/e`` for ``branch=0``; ``-1/e <= z < 0`` for ``branch=-1``. The
        double nearest -1/e (:data:`BRANCH_POINT`, which lies just below it) is accepted and
        gives -1.
    branch : {0, -1}
        ``0`` for the principal branch (``w >= -1``), ``-1`` for the lower one (``w <= -1``).

    Returns
    -------
    ndarray or float
        Real ``W_branch(z)``, broadcast like ``z``; relative error a few units in the last
        place over the whole domain, including next to the branch point and next to 0.

    Raises
    ------
    ValueError
        For NaN or infinite ``z``, ``z`` outside the branch's real domain, or a branch other
        than 0 and -1.

    Examples
    --------
    >>> import numpy as np
    >>> w = lambertw(1.0)
    >>> bool(np.isclose(w * np.exp(w), 1.0))
    True
    >>> lambertw(-0.2, branch=-1) < -1 < lambertw(-0.2)
    True
    """
    branch = _check_branch(branch)
    z = _validate.real_array("z", z)
    if np.any(z < BRANCH_POINT):
        raise ValueError(
            f"z must be >= -1/e = {BRANCH_POINT!r} for a real W, got "
            f"{_validate.describe(z, z < BRANCH_POINT)}"
        )
    if branch == -1 and np.any(z >= 0):
        raise ValueError(f"z must be < 0 on branch -1, got {_validate.describe(z, z >= 0)}")
    if branch == -1:
        return _validate.unwrap(-_y_lower(_q_of(z)))
    neg = z < 0
    zn = np.where(neg, z, -0.1)
    with np.errstate(divide="ignore", invalid="ignore"):
        w_neg = -y_upper_unchecked(_q_of(zn), t=-zn)
        w_pos = _w_positive(np.where(neg | (z == 0), 1.0, z))
    return _validate.unwrap(np.where(neg, w_neg, np.where(z == 0, 0.0, w_pos)))


def lambertw_negexp(q, branch=-1):
    """``W_branch(-exp(-1 - q))`` for ``q >= 0``, computed from ``q`` rather than from ``z``.

    Where ``q`` is known in closed form this form is both more accurate and safer than
    :func:`lambertw`: ``q`` is the distance from the branch point on a logarithmic scale, so it
    resolves arguments next to ``-1/e`` that a double cannot tell apart, and arguments next to 0
    (large ``q``) whose ``z = -exp(-1 - q)`` underflows to zero.

    Parameters
    ----------
    q : array_like
        ``q >= 0``, finite.
    branch : {-1, 0}
        Lower (default) or principal branch.

    Returns
    -------
    ndarray or float
        The real ``W``; ``<= -1`` on branch -1, in ``[-1, 0)`` on branch 0.

    Examples
    --------
    >>> import numpy as np
    >>> w = lambertw_negexp(1.0)
    >>> bool(np.isclose(w * np.exp(w), -np.exp(-2.0)))
    True
    >>> round(lambertw_negexp(2000.0), 6)  # W_{-1}(-exp(-2001)): that argument underflows
    -2008.605196
    """
    branch = _check_branch(branch)
    q = _validate.nonnegative("q", q)
    y = _y_lower(q) if branch == -1 else y_upper_unchecked(q)
    return _validate.unwrap(-y)
