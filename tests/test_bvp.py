"""pdlib.bvp: the gains it returns, simulated, meet the request; checked against brentq, mpmath,
scipy's integrators and brute force, never against numbers copied from a run."""

import math
import re

import mpmath
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import pdlib
from pdlib.bvp import (
    arrival_distance_limit,
    arrival_gains,
    arrival_gains_with_velocity,
    arrival_root_count,
    end_velocity,
    reachable_end_velocities,
    setpoint,
)

EPS = np.finfo(float).eps


# -- helpers ----------------------------------------------------------------------------------


def error_at(t, e0, v0, m, k, b):
    """Distance to the target at ``t`` from pdlib's closed form, in error coordinates."""
    return pdlib.response(t, e0, v0, m, k, b)[0]


def rounding_floor(e0, v0, T, eps, u):
    """Relative size of the rounding any double evaluation of the closed form carries.

    ``e(T) = exp(-u) (e0 + v0 T + u e0)`` sums terms of size ``exp(-u)(|e0| + |v0| T + u |e0|)``
    to get ``eps``, and a rounding of ``g`` by one unit moves ``u`` by ``u EPS``: the result is
    only defined to about ``EPS`` times ``kappa`` below, relative to ``eps``.
    """
    terms = math.exp(-u) * (abs(e0) + abs(v0) * T + u * abs(e0))
    return EPS * (terms / eps) * (1.0 + u)


def miss(e0, v0, T, eps, m, k, b):
    """Relative miss of the requested distance at T, and the tolerance 1e-9 plus rounding."""
    u = math.sqrt(k / m) * T
    got = float(error_at(T, e0, v0, m, k, b))
    return abs(got - math.copysign(eps, e0)) / eps, 1e-9 + 64 * rounding_floor(e0, v0, T, eps, u)


@st.composite
def requests(draw, overshoot=False):
    """Arrival requests over wide ranges, with eps drawn inside the feasible set."""
    m = draw(st.floats(1e-3, 1e3))
    T = draw(st.floats(1e-3, 1e3))
    x_d = draw(st.floats(-1e3, 1e3))
    e0 = draw(st.floats(1e-3, 1e3)) * draw(st.sampled_from([-1.0, 1.0]))
    if overshoot:  # moving towards the target: a = v0 T / e0 < 0
        a = draw(st.one_of(st.floats(-5.0, -1e-6), st.floats(-60.0, -1e-6)))
    else:
        a = draw(st.one_of(st.floats(-5.0, 5.0), st.floats(-60.0, 1e6)))
    v0 = a * e0 / T
    x0 = x_d + e0
    e0 = x0 - x_d  # what the library sees
    assume(e0 != 0)
    a = v0 * T / e0
    frac = draw(st.floats(1e-9, 1.0 - 1e-9))
    if overshoot:
        lo, hi = abs(e0) * max(1.0 + a, 0.0), abs(e0) * math.exp(a)
        eps = lo + frac * (hi - lo)
        assume(lo < eps < hi)
    else:
        eps = frac * float(arrival_distance_limit(x0, v0, x_d, T).eps)
    assume(eps > 1e-250)
    return x0, v0, x_d, T, eps, m


# -- arrival_gains: the request is met --------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(requests())
def test_no_crossing_gains_meet_the_request(req):
    x0, v0, x_d, T, eps, m = req
    k, b = arrival_gains(x0, v0, x_d, T, eps, m)
    assert 0 < k < np.inf
    assert b == pytest.approx(2 * math.sqrt(k * m), rel=4 * EPS)
    e0 = x0 - x_d
    rel, tol = miss(e0, v0, T, eps, m, k, b)
    assert rel <= tol
    # never crosses: the linear factor e0 + (v0 + g e0) t keeps the sign of e0 for all t >= 0
    g = math.sqrt(k / m)
    assert (v0 + g * e0) / e0 >= -1e-12 * g


@settings(max_examples=300, deadline=None)
@given(requests(overshoot=True))
def test_crossing_gains_meet_the_request_and_cross_after_T(req):
    x0, v0, x_d, T, eps, m = req
    k, b = arrival_gains(x0, v0, x_d, T, eps, m, overshoot=True)
    k_stiff, _ = arrival_gains(x0, v0, x_d, T, eps, m)
    assert 0 < k <= k_stiff * (1 + 1e-12)
    assert b == pytest.approx(2 * math.sqrt(k * m), rel=4 * EPS)
    e0 = x0 - x_d
    rel, tol = miss(e0, v0, T, eps, m, k, b)
    assert rel <= tol
    g = math.sqrt(k / m)
    slope = v0 + g * e0
    if slope / e0 < 0:  # crosses at t* = -e0 / (v0 + g e0), after T
        assert -e0 / slope >= T * (1 - 1e-9)
    else:  # only on the boundary, where the two solutions merge and the trajectory just touches
        assert k == pytest.approx(k_stiff, rel=1e-6)


