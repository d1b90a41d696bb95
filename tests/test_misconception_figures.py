"""The figures of the non-zero-target and misconception chapters draw what they claim.

Each drawn curve is compared with a reference computed independently of the figure (scipy's
solve_ivp, brentq, pdlib's closed form on its own), and every axis must name its unit.
"""

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import pdlib
from pdlib.figures import misconceptions as mf


def _solve(m, k, b, x0, v0, t, x_d=lambda s: 0.0, v_d=0.0):
    """m x'' + b (x' - v_d) + k (x - x_d(t)) = 0 with solve_ivp, sampled at t."""
    sol = solve_ivp(
        lambda s, y: [y[1], (-k * (y[0] - x_d(s)) - b * (y[1] - v_d)) / m],
        (t[0], t[-1]),
        [x0, v0],
        t_eval=t,
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
    )
    return sol.y[0]


def _assert_units(fig):
    for ax in fig.axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            if label:
                assert "(" in label and label.rstrip().endswith(")"), f"no unit in {label!r}"


def _line(ax, i):
    t, y = ax.lines[i].get_data()
    return np.asarray(t, float), np.asarray(y, float)


# ---------------------------------------------------------------------------------------------


def test_target_offset_collapses_to_one_curve():
    m, k, d0, v0, x_ds = 1.3, 5.0, 1.2, -0.4, (0.0, 2.0, -1.5)
    fig = mf.target_offset_figure(m=m, k=k, d0=d0, v0=v0, x_ds=x_ds)
    left, right = fig.axes
    b = pdlib.critical_damping(m, k)
    t, _ = _line(right, 0)
    ref = _solve(m, k, b, d0, v0, t)  # the target-0 motion from (d0, v0)
    for i, x_d in enumerate(x_ds):
        _, y = _line(right, i)
        np.testing.assert_allclose(y, ref, atol=1e-8)
    left_curves = [ln for ln in left.lines if len(ln.get_xdata()) == len(t)]
    for ln, x_d in zip(left_curves, x_ds):
        np.testing.assert_allclose(np.asarray(ln.get_ydata()) - x_d, ref, atol=1e-8)
    _assert_units(fig)


def test_log_distance_figure():
    m, k, zetas, x0, v0, eps = 1.0, 4.0, (2.0, 1.0, 0.2), 1.0, 0.0, 1e-3
    fig = mf.log_distance_figure(m=m, k=k, zetas=zetas, x0=x0, v0=v0, eps=eps)
    top, bottom = fig.axes
    assert top.get_yscale() == "log" and bottom.get_yscale() == "log"
    omega = np.sqrt(k / m)
    for i, zeta in enumerate(zetas):
        b = zeta * pdlib.critical_damping(m, k)
        t, dist = _line(top, 3 * i)
        ref = _solve(m, k, b, x0, v0, t)
        np.testing.assert_allclose(dist, np.abs(ref), atol=1e-9)
        # the dashed term dominates: ratio -> 1 (over/critical), an envelope that touches (under)
        t_lead, lead = _line(top, 3 * i + 1)
        x_lead, _ = pdlib.response(t_lead, x0, v0, m, k, b)
        late = t_lead > 0.75 * t_lead[-1]
        if zeta >= 1.0:
            ratio = np.abs(x_lead[late]) / lead[late]
            assert abs(ratio[-1] - 1.0) < abs(ratio[0] - 1.0) + 1e-12
            assert abs(ratio[-1] - 1.0) < (0.1 if zeta == 1.0 else 1e-6)
        else:
            assert np.all(np.abs(x_lead) <= lead * (1 + 1e-12))
            assert np.max(np.abs(x_lead[late]) / lead[late]) > 0.99
        # the dot sits at (settling time, eps), and the particle is at distance eps there
        t_dot, y_dot = _line(top, 3 * i + 2)
        assert y_dot[0] == eps
        assert abs(pdlib.response(t_dot[0], x0, v0, m, k, b)[0]) == pytest.approx(eps, rel=1e-9)
        # the state's distance from rest is the hypotenuse and never zero
        tb, state = _line(bottom, i)
        xs, vs = pdlib.response(tb, x0, v0, m, k, b)
        np.testing.assert_allclose(state, np.hypot(xs, vs / omega), rtol=1e-12)
        assert np.all(state > 0)
    _assert_units(fig)


