"""Settling time: how long the PD-controlled particle takes to stay within a distance of its target.

The particle of :mod:`pdlib.model` (with no desired velocity) approaches its target ``x_d`` only
as :math:`t \\to \\infty`, so "arrival" has to be given a tolerance. :func:`time_to_within` returns
the *settling time*

.. math::

   T_\\varepsilon = \\inf\\{\\,t \\ge 0 : |x(s) - x_d| \\le \\varepsilon
   \\text{ for all } s \\ge t\\,\\},

the moment after which the particle never again leaves the band of half-width
:math:`\\varepsilon` around the target. It is computed exactly, not by sampling:

* The error :math:`e = x - x_d` is monotone between consecutive zeros of the velocity, and the
  velocity's zeros are known in closed form (at most one for :math:`t > 0` in the overdamped and
  critically damped cases; an arithmetic progression of period :math:`\\pi/\\omega_d` in the
  underdamped case, where the peaks :math:`|e|` shrink by the fixed factor
  :math:`e^{-\\pi\\zeta/\\sqrt{1-\\zeta^2}}` from one to the next).
* So the last peak of :math:`|e|` above :math:`\\varepsilon` is found without search, and after it
  :math:`e` is monotone up to the next zero of the velocity (or for ever): exactly one crossing
  of :math:`|e| = \\varepsilon` lies there. It is refined by a vectorized bracketing root solve
  (Chandrupatla's method, :func:`scipy.optimize.elementwise.find_root`) on the closed form
  :func:`pdlib.analytic.flow`.

For a particle with a desired velocity :math:`v_d` the motion is that of a particle with target
:func:`pdlib.steady_state` and no desired velocity, so its settling time about its resting point
is ``time_to_within(eps, x0, v0, m, k, b, x_d=steady_state(m, k, b, x_d, v_d))``.

:func:`crossing_time` answers the other question of Misconception I: not when the particle
settles, but whether and when it first passes through its target. It is a closed form in every
regime, with no root solve.

:func:`steps_to_settle` is the settling time of the *simulated* particle, counted in steps: the
first index after which every sample of a one-step method of :mod:`pdlib.steps` stays in the
band. A sampled tail cannot be checked sample by sample for ever, so the count is certified
with a quadratic Lyapunov function of the method's update matrix, which bounds every later
sample by the current state (see its docstring).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import elementwise

from . import _validate
from .analytic import flow, modes
from .model import is_critical
from .stability import is_stable_unchecked
from .steps import check_method, update_coefficients

#: Steps simulated between two checks of the tail bound in :func:`steps_to_settle`.
_CHUNK = 64

#: Relative margin by which the tail bound of :func:`steps_to_settle` must clear ``eps``, so that
#: the rounding of the recurrence and of the Lyapunov solve cannot carry a sample out of the band.
_MARGIN = 1e-9

#: Upper bound on the doublings used to bracket the last crossing when no later velocity zero
#: bounds it (each doubling doubles the time span; far fewer than this are ever needed).
_MAX_DOUBLINGS = 2000


def time_to_within(eps, x0, v0, m, k, b, x_d=0.0):
    """Settling time: the first time after which ``|x(t) - x_d| <= eps`` for ever.

    Exact for every damping regime (the last crossing of ``|x - x_d| = eps`` is bracketed from
    the closed-form velocity zeros and refined by a root solve, see the module docstring), and
    vectorized: all arguments broadcast together.

    Parameters
    ----------
    eps : array_like
        Half-width of the band around the target (length), > 0.
    x0, v0 : array_like
        Initial position and velocity.
    m, k, b : array_like
        Mass (> 0), stiffness (>= 0) and damping (>= 0).
    x_d : array_like, optional
        Constant target position (default 0).

    Returns
    -------
    ndarray or float
        The settling time (s). ``0`` when the particle never leaves the band, and ``inf`` when
        it never settles in it: with no damping (``b == 0``) and an oscillation wider than
        ``eps``, or with no spring (``k == 0``) when the damper stops the particle farther than
        ``eps`` from the target.

    Raises
    ------
    ValueError
        For eps <= 0, m <= 0, k < 0, b < 0, NaN or infinite arguments, or shapes that do not
        broadcast.

    Examples
    --------
    A critically damped particle released from rest at 1 m settles within 1 cm of the target
    after :math:`-1 - W_{-1}(-0.01/e)` divided by :math:`\\sqrt{k/m}` seconds:

    >>> import numpy as np
    >>> from scipy.special import lambertw
    >>> t = time_to_within(0.01, x0=1.0, v0=0.0, m=1.0, k=4.0, b=4.0)
    >>> closed_form = (-1.0 - lambertw(-0.01 / np.e, -1).real) / 2.0
    >>> bool(np.isclose(t, closed_form, rtol=1e-12))
    True
    >>> time_to_within(0.01, x0=1.0, v0=0.0, m=1.0, k=4.0, b=0.0)  # undamped: never
    inf
    """
    eps = _validate.positive("eps", eps)
    x0 = _validate.real_array("x0", x0)
    v0 = _validate.real_array("v0", v0)
    m, k, b = _validate.particle(m, k, b)
    x_d = _validate.real_array("x_d", x_d)
    eps, x0, v0, m, k, b, x_d = _validate.broadcast(eps=eps, x0=x0, v0=v0, m=m, k=k, b=b, x_d=x_d)
    shape = eps.shape
    e0, eps, v0, m, k, b = (np.asarray(a, dtype=float).reshape(-1)
                            for a in (x0 - x_d, eps, v0, m, k, b))
    out = np.zeros(e0.size)

    free = k == 0
    undamped = (k > 0) & (b == 0)
    decaying = (k > 0) & (b > 0)
    if free.any():
        out[free] = _free_particle(eps[free], e0[free], v0[free], m[free], b[free])
    if undamped.any():
        amplitude = np.hypot(e0[undamped], v0[undamped] * np.sqrt(m[undamped] / k[undamped]))
        out[undamped] = np.where(amplitude <= eps[undamped], 0.0, np.inf)
    if decaying.any():
        out[decaying] = _decaying(eps[decaying], e0[decaying], v0[decaying],
                                  m[decaying], k[decaying], b[decaying])
    return _validate.unwrap(out.reshape(shape))


def _free_particle(eps, e0, v0, m, b):
    """No spring: the damper alone stops the particle at ``e0 + m v0 / b`` (or never, if b = 0)."""
    out = np.full(e0.size, np.inf)
    inside = np.abs(e0) <= eps
    coasting = b == 0
    out[coasting & (v0 == 0) & inside] = 0.0
    damped = ~coasting
    if damped.any():
        e0d, v0d, md, bd, epsd = e0[damped], v0[damped], m[damped], b[damped], eps[damped]
        rest = e0d + md * v0d / bd  # e(t) = rest - (m v0 / b) exp(-b t / m), monotone in t
        side = np.sign(e0d)
        with np.errstate(divide="ignore", invalid="ignore"):
            enter = md / bd * np.log((rest - e0d) / (rest - side * epsd))
        settles = np.abs(rest) <= epsd
        res = np.where(settles & (np.abs(e0d) <= epsd), 0.0,
                       np.where(settles & (np.abs(e0d) > epsd), enter, np.inf))
        out[damped] = np.where(np.isnan(res), np.inf, res)
    return out


def _error(t, e0, v0, m, k, b):
    """Distance from the target, ``e(t) = x(t) - x_d``, of the unforced particle."""
    p00, p01, _, _ = flow(t, m, k, b)
    return p00 * e0 + p01 * v0


def _crossing(t, e0, v0, m, k, b, side, eps):
    """Zero where the particle is at distance ``eps`` on the side ``side`` of the target."""
    return side * _error(t, e0, v0, m, k, b) - eps


def _velocity_zero_ratio(e0, v0, m, k, sigma):
    """``r`` with ``S(t)/C(t) = r`` at the velocity's zeros (see :mod:`pdlib.analytic`)."""
    den = sigma * v0 - (k / m) * e0  # v(t) = e^{sigma t} (C(t) v0 + S(t) den)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(den != 0, -v0 / np.where(den != 0, den, 1.0), np.copysign(np.inf, -v0))
    return np.where((v0 == 0) & (den == 0), 0.0, r)  # the trivial state e0 = v0 = 0