@settings(max_examples=200, deadline=None)
@given(st.booleans().flatmap(lambda over: st.tuples(st.just(over), requests(overshoot=over))))
def test_exponent_is_accurate_to_its_condition_number(case):
    """u = g T against the root at 60 digits of the equation for the same double inputs.

    The allowance is what the problem itself admits: a few units of u (the round trip through
    k = m g^2), plus the effect of one rounding of the inputs, ``eps S / |1 - y|`` with
    ``f'(u) = (1 - y) e^-u`` and ``y = c + u``, capped by ``sqrt(2 eps S)`` next to a double root.
    """
    overshoot, (x0, v0, x_d, T, eps, m) = case
    k, _ = arrival_gains(x0, v0, x_d, T, eps, m, overshoot=overshoot)
    u_ours = math.sqrt(k / m) * T
    with mpmath.workdps(60):
        e0 = mpmath.mpf(x0) - mpmath.mpf(x_d)
        a = mpmath.mpf(v0) * mpmath.mpf(T) / e0
        r = mpmath.mpf(eps) / abs(e0)
        u = -(1 + a) - mpmath.lambertw(-r * mpmath.exp(-(1 + a)), 0 if overshoot else -1).real
        y = 1 + a + u
        size = 1 + abs(a) + abs(mpmath.log(r)) + u
        allowed = 16 * EPS * u + 16 * min(EPS * size / abs(1 - y), mpmath.sqrt(2 * EPS * size))
        assert abs(u_ours - u) <= allowed


def test_crossing_is_visible_in_the_simulated_trajectory():
    x0, v0, x_d, T, eps, m = 1.0, -1.5, 0.2, 1.0, 0.1, 2.0
    t = np.linspace(0.0, 20.0, 20001)
    for overshoot in (False, True):
        k, b = arrival_gains(x0, v0, x_d, T, eps, m, overshoot=overshoot)
        x, _ = pdlib.response(t, x0, v0, m, k, b, x_d=x_d)
        before, after = x[t <= T] - x_d, x[t > T] - x_d
        assert np.all(before > 0)
        assert np.any(after < 0) == overshoot
        assert np.interp(T, t, x) == pytest.approx(x_d + eps, rel=1e-6)


@pytest.mark.parametrize("seed", range(3))
def test_simulated_with_pdlib_simulate_and_solve_ivp(seed):
    rng = np.random.default_rng(seed)
    n = 40
    x_d = rng.uniform(-2, 2, n)
    x0 = x_d + rng.uniform(0.2, 2, n) * rng.choice([-1, 1], n)
    v0 = rng.uniform(-2, 2, n)
    T = rng.uniform(0.2, 2, n)
    m = rng.uniform(0.5, 3, n)
    eps = arrival_distance_limit(x0, v0, x_d, T).eps * rng.uniform(0.01, 0.95, n)
    k, b = arrival_gains(x0, v0, x_d, T, eps, m)
    target = x_d + np.sign(x0 - x_d) * eps
    steps = 50
    for i in range(n):
        run = pdlib.simulate(
            m[i], k[i], b[i], x0[i], v0[i], T[i] / steps, steps, method="exact", x_d=x_d[i]
        )
        assert abs(run.x[-1] - target[i]) <= 1e-9 * eps[i] + 8 * EPS * (abs(x0[i]) + abs(x_d[i]))

        def rhs(_, y, i=i):
            return [y[1], (-k[i] * (y[0] - x_d[i]) - b[i] * y[1]) / m[i]]

        sol = solve_ivp(rhs, (0.0, T[i]), [x0[i], v0[i]], method="DOP853", rtol=1e-12, atol=1e-14)
        assert abs(sol.y[0, -1] - target[i]) <= 1e-8 * eps[i] + 1e-11


# -- against brentq and brute force -----------------------------------------------------------


def _cases(seed, n=60):
    rng = np.random.default_rng(seed)
    e0 = rng.uniform(0.1, 3, n) * rng.choice([-1, 1], n)
    v0 = rng.uniform(-4, 4, n)
    T = rng.uniform(0.1, 3, n)
    return e0, v0, T


@pytest.mark.parametrize("seed", range(4))
def test_exponents_equal_brentq_on_each_branch(seed):
    e0, v0, T = _cases(seed)
    for i in range(len(e0)):
        c = 1 + v0[i] * T[i] / e0[i]

        def f(u, c=c, r=None):
            return (c + u) * math.exp(-u)

        lim = float(arrival_distance_limit(e0[i], v0[i], 0.0, T[i]).eps)
        for frac in (1e-6, 0.3, 0.9):
            eps = frac * lim
            r = eps / abs(e0[i])
            lo = max(0.0, 1.0 - c)
            hi = lo + 1.0
            while f(hi) > r:
                hi *= 2
            u_ref = brentq(lambda u: f(u) - r, lo, hi, xtol=1e-300, rtol=4 * EPS)
            k, _ = arrival_gains(e0[i], v0[i], 0.0, T[i], eps)
            assert math.sqrt(k) * T[i] == pytest.approx(u_ref, rel=1e-12)
            if c < 1 and r > max(c, 0.0):  # a second, crossing root in (max(0, -c), 1 - c)
                u0 = brentq(lambda u: f(u) - r, max(0.0, -c), 1.0 - c, xtol=1e-300, rtol=4 * EPS)
                k0, _ = arrival_gains(e0[i], v0[i], 0.0, T[i], eps, overshoot=True)
                assert math.sqrt(k0) * T[i] == pytest.approx(u0, rel=1e-10)
                assert u0 < u_ref