def _ivp_settling(eps, x0, v0, m, k, b, t_max):
    sol = solve_ivp(
        lambda _, y: [y[1], (-k * y[0] - b * y[1]) / m],
        (0.0, t_max),
        [x0, v0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        events=(lambda _, y: y[0] - eps, lambda _, y: y[0] + eps),
    )
    hits = np.concatenate(sol.t_events)
    return hits.max() if hits.size else 0.0


def test_settling_gains_map_values():
    x0, v0, m, eps, shape = 1.0, -1.0, 1.5, 0.02, (24, 18)
    fig = mf.settling_gains_map(
        x0=x0, v0=v0, m=m, eps=eps, k_range=(2.0, 200.0), zeta_range=(0.2, 2.5), shape=shape
    )
    ax = fig.axes[0]
    times = np.asarray(ax.collections[0].get_array()).reshape(shape[1], shape[0])
    k = np.geomspace(2.0, 200.0, shape[0])
    zeta = np.linspace(0.2, 2.5, shape[1])
    rng = np.random.default_rng(2)
    for _ in range(12):
        i, j = rng.integers(shape[1]), rng.integers(shape[0])
        b = zeta[i] * 2 * np.sqrt(k[j] * m)
        ref = _ivp_settling(eps, x0, v0, m, k[j], b, t_max=2 * times[i, j] + 1)
        assert times[i, j] == pytest.approx(ref, rel=1e-7)
    # the dotted curve joins the fastest damping ratio of each stiffness
    _, fastest = _line(ax, 1)
    np.testing.assert_array_equal(fastest, zeta[np.argmin(times, axis=0)])
    assert "(s)" in fig.axes[1].get_ylabel()  # the colour bar names its unit
    _assert_units(fig)


def test_settling_states_map_values():
    m, k, eps, shape = 2.0, 8.0, 0.01, (15, 13)
    fig = mf.settling_states_map(m=m, k=k, zeta=1.0, eps=eps, shape=shape)
    ax = fig.axes[0]
    times = np.asarray(ax.collections[0].get_array()).reshape(shape[1], shape[0])
    x0 = np.linspace(-2, 2, shape[0])
    v0 = np.linspace(-8, 8, shape[1])
    b = pdlib.critical_damping(m, k)
    for i, j in [(0, 0), (6, 7), (12, 3), (3, 11), (9, 14)]:
        ref = _ivp_settling(eps, x0[j], v0[i], m, k, b, t_max=2 * times[i, j] + 1)
        assert times[i, j] == pytest.approx(ref, rel=1e-7, abs=1e-12)
    # the dashed line is v0 = -g x0, g = sqrt(k/m)
    xs, vs = _line(ax, 0)
    np.testing.assert_allclose(vs, -np.sqrt(k / m) * xs)
    _assert_units(fig)


def test_stiff_spring_figure():
    m, x0, ratio, dt, arrivals = 1.0, 1.0, 0.01, 1 / 60, (0.5, 0.2, 0.13)
    fig = mf.stiff_spring_figure(m=m, x0=x0, ratio=ratio, dt=dt, arrival_times=arrivals)
    left, right = fig.axes
    # g T solves (1 + g T) exp(-g T) = ratio, the critically damped from-rest settling condition
    g_t = brentq(lambda u: (1 + u) * np.exp(-u) - ratio, 1.0, 50.0, xtol=1e-15)
    for i, arrival in enumerate(arrivals):
        g = g_t / arrival
        k, b = m * g**2, 2 * m * g
        t_line, x_line = _line(left, 2 * i)
        np.testing.assert_allclose(x_line, _solve(m, k, b, x0, 0.0, t_line), atol=1e-8)
        t_run, x_run = _line(left, 2 * i + 1)
        # semi-implicit Euler by hand: v += h a, x += h v
        x, v, ref = x0, 0.0, [x0]
        for _ in range(len(t_run) - 1):
            v += dt * (-k * x - b * v) / m
            x += dt * v
            ref.append(x)
        np.testing.assert_allclose(x_run, ref, rtol=1e-9, atol=1e-12)
    # the last run is beyond the stability limit and grows; the others decay
    assert np.abs(_line(left, 5)[1][-1]) > 1.0 and np.abs(_line(left, 3)[1][-1]) < 1e-3
    # the unstable region ends where dt * g reaches semi-implicit Euler's limit 2(sqrt(2) - 1)
    t_min = right.lines[1].get_xdata()[0]
    assert dt * g_t / t_min == pytest.approx(2 * (np.sqrt(2) - 1), rel=1e-12)
    for arrival, warns in ((1.001 * t_min, False), (0.999 * t_min, True)):
        g = g_t / arrival
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            pdlib.simulate(m, m * g**2, 2 * m * g, x0, 0.0, dt, 10)
        assert any(issubclass(w.category, RuntimeWarning) for w in caught) == warns
    # the force curve is k |x0| = m (g_t / T)^2 |x0|
    t_force, force = _line(right, 0)
    np.testing.assert_allclose(force, m * (g_t / t_force) ** 2 * abs(x0), rtol=1e-12)
    _assert_units(fig)


@pytest.mark.parametrize("m, k", [(1.0, 1.0), (1.0, 4.0), (2.0, 0.5)])
def test_desired_velocity_figure(m, k):
    x0, v0, x_d, v_ds = 1.0, 0.0, 0.0, (0.0, -1.0)
    fig = mf.desired_velocity_figure(m=m, k=k, x0=x0, v0=v0, x_d=x_d, v_ds=v_ds, t_end=12.0)
    ax = fig.axes[0]
    b = 2 * np.sqrt(k * m)
    curves = [ln for ln in ax.lines if len(ln.get_xdata()) > 2]
    assert len(curves) == 2
    for ln, v_d in zip(curves, v_ds):
        t, x = (np.asarray(a, float) for a in ln.get_data())
        np.testing.assert_allclose(x, _solve(m, k, b, x0, v0, t, v_d=v_d), atol=1e-8)
    assert curves[0].get_linestyle() == "-" and curves[1].get_linestyle() == "--"
    # dotted resting lines at x_d + (b/k) v_d, which is not x_d + (b/m) v_d unless k = m
    levels = sorted(ln.get_ydata()[0] for ln in ax.lines if len(ln.get_xdata()) == 2)
    assert levels == pytest.approx(sorted([x_d, x_d + b / k * v_ds[1]]))
    if k != m:
        assert np.min(np.abs(np.array(levels) - (x_d + b / m * v_ds[1]))) > 0.1
    _assert_units(fig)


def test_ramp_target_figure_tracks_the_ramp():
    m, k, x0, v0, speed = 1.0, 4.0, 0.0, 0.0, 1.5
    fig = mf.ramp_target_figure(m=m, k=k, x0=x0, v0=v0, speed=speed, t_end=8.0)
    left, right = fig.axes
    b = 2 * np.sqrt(k * m)
    for i, v_d in ((1, 0.0), (2, speed)):
        t, x = _line(left, i)
        ref = _solve(m, k, b, x0, v0, t, x_d=lambda s: speed * s, v_d=v_d)
        np.testing.assert_allclose(x, ref, atol=1e-8)
        _, err = _line(right, i - 1)
        np.testing.assert_allclose(err, ref - speed * t, atol=1e-8)
    _, lagging = _line(right, 0)
    _, fed = _line(right, 1)
    assert lagging[-1] == pytest.approx(-b * speed / k, rel=1e-4)
    assert abs(fed[-1]) < 1e-4 * speed
    _assert_units(fig)


def test_figures_reject_bad_parameters():
    with pytest.raises(ValueError, match="eps must be > 0"):
        mf.settling_gains_map(eps=0.0, shape=(4, 4))
    with pytest.raises(ValueError, match="m must be > 0"):
        mf.desired_velocity_figure(m=-1.0)


def test_simulated_settling_figure():
    n, ratio = 120, 0.01
    fig = mf.simulated_settling_figure(ratio=ratio, n=n)
    left, right = fig.axes
    u, counts = _line(left, 0)
    assert u.size == n
    # the count is one past the last sample of a long semi-implicit Euler run outside the band
    for i in (0, 40, 85, n - 1):
        x, v, last = 1.0, 0.0, -1
        for j in range(20000):
            if abs(x) > ratio:
                last = j
            v += u[i] * (-x - 2.0 * v)
            x += u[i] * v
        assert counts[i] == last + 1
    # the exact motion's count is T / h, with T omega_0 from (1 + T) exp(-T) = ratio
    g_t = brentq(lambda s: (1 + s) * np.exp(-s) - ratio, 1.0, 50.0, xtol=1e-15)
    np.testing.assert_allclose(_line(left, 1)[1], g_t / u, rtol=1e-12)
    # at the smallest step the simulated count is within 10 % of the exact one
    assert abs(counts[0] * u[0] / g_t - 1.0) < 0.1
    # the dot is the grid's fewest steps; the vertical line is 2 (sqrt 2 - 1)
    u_dot, n_dot = _line(left, 2)
    assert n_dot[0] == counts.min() and u_dot[0] == u[np.argmin(counts)]
    assert _line(left, 3)[0][0] == pytest.approx(2 * (np.sqrt(2) - 1), rel=1e-12)
    # right: the same counts times the step
    np.testing.assert_allclose(_line(right, 0)[1], counts * u, rtol=1e-12)
    _assert_units(fig)
