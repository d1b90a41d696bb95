"""pdlib.analytic against oracles nobody here wrote: scipy's integrators, python-control, mpmath."""

import control
import mpmath
import numpy as np
import pytest
from helpers import particles
from scipy.integrate import solve_ivp

import pdlib
from pdlib import analytic


def rhs(m, k, b, x_d, v_d):
    return lambda t, y: [y[1], (-k * (y[0] - x_d) - b * (y[1] - v_d)) / m]


@pytest.mark.parametrize("p", particles(seed=1, n=2))
def test_response_matches_solve_ivp(p):
    m, k, b, x0, v0, x_d, v_d = p
    t = np.linspace(0.0, 3.0, 61)
    sol = solve_ivp(rhs(m, k, b, x_d, v_d), (0.0, 3.0), [x0, v0], t_eval=t,
                    method="DOP853", rtol=1e-12, atol=1e-12)
    x, v = pdlib.response(t, x0, v0, m, k, b, x_d, v_d)
    scale = 1.0 + abs(x0) + abs(x_d) + abs(v_d) * b / k
    np.testing.assert_allclose(x, sol.y[0], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(v, sol.y[1], rtol=0, atol=1e-9 * scale * np.sqrt(k / m))


@pytest.mark.parametrize("p", particles(seed=2, n=2))
def test_response_matches_python_control(p):
    """The state-space system [[0, 1], [-k/m, -b/m]] driven by the constant force k x_d + b v_d."""
    m, k, b, x0, v0, x_d, v_d = p
    sys = control.ss(
        [[0.0, 1.0], [-k / m, -b / m]], [[0.0], [1.0 / m]], np.eye(2), np.zeros((2, 1))
    )
    t = np.linspace(0.0, 2.0, 201)
    u = np.full_like(t, k * x_d + b * v_d)
    out = control.forced_response(sys, T=t, U=u, X0=[x0, v0]).states
    x, v = pdlib.response(t, x0, v0, m, k, b, x_d, v_d)
    scale = 1.0 + abs(x0) + abs(v0) + abs(x_d) + abs(v_d) * b / k
    np.testing.assert_allclose(x, out[0], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(v, out[1], rtol=0, atol=1e-10 * scale * (1 + np.sqrt(k / m)))


def _mp_response(t, x0, v0, m, k, b):
    """Reference solution of m x'' + b x' + k x = 0 in 60-digit arithmetic, from the eigenvalues."""
    mpmath.mp.dps = 60
    m, k, b, t, x0, v0 = (mpmath.mpf(repr(float(a))) for a in (m, k, b, t, x0, v0))
    disc = b * b - 4 * k * m
    if disc == 0:
        g = b / (2 * m)
        return float(mpmath.e ** (-g * t) * (x0 + (v0 + g * x0) * t))
    r = mpmath.sqrt(mpmath.mpc(disc)) / (2 * m)
    l1, l2 = -b / (2 * m) + r, -b / (2 * m) - r
    c1 = (v0 - l2 * x0) / (l1 - l2)
    c2 = x0 - c1
    return float(mpmath.re(c1 * mpmath.e ** (l1 * t) + c2 * mpmath.e ** (l2 * t)))


@pytest.mark.parametrize("rel", [0.0, 1e-12, -1e-12, 1e-9, -1e-9, 1e-8, -1e-8, 1e-6, -1e-6])
def test_continuous_across_critical_damping(rel):
    """No cancellation blow-up next to damping ratio 1: accurate to 1e-12 against 60 digits."""
    m, k, x0, v0 = 1.3, 7.0, 0.8, -2.1
    b = 2 * np.sqrt(k * m) * (1 + rel)
    for t in (0.1, 0.7, 2.0, 5.0):
        x, _ = pdlib.response(t, x0, v0, m, k, b)
        ref = _mp_response(t, x0, v0, m, k, b)
        assert abs(x - ref) <= 1e-12 * (abs(x0) + abs(v0)), (t, x, ref)


def test_paper_equation_2_critically_damped():
    """x(t) = exp(-g t) (x0 + (v0 + x0 g) t) with g = sqrt(k/m), the paper's equation (2)."""
    m, k, x0, v0 = 2.0, 18.0, 1.5, -4.0
    g = np.sqrt(k / m)
    t = np.linspace(0, 4, 50)
    x, v = pdlib.response(t, x0, v0, m, k, 2 * np.sqrt(k * m))
    np.testing.assert_allclose(x, np.exp(-g * t) * (x0 + (v0 + x0 * g) * t), rtol=1e-13, atol=1e-15)
    dx = np.exp(-g * t) * (v0 - g * (v0 + x0 * g) * t)
    np.testing.assert_allclose(v, dx, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("k, b", [(0.0, 0.0), (0.0, 1.5), (1e-12, 1.0), (1e-7, 1e-3), (1e-9, 0.0)])
def test_vanishing_spring(k, b):
    """k = 0 and tiny k: the desired velocity acts as a drift, with no loss of digits."""
    m, x0, v0, x_d, v_d = 1.4, 0.3, -0.2, 0.7, 0.9
    t = np.linspace(0, 4, 21)
    sol = solve_ivp(rhs(m, k, b, x_d, v_d), (0, 4), [x0, v0], t_eval=t,
                    method="DOP853", rtol=1e-13, atol=1e-14)
    x, v = pdlib.response(t, x0, v0, m, k, b, x_d, v_d)
    np.testing.assert_allclose(x, sol.y[0], atol=1e-10)
    np.testing.assert_allclose(v, sol.y[1], atol=1e-10)


def test_strongly_overdamped_does_not_overflow():
    x, v = pdlib.response(np.array([0.0, 1.0, 100.0, 1e4]), 1.0, 0.0, 1.0, 1.0, 1e6)
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(v))
    ref = _mp_response(100.0, 1.0, 0.0, 1.0, 1.0, 1e6)
    assert x[2] == pytest.approx(ref, rel=1e-10)


def test_broadcasting_shapes():
    t = np.linspace(0, 1, 5)
    k = np.array([1.0, 4.0, 9.0])
    x, v = pdlib.response(t[:, None], 1.0, 0.0, 1.0, k, 0.5)
    assert x.shape == v.shape == (5, 3)
    for j, kj in enumerate(k):
        xj, _ = pdlib.response(t, 1.0, 0.0, 1.0, kj, 0.5)
        np.testing.assert_array_equal(x[:, j], xj)
    assert isinstance(pdlib.response(0.5, 1.0, 0.0, 1.0, 1.0, 1.0)[0], float)


def test_initial_state_is_reproduced():
    for m, k, b, x0, v0, x_d, v_d in particles(seed=3, n=1):
        x, v = pdlib.response(0.0, x0, v0, m, k, b, x_d, v_d)
        assert x == pytest.approx(x0, abs=1e-12) and v == pytest.approx(v0, abs=1e-12)


def test_flow_is_a_group():
    """Phi(s + t) = Phi(s) Phi(t) for the unforced particle, in every regime."""
    for m, k, b, *_ in particles(seed=4, n=1):
        def mat(t):
            return np.array(analytic.flow(t, m, k, b)).reshape(2, 2)
        np.testing.assert_allclose(mat(0.7), mat(0.3) @ mat(0.4), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(m=0.0), "m must be > 0"),
        (dict(k=-1.0), "k must be >= 0"),
        (dict(b=-1e-3), "b must be >= 0"),
        (dict(t=np.nan), "t must be finite"),
        (dict(x0=np.inf), "x0 must be finite"),
        (dict(v_d=np.array([1.0, np.nan])), "v_d must be finite"),
    ],
)
def test_bad_input(kwargs, match):
    args = dict(t=1.0, x0=1.0, v0=0.0, m=1.0, k=1.0, b=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        pdlib.response(**args)


def test_incompatible_shapes_named():
    with pytest.raises(ValueError, match="cannot be broadcast"):
        pdlib.response(np.zeros(3), np.zeros(2), 0.0, 1.0, 1.0, 1.0)