@pytest.mark.parametrize("seed", range(3))
def test_root_count_matches_a_brute_force_count(seed):
    e0, v0, T = _cases(seed, 80)
    u = np.geomspace(1e-6, 80.0, 200001)
    for i in range(len(e0)):
        c = 1 + v0[i] * T[i] / e0[i]
        for r in (0.01, 0.2, 0.6, 1.1, 2.5):
            f = (c + u) * np.exp(-u) - r
            # keep clear of tangencies and of roots at the ends of the grid
            if np.min(np.abs(f)) < 1e-6 or abs(c - r) < 1e-3 or abs(r - math.exp(c - 1)) < 1e-3:
                continue
            brute = int(np.count_nonzero(np.diff(np.sign(f))))
            assert arrival_root_count(e0[i], v0[i], 0.0, T[i], r * abs(e0[i])) == brute


def test_from_rest_the_only_root_is_the_lower_branch():
    from scipy.special import lambertw as scipy_w

    for frac in (0.01, 0.05, 0.5):
        k, _ = arrival_gains(1.0, 0.0, 0.0, 1.0, frac)
        assert math.sqrt(k) == pytest.approx(-1 - scipy_w(-frac / math.e, -1).real, rel=1e-13)
        assert -1 - scipy_w(-frac / math.e, 0).real < 0  # W_0 gives a negative exponent
        assert arrival_root_count(1.0, 0.0, 0.0, 1.0, frac) == 1
        with pytest.raises(ValueError, match="a solution that crosses x_d needs"):
            arrival_gains(1.0, 0.0, 0.0, 1.0, frac, overshoot=True)


def test_reference_solutions_in_mpmath():
    """Every branch, solved at 50 digits from the equation itself, against the doubles returned."""
    for x0, v0, T, eps, over in [
        (1.0, 0.0, 2.0, 0.01, False),
        (1.0, 3.0, 0.5, 1.5, False),
        (-2.0, 1.0, 1.0, 0.1, False),
        (1.0, -1.5, 1.0, 0.1, True),
        (1.0, -1.5, 1.0, 0.1, False),
        (0.3, -1.0, 0.4, 0.05, True),
    ]:
        k, _ = arrival_gains(x0, v0, 0.0, T, eps, overshoot=over)
        g_ours = math.sqrt(k)

        def f(g):
            return mpmath.exp(-g * T) * (x0 + (v0 + g * x0) * T) - mpmath.sign(x0) * eps

        with mpmath.workdps(50):
            g_ref = mpmath.findroot(f, g_ours)
            assert abs(g_ref / g_ours - 1) < 1e-14


# -- the feasible set and the messages --------------------------------------------------------


def _number_after(text, message):
    match = re.search(re.escape(text) + r"\s*(-?[0-9.]+(?:e[-+]?[0-9]+)?)", message)
    assert match, f"{text!r} not in {message!r}"
    return float(match.group(1))


def test_distance_limit_is_sharp_moving_away():
    x0, v0, x_d, T = 1.0, 0.5, 0.0, 2.0
    lim = arrival_distance_limit(x0, v0, x_d, T)
    assert lim.eps == pytest.approx(abs(x0 + v0 * T - x_d)) and not lim.attained
    arrival_gains(x0, v0, x_d, T, 0.999 * lim.eps)
    with pytest.raises(ValueError) as info:
        arrival_gains(x0, v0, x_d, T, 1.01 * lim.eps)
    msg = str(info.value)
    assert _number_after("eps must be <", msg) == pytest.approx(lim.eps, rel=1e-5)
    t_min = _number_after("T must be >", msg)
    arrival_gains(x0, v0, x_d, t_min * 1.001, 1.01 * lim.eps)
    with pytest.raises(ValueError):
        arrival_gains(x0, v0, x_d, t_min * 0.999, 1.01 * lim.eps)


def test_distance_limit_is_sharp_moving_towards():
    x0, v0, x_d, T = 1.0, -0.8, 0.0, 1.5
    lim = arrival_distance_limit(x0, v0, x_d, T)
    assert lim.eps == pytest.approx(math.exp(v0 * T / x0)) and lim.attained
    # on the boundary the two branches merge: the same spring, which only touches x_d
    k1, _ = arrival_gains(x0, v0, x_d, T, lim.eps * (1 - 1e-12))
    k0, _ = arrival_gains(x0, v0, x_d, T, lim.eps * (1 - 1e-12), overshoot=True)
    assert k0 == pytest.approx(k1, rel=1e-5)
    with pytest.raises(ValueError) as info:
        arrival_gains(x0, v0, x_d, T, 1.01 * lim.eps)
    msg = str(info.value)
    assert _number_after("eps must be <=", msg) == pytest.approx(lim.eps, rel=1e-5)
    t_max = _number_after("T must be <=", msg)
    arrival_gains(x0, v0, x_d, t_max * 0.999, 1.01 * lim.eps)
    with pytest.raises(ValueError):
        arrival_gains(x0, v0, x_d, t_max * 1.001, 1.01 * lim.eps)


