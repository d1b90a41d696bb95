"""pdlib.time_to_within: the settling time against solve_ivp, brentq, brute force and Lambert W."""

import mpmath
import numpy as np
import pytest
from helpers import particles
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import lambertw

import pdlib
from pdlib.settling import crossing_time, steps_to_settle, time_to_within


def _ivp_settling(eps, x0, v0, m, k, b, x_d, t_max):
    """Last time solve_ivp sees |x - x_d| = eps before t_max (0 if it never does)."""

    def rhs(_, y):
        return [y[1], (-k * (y[0] - x_d) - b * y[1]) / m]

    def upper(_, y):
        return y[0] - x_d - eps

    def lower(_, y):
        return y[0] - x_d + eps

    sol = solve_ivp(rhs, (0.0, t_max), [x0, v0], method="DOP853", rtol=1e-12, atol=1e-14,
                    events=(upper, lower))
    hits = np.concatenate(sol.t_events)
    return float(hits.max()) if hits.size else 0.0


def _grid_brentq_settling(eps, x0, v0, m, k, b, x_d, t_max, n=200_001):
    """Last sign change of |e| - eps on a fine grid of the closed form, refined with brentq."""
    t = np.linspace(0.0, t_max, n)
    gap = np.abs(pdlib.response(t, x0, v0, m, k, b, x_d)[0] - x_d) - eps
    outside = np.flatnonzero(gap > 0)
    if outside.size == 0:
        return 0.0
    i = outside[-1]
    assert i + 1 < n, "grid too short to see the particle settle"

    def f(s):
        return abs(pdlib.response(s, x0, v0, m, k, b, x_d)[0] - x_d) - eps

    return brentq(f, t[i], t[i + 1], xtol=1e-14, rtol=1e-15)


def _lambert_from_rest(eps, e0, g):
    """Critically damped from rest: g T = -1 - W_{-1}(-eps / (e |e0|))."""
    return (-1.0 - lambertw(-eps / (np.e * abs(e0)), -1).real) / g


# ---------------------------------------------------------------------------------------------
# against independent references
# ---------------------------------------------------------------------------------------------

DECAYING = [p for p in particles(seed=30, n=2) if p[2] > 0]


