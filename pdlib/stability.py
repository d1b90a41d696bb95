"""Stability of the one-step methods on the PD-controlled particle.

A method applied to :math:`m\\ddot x = -k(x - x_d) - b\\dot x` is the linear recurrence
:math:`z_{n+1} = M z_n + \\text{const}` with the 2x2 update matrix ``M`` of
:func:`update_matrix`. It stays bounded when the spectral radius of ``M`` is below one (or
equal to one with distinct eigenvalues, the undamped oscillation that neither grows nor
decays). In units of the natural frequency, ``M`` depends only on the dimensionless step
:math:`h\\omega` and the damping ratio :math:`\\zeta` (:func:`dimensionless_matrix`);
:func:`stability_limit` gives the largest stable :math:`h\\omega` for each method,
:func:`max_stiffness` turns it into the stiffest spring a time step can carry,
:func:`max_time_step` into the longest step a particle can take, and
:func:`effective_damping` reads off the damping ratio the method actually simulates.
:func:`pdlib.simulate` warns with these same functions.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.polynomial.polynomial import polyval
from numpy.typing import ArrayLike
from scipy.optimize import elementwise

from . import _validate
from .model import damping_ratio_unchecked
from .steps import METHODS, check_method, update_coefficients

#: Tolerance on the spectral radius: growth by less than this per step does not count.
RADIUS_TOL = 1e-12


def _rk4_limit_poly(z):
    """Coefficients, highest power first, of ``576 (det M - 1) / u`` for RK4 at damping ratio ``z``.

    A polynomial of degree 7 in ``u = h omega``. For ``z < 1`` the two eigenvalues of RK4's
    update matrix are complex conjugates, so ``det M`` is the squared spectral radius and the
    stability limit is the root of this polynomial (derived in the discrete-simulation chapter,
    where it is also shown to be negative at ``u = 2`` and positive at ``u = 3``).
    """
    return [
        np.ones_like(z),
        -8.0 * z,
        48.0 * z**2 - 8.0,
        -192.0 * z**3 + 48.0 * z,
        384.0 * z**4,
        -768.0 * z**3,
        1152.0 * z**2,
        -1152.0 * z,
    ]


#: RK4's stability function is R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24; on the negative real axis
#: it reaches 1 again at the real root of z^3 + 4 z^2 + 12 z + 24 (R(z) = 1 with z != 0).
_RK4_REAL_EDGE = float(
    -min(r.real for r in np.roots([1.0, 4.0, 12.0, 24.0]) if abs(r.imag) < 1e-12)
)


def _matrix(c):
    """Stack the entries of :class:`~pdlib.steps.UpdateCoefficients` into 2x2 matrices."""
    return np.stack([np.stack([c.xx, c.xv], -1), np.stack([c.vx, c.vv], -1)], -2)


def update_matrix(method, m, k, b, dt):
    """The update matrix ``M`` with ``(x, v)_{n+1} = M (x, v)_n`` for a zero target.

    Parameters
    ----------
    method : str
        One of :data:`pdlib.METHODS`.
    m, k, b : array_like
        Mass (> 0), stiffness (>= 0) and damping (>= 0); broadcast together.
    dt : array_like
        Time step (s), > 0.

    Returns
    -------
    ndarray
        Shape ``(*batch, 2, 2)``.

    Examples
    --------
    >>> update_matrix("explicit_euler", 1.0, 4.0, 0.0, 0.1)
    array([[ 1. ,  0.1],
           [-0.4,  1. ]])
    """
    method = check_method(method)
    m, k, b = _validate.particle(m, k, b)
    dt = _validate.positive("dt", dt)
    return _matrix(update_coefficients(method, m, k, b, dt))


def _trace_det(mat):
    """Trace and determinant of stacked 2x2 matrices."""
    tr = mat[..., 0, 0] + mat[..., 1, 1]
    det = mat[..., 0, 0] * mat[..., 1, 1] - mat[..., 0, 1] * mat[..., 1, 0]
    return tr, det


def _radius(mat):
    """Spectral radius of stacked 2x2 matrices from their trace and determinant."""
    tr, det = _trace_det(mat)
    disc = tr * tr / 4.0 - det
    root = np.sqrt(np.abs(disc))
    real = np.maximum(np.abs(tr / 2.0 + root), np.abs(tr / 2.0 - root))
    return np.where(disc >= 0, real, np.sqrt(np.abs(det)))


def spectral_radius(method, m, k, b, dt):
    """Largest eigenvalue magnitude of the method's update matrix (growth factor per step).

    Examples
    --------
    >>> float(spectral_radius("exact", 1.0, 1.0, 2.0, 0.5)) == float(np.exp(-0.5))
    True
    """
    return _radius(update_matrix(method, m, k, b, dt))


def _dimensionless(method, u, zeta):
    """Update matrix at step ``u = h omega`` and damping ratio ``zeta`` (m = 1, omega = 1)."""
    u, zeta = np.broadcast_arrays(np.asarray(u, float), np.asarray(zeta, float))
    return _matrix(update_coefficients(method, 1.0, 1.0, 2.0 * zeta, u))


def dimensionless_matrix(method: str, h_omega: ArrayLike, zeta: ArrayLike) -> np.ndarray:
    """The update matrix in units of the natural frequency: a function of ``h omega`` and ``zeta``.

    It is the update matrix of a particle with ``m = 1``, ``k = 1`` (so ``omega = 1``) and
    ``b = 2 zeta`` stepped by ``h omega``. For any other particle with the same ``h omega`` and
    ``zeta`` the update matrix is ``S M S^{-1}`` with ``S = diag(1, omega)``: the same
    eigenvalues, hence the same stability and numerical damping.

    Parameters
    ----------
    method : str
        One of :data:`pdlib.METHODS`.
    h_omega : array_like
        Dimensionless step ``dt * sqrt(k/m)`` (radians of the undamped oscillation per step), >= 0.
    zeta : array_like
        Damping ratio, >= 0. Broadcast with ``h_omega``.

    Returns
    -------
    ndarray
        Shape ``(*broadcast shape, 2, 2)``.

    Examples
    --------
    >>> dimensionless_matrix("semi_implicit_euler", 0.5, 0.0)
    array([[ 0.75,  0.5 ],
           [-0.5 ,  1.  ]])
    """
    method = check_method(method)
    u = _validate.nonnegative("h_omega", h_omega)
    zeta = _validate.nonnegative("zeta", zeta)
    u, zeta = _validate.broadcast(h_omega=u, zeta=zeta)
    return _dimensionless(method, u, zeta)


def dimensionless_radius(method: str, h_omega: ArrayLike, zeta: ArrayLike) -> np.ndarray:
    """Spectral radius of :func:`dimensionless_matrix`: growth per step at ``(h omega, zeta)``.

    Vectorized over both arguments, e.g. ``dimensionless_radius(m, u[None, :], z[:, None])`` is a
    whole stability map.

    Examples
    --------
    >>> round(float(dimensionless_radius("explicit_euler", 0.5, 0.0)), 6)  # sqrt(1 + 0.25)
    1.118034
    """
    return _radius(dimensionless_matrix(method, h_omega, zeta))


def _bounded(mat):
    """Whether powers of stacked 2x2 matrices stay bounded.

    True when the spectral radius is below one, or equal to one (within :data:`RADIUS_TOL`) with
    distinct eigenvalues or a multiple of the identity; a repeated eigenvalue on the unit circle
    with a Jordan block (``M^n`` grows like ``n``) is not bounded.
    """
    tr, det = _trace_det(mat)
    disc = tr * tr / 4.0 - det
    rho = _radius(mat)
    scalar = (
        (np.abs(mat[..., 0, 1]) <= RADIUS_TOL)
        & (np.abs(mat[..., 1, 0]) <= RADIUS_TOL)
        & (np.abs(mat[..., 0, 0] - mat[..., 1, 1]) <= RADIUS_TOL)
    )
    on_circle = np.abs(rho - 1.0) <= RADIUS_TOL
    distinct = np.abs(disc) > RADIUS_TOL
    return (rho < 1.0 - RADIUS_TOL) | (on_circle & (distinct | scalar))


def stable_region(method: str, h_omega: ArrayLike, zeta: ArrayLike) -> np.ndarray:
    """Boolean map of the steps at which ``method`` keeps the particle bounded.

    Computed from the eigenvalues of :func:`dimensionless_matrix` alone: spectral radius below
    one, or on the unit circle with distinct eigenvalues (the undamped oscillation of
    semi-implicit Euler or of the exact map). Vectorized: a row of ``h_omega`` and a column of
    ``zeta`` give a 2D map. Agrees with ``h_omega < stability_limit(method, zeta)`` everywhere
    but on the boundary itself, where most methods are neutrally stable (an eigenvalue of modulus
    exactly one); :func:`is_stable` counts the boundary as unstable.

    Examples
    --------
    >>> stable_region("semi_implicit_euler", [1.9, 2.0, 2.1], 0.0)
    array([ True, False, False])
    """
    return _bounded(dimensionless_matrix(method, h_omega, zeta))


def _rk4_poly(u, *coeffs):
    """:func:`_rk4_limit_poly` at ``u``, its coefficients given highest power first."""
    return polyval(u, coeffs[::-1], tensor=False)


def _rk4_limit(zeta):
    """RK4's largest stable h*omega: the root of :func:`_rk4_limit_poly` in (2, 3) below critical
    damping, ``_RK4_REAL_EDGE`` over the fastest real rate at and above it."""
    zeta = np.asarray(zeta, float)
    zu = np.minimum(zeta, 1.0)
    coeffs = np.broadcast_arrays(*_rk4_limit_poly(zu))
    # the polynomial is negative at 2 and positive at 3 for every zeta in [0, 1]
    res = elementwise.find_root(_rk4_poly, (2.0, 3.0), args=tuple(coeffs))
    fastest = zeta + np.sqrt(np.maximum(zeta * zeta - 1.0, 0.0))
    with np.errstate(divide="ignore"):
        real = _RK4_REAL_EDGE / np.maximum(fastest, 1.0)
    return np.where(zeta < 1.0, res.x, real)


def _limit(method, zeta):
    """Largest stable h*omega from its closed form (see the discrete-simulation chapter).

    ``zeta`` is a validated float array (or a float); the result is a float array of its shape.
    """
    zeta = np.asarray(zeta, dtype=float)
    if method == "explicit_euler":
        return np.where(
            zeta <= 1.0, 2.0 * zeta, 2.0 * (zeta - np.sqrt(np.maximum(zeta**2 - 1.0, 0)))
        )
    if method == "semi_implicit_euler":
        return 2.0 / (np.sqrt(zeta**2 + 1.0) + zeta)
    if method == "stable_pd":
        return 2.0 / 3.0 * (zeta + np.sqrt(zeta**2 + 3.0))
    if method == "rk4":
        return _rk4_limit(zeta)
    return np.full_like(zeta, np.inf)  # exact


def numeric_limit(method, zeta, u_max=64.0, grid=4096, iterations=60):
    """Largest stable h*omega found from the spectral radius alone (no closed form used).

    Scans ``h omega`` on a grid up to ``u_max`` for the first step whose update matrix has
    spectral radius above ``1 + RADIUS_TOL`` and refines that crossing with a bracketing root
    solve (:func:`scipy.optimize.elementwise.find_root`, at most ``iterations`` steps).
    Returns ``inf`` where no unstable step is found below ``u_max``. Memory grows as
    ``zeta.size * grid``: meant for checks on a few hundred damping ratios, not for batches.
    """
    method = check_method(method)
    zeta = _validate.nonnegative("zeta", zeta)
    z = zeta.reshape(-1)
    us = np.linspace(0.0, u_max, grid + 1)[1:]
    rho = _radius(_dimensionless(method, us[None, :], z[:, None]))
    bad = rho > 1.0 + RADIUS_TOL
    first = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
    lo = np.where(first > 0, us[np.maximum(first - 1, 0)], 0.0)
    hi = np.where(first >= 0, us[np.maximum(first, 0)], np.inf)
    finite = first >= 0
    out = np.full(z.shape, np.inf)
    if finite.any():

        def excess(u, zz):
            return _radius(_dimensionless(method, u, zz)) - (1.0 + RADIUS_TOL)

        res = elementwise.find_root(
            excess, (lo[finite], hi[finite]), args=(z[finite],), maxiter=iterations
        )
        out[finite] = res.x
    return _validate.unwrap(out.reshape(zeta.shape))


def stability_limit(method, zeta):
    """Largest stable dimensionless step :math:`h\\omega` for a damping ratio :math:`\\zeta`.

    Steps with ``dt * sqrt(k/m)`` at or beyond this value make the method's trajectory grow
    without bound. Closed forms (derived in the discrete-simulation chapter):

    - explicit Euler: ``2 zeta`` for ``zeta <= 1``, ``2 (zeta - sqrt(zeta^2 - 1))`` above;
    - semi-implicit Euler: ``2 (sqrt(zeta^2 + 1) - zeta)``;
    - stable PD: ``(2/3) (zeta + sqrt(zeta^2 + 3))``;
    - RK4: ``2.7853 / (zeta + sqrt(zeta^2 - 1))`` for ``zeta >= 1``; below, the one positive
      root of a degree-7 polynomial in ``h omega`` (found by a bracketing root solve,
      :func:`scipy.optimize.elementwise.find_root`; ``2 sqrt(2)`` at 0);
    - exact: ``inf``.

    Vectorized over ``zeta``.

    Examples
    --------
    >>> stability_limit("semi_implicit_euler", 0.0)
    2.0
    >>> round(stability_limit("rk4", 0.0) ** 2, 12)
    8.0
    """
    method = check_method(method)
    zeta = _validate.nonnegative("zeta", zeta)
    return _validate.unwrap(_limit(method, zeta))


def max_stiffness(method: str, zeta: ArrayLike, dt: ArrayLike, m: ArrayLike = 1.0):
    """The stiffest spring ``k`` a method can step stably at ``dt`` when the damping ratio is held.

    From ``dt * sqrt(k/m) < stability_limit(method, zeta)``: ``k < m (limit / dt)^2``. The
    damping gain that goes with it is ``b = 2 zeta sqrt(k m)``: the damper grows with the spring.
    ``0`` means no spring is stable (undamped explicit Euler), ``inf`` any spring is.

    Parameters
    ----------
    method : str
        One of :data:`pdlib.METHODS`.
    zeta : array_like
        Damping ratio, >= 0.
    dt : array_like
        Time step (s), > 0.
    m : array_like, optional
        Mass (kg), > 0; with ``m = 1`` the result is the stiffness per unit mass (1/s^2).

    Examples
    --------
    >>> max_stiffness("semi_implicit_euler", 0.0, 1 / 60)  # (2 * 60)^2
    14400.0
    """
    method = check_method(method)
    zeta = _validate.nonnegative("zeta", zeta)
    dt = _validate.positive("dt", dt)
    m = _validate.positive("m", m)
    return _validate.unwrap(m * (_limit(method, zeta) / dt) ** 2)


def max_time_step(method: str, m: ArrayLike, k: ArrayLike, b: ArrayLike):
    """The longest time step at which ``method`` keeps the particle bounded.

    From ``dt * omega_0 < stability_limit(method, zeta)`` with ``omega_0 = sqrt(k/m)`` and
    ``zeta = b / (2 sqrt(k m))``. Damping shrinks the step of semi-implicit Euler,
    ``2 (sqrt(zeta^2 + 1) - zeta) / omega_0``, below the undamped ``2 / omega_0``.

    Parameters
    ----------
    method : str
        One of :data:`pdlib.METHODS`.
    m, k, b : array_like
        Mass (> 0), stiffness (> 0) and damping (>= 0); broadcast together.

    Returns
    -------
    ndarray or float
        The step (s): steps at or beyond it grow without bound; ``inf`` for the exact map.

    Examples
    --------
    >>> max_time_step("semi_implicit_euler", 1.0, 4.0, 0.0)  # 2 / omega_0
    1.0
    >>> round(max_time_step("semi_implicit_euler", 1.0, 1.0, 2.0), 12)  # 2 (sqrt(2) - 1)
    0.828427124746
    """
    method = check_method(method)
    m = _validate.positive("m", m)
    k = _validate.positive("k", k)
    b = _validate.nonnegative("b", b)
    m, k, b = _validate.broadcast(m=m, k=k, b=b)
    return _validate.unwrap(_limit(method, damping_ratio_unchecked(m, k, b)) / np.sqrt(k / m))


def stable_pd_max_stiffness(m: ArrayLike, b: ArrayLike, dt: ArrayLike):
    """Stiffest spring stable PD can step at ``dt`` with the damping gain ``b`` held fixed.

    Stable PD (followed by the semi-implicit position update of :func:`pdlib.simulate`) is
    stable exactly when ``3 h^2 k - 2 b h - 4 m < 0``, that is for
    ``k < (4 m + 2 b h) / (3 h^2)``, or equivalently ``b > 1.5 k h - 2 m / h``. With ``b`` fixed
    the bound is finite; only a damping gain growing at least like ``1.5 k h`` admits every ``k``.

    Examples
    --------
    >>> stable_pd_max_stiffness(1.0, 0.0, 0.1)  # 4 / (3 * 0.01)
    133.33333333333331
    """
    m = _validate.positive("m", m)
    b = _validate.nonnegative("b", b)
    dt = _validate.positive("dt", dt)
    return _validate.unwrap((4.0 * m + 2.0 * b * dt) / (3.0 * dt * dt))


class EffectiveOscillator(NamedTuple):
    """The continuous spring whose exact samples a method's steps reproduce.

    ``zeta`` is its damping ratio and ``omega_ratio`` its natural frequency over the true one.
    Both are NaN where no continuous damped spring gives those samples (an eigenvalue of the
    update matrix on the non-positive real axis: motion that flips sign from step to step, or
    real eigenvalues on both sides of 1).
    """

    zeta: np.ndarray
    omega_ratio: np.ndarray


def effective_damping(method: str, h_omega: ArrayLike, zeta: ArrayLike) -> EffectiveOscillator:
    """Damping ratio and frequency that a method's discrete motion actually has.

    If the update matrix has eigenvalues ``mu = exp(s h)``, the samples are exactly those of
    the continuous spring with characteristic roots ``s = log(mu) / h``; its damping ratio is
    ``-(s_1 + s_2) / (2 sqrt(s_1 s_2))`` and its natural frequency ``sqrt(s_1 s_2)``. For the
    exact map that gives back ``zeta`` and ``omega`` (while the damped oscillation turns by
    less than half a cycle per step); for the other methods the difference from ``zeta`` is
    the numerical damping (negative: numerical energy gain).

    Parameters
    ----------
    method : str
        One of :data:`pdlib.METHODS`.
    h_omega : array_like
        Dimensionless step ``dt * sqrt(k/m)``, > 0.
    zeta : array_like
        True damping ratio, >= 0. Broadcast with ``h_omega``.

    Returns
    -------
    EffectiveOscillator
        ``(zeta, omega_ratio)`` arrays of the broadcast shape (floats for scalar input).

    Examples
    --------
    >>> eff = effective_damping("semi_implicit_euler", 0.5, 0.0)
    >>> float(eff.zeta)  # symplectic: no numerical damping
    0.0
    >>> round(float(effective_damping("stable_pd", 0.5, 0.0).zeta), 4)
    0.2649
    """
    method = check_method(method)
    u = _validate.positive("h_omega", h_omega)
    zeta = _validate.nonnegative("zeta", zeta)
    u, zeta = _validate.broadcast(h_omega=u, zeta=zeta)
    tr, det = _trace_det(_dimensionless(method, u, zeta))
    disc = tr * tr / 4.0 - det
    with np.errstate(invalid="ignore", divide="ignore"):
        # complex pair r exp(+-i theta): log gives ln r +- i theta
        root = np.sqrt(np.abs(disc))
        half_log_det = 0.5 * np.log(np.where(det > 0, det, np.nan))
        theta = np.arctan2(root, tr / 2.0)
        sum_c, prod_c = 2.0 * half_log_det, half_log_det**2 + theta**2
        # two real eigenvalues: both must be positive and on the same side of 1
        hi_ev, lo_ev = tr / 2.0 + root, tr / 2.0 - root
        log_hi = np.log(np.where(hi_ev > 0, hi_ev, np.nan))
        log_lo = np.log(np.where(lo_ev > 0, lo_ev, np.nan))
        sum_r, prod_r = log_hi + log_lo, log_hi * log_lo
        complex_pair = disc < 0
        total = np.where(complex_pair, sum_c, sum_r)
        prod = np.where(complex_pair, prod_c, prod_r)
        prod = np.where(prod > 0, prod, np.nan)
        eff_zeta = -total / (2.0 * np.sqrt(prod)) + 0.0  # + 0.0: no negative zero
        ratio = np.sqrt(prod) / u
    return EffectiveOscillator(_validate.unwrap(eff_zeta), _validate.unwrap(ratio))


def is_stable(method, m, k, b, dt):
    """Whether the method keeps the particle bounded at step ``dt`` (boolean array).

    With a spring (k > 0): ``dt * sqrt(k/m) < stability_limit(method, zeta)``. Without one the
    position only integrates the velocity, which decays at each step by the factor ``M[1, 1]``;
    that is stable when ``|M[1, 1]| <= 1``.

    Examples
    --------
    >>> is_stable("semi_implicit_euler", 1.0, 1.0, 0.0, [1.9, 2.1])
    array([ True, False])
    """
    method = check_method(method)
    m, k, b = _validate.particle(m, k, b)
    dt = _validate.positive("dt", dt)
    return is_stable_unchecked(method, m, k, b, dt)


def is_stable_unchecked(method, m, k, b, dt):
    """:func:`is_stable`; arguments are trusted: validated by the caller."""
    m, k, b, dt = np.broadcast_arrays(m, k, b, dt)
    spring = k > 0
    omega = np.sqrt(k / m)
    zeta = np.where(spring, damping_ratio_unchecked(m, k, b), 0.0)  # k = 0 is judged below
    ok = dt * omega < _limit(method, zeta)
    if not spring.all():
        vv = update_coefficients(method, m, k, b, dt).vv
        ok = np.where(spring, ok, np.abs(vv) <= 1.0 + RADIUS_TOL)
    return ok


def instability_message(method, m, k, b, dt, unstable):
    """Warning text naming the stability limit that the first unstable particle exceeds.

    Arguments are trusted: validated by the caller (``unstable`` is the boolean array of
    :func:`is_stable_unchecked` negated).
    """
    m, k, b = (np.broadcast_to(a, unstable.shape)[unstable].flat[0] for a in (m, k, b))
    count = int(np.count_nonzero(unstable))
    who = "the particle" if unstable.size == 1 else f"{count} of {unstable.size} particles"
    if k > 0:
        zeta = float(damping_ratio_unchecked(m, k, b))
        limit = float(_limit(method, zeta))
        return (
            f"{method} is unstable for {who}: dt*sqrt(k/m) = {dt * np.sqrt(k / m):.6g} is at or "
            f"beyond its stability limit {limit:.6g} for damping ratio {zeta:.6g}; the "
            f"simulation will grow without bound (reduce dt or choose a more stable method)"
        )
    return (
        f"{method} is unstable for {who}: with k = 0 the velocity is multiplied by "
        f"{1 - b * dt / m:.6g} each step, so b*dt/m = {b * dt / m:.6g} must stay within the "
        f"method's limit; reduce dt"
    )


__all__ = [
    "METHODS",
    "RADIUS_TOL",
    "is_stable_unchecked",
    "update_matrix",
    "spectral_radius",
    "dimensionless_matrix",
    "dimensionless_radius",
    "stable_region",
    "stability_limit",
    "numeric_limit",
    "max_stiffness",
    "max_time_step",
    "stable_pd_max_stiffness",
    "EffectiveOscillator",
    "effective_damping",
    "is_stable",
    "instability_message",
]