def test_crossing_solution_bounds_in_the_message():
    x0, v0, x_d, T = 1.0, -0.5, 0.0, 1.0  # c = 0.5: crossing solutions need 0.5 < eps <= e^-0.5
    with pytest.raises(ValueError) as info:
        arrival_gains(x0, v0, x_d, T, 0.3, overshoot=True)
    msg = str(info.value)
    lower = _number_after("need", msg)
    upper = _number_after("< eps <=", msg)
    assert lower == pytest.approx(0.5) and upper == pytest.approx(math.exp(-0.5), rel=1e-5)
    arrival_gains(x0, v0, x_d, T, 0.5001, overshoot=True)
    with pytest.raises(ValueError) as info:  # beyond the largest distance: no root at all
        arrival_gains(x0, v0, x_d, T, 0.7, overshoot=True)
    assert _number_after("< eps <=", str(info.value)) == pytest.approx(math.exp(-0.5), rel=1e-5)
    arrival_gains(x0, v0, x_d, T, 0.3)  # the no-crossing solution exists
    with pytest.raises(ValueError, match="moving towards x_d"):
        arrival_gains(x0, 0.5, x_d, T, 0.3, overshoot=True)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(T=0.0), "T must be > 0, got 0.0"),
        (dict(T=-1.0), "T must be > 0, got -1.0"),
        (dict(eps=0.0), "eps must be > 0, got 0.0"),
        (dict(m=-2.0), "m must be > 0, got -2.0"),
        (dict(x0=0.0), "x0 must differ from x_d"),
        (dict(eps=1.5), "eps must be < 1"),  # from rest: closer than the start at every T
        (dict(v0=-2.0, eps=1.2), "no T works"),
        (dict(v0=np.nan), "v0 must be finite"),
        (dict(x_d=np.inf), "x_d must be finite"),
    ],
)
def test_infeasible_requests_raise_naming_the_rule(kwargs, message):
    args = dict(x0=1.0, v0=0.0, x_d=0.0, T=1.0, eps=0.1, m=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=re.escape(message)):
        arrival_gains(**args)


def test_bad_options_raise():
    with pytest.raises(ValueError, match="on_infeasible must be one of"):
        arrival_gains(1.0, 0.0, 0.0, 1.0, 0.1, on_infeasible="skip")
    with pytest.raises(ValueError, match="overshoot must be True or False"):
        arrival_gains(1.0, 0.0, 0.0, 1.0, 0.1, overshoot="yes")
    with pytest.raises(ValueError, match="v0 must be finite"):  # NaN mode is for requests, not data
        arrival_gains(1.0, np.nan, 0.0, 1.0, 0.1, on_infeasible="nan")


def test_array_message_names_the_entry_and_the_count():
    eps = np.array([0.1, 0.2, 1.5, 0.3, 2.0])
    with pytest.raises(ValueError, match=r"entry \(2,\); 2 of 5 requests fail"):
        arrival_gains(1.0, 0.0, 0.0, 1.0, eps)


def test_nan_mode_marks_exactly_the_infeasible_entries():
    x0 = np.array([1.0, 1.0, 1.0, 0.0, 1.0, 1.0, -1.0, 1.0])
    v0 = np.array([0.0, 0.0, -3.0, 0.0, 0.0, 0.0, 2.0, 0.0])
    T = np.array([1.0, 1.0, 1.0, 1.0, -1.0, 1.0, 0.5, 1.0])
    eps = np.array([0.1, 1.5, 0.2, 0.1, 0.1, 0.0, 0.05, 0.2])
    m = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 2.0, 0.0])
    k, b = arrival_gains(x0, v0, 0.0, T, eps, m, on_infeasible="nan")
    feasible = np.array([True, False, False, False, False, False, True, False])
    assert np.array_equal(np.isnan(k), ~feasible) and np.array_equal(np.isnan(b), ~feasible)
    for i in range(len(x0)):
        if feasible[i]:
            assert (k[i], b[i]) == arrival_gains(x0[i], v0[i], 0.0, T[i], eps[i], m[i])
        else:
            with pytest.raises(ValueError):
                arrival_gains(x0[i], v0[i], 0.0, T[i], eps[i], m[i])


def test_nan_mode_on_a_large_sweep_runs_to_the_end():
    rng = np.random.default_rng(9)
    n = 200_000
    x0, v0, T = rng.uniform(-2, 2, n), rng.uniform(-3, 3, n), rng.uniform(0.05, 3, n)
    eps = rng.uniform(0.0, 2.0, n)
    k, _ = arrival_gains(x0, v0, 0.0, T, eps, on_infeasible="nan")
    count = arrival_root_count(x0, v0, 0.0, T, eps)
    assert np.array_equal(np.isfinite(k), count > 0)
    assert 0.2 < np.mean(count > 0) < 0.9  # a real mix
    k0, _ = arrival_gains(x0, v0, 0.0, T, eps, overshoot=True, on_infeasible="nan")
    assert np.array_equal(np.isfinite(k0), count == 2)
    assert 0.01 < np.mean(count == 2) < 0.5