@pytest.mark.parametrize("p", DECAYING)
@pytest.mark.parametrize("eps", [1e-1, 1e-3])
def test_matches_solve_ivp_events(p, eps):
    m, k, b, x0, v0, x_d, _ = p
    t = time_to_within(eps, x0, v0, m, k, b, x_d)
    assert np.isfinite(t)
    ref = _ivp_settling(eps, x0, v0, m, k, b, x_d, t_max=1.5 * t + 1.0)
    assert t == pytest.approx(ref, rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("p", DECAYING[::2])
def test_matches_fine_grid_and_brentq(p):
    m, k, b, x0, v0, x_d, _ = p
    eps = 1e-2
    t = time_to_within(eps, x0, v0, m, k, b, x_d)
    ref = _grid_brentq_settling(eps, x0, v0, m, k, b, x_d, t_max=1.5 * t + 1.0)
    assert t == pytest.approx(ref, rel=1e-10, abs=1e-12)


@pytest.mark.parametrize("zeta", [0.15, 1.0, 2.5])
def test_matches_brute_force_simulation(zeta):
    """RK4 at a tiny step: the last sample outside the band lies within one step of T."""
    m, k, x0, v0, eps = 1.3, 9.0, 0.8, -2.0, 1e-3
    b = zeta * pdlib.critical_damping(m, k)
    t = time_to_within(eps, x0, v0, m, k, b)
    dt = 1e-4
    run = pdlib.simulate(m, k, b, x0, v0, dt, int(np.ceil((t + 2.0) / dt)), method="rk4")
    last_out = run.t[np.flatnonzero(np.abs(run.x) > eps)[-1]]
    assert last_out <= t + 1e-9 <= last_out + dt + 1e-9


def _mp_error(t, e0, v0, m, k, b):
    """e(t) from the characteristic roots, at 50 digits (complex roots when underdamped)."""
    with mpmath.workdps(50):
        m, k, b, e0, v0 = (mpmath.mpf(a) for a in (m, k, b, e0, v0))
        disc = b * b - 4 * k * m
        if disc == 0:
            g = b / (2 * m)
            return mpmath.exp(-g * t) * (e0 + (v0 + g * e0) * t)
        root = mpmath.sqrt(mpmath.mpc(disc)) / (2 * m)
        l1, l2 = -b / (2 * m) + root, -b / (2 * m) - root
        c1, c2 = (v0 - l2 * e0) / (l1 - l2), (l1 * e0 - v0) / (l1 - l2)
        return mpmath.re(c1 * mpmath.exp(l1 * t) + c2 * mpmath.exp(l2 * t))


@pytest.mark.parametrize("p", DECAYING[::3])
def test_crossing_is_exact_at_50_digits(p):
    """The returned time is a root of |e| = eps to rounding (mpmath's findroot polishes it)."""
    m, k, b, x0, v0, x_d, _ = p
    eps = 1e-4
    t = time_to_within(eps, x0, v0, m, k, b, x_d)
    with mpmath.workdps(50):
        side = mpmath.sign(_mp_error(mpmath.mpf(t), x0 - x_d, v0, m, k, b))
        root = mpmath.findroot(lambda s: _mp_error(s, x0 - x_d, v0, m, k, b) - side * eps,
                               mpmath.mpf(t))
    assert t == pytest.approx(float(root), rel=1e-12)


@pytest.mark.parametrize("ratio", [0.5, 0.1, 1e-2, 1e-4, 1e-8])
@pytest.mark.parametrize("e0", [2.5, -0.7])
def test_critical_from_rest_is_lambert_w(ratio, e0):
    m, k = 1.7, 23.0
    g = np.sqrt(k / m)
    eps = ratio * abs(e0)
    t = time_to_within(eps, e0 + 0.3, 0.0, m, k, pdlib.critical_damping(m, k), x_d=0.3)
    assert t == pytest.approx(_lambert_from_rest(eps, e0, g), rel=1e-11)
    # and at 30 digits with mpmath's own Lambert W
    exact = (-1 - mpmath.lambertw(-mpmath.mpf(ratio) / mpmath.e, -1).real) / mpmath.sqrt(
        mpmath.mpf(k) / m)
    assert t == pytest.approx(float(exact), rel=1e-11)


def test_lambert_examples_in_units_of_g():
    """g T for 1% and 5% of the start distance: the W_{-1} root, not the W_0 one."""
    for ratio in (0.01, 0.05):
        gt = time_to_within(ratio, 1.0, 0.0, 1.0, 1.0, 2.0)
        assert gt == pytest.approx(-1.0 - lambertw(-ratio / np.e, -1).real, rel=1e-12)
        assert gt != pytest.approx(-1.0 - lambertw(-ratio / np.e, 0).real, rel=1e-3)


# ---------------------------------------------------------------------------------------------
# what the settling time means
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("p", DECAYING[1::3])
def test_definition_holds(p):
    """|e(T)| = eps, |e| <= eps on a fine grid after T, and |e| > eps just before T."""
    m, k, b, x0, v0, x_d, _ = p
    eps = 5e-3
    t = time_to_within(eps, x0, v0, m, k, b, x_d)
    assert t > 0
    x_t, _ = pdlib.response(t, x0, v0, m, k, b, x_d)
    assert abs(x_t - x_d) == pytest.approx(eps, rel=1e-9)
    after = t + np.linspace(0.0, 3.0 * t + 10.0 / np.sqrt(k / m), 50_001)[1:]
    assert np.all(np.abs(pdlib.response(after, x0, v0, m, k, b, x_d)[0] - x_d) <= eps * (1 + 1e-9))
    before = t - np.logspace(-9, -4, 20) * t
    assert np.any(np.abs(pdlib.response(before, x0, v0, m, k, b, x_d)[0] - x_d) > eps)


def test_settling_is_not_the_first_entry():
    """An underdamped particle enters the band, overshoots out of it, and settles later."""
    m, k, b, x0, v0, eps = 1.0, 25.0, 2.0, 1.0, 0.0, 0.05  # zeta = 0.2
    t = time_to_within(eps, x0, v0, m, k, b)
    first_entry = brentq(lambda s: pdlib.response(s, x0, v0, m, k, b)[0] - eps, 0.0, 0.4)
    assert t > first_entry + 1.0
    # the peaks decay by exp(-pi zeta / sqrt(1 - zeta^2)) per half period: T lies after the last
    # peak above eps and less than half a period later
    half = np.pi / np.sqrt(k / m - (b / (2 * m)) ** 2)
    decrement = np.pi * 0.2 / np.sqrt(1 - 0.04)
    last_peak = np.floor(np.log(1.0 / eps) / decrement)  # from rest, peak j is at j * half
    assert last_peak * half < t < (last_peak + 1) * half


def test_overshoot_past_the_band_counts():
    """Critically damped, thrown at the target: it crosses, peaks beyond eps, comes back."""
    m, k = 1.0, 4.0
    b = pdlib.critical_damping(m, k)
    x0, v0, eps = 1.0, -10.0, 0.05
    t = time_to_within(eps, x0, v0, m, k, b)
    ts = np.linspace(0, 10, 100_001)
    x = pdlib.response(ts, x0, v0, m, k, b)[0]
    assert x.min() < -eps  # the overshoot leaves the band on the far side
    assert pdlib.response(t, x0, v0, m, k, b)[0] == pytest.approx(-eps, rel=1e-10)


def test_decreases_with_eps():
    m, k, b, x0, v0 = 0.8, 12.0, 1.1, -1.2, 3.0
    eps = np.logspace(-8, 0, 200)
    t = time_to_within(eps, x0, v0, m, k, b)
    assert np.all(np.diff(t) <= 0)
    assert t[0] > t[-1]


def test_depends_only_on_distance_to_target():
    m, k, b, v0, eps = 2.0, 7.0, 3.0, 0.4, 1e-3
    x_d = np.array([-3.0, 0.0, 1.0, 10.0])
    t = time_to_within(eps, x_d + 0.6, v0, m, k, b, x_d=x_d)
    np.testing.assert_allclose(t, time_to_within(eps, 0.6, v0, m, k, b), rtol=1e-12)


@pytest.mark.parametrize("zeta", [0.3, 1.0, 2.0])
def test_time_scales_with_natural_frequency(zeta):
    """Stiffening by c^2 (damping by c, same zeta) with v0 scaled by c divides T by c."""
    m, k, x0, v0, eps = 1.0, 3.0, 1.0, -1.5, 1e-3
    c = np.array([0.5, 2.0, 10.0])
    b = zeta * pdlib.critical_damping(m, k)
    t = time_to_within(eps, x0, c * v0, m, c**2 * k, c * b)
    np.testing.assert_allclose(t * c, time_to_within(eps, x0, v0, m, k, b), rtol=1e-10)


def test_continuous_across_critical_damping():
    m, k, x0, v0, eps = 1.0, 4.0, 1.0, 0.5, 1e-3
    bc = pdlib.critical_damping(m, k)
    b = bc * (1 + np.array([-1e-9, -1e-12, 0.0, 1e-12, 1e-9]))
    t = time_to_within(eps, x0, v0, m, k, b)
    np.testing.assert_allclose(t, t[2], rtol=1e-7)


# ---------------------------------------------------------------------------------------------
# edge cases
# ---------------------------------------------------------------------------------------------


def test_zero_when_never_outside():
    m, k, b = 1.0, 4.0, 4.0
    assert time_to_within(0.1, 0.0, 0.0, m, k, b) == 0.0
    assert time_to_within(0.1, 0.05, 0.0, m, k, b) == 0.0
    # starting inside but heading out: not zero
    assert time_to_within(0.1, 0.05, 2.0, m, k, b) > 0.0


def test_undamped_never_settles_unless_it_swings_inside():
    m, k = 2.0, 8.0  # omega = 2
    assert time_to_within(0.1, 1.0, 0.0, m, k, 0.0) == np.inf
    assert time_to_within(0.1, 0.06, 0.16, m, k, 0.0) == 0.0  # amplitude 0.1 exactly
    assert time_to_within(0.1, 0.06, 0.17, m, k, 0.0) == np.inf


def test_damper_alone():
    """k = 0: the particle stops at x0 + m v0 / b, which may or may not be within eps."""
    m, b, eps = 2.0, 4.0, 0.1
    assert time_to_within(eps, 1.0, 0.0, m, 0.0, b) == np.inf  # never moves
    assert time_to_within(eps, 1.0, -1.0, m, 0.0, b) == np.inf  # stops at 0.5
    t = time_to_within(eps, 1.0, -2.0, m, 0.0, b)  # stops at 0.0: enters the band at +eps
    x, _ = pdlib.response(t, 1.0, -2.0, m, 0.0, b)
    assert x == pytest.approx(eps, rel=1e-12)
    assert time_to_within(eps, 0.05, 0.01, m, 0.0, b) == 0.0  # inside, stops inside
    assert time_to_within(eps, 0.0, 0.0, m, 0.0, 0.0) == 0.0  # no force at all, at the target
    assert time_to_within(eps, 0.0, 1.0, m, 0.0, 0.0) == np.inf  # coasts away


def test_damper_alone_matches_brentq():
    m, b, eps, x0, v0 = 1.5, 0.9, 0.2, 2.0, -1.0  # rests at 2 - 1.5/0.9 = 0.333: never within 0.2
    assert time_to_within(eps, x0, v0, m, 0.0, b) == np.inf
    v0 = -1.2  # rests at 0.0
    t = time_to_within(eps, x0, v0, m, 0.0, b)
    ref = brentq(lambda s: pdlib.response(s, x0, v0, m, 0.0, b)[0] - eps, 0.0, 100.0)
    assert t == pytest.approx(ref, rel=1e-12)


def test_vectorized_matches_elementwise():
    rng = np.random.default_rng(4)
    m = rng.uniform(0.5, 2.0, (3, 1))
    k = rng.uniform(1.0, 50.0, (1, 4))
    b = rng.uniform(0.0, 2.0, (3, 4)) * 2 * np.sqrt(m * k)
    x0, v0 = rng.uniform(-1, 1, (3, 4)), rng.uniform(-3, 3, (3, 4))
    eps = 1e-2
    t = time_to_within(eps, x0, v0, m, k, b)
    assert t.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            one = time_to_within(eps, x0[i, j], v0[i, j], m[i, 0], k[0, j], b[i, j])
            assert isinstance(one, float)
            assert one == t[i, j]


def test_mixed_regimes_in_one_call():
    """Each regime gives the same answer alone as inside a batch with the others."""
    m = 1.0
    b = np.array([0.0, 0.8, 4.0, 9.0, 0.0])
    kk = np.array([4.0, 4.0, 4.0, 4.0, 0.0])
    t = time_to_within(1e-2, 1.0, -1.0, m, kk, b)
    alone = [time_to_within(1e-2, 1.0, -1.0, m, kk[i], b[i]) for i in range(5)]
    np.testing.assert_array_equal(t, alone)
    assert t[0] == np.inf and np.all(np.isfinite(t[1:4])) and t[4] == np.inf


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs, message", [
    (dict(eps=0.0), "eps must be > 0, got 0.0"),
    (dict(eps=-1e-3), "eps must be > 0"),
    (dict(eps=np.array([1e-3, 0.0])), "eps must be > 0, got an array containing 0.0"),
    (dict(eps=np.nan), "eps must be finite"),
    (dict(m=0.0), "m must be > 0"),
    (dict(k=-1.0), "k must be >= 0, got -1.0"),
    (dict(b=-0.5), "b must be >= 0"),
    (dict(x0=np.inf), "x0 must be finite"),
    (dict(v0="fast"), "v0 must be a real number"),
    (dict(x_d=1j), "x_d must be real"),
    (dict(x0=np.zeros(3), v0=np.zeros(2)), "cannot be broadcast"),
])
def test_bad_input_raises(kwargs, message):
    args = dict(eps=1e-3, x0=1.0, v0=0.0, m=1.0, k=4.0, b=4.0, x_d=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(".", r"\.")):
        time_to_within(**args)