def _decaying(eps, e0, v0, m, k, b):
    """Settling time for k > 0, b > 0 (all three regimes), on flat arrays."""
    n = e0.size
    md = modes(m, k, b)
    sigma, d2 = md.sigma, md.d2  # d2 = delta^2: > 0 overdamped, < 0 underdamped
    rate = np.sqrt(np.abs(d2))  # delta, or the damped frequency omega_d
    under = d2 < 0
    r = _velocity_zero_ratio(e0, v0, m, k, sigma)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        y = rate * r  # NaN for 0 * inf (critical damping, den = 0): no velocity zero, as wanted
        # r * atanh(y) / y and r * atan(y) / y, written so that y -> 0 (critical damping) is exact
        y_or_1 = np.where(y == 0, 1.0, y)
        ratio_h = np.where(y == 0, 1.0, np.arctanh(np.clip(y, -1.0, 1.0)) / y_or_1)
        ratio_t = np.where(y == 0, 1.0, np.arctan(y) / y_or_1)
        # over/critical: one velocity zero at t1 > 0 iff 0 < r and delta r < 1
        has_t1 = ~under & (r > 0) & (y < 1.0) & np.isfinite(r)
        t1 = np.where(has_t1, r * ratio_h, np.inf)
        # underdamped: first velocity zero t0 > 0, then every half period
        half = np.where(under, np.pi / np.where(under, rate, 1.0), np.inf)
        t0_pos = np.where(np.isfinite(r), r * ratio_t, 0.5 * half)
        t0 = np.where(r > 0, t0_pos, half + np.where(np.isfinite(r), r * ratio_t, -0.5 * half))
    first = np.where(under, t0, t1)  # first velocity zero after t = 0 (inf if none)
    first_peak = np.abs(_error(np.where(np.isfinite(first), first, 0.0), e0, v0, m, k, b))
    first_peak = np.where(np.isfinite(first), first_peak, 0.0)

    # the last peak of |e| that exceeds eps, and the velocity zero that ends its monotone stretch
    lo = np.zeros(n)
    hi = first.copy()
    peak_above = first_peak > eps
    if (peak_above & ~under).any():
        sel = peak_above & ~under
        lo[sel], hi[sel] = first[sel], np.inf
    sel = peak_above & under
    if sel.any():
        decrement = -sigma[sel] * half[sel]  # log of the ratio of consecutive peaks
        log_excess = np.log(first_peak[sel] / eps[sel])
        j = np.maximum(np.ceil(log_excess / decrement) - 1.0, 0.0)
        j = np.where(log_excess - j * decrement <= 0, j - 1.0, j)  # guard the rounding of ceil
        j = np.where(log_excess - (j + 1.0) * decrement > 0, j + 1.0, j)
        j = np.maximum(j, 0.0)
        lo[sel] = first[sel] + j * half[sel]
        hi[sel] = lo[sel] + half[sel]

    start_outside = np.abs(e0) > eps
    active = peak_above | start_outside  # otherwise |e| <= eps from t = 0 on: settled at once
    out = np.zeros(n)
    if not active.any():
        return out
    idx = np.flatnonzero(active)
    e0a, v0a, ma, ka, ba, epsa = e0[idx], v0[idx], m[idx], k[idx], b[idx], eps[idx]
    lo_a, hi_a = lo[idx], hi[idx]
    side = np.sign(_error(lo_a, e0a, v0a, ma, ka, ba))
    args = (e0a, v0a, ma, ka, ba, side, epsa)
    f_lo = _crossing(lo_a, *args)

    # no velocity zero ends the stretch: e decays monotonically; double the span until inside
    open_end = ~np.isfinite(hi_a)
    if open_end.any():
        slow = np.where(d2[idx] > 0, md.slow[idx], sigma[idx])
        span = np.where(open_end, 1.0 / -slow, 0.0)
        hi_a = np.where(open_end, lo_a + span, hi_a)
        pending = open_end & (_crossing(hi_a, *args) > 0)
        for _ in range(_MAX_DOUBLINGS):
            if not pending.any():
                break
            lo_a = np.where(pending, hi_a, lo_a)
            span = np.where(pending, 2.0 * span, span)
            hi_a = np.where(pending, lo_a + span, hi_a)
            pending = pending & (_crossing(hi_a, *args) > 0)
        f_lo = _crossing(lo_a, *args)

    f_hi = _crossing(hi_a, *args)
    at_lo = f_lo <= 0  # the peak is at eps to rounding: the band is (re)entered right there
    at_hi = ~at_lo & (f_hi == 0)
    solve = ~at_lo & ~at_hi
    root = np.where(at_lo, lo_a, hi_a)
    if solve.any():
        res = elementwise.find_root(_crossing, (lo_a[solve], hi_a[solve]),
                                    args=tuple(a[solve] for a in args))
        if not np.all(res.success):  # pragma: no cover - a valid bracket always converges
            raise RuntimeError("time_to_within: root refinement did not converge")
        root[solve] = res.x
    out[idx] = root
    return out