@settings(max_examples=60, deadline=None)
@given(st.lists(requests(), min_size=1, max_size=12))
def test_scalar_and_array_calls_give_identical_numbers(reqs):
    arrays = [np.array(col) for col in zip(*reqs)]
    k, b = arrival_gains(*arrays)
    for i, req in enumerate(reqs):
        assert (k[i], b[i]) == arrival_gains(*req)


def test_broadcasting_and_return_types():
    k, b = arrival_gains(np.array([1.0, 2.0, -1.0]), 0.0, 0.0, np.array([[0.5], [1.0]]), 0.05)
    assert k.shape == b.shape == (2, 3)
    assert k[1, 2] == arrival_gains(-1.0, 0.0, 0.0, 1.0, 0.05)[0]
    k, b = arrival_gains(1.0, 0.0, 0.0, 1.0, 0.05)
    assert isinstance(k, float) and isinstance(b, float)


def test_gains_scale_with_the_mass():
    k1, b1 = arrival_gains(1.0, 0.3, 0.0, 1.0, 0.05, 1.0)
    k3, b3 = arrival_gains(1.0, 0.3, 0.0, 1.0, 0.05, 3.0)
    assert k3 == pytest.approx(3 * k1, rel=4 * EPS) and b3 == pytest.approx(3 * b1, rel=4 * EPS)


def test_gains_depend_on_the_initial_state():
    """Misconception II in one line: the same request from another start needs another spring."""
    ks = [arrival_gains(1.0, v0, 0.0, 1.0, 0.05)[0] for v0 in (-1.0, 0.0, 1.0)]
    assert ks[0] < ks[1] < ks[2]
    k, b = arrival_gains(1.0, 0.0, 0.0, 1.0, 0.05)
    for v0 in (-1.0, 1.0):  # reused from another initial velocity, the spring misses by 17 %
        assert abs(error_at(1.0, 1.0, v0, 1.0, k, b) / 0.05 - 1) > 0.15


# -- the end-velocity problem -----------------------------------------------------------------


def _velocity_cases(seed, n=25):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        x0, x_d = rng.uniform(-2, 2, 2)
        v0, T, m = rng.uniform(-3, 3), rng.uniform(0.2, 3), rng.uniform(0.3, 4)
        rng_v = reachable_end_velocities(x0, v0, x_d, T)
        v_d = rng_v.low + rng.uniform(0.02, 0.98) * (rng_v.high - rng_v.low)
        out.append((x0, v0, x_d, v_d, T, m))
    return out


@pytest.mark.parametrize("seed", range(3))
def test_velocity_gains_meet_position_and_velocity(seed):
    for x0, v0, x_d, v_d, T, m in _velocity_cases(seed):
        for solution in ("stiff", "soft"):
            k, b, s = arrival_gains_with_velocity(x0, v0, x_d, v_d, T, m, solution=solution)
            assert 0 < k < np.inf and b == pytest.approx(2 * math.sqrt(k * m), rel=4 * EPS)
            scale = abs(x0) + abs(x_d) + abs(s) + abs(v0) * T
            x, v = pdlib.response(T, x0, v0, m, k, b, x_d=s)
            assert abs(x - x_d) <= 1e-11 * scale
            assert abs(v - v_d) <= 1e-9 * (abs(v0) + abs(x_d - x0) / T + abs(v_d) + scale / T)
            run = pdlib.simulate(m, k, b, x0, v0, T / 40, 40, method="exact", x_d=s)
            assert abs(run.x[-1] - x_d) <= 1e-10 * scale
            assert abs(run.v[-1] - v_d) <= 1e-8 * (abs(v0) + scale / T)

            def rhs(_, y):
                return [y[1], (-k * (y[0] - s) - b * y[1]) / m]

            sol = solve_ivp(rhs, (0.0, T), [x0, v0], method="DOP853", rtol=1e-12, atol=1e-12)
            assert abs(sol.y[0, -1] - x_d) <= 1e-8 * scale
            assert abs(sol.y[1, -1] - v_d) <= 1e-7 * (abs(v0) + scale / T)


def test_velocity_example_against_mpmath():
    """x0 = 0 at rest, at x_d = 1 with v_d = 0.8 after T = 1 s, m = 2 kg: solved at 50 digits."""
    k, b, s = arrival_gains_with_velocity(0.0, 0.0, 1.0, 0.8, 1.0, 2.0)
    x0, v0, x_d, v_d, T, m = 0, 0, 1, mpmath.mpf(0.8), 1, 2

    def equations(g, sp_):
        e0 = x0 - sp_
        e = mpmath.exp(-g * T) * (e0 + (v0 + g * e0) * T)
        v = mpmath.exp(-g * T) * (v0 - g * (v0 + g * e0) * T)
        return [sp_ + e - x_d, v - v_d]

    with mpmath.workdps(50):
        g_ref, s_ref = mpmath.findroot(equations, (math.sqrt(k / m), s))
        assert abs(m * g_ref**2 / k - 1) < 1e-13
        assert abs(2 * m * g_ref / b - 1) < 1e-13
        assert abs(s_ref / s - 1) < 1e-13