# ---------------------------------------------------------------------------------------------
# crossing_time: the first passage through the target
# ---------------------------------------------------------------------------------------------


def _first_sign_change(e0, v0, m, k, b, t_max, n=200_001):
    """First zero of e(t) after 0: a sign change on a fine grid of the closed form, then brentq.

    ``inf`` when e keeps the sign it starts with on the whole grid.
    """
    grid = [np.linspace(0.0, t_max, n), np.geomspace(t_max * 1e-9, t_max, 2001)]
    t = np.unique(np.concatenate(grid))
    e = pdlib.response(t, e0, v0, m, k, b)[0]
    crossed = np.flatnonzero(np.sign(e[1:]) != np.sign(e0))
    if crossed.size == 0:
        return np.inf
    i = crossed[0]
    return brentq(lambda s: pdlib.response(s, e0, v0, m, k, b)[0], t[i], t[i + 1],
                  xtol=1e-15, rtol=4 * np.finfo(float).eps)


def _slowest_rate(m, k, b):
    """Decay rate of the slowest part of the motion (1/s), so the sign of e is settled by 600/it."""
    if k == 0:
        return b / m if b > 0 else 0.01
    md = pdlib.analytic.modes(m, k, b)
    return float(-md.slow) if md.d2 > 0 else max(float(-md.sigma), 1e-3 * np.sqrt(k / m))