def crossing_time(x0, v0, m, k, b, x_d=0.0):
    """The first time ``t > 0`` at which the particle is at its target, ``x(t) = x_d``.

    With the error :math:`e = x - x_d` flipped so that it starts on the positive side,
    :math:`a = |e_0|` and :math:`w` the velocity in that frame (:math:`w < 0` heads for the
    target), the closed forms are

    - underdamped and undamped, :math:`\\omega_d = \\sqrt{k/m - \\sigma^2}`: it always crosses, at
      :math:`t = \\operatorname{atan2}(a\\,\\omega_d,\\ \\sigma a - w) / \\omega_d`;
    - critically damped, :math:`e = e^{\\sigma t}(a + (w - \\sigma a) t)`: at
      :math:`t = a / (\\sigma a - w)` when that is positive;
    - overdamped, modes :math:`s_\\pm = \\sigma \\pm \\delta`: only when :math:`w < s_- a` (faster
      than the *fast* mode), at :math:`e^{2\\delta t} = (w - s_+ a) / (w - s_- a)`;
    - no spring: the damper carries the particle to :math:`a + m w / b`, so it crosses when
      :math:`m w + b a < 0`, at :math:`t = -(m/b) \\ln(1 + b a / (m w))` (:math:`-a / w` with
      no damper either).

    Here :math:`\\sigma = -b/(2m)` and :math:`\\delta = \\sqrt{\\sigma^2 - k/m}`. As
    :func:`pdlib.regime` does, damping within relative :data:`pdlib.model.CRITICAL_RTOL` of
    :math:`2\\sqrt{km}` counts as critical. Vectorized: all arguments broadcast together.

    Parameters
    ----------
    x0, v0 : array_like
        Initial position and velocity.
    m, k, b : array_like
        Mass (> 0), stiffness (>= 0) and damping (>= 0).
    x_d : array_like, optional
        Constant target position (default 0).

    Returns
    -------
    ndarray or float
        The time (s) of the first crossing; ``inf`` where the particle never reaches ``x_d``.
        A particle that starts on the target (``x0 == x_d``) is there again at its first
        return (``inf`` if it never returns), or at once (``0``) if it starts there at rest.

    Raises
    ------
    ValueError
        For m <= 0, k < 0, b < 0, NaN or infinite arguments, or shapes that do not broadcast.

    Examples
    --------
    Released from rest, the undamped spring is at its target after a quarter period; the
    critically damped particle never gets there, unless it is thrown at it fast enough:

    >>> import numpy as np
    >>> bool(np.isclose(crossing_time(1.0, 0.0, m=1.0, k=1.0, b=0.0), np.pi / 2))
    True
    >>> crossing_time(1.0, 0.0, m=1.0, k=4.0, b=4.0)
    inf
    >>> crossing_time(1.0, -3.0, m=1.0, k=4.0, b=4.0)  # e = e^{-2t} (1 - t)
    1.0
    """
    x0 = _validate.real_array("x0", x0)
    v0 = _validate.real_array("v0", v0)
    m, k, b = _validate.particle(m, k, b)
    x_d = _validate.real_array("x_d", x_d)
    x0, v0, m, k, b, x_d = _validate.broadcast(x0=x0, v0=v0, m=m, k=k, b=b, x_d=x_d)
    shape = x0.shape
    e0, v0, m, k, b = (np.asarray(a, dtype=float).reshape(-1) for a in (x0 - x_d, v0, m, k, b))
    return _validate.unwrap(_crossing_time(e0, v0, m, k, b).reshape(shape))