def test_reachable_range_against_brute_force():
    g = np.geomspace(1e-4, 200.0, 40001)
    rng = np.random.default_rng(4)
    for _ in range(30):
        x0, x_d = rng.uniform(-2, 2, 2)
        v0, T = rng.uniform(-3, 3), rng.uniform(0.2, 3)
        s = setpoint(g, x0, v0, x_d, T)
        # the end velocity by the closed form of pdlib.analytic, not by the bvp formula
        x, v = pdlib.response(T, x0, v0, 1.0, g**2, 2 * g, x_d=s)
        assert np.allclose(x, x_d, rtol=0, atol=1e-9 * (1 + np.abs(s)))
        assert np.allclose(v, end_velocity(g, x0, v0, x_d, T), rtol=1e-9, atol=1e-9)
        r = reachable_end_velocities(x0, v0, x_d, T)
        span = r.high - r.low
        assert r.low - 1e-9 * span <= v.min() and v.max() <= r.high + 1e-9 * span
        assert v.min() - r.low < 2e-3 * span and r.high - v.max() < 2e-3 * span


def test_extremum_of_the_end_velocity():
    """For v0 T / D > 1 the extreme end velocity is v0 e^{-u*}, u* = p + W_0(-p e^{-p})."""
    from scipy.optimize import minimize_scalar
    from scipy.special import lambertw as scipy_w

    for x0, v0, x_d, T in [(0.0, 3.0, 1.0, 1.0), (0.0, 1.5, 1.0, 1.0), (1.0, -2.0, 0.0, 2.0)]:
        D = x_d - x0
        p = v0 * T / D
        u_star = p + scipy_w(-p * math.exp(-p), 0).real
        sign = np.sign(D)
        best = minimize_scalar(
            lambda lu: -sign * end_velocity(math.exp(lu) / T, x0, v0, x_d, T),
            bounds=(-8, 5),
            method="bounded",
            options={"xatol": 1e-10},
        )
        assert math.exp(best.x) == pytest.approx(u_star, rel=1e-4)
        r = reachable_end_velocities(x0, v0, x_d, T)
        extreme = r.high if D > 0 else r.low
        assert extreme == pytest.approx(v0 * math.exp(-u_star), rel=1e-12)
        assert extreme == pytest.approx(-sign * best.fun, rel=1e-9)
        assert r.high_closed if D > 0 else r.low_closed


def test_two_velocity_solutions_when_the_map_bends():
    x0, v0, x_d, T, m = 0.0, 2.0, 1.0, 1.0, 1.0  # p = 2: range (0, v*], two roots inside
    r = reachable_end_velocities(x0, v0, x_d, T)
    assert r.low == 0.0 and not r.low_closed and r.high_closed
    v_d = 0.5 * r.high
    k_s, _, s_s = arrival_gains_with_velocity(x0, v0, x_d, v_d, T, m, solution="stiff")
    k_f, _, s_f = arrival_gains_with_velocity(x0, v0, x_d, v_d, T, m, solution="soft")
    assert k_f < k_s
    for k, s in ((k_s, s_s), (k_f, s_f)):
        x, v = pdlib.response(T, x0, v0, m, k, 2 * math.sqrt(k * m), x_d=s)
        assert x == pytest.approx(x_d, abs=1e-10) and v == pytest.approx(v_d, rel=1e-9)
    # at the extremum the two merge
    k_a, _, _ = arrival_gains_with_velocity(x0, v0, x_d, r.high, T, m, solution="stiff")
    k_b, _, _ = arrival_gains_with_velocity(x0, v0, x_d, r.high, T, m, solution="soft")
    assert k_a == k_b


def test_the_setpoint_is_the_lambert_w_arrival_for_itself():
    """(g, s) solves the arrival problem with the target moved to s, at eps = |x_d - s|."""
    for v_d in (0.2, 0.8, 1.5):
        k, b, s = arrival_gains_with_velocity(0.0, 0.0, 1.0, v_d, 1.0, 2.0)
        assert s > 1.0  # beyond the target
        k_w, b_w = arrival_gains(0.0, 0.0, s, 1.0, s - 1.0, 2.0)
        assert k_w == pytest.approx(k, rel=1e-10) and b_w == pytest.approx(b, rel=1e-10)