CROSSING_PARTICLES = particles(seed=31, n=2)


@pytest.mark.parametrize("p", CROSSING_PARTICLES)
def test_crossing_time_matches_a_fine_grid_and_brentq(p):
    m, k, b, e0, v0, _, _ = p
    omega = np.sqrt(k / m)
    checked = 0
    for v in (v0, 0.0, -3.0 * omega * e0, -12.0 * omega * e0):
        t = crossing_time(e0, v, m, k, b)
        sigma = -b / (2 * m)
        if np.isfinite(t) and sigma * t < -600:
            continue  # the crossing happens where e(t) underflows: no grid can see it
        t_max = 1.5 * t + 1.0 / omega if np.isfinite(t) else 600.0 / _slowest_rate(m, k, b)
        ref = _first_sign_change(e0, v, m, k, b, t_max)
        if np.isinf(ref):
            assert t == np.inf, (v, t)
        else:
            assert t == pytest.approx(ref, rel=1e-9, abs=1e-13), v
        checked += 1
    assert checked >= 2


@pytest.mark.parametrize("m, k, b, e0, v0", [
    (1.0, 0.0, 0.0, 1.0, -0.5), (1.0, 0.0, 0.0, 1.0, 0.5), (2.0, 0.0, 1.0, 1.0, -0.6),
    (2.0, 0.0, 1.0, 1.0, -0.4), (0.5, 0.0, 3.0, -0.2, 2.0), (1.0, 0.0, 1.0, 1.0, 0.0),
])
def test_crossing_time_without_a_spring(m, k, b, e0, v0):
    """A damper alone stops the particle at e0 + m v0 / b: it crosses iff that is past 0."""
    t = crossing_time(e0, v0, m, k, b)
    stop = e0 + (m * v0 / b if b > 0 else np.sign(v0) * np.inf)
    assert np.isfinite(t) == (np.sign(stop) == -np.sign(e0))
    ref = _first_sign_change(e0, v0, m, k, b, 200.0)
    assert t == (pytest.approx(ref, rel=1e-9) if np.isfinite(ref) else np.inf)


