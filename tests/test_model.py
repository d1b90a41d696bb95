"""pdlib.model against its definitions and sympy."""

import numpy as np
import pytest
import sympy as sp

import pdlib
from pdlib import model


def test_natural_frequency_and_critical_damping():
    assert pdlib.natural_frequency(2.0, 18.0) == pytest.approx(3.0)
    assert pdlib.critical_damping(2.0, 18.0) == pytest.approx(12.0)
    m, k = np.array([1.0, 4.0]), np.array([9.0, 1.0])
    np.testing.assert_allclose(pdlib.natural_frequency(m, k), [3.0, 0.5])
    np.testing.assert_allclose(pdlib.critical_damping(m, k), [6.0, 4.0])


def test_damping_ratio():
    assert pdlib.damping_ratio(1.0, 4.0, 2.0) == pytest.approx(0.5)
    assert pdlib.damping_ratio(1.0, 0.0, 1.0) == np.inf
    assert pdlib.damping_ratio(1.0, 0.0, 0.0) == 0.0
    zeta = pdlib.damping_ratio(2.0, 8.0, np.array([0.0, 8.0, 16.0]))
    np.testing.assert_allclose(zeta, [0.0, 1.0, 2.0])


@pytest.mark.parametrize(
    "scale, expected",
    [
        (1.0, "critical"),
        (1 + 5e-10, "critical"),
        (1 - 5e-10, "critical"),
        (1 + 1e-8, "overdamped"),
        (1 - 1e-8, "underdamped"),
        (3.0, "overdamped"),
        (0.0, "underdamped"),
    ],
)
def test_regime(scale, expected):
    m, k = 1.7, 23.0
    assert pdlib.regime(m, k, scale * 2 * np.sqrt(k * m)) == expected


def test_regime_vectorized():
    out = pdlib.regime(1.0, 1.0, np.array([1.0, 2.0, 3.0]))
    assert list(out) == ["underdamped", "critical", "overdamped"]


def test_steady_state_matches_sympy():
    m, b, k, x, xd, vd = sp.symbols("m b k x x_d v_d", positive=True)
    # at rest x'' = x' = 0 in m x'' + b (x' - v_d) + k (x - x_d) = 0
    rest = sp.solve(sp.Eq(b * (0 - vd) + k * (x - xd), 0), x)[0]
    f = sp.lambdify((m, k, b, xd, vd), rest)
    rng = np.random.default_rng(0)
    for _ in range(20):
        args = rng.uniform(0.1, 5.0, 5) * np.array([1, 1, 1, 1, -1])
        assert pdlib.steady_state(*args) == pytest.approx(f(*args), rel=1e-14)
    assert sp.simplify(rest - (xd + b * vd / k)) == 0


def test_steady_state_without_desired_velocity_is_the_target():
    assert pdlib.steady_state(1.0, 3.0, 0.5, x_d=2.5) == 2.5
    assert pdlib.steady_state(1.0, 0.0, 0.5, x_d=2.5) == 2.5  # no drive to rest elsewhere


def test_steady_state_rejects_a_drifting_damper():
    with pytest.raises(ValueError, match="k must be > 0 when b \\* v_d != 0"):
        pdlib.steady_state(1.0, 0.0, 2.0, 0.0, 1.0)


@pytest.mark.parametrize(
    "func, args, match",
    [
        (model.natural_frequency, (0.0, 1.0), "m must be > 0, got 0.0"),
        (model.natural_frequency, (1.0, -1.0), "k must be >= 0, got -1.0"),
        (model.damping_ratio, (1.0, 1.0, -0.5), "b must be >= 0, got -0.5"),
        (model.damping_ratio, (np.nan, 1.0, 1.0), "m must be finite"),
        (model.regime, (1.0, np.inf, 1.0), "k must be finite"),
        (model.steady_state, (1.0, 1.0, 1.0, np.nan), "x_d must be finite"),
        (model.critical_damping, (-2.0, 1.0), "m must be > 0"),
        (model.steady_state, (1.0, 1.0, 1.0, "a"), "x_d must be a real number"),
        (model.steady_state, (1.0, 1.0, 1.0, 1j), "x_d must be real"),
    ],
)
def test_bad_input(func, args, match):
    with pytest.raises(ValueError, match=match):
        func(*args)