def test_unreachable_end_velocity_states_the_range():
    with pytest.raises(ValueError) as info:
        arrival_gains_with_velocity(0.0, 0.0, 1.0, 2.5, 1.0)
    assert "reachable end velocities are (0, 2)" in str(info.value)
    with pytest.raises(ValueError, match=r"\(0, 2\)"):
        arrival_gains_with_velocity(0.0, 0.0, 1.0, 0.0, 1.0)  # 0 needs an infinite stiffness
    with pytest.raises(ValueError) as info:
        arrival_gains_with_velocity(0.0, 3.0, 1.0, 0.5, 1.0)
    high = float(reachable_end_velocities(0.0, 3.0, 1.0, 1.0).high)
    assert f"(-1, {high:.6g}]" in str(info.value)


@pytest.mark.parametrize(
    "args, message",
    [
        ((1.0, 0.0, 1.0, 0.0, 1.0), "at rest on its target"),
        ((0.0, 0.0, 1.0, 0.5, 0.0), "T must be > 0"),
        ((0.0, 0.0, 1.0, 0.5, 1.0, -1.0), "m must be > 0"),
        ((0.0, np.nan, 1.0, 0.5, 1.0), "v0 must be finite"),
    ],
)
def test_velocity_bad_input(args, message):
    with pytest.raises(ValueError, match=message):
        arrival_gains_with_velocity(*args)
    with pytest.raises(ValueError, match="solution must be one of"):
        arrival_gains_with_velocity(0.0, 0.0, 1.0, 0.5, 1.0, solution="both")


def test_velocity_arrays_broadcast_entry_by_entry():
    v_d = np.array([0.25, 0.8, 1.5])
    k, b, s = arrival_gains_with_velocity(0.0, 0.0, 1.0, v_d, 1.0)
    assert k.shape == (3,)
    for i in range(3):
        assert (k[i], b[i], s[i]) == arrival_gains_with_velocity(0.0, 0.0, 1.0, v_d[i], 1.0)


@pytest.mark.parametrize("seed", range(2))
def test_velocity_exponents_equal_brentq_on_a_scanned_bracket(seed):
    """All requests solved in one call, against brentq one request at a time.

    The roots of ``end_velocity(g) = v_d`` are found independently of pdlib's brackets: sign
    changes on a scan of ln(g T), each refined by brentq; 'stiff' is the largest, 'soft' the
    smallest.
    """
    cases = _velocity_cases(10 + seed, n=30)
    columns = [np.array(column) for column in zip(*cases)]
    log_u = np.linspace(-25.0, 8.0, 3301)
    for solution, pick in (("stiff", -1), ("soft", 0)):
        k, _, _ = arrival_gains_with_velocity(*columns, solution=solution)
        for i, (x0, v0, x_d, v_d, T, m) in enumerate(cases):

            def f(lu, x0=x0, v0=v0, x_d=x_d, v_d=v_d, T=T):
                return end_velocity(np.exp(lu) / T, x0, v0, x_d, T) - v_d

            values = f(log_u)
            changes = np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)
            assert changes.size in (1, 2)
            j = changes[pick]
            root = brentq(f, log_u[j], log_u[j + 1], xtol=1e-15, rtol=4 * EPS)
            assert math.sqrt(k[i] / m) * T == pytest.approx(math.exp(root), rel=1e-12)


def test_velocity_array_message_names_the_first_failing_entry():
    with pytest.raises(ValueError, match="v_d = 2.5 cannot be met"):
        arrival_gains_with_velocity([0.0, 1.0], 0.0, 1.0, [2.5, 0.0], 1.0)
    with pytest.raises(ValueError, match="at rest on its target"):
        arrival_gains_with_velocity([1.0, 0.0], 0.0, 1.0, [0.0, 2.5], 1.0)


# -- the chapter's figures draw what pdlib computes -------------------------------------------


def _units(fig):
    for ax in fig.axes:
        assert re.search(r"\((m|s|m/s|1/s)\)", ax.get_xlabel()), ax.get_xlabel()
        assert re.search(r"\((m|s|m/s|1/s)\)", ax.get_ylabel()) or ax.get_ylabel() == ""


def test_arrival_figure_hits_the_request():
    from pdlib.figures.bvp import arrival_figure

    v0s = (-2.0, 0.0, 2.0)
    fig = arrival_figure(x0=1.0, x_d=0.0, T=1.0, eps=0.05, v0s=v0s, m=1.0)
    lines = fig.axes[0].lines[: len(v0s)]
    for line, v0 in zip(lines, v0s):
        t, x = line.get_data()
        k, b = arrival_gains(1.0, v0, 0.0, 1.0, 0.05)
        np.testing.assert_allclose(x, pdlib.response(t, 1.0, v0, 1.0, k, b)[0])
        assert np.interp(1.0, t, x) == pytest.approx(0.05, abs=2e-4)
    _units(fig)


def test_two_solutions_figure_shows_both_branches():
    from pdlib.figures.bvp import two_solutions_figure

    fig = two_solutions_figure(x0=1.0, v0=-1.5, x_d=0.0, T=1.0, eps=0.1)
    (t, x_stiff), (_, x_soft) = (ax.lines[0].get_data() for ax in fig.axes)
    assert np.all(x_stiff > 0)
    assert np.all(x_soft[t <= 1.0] > 0) and np.any(x_soft[t > 1.0] < 0)
    _units(fig)