@pytest.mark.parametrize("m, k, b, e0, v0", [
    (1.0, 4.0, 1.0, 1.0, 0.0), (2.0, 3.0, 0.0, -0.5, 1.0), (1.0, 4.0, 4.0, 1.0, -3.0),
    (0.7, 9.0, 20.0, 0.4, -30.0), (3.0, 5.0, 2.0, 1.5, 2.0),
])
def test_crossing_time_matches_solve_ivp_events(m, k, b, e0, v0):
    def rhs(_, y):
        return [y[1], (-k * y[0] - b * y[1]) / m]

    def at_target(_, y):
        return y[0]

    at_target.terminal = True
    sol = solve_ivp(rhs, (0.0, 50.0), [e0, v0], method="DOP853", rtol=1e-12, atol=1e-14,
                    events=at_target)
    assert crossing_time(e0, v0, m, k, b) == pytest.approx(sol.t_events[0][0], rel=1e-7)


def test_crossing_time_critical_closed_form_and_its_neighbours():
    """Critical: t = -e0 / (v0 + g e0); just above and below critical damping it barely moves."""
    m, k, e0, v0 = 2.0, 8.0, 1.0, -5.0
    g = np.sqrt(k / m)
    t = crossing_time(e0, v0, m, k, 2 * np.sqrt(k * m))
    assert t == pytest.approx(-e0 / (v0 + g * e0), rel=1e-14)
    for zeta in (1 - 1e-6, 1 - 1e-10, 1 + 1e-10, 1 + 1e-6):
        assert crossing_time(e0, v0, m, k, zeta * 2 * np.sqrt(k * m)) == pytest.approx(t, rel=1e-5)
    assert crossing_time(e0, -1.9, m, k, 2 * np.sqrt(k * m)) == np.inf  # slower than g e0