def _crossing_time(e0, v0, m, k, b):
    """:func:`crossing_time` on flat float arrays, in error coordinates."""
    side = np.where(e0 != 0, np.sign(e0), np.sign(v0))  # on the target: flipped to leave it upwards
    a, w = np.abs(e0), side * v0
    md = modes(m, k, b)
    sigma, d2 = md.sigma, md.d2
    spring = k > 0
    critical = spring & is_critical(m, k, b)  # the rule of pdlib.regime
    under = spring & ~critical & (d2 < 0)
    over = spring & ~critical & (d2 > 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        wd = np.sqrt(np.where(under, -d2, 1.0))
        t_under = np.arctan2(a * wd, sigma * a - w) / wd
        t_critical = a / (sigma * a - w)
        delta = np.sqrt(np.where(over, d2, 1.0))
        # ln((w - slow a) / (w - fast a)) with slow - fast = 2 delta, exact as delta -> 0
        t_over = np.log1p(2.0 * delta * a / (md.fast * a - w)) / (2.0 * delta)
        t_free = np.where(b > 0, -(m / b) * np.log1p(b * a / (m * w)), -a / w)
        t = np.select([under, critical, over], [t_under, t_critical, t_over], t_free)
    t = np.where(t > 0, t, np.inf)  # NaN, negative or zero roots: no crossing after t = 0
    return np.where((e0 == 0) & (v0 == 0), 0.0, t)


def steps_to_settle(eps, x0, v0, m, k, b, dt, method="semi_implicit_euler", x_d=0.0,
                    max_steps=1_000_000):
    """Settling time of the simulated particle, in steps of the integrator.

    The particle is stepped with ``method`` from ``(x0, v0)`` towards the constant target
    ``x_d``; the result is the first step index ``n`` such that ``|x_j - x_d| <= eps`` for
    every ``j >= n``, so that ``n * dt`` is the simulated counterpart of
    :func:`time_to_within`.

    "Every" is decided by a certificate, not by a long run. In error coordinates
    :math:`z_j = (x_j - x_d,\\ v_j)` the method is :math:`z_{j+1} = M z_j`, and when ``M`` is
    stable the discrete Lyapunov equation :math:`P - M^T P M = Q`, with
    :math:`Q = \\operatorname{diag}(1, m/k)`, has a positive definite solution ``P``. Then
    :math:`V(z) = z^T P z` never grows along the run, and for every :math:`j \\ge N`

    .. math:: |x_j - x_d| \\le \\sqrt{(P^{-1})_{11}\\, V(z_N)},

    the largest first coordinate on the ellipse :math:`V = V(z_N)`. The particle is simulated
    until this bound falls below ``eps`` (with a relative margin of :data:`_MARGIN` against
    rounding); the count is one past the last sample seen outside the band. Vectorized: all
    arguments but ``method`` and ``max_steps`` broadcast together, ``dt`` included.

    Parameters
    ----------
    eps : array_like
        Half-width of the band around the target (length), > 0.
    x0, v0 : array_like
        Initial position and velocity.
    m, k, b : array_like
        Mass, stiffness and damping, all > 0 (a spring and a damper, so that the motion can
        decay to the target).
    dt : array_like
        Time step (s), > 0.
    method : str, optional
        One of :data:`pdlib.METHODS` (default ``'semi_implicit_euler'``).
    x_d : array_like, optional
        Constant target position (default 0).
    max_steps : int, optional
        Most steps simulated for any particle before the tail bound must hold.

    Returns
    -------
    ndarray or float
        The number of steps (a whole number, as a float). ``0`` when no sample leaves the band;
        ``inf`` where the step is at or beyond the method's stability limit
        (:func:`pdlib.stability.is_stable` is False): such a run does not converge to the
        target, and it counts as never settling, unless it starts at rest on the target.

    Raises
    ------
    ValueError
        For eps, m, k, b or dt <= 0, NaN or infinite arguments, shapes that do not broadcast,
        an unknown method, or max_steps not an integer >= 1.
    RuntimeError
        When some stable run is not certified within ``max_steps`` steps (a step very close
        to the stability limit, where the slowest mode barely decays).

    Examples
    --------
    Critically damped, released from rest at 1 m, band of 1 cm. At a small step the count
    times the step is the exact settling time to within 0.1 %; at ``dt * sqrt(k/m) = 0.82``, just
    inside semi-implicit Euler's stability limit, an eigenvalue of the update near -1 keeps
    the particle jumping across the target for about a hundred steps:

    >>> import numpy as np
    >>> exact = time_to_within(0.01, 1.0, 0.0, m=1.0, k=1.0, b=2.0)
    >>> n = steps_to_settle(0.01, 1.0, 0.0, m=1.0, k=1.0, b=2.0, dt=1e-3)
    >>> bool(abs(n * 1e-3 - exact) < 1e-3 * exact)
    True
    >>> steps_to_settle(0.01, 1.0, 0.0, m=1.0, k=1.0, b=2.0, dt=[0.5, 0.82, 0.9])
    array([ 17., 104.,  inf])
    """
    eps = _validate.positive("eps", eps)
    x0 = _validate.real_array("x0", x0)
    v0 = _validate.real_array("v0", v0)
    m, k, b = (_validate.positive(name, value) for name, value in (("m", m), ("k", k), ("b", b)))
    dt = _validate.positive("dt", dt)
    method = check_method(method)
    x_d = _validate.real_array("x_d", x_d)
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
        raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
    arrays = _validate.broadcast(eps=eps, x0=x0, v0=v0, m=m, k=k, b=b, dt=dt, x_d=x_d)
    shape = arrays[0].shape
    eps, x0, v0, m, k, b, dt, x_d = (np.asarray(a, dtype=float).reshape(-1) for a in arrays)
    out = _steps_to_settle(eps, x0 - x_d, v0, m, k, b, dt, method, int(max_steps))
    return _validate.unwrap(out.reshape(shape))


def _lyapunov(c, q22):
    """``P`` with ``P - M^T P M = diag(1, q22)`` for stacked 2x2 update matrices ``M``.

    The three unknowns ``(p11, p12, p22)`` of the symmetric ``P`` solve a 3x3 linear system per
    matrix, solved for the whole stack by :func:`numpy.linalg.solve`.
    """
    a, bb, cc, d = c.xx, c.xv, c.vx, c.vv
    one, zero = np.ones_like(a), np.zeros_like(a)
    system = np.stack([
        np.stack([1.0 - a * a, -2.0 * a * cc, -cc * cc], -1),
        np.stack([-a * bb, 1.0 - a * d - bb * cc, -cc * d], -1),
        np.stack([-bb * bb, -2.0 * bb * d, 1.0 - d * d], -1),
    ], -2)
    rhs = np.stack([one, zero, q22], -1)[..., None]
    p11, p12, p22 = np.moveaxis(np.linalg.solve(system, rhs)[..., 0], -1, 0)
    return p11, p12, p22


def _steps_to_settle(eps, e0, v0, m, k, b, dt, method, max_steps):
    """:func:`steps_to_settle` on flat float arrays, in error coordinates."""
    out = np.where((e0 == 0) & (v0 == 0), 0.0, np.inf)
    run = np.flatnonzero(is_stable_unchecked(method, m, k, b, dt))
    if not run.size:
        return out
    c = update_coefficients(method, m[run], k[run], b[run], dt[run])
    p11, p12, p22 = _lyapunov(c, m[run] / k[run])
    det = p11 * p22 - p12 * p12
    if not np.all((p11 > 0) & (det > 0)):  # pragma: no cover - a stable M has P > 0
        raise RuntimeError("steps_to_settle: no Lyapunov bound for a step inside the limit")
    gain = p22 / det  # (P^-1)_11
    limit = (eps[run] * (1.0 - _MARGIN)) ** 2
    e, v, band = e0[run].copy(), v0[run].copy(), eps[run]
    last = np.full(run.size, -1.0)  # last index with a sample outside the band
    live = np.arange(run.size)
    n = 0
    while True:
        tail = gain[live] * (p11[live] * e[live] ** 2 + 2.0 * p12[live] * e[live] * v[live]
                             + p22[live] * v[live] ** 2)
        live = live[tail > limit[live]]
        if not live.size:
            break
        if n >= max_steps:
            raise RuntimeError(f"steps_to_settle: {live.size} run(s) not certified within "
                               f"max_steps={max_steps}; raise max_steps or shorten the step")
        cx, cxv, cvx, cv = c.xx[live], c.xv[live], c.vx[live], c.vv[live]
        el, vl, bl, ll = e[live], v[live], band[live], last[live]
        for _ in range(min(_CHUNK, max_steps - n)):
            ll = np.where(np.abs(el) > bl, n, ll)
            el, vl = cx * el + cxv * vl, cvx * el + cv * vl
            n += 1
        e[live], v[live], last[live] = el, vl, ll
    out[run] = last + 1.0
    return out


__all__ = ["crossing_time", "steps_to_settle", "time_to_within"]