def test_feasible_region_figure_is_the_root_count():
    from pdlib.figures.bvp import feasible_region_figure

    fig = feasible_region_figure(x0=1.0, x_d=0.0, v0s=(-1.0, 1.0), T_max=3.0, eps_max=2.5, n=31)
    for ax, v0 in zip(fig.axes, (-1.0, 1.0)):
        T, eps = ax.lines[0].get_data()
        np.testing.assert_allclose(eps, arrival_distance_limit(1.0, v0, 0.0, T).eps)
        mesh = ax.collections[0].get_array().reshape(31, 31)
        Ts, epss = np.linspace(3.0 / 31, 3.0, 31), np.linspace(2.5 / 31, 2.5, 31)
        np.testing.assert_array_equal(
            mesh, arrival_root_count(1.0, v0, 0.0, Ts[None, :], epss[:, None])
        )
    _units(fig)


def test_end_velocity_figure_draws_the_map_and_its_range():
    from pdlib.figures.bvp import end_velocity_figure

    fig = end_velocity_figure(x0=0.0, x_d=1.0, T=1.0, v0s=(0.0, 3.0), v0s_range=(1.5,))
    left, right = fig.axes
    g, v = left.lines[0].get_data()
    np.testing.assert_allclose(v, end_velocity(g, 0.0, 0.0, 1.0, 1.0))
    T, high = right.lines[0].get_data()
    np.testing.assert_allclose(high, reachable_end_velocities(0.0, 1.5, 1.0, T).high)
    _units(fig)


def test_velocity_arrival_figure_meets_position_and_velocity():
    from pdlib.figures.bvp import velocity_arrival_figure

    fig = velocity_arrival_figure(x0=0.0, v0=0.0, x_d=1.0, T=1.0, v_ds=(0.25, 1.5))
    left, right = fig.axes
    for i, v_d in enumerate((0.25, 1.5)):
        t, x = left.lines[2 * i].get_data()
        _, v = right.lines[2 * i].get_data()
        assert np.interp(1.0, t, x) == pytest.approx(1.0, abs=1e-3)
        assert np.interp(1.0, t, v) == pytest.approx(v_d, abs=5e-3)
    _units(fig)


def test_arrival_gains_is_the_least_stiffness_that_settles_by_T_from_rest_or_moving_away():
    """Not heading for the target, the particle's distance falls with the stiffness at every time,
    so the settling time falls too: brentq on pdlib.time_to_within finds the stiffness of
    arrival_gains, and the slowest of several segments decides the stiffness for all of them."""
    rng = np.random.default_rng(14)
    x_d = rng.uniform(-2.0, 2.0, 12)
    e0 = rng.choice([-1.0, 1.0], 12) * rng.uniform(0.2, 2.0, 12)
    T, eps, m = 1.3, 0.02, 0.7
    v0 = np.sign(e0) * rng.uniform(0.0, 3.0, 12) * np.abs(e0) / T
    v0[:3] = 0.0
    k, b = arrival_gains(x_d + e0, v0, x_d, T, eps, m)
    np.testing.assert_allclose(b, 2 * np.sqrt(k * m), rtol=1e-14)

    def settling(kk, i):
        return pdlib.time_to_within(eps, x_d[i] + e0[i], v0[i], m, kk, 2 * np.sqrt(kk * m), x_d[i])

    for i in range(12):
        root = brentq(lambda log_k: settling(np.exp(log_k), i) - T, -10.0, 20.0, xtol=1e-13)
        assert k[i] == pytest.approx(np.exp(root), rel=1e-9)
    worst = k.max()
    times = pdlib.time_to_within(eps, x_d + e0, v0, m, worst, 2 * np.sqrt(worst * m), x_d)
    assert np.all(times <= T * (1 + 1e-12)) and times.max() == pytest.approx(T, rel=1e-9)
    softer = 0.999 * worst
    assert (
        pdlib.time_to_within(eps, x_d + e0, v0, m, softer, 2 * np.sqrt(softer * m), x_d).max() > T
    )


def test_keyframe_chain_figure_draws_the_chain():
    from pdlib.figures.bvp import KEYFRAMES, keyframe_chain_figure
    from pdlib.keyframes import keyframe_chain

    times, positions = KEYFRAMES
    fig = keyframe_chain_figure()
    chain = keyframe_chain(times, positions)
    left, right = fig.axes
    segments = [line for line in left.lines if line.get_label().startswith("keyframe ")]
    assert len(segments) == len(times) - 1
    for i, line in enumerate(segments):
        t, x = line.get_data()
        assert t[0] == pytest.approx(times[i]) and t[-1] == pytest.approx(times[i + 1])
        assert x[0] == pytest.approx(positions[i], abs=1e-12)
        assert x[-1] == pytest.approx(positions[i + 1], abs=1e-12)
        assert f"k = {chain.k[i]:.3g} N/m" in line.get_label()
    (marked,) = [line for line in right.lines if line.get_label() == "velocity at each keyframe"]
    _, v_marked = marked.get_data()
    np.testing.assert_allclose(v_marked, chain.v)
    _units(fig)