def test_crossing_time_overdamped_crosses_only_faster_than_the_fast_mode():
    m, k, b, e0 = 1.0, 3.0, 4.0, 0.5  # modes -1 (slow) and -3 (fast)
    assert crossing_time(e0, -3.0 * e0 * (1 + 1e-6), m, k, b) < np.inf
    assert crossing_time(e0, -3.0 * e0 * (1 - 1e-6), m, k, b) == np.inf
    assert crossing_time(e0, -2.0 * e0, m, k, b) == np.inf  # faster than the slow mode: not enough
    v0 = -5.0 * e0
    assert crossing_time(e0, v0, m, k, b) == pytest.approx(np.log((v0 + e0) / (v0 + 3 * e0)) / 2.0,
                                                           rel=1e-14)


def test_crossing_time_symmetry_translation_and_batches():
    rng = np.random.default_rng(32)
    m, k = rng.uniform(0.2, 5, 40), rng.uniform(0.5, 100, 40)
    b = rng.uniform(0, 3, 40) * 2 * np.sqrt(k * m)
    e0, v0 = rng.uniform(-2, 2, 40), rng.uniform(-20, 20, 40)
    t = crossing_time(e0, v0, m, k, b)
    assert t.shape == (40,) and np.isinf(t).any() and np.isfinite(t).any()
    np.testing.assert_array_equal(crossing_time(-e0, -v0, m, k, b), t)
    np.testing.assert_allclose(crossing_time(e0 + 3.0, v0, m, k, b, x_d=3.0), t, rtol=1e-12)
    for i in range(0, 40, 7):
        one = crossing_time(e0[i], v0[i], m[i], k[i], b[i])
        assert isinstance(one, float) and one == t[i]
    assert crossing_time(np.zeros((2, 3)), 1.0, 1.0, 1.0, 0.5).shape == (2, 3)


def test_crossing_time_from_the_target():
    """Starting on the target: back at its first return, or never, or at once when at rest."""
    m, k, b = 1.0, 4.0, 1.0
    wd = np.sqrt(k / m - (b / (2 * m)) ** 2)
    assert crossing_time(0.0, 1.0, m, k, b) == pytest.approx(np.pi / wd, rel=1e-14)
    assert crossing_time(0.0, -1.0, m, k, b) == pytest.approx(np.pi / wd, rel=1e-14)
    assert crossing_time(0.0, 1.0, m, k, 4.0) == np.inf
    assert crossing_time(0.0, 1.0, m, k, 9.0) == np.inf
    assert crossing_time(0.0, 0.0, m, k, b) == 0.0


@pytest.mark.parametrize("kwargs, message", [
    (dict(m=0.0), "m must be > 0"),
    (dict(k=-1.0), "k must be >= 0, got -1.0"),
    (dict(b=-0.5), "b must be >= 0"),
    (dict(x0=np.inf), "x0 must be finite"),
    (dict(v0="fast"), "v0 must be a real number"),
    (dict(x_d=1j), "x_d must be real"),
    (dict(x0=np.zeros(3), v0=np.zeros(2)), "cannot be broadcast"),
])
def test_crossing_time_bad_input_raises(kwargs, message):
    args = dict(x0=1.0, v0=0.0, m=1.0, k=4.0, b=4.0, x_d=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(".", r"\.")):
        crossing_time(**args)


# steps_to_settle: the settling time of the simulated particle, in steps -------------------------

def _brute_steps(eps, x0, v0, m, k, b, dt, method, x_d, steps):
    """One past the last sample of a long pdlib.simulate run outside the band (0 if none)."""
    run = pdlib.simulate(m, k, b, x0, v0, dt, steps, method=method, x_d=x_d)
    outside = np.flatnonzero(np.abs(run.x - x_d) > eps)
    return 0 if not outside.size else int(outside[-1]) + 1


SIMULATED_CASES = [
    # eps, x0, v0, m, k, b, dt, method, x_d
    (0.01, 1.0, 0.0, 1.0, 1.0, 2.0, 0.82, "semi_implicit_euler", 0.0),
    (0.01, 1.0, 0.0, 1.0, 1.0, 2.0, 0.732, "semi_implicit_euler", 0.0),
    (0.02, 2.5, -1.0, 2.0, 50.0, 4.0, 0.01, "semi_implicit_euler", 1.0),
    (0.005, -1.0, 3.0, 1.0, 4.0, 1.0, 0.02, "explicit_euler", 0.5),
    (0.01, 1.0, 0.0, 0.5, 8.0, 12.0, 0.05, "rk4", -2.0),
    (0.03, 0.4, -2.0, 1.5, 30.0, 2.0, 0.04, "stable_pd", 0.0),
    (0.01, 1.0, 1.0, 1.0, 9.0, 1.0, 0.1, "exact", 0.0),
]


