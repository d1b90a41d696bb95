"""pdlib.engines against the exact step, a float32 port of the published code, and root solves."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from pdlib import engines, steps


def _port(current, target, velocity, smooth_time, dt, max_speed=math.inf, *, f=np.float32,
          guard=True):
    """The published SmoothDamp, line by line, in the number type ``f`` (by default single
    precision, as the engine runs it), the overshoot guard optional."""
    current, target, velocity = f(current), f(target), f(velocity)
    smooth_time, dt, max_speed = f(smooth_time), f(dt), f(max_speed)
    smooth_time = max(f(0.0001), smooth_time)
    omega = f(2.0) / smooth_time
    x = omega * dt
    exp = f(1.0) / (f(1.0) + x + f(0.48) * x * x + f(0.235) * x * x * x)
    change = current - target
    original_to = target
    max_change = max_speed * smooth_time
    change = min(max(change, -max_change), max_change)
    target = current - change
    temp = (velocity + omega * change) * dt
    velocity = (velocity - omega * temp) * exp
    output = target + (change + temp) * exp
    if guard and (original_to - current > f(0.0)) == (output > original_to):
        output = original_to
        velocity = (output - original_to) / dt
    return float(output), float(velocity)


def _random_calls(rng, n):
    return [dict(current=float(rng.uniform(-2, 2)), target=float(rng.uniform(-2, 2)),
                 velocity=float(rng.uniform(-5, 5)), smooth_time=float(rng.uniform(0.02, 1.0)),
                 dt=float(1.0 / rng.choice([24, 30, 60, 144])),
                 max_speed=float(rng.choice([math.inf, rng.uniform(0.5, 10.0)])))
            for _ in range(n)]


def test_smooth_damp_matches_a_float32_port_of_the_published_code():
    rng = np.random.default_rng(7)
    guarded = 0
    for call in _random_calls(rng, 400):
        x, v = engines.smooth_damp(**call)
        x32, v32 = _port(**call)
        assert x == pytest.approx(x32, abs=2e-6, rel=2e-6), call
        assert v == pytest.approx(v32, abs=2e-5, rel=2e-6), call
        guarded += v == 0.0
    assert guarded >= 3  # the guard was exercised


def test_smooth_damp_is_elementwise():
    rng = np.random.default_rng(1)
    calls = _random_calls(rng, 50)
    arrays = {k: np.array([c[k] for c in calls]) for k in calls[0]}
    x, v = engines.smooth_damp(**arrays)
    for i, call in enumerate(calls):
        xi, vi = engines.smooth_damp(**call)
        assert x[i] == xi and v[i] == vi
    assert x.dtype == np.float64


def test_run_with_the_exact_exponential_and_no_guard_is_the_exact_step():
    rng = np.random.default_rng(3)
    x0, v0, g = rng.uniform(-1, 1, 20), rng.uniform(-3, 3, 20), rng.uniform(-1, 1, 20)
    smooth_time, dt = rng.uniform(0.05, 1.0, 20), 1 / 60
    targets = np.broadcast_to(g, (30, 20))
    xs, vs = engines.smooth_damp_run(x0, v0, targets, smooth_time, dt, decay="exact", guard=False)
    omega = 2.0 / smooth_time
    x, v = x0, v0
    for n in range(30):
        x, v = steps.exact_step(x, v, dt, 1.0, omega**2, 2.0 * omega, g)
        np.testing.assert_allclose(xs[n + 1], x, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(vs[n + 1], v, rtol=1e-13, atol=1e-13)


def test_the_exact_run_follows_solve_ivp():
    smooth_time, dt, n = 0.3, 1 / 30, 45
    xs, _ = engines.smooth_damp_run(0.0, 0.5, np.ones(n), smooth_time, dt, decay="exact",
                                    guard=False)
    omega = 2.0 / smooth_time
    sol = solve_ivp(lambda t, y: [y[1], -omega**2 * (y[0] - 1) - 2 * omega * y[1]], (0, n * dt),
                    [0.0, 0.5], t_eval=np.arange(n + 1) * dt, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(xs, sol.y[0], atol=1e-9)


def test_the_guard_snaps_onto_the_target_with_zero_velocity():
    # thrown at the target fast enough to cross it (omega e0 + v0 pointing beyond)
    x, v = engines.smooth_damp(0.0, 1.0, 50.0, 0.3, 1 / 30)
    assert (x, v) == (1.0, 0.0)
    xs, _ = engines.smooth_damp_run(0.0, 50.0, np.ones(1), 0.3, 1 / 30, guard=False)
    assert xs[-1] > 1.0


def _guard_frames_by_hand(current, velocity, targets, smooth_time, dt, max_speed):
    """Walk the run with the port in Python floats (double precision), noting each frame whose
    guarded step differs from the free step taken from the same state."""
    frames = []
    for n, g in enumerate(targets, start=1):
        free = _port(current, g, velocity, smooth_time, dt, max_speed, f=float, guard=False)
        current, velocity = _port(current, g, velocity, smooth_time, dt, max_speed, f=float)
        if (current, velocity) != free:
            frames.append(n)
    return frames


@pytest.mark.parametrize("hz", [30, 60, 144])
def test_guard_frames_are_those_a_walk_of_the_published_code_finds(hz):
    dt, frames = 1.0 / hz, 2 * hz
    t = np.arange(1, frames + 1) * dt
    runs = [  # (current, velocity, targets, smooth_time, max_speed)
        (1.0, -12.0, np.zeros(frames), 0.3, math.inf),  # thrown at the target: one snap
        (-1.0, 20.0, np.zeros(frames), 0.5, math.inf),
        (1.0, 0.0, np.zeros(frames), 0.3, math.inf),  # from rest: the guard never acts
        (0.5, 0.0, np.full(frames, 0.5), 0.3, math.inf),  # at rest on the target: its test
        # holds every frame, yet it changes nothing
        (0.0, 0.0, np.repeat([1.0, -1.0, 0.5, 2.0], -(-frames // 4))[:frames], 0.05, math.inf),
        (0.0, 0.0, np.sin(2.0 * np.pi * t), 0.1, 5.0),  # a swing, the clamp acting
        (0.0, 8.0, 2.0 * t, 1.0, 3.0),
    ]
    found = 0
    for current, velocity, targets, smooth_time, max_speed in runs:
        expected = _guard_frames_by_hand(current, velocity, targets.tolist(), smooth_time, dt,
                                         max_speed)
        xs, vs = engines.smooth_damp_run(current, velocity, targets, smooth_time, dt, max_speed)
        assert engines.guard_frames(xs, vs, targets, smooth_time, dt, max_speed) == expected
        for n in expected:  # each listed frame is a snap onto that frame's target
            assert (xs[n], vs[n]) == (targets[n - 1], 0.0)
        found += len(expected)
    # the throw is snapped once, after which it rests on the target
    assert len(_guard_frames_by_hand(1.0, -12.0, [0.0] * frames, 0.3, dt, math.inf)) == 1
    assert _guard_frames_by_hand(0.5, 0.0, [0.5] * frames, 0.3, dt, math.inf) == []
    assert found >= 3  # the guard was exercised, in more than one run


def test_guard_frames_reads_a_run_of_the_exact_decay_and_of_many_particles():
    x0, v0 = np.array([1.0, 1.0, -1.0]), np.array([-50.0, 0.0, 0.0])
    xs, vs = engines.smooth_damp_run(x0, v0, np.zeros((20, 3)), 0.3, 1 / 30, decay="exact")
    assert engines.guard_frames(xs, vs, 0.0, 0.3, 1 / 30, decay="exact") == [1]
    assert engines.guard_frames(xs[:, 1:], vs[:, 1:], 0.0, 0.3, 1 / 30, decay="exact") == []
    # read with the wrong decay, the run's every step looks changed
    assert engines.guard_frames(xs[:, 1:], vs[:, 1:], 0.0, 0.3, 1 / 30) == list(range(1, 21))


def test_the_clamp_limits_the_distance_seen():
    far = engines.smooth_damp(0.0, 100.0, 0.0, 0.5, 1 / 60, max_speed=2.0)
    near = engines.smooth_damp(0.0, 1.0, 0.0, 0.5, 1 / 60)  # 2 * 0.5 = 1 unit away
    assert far == pytest.approx(near, rel=1e-15)


def test_rational_decay_error_bounds_on_a_dense_grid():
    x = np.linspace(0.0, 1.0, 100_001)
    rel = np.abs(engines.rational_decay(x) * np.exp(x) - 1.0)
    assert 1.0e-3 < rel.max() < 1.3e-3
    x = np.linspace(0.0, 200.0, 400_001)
    assert np.abs(engines.rational_decay(x) - np.exp(-x)).max() < 0.02


def test_ramp_lag_matches_a_long_run_and_the_continuous_limit():
    for decay in engines.DECAYS:
        for hz in (30, 60, 144):
            dt, n = 1 / hz, 40 * hz
            targets = 2.0 * dt * np.arange(1, n + 1)
            xs, _ = engines.smooth_damp_run(0.0, 0.0, targets, 0.3, dt, decay=decay)
            assert targets[-1] - xs[-1] == pytest.approx(engines.ramp_lag(2.0, 0.3, dt, decay),
                                                         rel=1e-10)
    assert engines.ramp_lag(2.0, 0.3) == pytest.approx(0.6, rel=1e-15)
    assert engines.ramp_lag(2.0, 0.3, 1e-6) == pytest.approx(0.6, rel=1e-5)


def test_exp_lerp_composes_and_matches_the_first_order_flow():
    a = engines.exp_lerp(engines.exp_lerp(0.2, 1.0, 3.0, 0.01), 1.0, 3.0, 0.01)
    assert a == pytest.approx(engines.exp_lerp(0.2, 1.0, 3.0, 0.02), rel=1e-14)
    assert a == pytest.approx(1.0 + (0.2 - 1.0) * math.exp(-3.0 * 0.02), rel=1e-14)


def test_euler_lerp_limits_by_brute_force():
    dt = 1 / 60
    stable = engines.euler_lerp_rate_limit(dt)
    monotone = engines.euler_lerp_rate_limit(dt, "monotone")
    for rate in np.linspace(1.0, 200.0, 400):
        e = 1.0
        path = [e := e * (1 - rate * dt) for _ in range(200)]
        assert (abs(path[-1]) < 1.0) == (rate < stable), rate  # decays, or grows
        assert (min(path) >= 0) == (rate <= monotone), rate


def _settle_brute(smooth_time, eps, v0):
    """Settling time from (1 + (1 - c) u) e^{-u}, sampled densely then refined by brentq."""
    omega = 2.0 / smooth_time
    c = v0 / omega

    def e(u):
        return (1.0 + (1.0 - c) * u) * np.exp(-u)

    u = np.linspace(0.0, 60.0, 600_001)
    outside = np.flatnonzero(np.abs(e(u)) > eps)
    i = outside[-1]
    side = np.sign(e(u[i]))
    return brentq(lambda s: side * e(s) - eps, u[i], u[i + 1], xtol=1e-14) / omega


@pytest.mark.parametrize("T, eps, v0, continuous", [
    (1.0, 0.01, 0.0, True), (0.5, 0.05, 0.0, True), (2.0, 1e-3, 0.0, True),
    (1.0, 0.01, 1.0, True), (1.0, 0.01, -2.0, True), (0.7, 0.02, 3.0, True),
    (1.0, 0.01, 20.0, True),
    (0.3, 0.5, 4.0, False),  # the answer sits where the overshoot starts to leave the band
])
def test_smooth_time_for_deadline_against_brentq(T, eps, v0, continuous):
    s = engines.smooth_time_for_deadline(T, eps, v0)
    # the largest smooth time that meets the deadline: just below it does, just above does not
    assert _settle_brute(s * (1 - 1e-9), eps, v0) <= T * (1 + 1e-9)
    assert _settle_brute(s * (1 + 1e-6), eps, v0) > T
    if continuous:
        assert _settle_brute(s, eps, v0) == pytest.approx(T, rel=1e-9)
    else:
        assert _settle_brute(s * (1 + 1e-6), eps, v0) > 1.5 * _settle_brute(s * (1 - 1e-6), eps, v0)
    if v0 == 0.0:
        u = brentq(lambda u: (1 + u) * math.exp(-u) - eps, 0.0, 100.0, xtol=1e-15)
        assert s == pytest.approx(2 * T / u, rel=1e-12)


@pytest.mark.parametrize("call, match", [
    (lambda: engines.smooth_damp(0, 1, 0, 0.3, 0.0), "dt must be > 0"),
    (lambda: engines.smooth_damp(0, 1, 0, -0.3, 0.1), "smooth_time must be >= 0"),
    (lambda: engines.smooth_damp(0, 1, 0, 0.3, 0.1, max_speed=-1), "max_speed must be >= 0"),
    (lambda: engines.smooth_damp(np.nan, 1, 0, 0.3, 0.1), "current must be finite"),
    (lambda: engines.smooth_damp_run(0, 0, [], 0.3, 0.1), "targets must hold one target"),
    (lambda: engines.smooth_damp_run(0, 0, [1], 0.3, 0.1, decay="pade"), "decay must be one of"),
    (lambda: engines.guard_frames([0.0], [0.0], 1.0, 0.3, 0.1), "at frames 0 to N"),
    (lambda: engines.guard_frames([0, 1], [0, 1, 2], 1, 0.3, 0.1), "of one shape"),
    (lambda: engines.guard_frames([0, 1, 2], [0, 1, 2], [1], 0.3, 0.1), "one target per step"),
    (lambda: engines.guard_frames([0, 1], [0, 1], 1, 0.3, 0.1, decay="pade"), "decay must be"),
    (lambda: engines.exp_lerp(0, 1, 1, -1), "dt must be > 0"),
    (lambda: engines.smooth_time_for_deadline(1.0, 1.5), "eps must be < 1"),
    (lambda: engines.smooth_time_for_deadline(0.0, 0.1), "T must be > 0"),
    (lambda: engines.euler_lerp_rate_limit(0.1, "fast"), "kind must be one of"),
])
def test_bad_input_names_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_the_guard_figure_draws_what_smooth_damp_run_computes():
    import matplotlib

    matplotlib.use("Agg")
    from pdlib.figures.engines import overshoot_guard_figure

    before = dict(matplotlib.rcParams)
    fig = overshoot_guard_figure(smooth_time=0.3, dt=1 / 30, v0=12.0, t_end=1.0)
    assert dict(matplotlib.rcParams) == before
    top_left, bottom_left = fig.axes[0], fig.axes[2]
    xs, vs = engines.smooth_damp_run(0.0, 12.0, np.ones(30), 0.3, 1 / 30)
    guarded = [line for line in top_left.lines if "guard)" in str(line.get_label())][0]
    np.testing.assert_array_equal(guarded.get_ydata(), xs)
    guarded_v = [line for line in bottom_left.lines if "guard)" in str(line.get_label())][0]
    np.testing.assert_array_equal(guarded_v.get_ydata(), vs)
    for ax in fig.axes:
        assert "(s)" in ax.get_xlabel() or ax.get_xlabel() == ""
        assert "(m" in ax.get_ylabel()
