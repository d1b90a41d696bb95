"""pdlib.keyframes: keyframes reached on time, each segment checked against solve_ivp and brentq."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from pdlib.bvp import arrival_distance_limit, arrival_gains, end_velocity, setpoint
from pdlib.keyframes import keyframe_chain

EPS = np.finfo(float).eps


def _keyframes(seed, n=6):
    """Random keyframes: gaps of 0.5 to 1.5 s, steps of 0.3 to 1 m in either direction."""
    rng = np.random.default_rng(seed)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, n - 1))])
    positions = np.concatenate(
        [[0.0], np.cumsum(rng.uniform(0.3, 1.0, n - 1) * rng.choice([-1.0, 1.0], n - 1))]
    )
    return times, positions, rng.uniform(0.5, 2.0), rng.uniform(-0.5, 0.5)


@pytest.mark.parametrize("seed", range(6))
def test_keyframe_chain_is_on_every_keyframe_by_solve_ivp(seed):
    times, positions, m, v0 = _keyframes(seed)
    chain = keyframe_chain(times, positions, v0, m, beyond=0.2)
    state = [positions[0], v0]
    for i, (k, b, s) in enumerate(zip(chain.k, chain.b, chain.setpoint)):

        def rhs(_, y, k=k, b=b, s=s):
            return [y[1], (-k * (y[0] - s) - b * y[1]) / m]

        run = solve_ivp(
            rhs, (times[i], times[i + 1]), state, method="DOP853", rtol=1e-12, atol=1e-13
        )
        state = run.y[:, -1]  # the next segment starts where solve_ivp, not pdlib, left it
        assert state[0] == pytest.approx(positions[i + 1], abs=1e-9)
        assert state[1] == pytest.approx(chain.v[i + 1], abs=1e-8)
    np.testing.assert_allclose(chain.x, positions, atol=1e-12)
    assert chain.v[0] == v0
    np.testing.assert_allclose(chain.b, 2 * np.sqrt(chain.k * m))


@pytest.mark.parametrize("seed", range(3))
def test_keyframe_chain_exponents_equal_brentq_segment_by_segment(seed):
    times, positions, m, v0 = _keyframes(seed)
    beyond = 0.3
    chain = keyframe_chain(times, positions, v0, m, beyond=beyond)
    for i, s in enumerate(chain.setpoint):
        T, x0, v = times[i + 1] - times[i], chain.x[i], chain.v[i]
        assert s - positions[i + 1] == pytest.approx(beyond * (positions[i + 1] - positions[i]))

        def position_miss(g):  # x(T) - keyframe, the critically damped closed form (m cancels)
            return s + math.exp(-g * T) * ((x0 - s) + (v + g * (x0 - s)) * T) - positions[i + 1]

        lo = max(0.0, -v / (x0 - s))  # |e(T)| decreases in g from here on
        hi = lo + 1.0 / T
        while position_miss(hi) * position_miss(lo) > 0:
            hi *= 2.0
        g = brentq(position_miss, lo, hi, xtol=1e-15, rtol=4 * EPS)
        assert math.sqrt(chain.k[i] / m) == pytest.approx(g, rel=1e-10)


def test_keyframe_chain_velocities_are_the_end_velocities_of_its_exponents():
    times, positions, m, v0 = _keyframes(7)
    chain = keyframe_chain(times, positions, v0, m)
    g, T = np.sqrt(chain.k / m), np.diff(times)
    segments = (positions[:-1], chain.v[:-1], positions[1:], T)
    np.testing.assert_allclose(setpoint(g, *segments), chain.setpoint, atol=1e-11)
    np.testing.assert_allclose(end_velocity(g, *segments), chain.v[1:], atol=1e-11)


def test_keyframe_chain_gains_depend_on_the_arriving_velocity():
    """Equal segments from rest share one spring; in a chain each segment gets its own."""
    times, positions = np.arange(5.0), np.array([0.0, 1.0, 0.0, 1.0, 0.0])
    chain = keyframe_chain(times, positions)
    k_rest, _ = arrival_gains(positions[:-1], 0.0, chain.setpoint, 1.0, 0.25)
    assert np.allclose(k_rest, k_rest[0])
    assert np.all(np.abs(chain.k[1:] / chain.k[0] - 1) > 0.01)


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        (([0.0, 1.0, 2.0], [0.0, 1.0]), {}, "one length >= 2"),
        (([0.0], [0.0]), {}, "one length >= 2"),
        (([[0.0, 1.0]], [[0.0, 1.0]]), {}, "1-D"),
        (([0.0, 1.0, 1.0], [0.0, 1.0, 2.0]), {}, "keyframes 1 and 2"),
        (([0.0, 1.0, 2.0], [0.0, 1.0, 1.0]), {}, "positions change"),
        (([0.0, 1.0], [0.0, np.nan]), {}, "positions must be finite"),
        (([0.0, 1.0], [0.0, 1.0]), {"beyond": 0.0}, "beyond must be > 0"),
        (([0.0, 1.0], [0.0, 1.0]), {"m": -1.0}, "m must be > 0"),
        (([0.0, 1.0], [0.0, 1.0]), {"v0": [0.0, 1.0]}, "v0 must be a scalar"),
    ],
)
def test_keyframe_chain_bad_input(args, kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        keyframe_chain(*args, **kwargs)


def test_keyframe_chain_names_the_segment_with_no_solution():
    # thrown off at 8 m/s, it passes keyframe 1 fast, towards keyframe 2 only 0.1 m further on
    first_failing = r"^segment 1 \(keyframe 1 to keyframe 2\).*eps must be <="
    with pytest.raises(ValueError, match=first_failing):
        keyframe_chain([0.0, 0.2, 1.2], [0.0, 1.0, 1.1], v0=8.0)
    chain = keyframe_chain([0.0, 0.2], [0.0, 1.0], v0=8.0)
    limit = arrival_distance_limit(1.0, chain.v[1], 1.125, 1.0).eps
    assert chain.v[1] > 0 and limit < 0.025