@pytest.mark.parametrize("case", SIMULATED_CASES)
def test_steps_to_settle_matches_a_long_simulation(case):
    eps, x0, v0, m, k, b, dt, method, x_d = case
    n = steps_to_settle(eps, x0, v0, m, k, b, dt, method=method, x_d=x_d)
    assert isinstance(n, float) and n == int(n)
    # a run twenty times longer than the count (and at least 5000 steps) leaves the band last
    # at sample n - 1, never after
    assert n == _brute_steps(eps, x0, v0, m, k, b, dt, method, x_d, max(5000, 20 * int(n)))


def test_steps_to_settle_broadcasts_over_the_step():
    u = np.linspace(0.05, 0.8, 31)
    batch = steps_to_settle(0.01, 1.0, 0.0, 1.0, 1.0, 2.0, u[:, None] * np.ones((1, 2)))
    assert batch.shape == (31, 2)
    for i in range(0, 31, 5):
        assert batch[i, 0] == batch[i, 1] == _brute_steps(0.01, 1.0, 0.0, 1.0, 1.0, 2.0, u[i],
                                                          "semi_implicit_euler", 0.0, 5000)


def test_steps_to_settle_depends_on_the_step_through_h_omega_only():
    """Scaling k by c^2 and b by c and dividing dt by c keeps h omega and zeta: same count."""
    c = np.array([0.5, 1.0, 3.0, 10.0])
    counts = steps_to_settle(0.01, 1.0, 0.0, 1.0, c**2, 2.0 * c, 0.7 / c)
    assert np.all(counts == counts[1])


def test_steps_to_settle_approaches_the_exact_settling_time():
    """As dt -> 0, n dt -> T_eps, with the first-order error of semi-implicit Euler."""
    m, k, b = 2.0, 8.0, 8.0  # critical, omega = 2
    exact = time_to_within(0.01, 1.0, 0.0, m, k, b)
    dts = np.array([1e-2, 1e-3, 1e-4])
    errors = np.abs(steps_to_settle(0.01, 1.0, 0.0, m, k, b, dts) * dts - exact)
    assert np.all(errors < 10.0 * dts) and np.all(np.diff(errors) < 0)
    # the exact integrator samples the exact motion: it settles at the first sample past T_eps
    n_exact = steps_to_settle(0.01, 1.0, 0.0, m, k, b, 1e-3, method="exact")
    assert n_exact == np.ceil(exact / 1e-3)


def test_steps_to_settle_beyond_the_stability_limit_and_at_rest():
    limit = pdlib.stability_limit("semi_implicit_euler", 1.0)
    above = steps_to_settle(0.01, 1.0, 0.0, 1.0, 1.0, 2.0, [1.001 * limit, 1.2])
    np.testing.assert_array_equal(above, [np.inf, np.inf])
    assert steps_to_settle(0.01, 3.0, 0.0, 1.0, 1.0, 2.0, 1.2, x_d=3.0) == 0.0  # at rest there
    assert steps_to_settle(0.01, 0.005, 0.0, 1.0, 1.0, 2.0, 0.1) == 0.0  # never leaves the band


def test_steps_to_settle_refuses_to_guess_past_max_steps():
    limit = pdlib.stability_limit("semi_implicit_euler", 1.0)
    with pytest.raises(RuntimeError, match="max_steps=100"):
        steps_to_settle(0.01, 1.0, 0.0, 1.0, 1.0, 2.0, 0.9999 * limit, max_steps=100)


@pytest.mark.parametrize("kwargs, message", [
    (dict(eps=0.0), "eps must be > 0"),
    (dict(k=0.0), "k must be > 0"),
    (dict(b=0.0), "b must be > 0"),
    (dict(dt=-0.1), "dt must be > 0"),
    (dict(x0=np.nan), "x0 must be finite"),
    (dict(method="verlet"), "method must be one of"),
    (dict(max_steps=10.0), "max_steps must be an integer >= 1"),
    (dict(dt=np.ones(3), x0=np.ones(2)), "cannot be broadcast"),
])
def test_steps_to_settle_bad_input_raises(kwargs, message):
    args = dict(eps=0.01, x0=1.0, v0=0.0, m=1.0, k=1.0, b=2.0, dt=0.1)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        steps_to_settle(**args)
