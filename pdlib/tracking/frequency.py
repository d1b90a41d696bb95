"""What the three control laws of :func:`pdlib.tracking.track` do to a sinusoidal reference.

:func:`frequency_response` is the complex gain from the reference to the particle, hold
included; :func:`frequency_lag` the time by which the particle trails; and
:func:`stiffness_for_error` the spring that a given relative accuracy needs.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .. import _validate
from ..model import critical_damping_unchecked
from .simulation import FEEDFORWARD, SAMPLE_AT

#: Stiffnesses of the coarse search of :func:`stiffness_for_error`, log-spaced.
SEARCH_GRID = 513


def _check_nyquist(omega, sample_dt):
    above = omega * sample_dt >= np.pi
    if np.any(above):
        raise ValueError(
            "omega * sample_dt must be < pi (below the Nyquist frequency of the samples), got "
            f"{float(np.broadcast_to(omega * sample_dt, np.shape(above))[above].flat[0])!r}"
        )


def _frequency_args(m, k, b, omega, feedforward, sample_dt, sample_at):
    feedforward = _validate.one_of("feedforward", feedforward, FEEDFORWARD, quote=True)
    sample_at = _validate.one_of("sample_at", sample_at, SAMPLE_AT, quote=True)
    m, k, b = _validate.particle(m, k, b)
    omega = _validate.positive("omega", omega)
    sample_dt = _validate.nonnegative("sample_dt", sample_dt)
    _check_nyquist(omega, sample_dt)
    return m, k, b, omega, feedforward, sample_dt, sample_at


def _phases(m, k, b, omega, feedforward, sample_dt, sample_at):
    """Phase lead of the loop and of the hold (each without wrapping), and the gain ``|H|``."""
    den = np.arctan2(b * omega, k - m * omega**2)
    if feedforward == "none":
        loop, num = -den, k
    else:
        loop, num = np.arctan2(b * omega, k) - den, np.hypot(k, b * omega)
    hold = (0.5 if sample_at == "end" else -0.5) * omega * sample_dt
    sinc = np.sinc(omega * sample_dt / (2 * np.pi))
    if feedforward == "acceleration":  # H = 1 exactly, even where the denominator vanishes
        return np.zeros_like(den), hold, np.ones_like(den) * sinc
    return loop, hold, num / np.hypot(k - m * omega**2, b * omega) * sinc


def _response(m, k, b, omega, feedforward, sample_dt, sample_at):
    """:func:`frequency_response` on validated arguments, as an array."""
    loop, hold, gain = _phases(m, k, b, omega, feedforward, sample_dt, sample_at)
    return gain * np.exp(1j * (loop + hold))


def frequency_response(m, k, b, omega, feedforward="none", sample_dt=0.0, sample_at="end"):
    """Complex gain from a sinusoidal reference to the particle, sample-and-hold included.

    For the reference :math:`r = e^{i\\Omega t}` the particle settles to :math:`H r` plus, when
    the reference is held, images at the frequencies :math:`\\Omega + 2\\pi n / T` that the
    spring filters out. With :math:`s = i\\Omega`,

    .. math::

        H = \\frac{N(s)}{m s^2 + b s + k}\\; e^{\\pm i\\Omega T/2}\\,
            \\frac{\\sin(\\Omega T/2)}{\\Omega T/2},
        \\qquad N = k,\\; k + b s,\\; m s^2 + b s + k

    for no, velocity and acceleration feedforward; the last factor is what holding each sample
    for ``T = sample_dt`` does to the fundamental, with the sign ``+`` when the sample is taken
    at the end of its interval and ``-`` at the start.

    Parameters
    ----------
    m, k, b : array_like
        Mass (> 0), stiffness (>= 0) and damping (>= 0).
    omega : array_like
        Angular frequency of the reference (rad/s), > 0 and below ``pi / sample_dt``.
    feedforward : {'none', 'velocity', 'acceleration'}
    sample_dt : float, optional
        Hold interval (s); 0 (default) for a continuously sampled reference.
    sample_at : {'end', 'start'}, optional
        As in :func:`pdlib.tracking.track`.

    Returns
    -------
    complex or ndarray of complex

    Examples
    --------
    >>> abs(frequency_response(1.0, 1.0, 2.0, 1.0))  # critically damped, Omega = omega_0
    0.5
    """
    args = _frequency_args(m, k, b, omega, feedforward, sample_dt, sample_at)
    return _validate.unwrap(_response(*args), complex)


def frequency_lag(m, k, b, omega, feedforward="none", sample_dt=0.0, sample_at="end"):
    """Time by which the particle trails a sinusoidal reference of frequency ``omega`` (s).

    ``-arg H / omega`` for the :func:`frequency_response` ``H``, with the phase taken without
    wrapping. Negative when the particle leads the reference.

    Examples
    --------
    A critically damped controller without feedforward trails a slow reference by about
    ``2 / omega_0``:

    >>> round(frequency_lag(1.0, 100.0, 20.0, 0.01), 6)
    0.2
    """
    args = _frequency_args(m, k, b, omega, feedforward, sample_dt, sample_at)
    loop, hold, _ = _phases(*args)
    return _validate.unwrap(-(loop + hold) / args[3])


def stiffness_for_error(
    m, omega, error, feedforward="none", zeta=1.0, sample_dt=0.0, sample_at="end", k_max=1e12
):
    """Stiffness at which a sinusoidal reference is tracked with a given relative error.

    Solves :math:`|H(k) - 1| =` ``error`` for ``k``, ``H`` the :func:`frequency_response` of a
    spring with damping ratio ``zeta``, searching from the stiffness whose natural frequency
    equals ``omega`` up to ``k_max``: the first crossing on a grid of :data:`SEARCH_GRID`
    logarithmically spaced stiffnesses, refined with :func:`scipy.optimize.brentq`, so the
    result is the softest spring that reaches the error. ``error`` is the amplitude of the
    tracking error as a fraction of the reference's amplitude (the RMS error of a swing of
    amplitude ``A`` is ``error * A / sqrt(2)``).

    The error need not fall monotonically with the stiffness. With a hold sampled at the end of
    each interval the samples lead the reference, a controller's lag can cancel part of that
    lead, and the error of a stiff spring can dip below the hold's own error before it rises
    back to it for stiffer springs; the softest stiffness is the one returned.

    Parameters
    ----------
    m : float
        Mass (kg), > 0.
    omega : float
        Angular frequency of the reference (rad/s), > 0.
    error : float
        Relative error amplitude, > 0.
    feedforward : {'none', 'velocity'}
        Full feedforward is not accepted: its error does not depend on the stiffness.
    zeta : float, optional
        Damping ratio (default 1, critical).
    sample_dt, sample_at : optional
        The hold, as in :func:`frequency_response`.
    k_max : float, optional
        Upper end of the search (N/m).

    Returns
    -------
    float
        The stiffness (N/m).

    Raises
    ------
    ValueError
        Invalid arguments, or an error that no stiffness in the search range reaches (for
        example, with ``sample_at='start'``, one below the error that the hold alone causes).

    Examples
    --------
    Critically damped with velocity feedforward the error is
    :math:`\\Omega^2 / (\\Omega^2 + \\omega_0^2)`, so a 10 % error needs
    :math:`\\omega_0^2 = 9\\,\\Omega^2`:

    >>> round(stiffness_for_error(1.0, 1.0, 0.1, "velocity"), 6)
    9.0
    """
    feedforward = _validate.one_of("feedforward", feedforward, ("none", "velocity"), quote=True)
    sample_at = _validate.one_of("sample_at", sample_at, SAMPLE_AT, quote=True)
    m = _validate.positive_scalar("m", m)
    omega = _validate.positive_scalar("omega", omega)
    error = _validate.positive_scalar("error", error)
    zeta = _validate.nonnegative_scalar("zeta", zeta)
    sample_dt = _validate.nonnegative_scalar("sample_dt", sample_dt)
    k_max = _validate.positive_scalar("k_max", k_max)
    k_min = m * omega**2
    if k_max <= k_min:
        raise ValueError(f"k_max must be > m * omega**2 = {k_min!r}, got {k_max!r}")
    _check_nyquist(omega, sample_dt)

    def excess(log_k):
        k = np.exp(log_k)
        h = _response(
            m, k, zeta * critical_damping_unchecked(m, k), omega, feedforward, sample_dt, sample_at
        )
        return np.abs(h - 1.0) - error

    grid = np.linspace(np.log(k_min), np.log(k_max), SEARCH_GRID)
    above = excess(grid) > 0
    crossings = np.flatnonzero(above[:-1] & ~above[1:])
    if not above[0] or not crossings.size:
        errors = excess(grid) + error
        raise ValueError(
            f"no stiffness between m * omega**2 = {k_min:.6g} and k_max = {k_max:.6g} N/m gives "
            f"the error {error!r}: the error there runs between {errors.min():.6g} and "
            f"{errors.max():.6g}, starting at {errors[0]:.6g}"
        )
    i = crossings[0]
    return float(
        np.exp(brentq(lambda x: float(excess(x)), grid[i], grid[i + 1], xtol=1e-14, rtol=1e-13))
    )


def simulated_response(m, k, b, omega, feedforward="none", periods=2, rtol=1e-10):
    """Complex gain of a control law, measured by integration instead of the formula.

    The law of :func:`pdlib.tracking.track` is fed the continuous reference
    :math:`r = \\sin\\Omega t` (no hold) and integrated with :func:`scipy.integrate.solve_ivp`
    (DOP853) from a particle on the reference. After 40 time constants of the slowest mode of
    the start-up (that of the root of :math:`ms^2 + bs + k` nearest the imaginary axis) the
    particle is sampled over ``periods`` whole periods and fitted by least
    squares as :math:`\\operatorname{Re}H\\,\\sin\\Omega t + \\operatorname{Im}H\\,\\cos\\Omega t`,
    the imaginary part of :math:`H e^{i\\Omega t}`. The result should equal
    :func:`frequency_response` with ``sample_dt = 0``; nothing of that formula is used here.

    Parameters
    ----------
    m, k, b : float
        Mass, stiffness and damping, each > 0 (so that the start-up dies out).
    omega : float
        Angular frequency of the reference (rad/s), > 0.
    feedforward : {'none', 'velocity', 'acceleration'}
    periods : int, optional
        Whole periods in the fit (>= 1, default 2).
    rtol : float, optional
        Relative tolerance of the integrator, > 0 (the absolute one is ``rtol / 100``).

    Returns
    -------
    complex

    Examples
    --------
    >>> h = simulated_response(1.0, 1.0, 2.0, 1.0)  # critically damped, Omega = omega_0
    >>> round(abs(h), 6), round(float(np.angle(h)), 6)  # half the swing, a quarter turn late
    (0.5, -1.570796)
    """
    feedforward = _validate.one_of("feedforward", feedforward, FEEDFORWARD, quote=True)
    m, k, b = (
        _validate.positive_scalar(name, value) for name, value in (("m", m), ("k", k), ("b", b))
    )
    omega = _validate.positive_scalar("omega", omega)
    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
        raise ValueError(f"periods must be an integer >= 1, got {periods!r}")
    rtol = _validate.positive_scalar("rtol", rtol)
    use_v, use_a = feedforward != "none", feedforward == "acceleration"

    def rhs(t, y):
        r, r_dot = np.sin(omega * t), omega * np.cos(omega * t)
        force = k * (r - y[0]) + b * (use_v * r_dot - y[1]) - use_a * m * omega**2 * r
        return [y[1], force / m]

    # slowest decay rate of the start-up: the root of m s^2 + b s + k nearest the axis
    decay = (b - np.sqrt(max(b * b - 4 * m * k, 0.0))) / (2 * m)
    settle = 40.0 / decay
    t_fit = settle + np.linspace(0.0, 2 * np.pi * periods / omega, 64 * periods + 1)
    sol = solve_ivp(
        rhs,
        (0.0, t_fit[-1]),
        [0.0, omega],
        method="DOP853",
        t_eval=t_fit,
        rtol=rtol,
        atol=rtol / 100,
    )
    basis = np.column_stack([np.sin(omega * t_fit), np.cos(omega * t_fit)])
    re, im = np.linalg.lstsq(basis, sol.y[0], rcond=None)[0]
    return complex(re, im)


__all__ = [
    "SEARCH_GRID",
    "frequency_response",
    "frequency_lag",
    "stiffness_for_error",
    "simulated_response",
]
