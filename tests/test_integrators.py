"""pdlib.simulate: each method against oracles, convergence orders, batching, bad input."""

import collections
import inspect
import warnings

import control
import numpy as np
import pytest
from helpers import particles
from scipy.integrate import solve_ivp

import pdlib
from pdlib import _validate, integrators, steps

METHODS = pdlib.METHODS


@pytest.mark.parametrize("p", particles(seed=10, n=2))
def test_exact_matches_analytic(p):
    m, k, b, x0, v0, x_d, v_d = p
    dt, steps = 0.01, 300
    t, x, v = pdlib.simulate(m, k, b, x0, v0, dt, steps, method="exact", x_d=x_d, v_d=v_d)
    xa, va = pdlib.response(t, x0, v0, m, k, b, x_d, v_d)
    np.testing.assert_allclose(x, xa, rtol=0, atol=1e-10)
    np.testing.assert_allclose(v, va, rtol=0, atol=1e-10 * (1 + np.sqrt(k / m)))


@pytest.mark.parametrize("p", particles(seed=11, n=1))
def test_exact_with_moving_target_matches_zero_order_hold(p):
    """python-control's zero-order-hold discretization is exact for a target held over each step."""
    m, k, b, x0, v0, *_ = p
    dt, steps = 0.02, 150
    rng = np.random.default_rng(7)
    x_d = np.cumsum(rng.normal(0, 0.1, steps))
    v_d = rng.normal(0, 0.5, steps)
    sys = control.ss(
        [[0.0, 1.0], [-k / m, -b / m]], [[0.0], [1.0 / m]], np.eye(2), np.zeros((2, 1))
    )
    disc = control.sample_system(sys, dt, method="zoh")
    u = np.append(k * x_d + b * v_d, 0.0)  # input n acts during step n; the last one is unused
    ref = control.forced_response(disc, U=u, X0=[x0, v0]).states
    t, x, v = pdlib.simulate(m, k, b, x0, v0, dt, steps, method="exact", x_d=x_d, v_d=v_d)
    np.testing.assert_allclose(x, ref[0], atol=1e-10)
    np.testing.assert_allclose(v, ref[1], atol=1e-10 * (1 + np.sqrt(k / m)))


def test_moving_target_matches_solve_ivp_piecewise():
    """Semi-independent check of held targets: solve_ivp restarted on every step."""
    m, k, b, x0, v0, dt, steps = 1.2, 30.0, 4.0, 0.5, 0.0, 0.05, 40
    x_d = np.sin(np.arange(steps) * dt * 3)
    t, x, v = pdlib.simulate(m, k, b, x0, v0, dt, steps, method="exact", x_d=x_d)
    state = [x0, v0]
    for n in range(steps):
        sol = solve_ivp(lambda _, y: [y[1], (-k * (y[0] - x_d[n]) - b * y[1]) / m], (0, dt), state,
                        method="DOP853", rtol=1e-12, atol=1e-12)
        state = sol.y[:, -1]
        assert x[n + 1] == pytest.approx(state[0], abs=1e-9)
        assert v[n + 1] == pytest.approx(state[1], abs=1e-8)


@pytest.mark.parametrize("method, order", [("explicit_euler", 1), ("semi_implicit_euler", 1),
                                           ("stable_pd", 1), ("rk4", 4)])
def test_convergence_order(method, order):
    m, k, b, x0, v0, x_d, v_d = 1.0, 10.0, 1.5, 1.0, 0.5, 0.2, 0.3
    t_end = 1.0
    exact_x, exact_v = pdlib.response(t_end, x0, v0, m, k, b, x_d, v_d)
    dts = np.array([0.02, 0.01, 0.005, 0.0025])
    errs = []
    for dt in dts:
        steps = int(round(t_end / dt))
        _, x, v = pdlib.simulate(m, k, b, x0, v0, dt, steps, method=method, x_d=x_d, v_d=v_d)
        errs.append(np.hypot(x[-1] - exact_x, v[-1] - exact_v))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert slope == pytest.approx(order, abs=0.15), (method, slope, errs)


def test_steps_follow_their_definitions():
    """One step of each method written out by hand on a single particle."""
    m, k, b, x, v, h, xd, vd = 1.5, 20.0, 2.0, 0.4, -1.0, 0.03, 0.1, 0.5
    a = (-k * (x - xd) - b * (v - vd)) / m
    expected = {
        "explicit_euler": (x + h * v, v + h * a),
        "semi_implicit_euler": (x + h * (v + h * a), v + h * a),
        "stable_pd": (x + h * (v + h * (-k * (x + h * v - xd) - b * (v - vd)) / (m + b * h)),
                      v + h * (-k * (x + h * v - xd) - b * (v - vd)) / (m + b * h)),
        "exact": pdlib.response(h, x, v, m, k, b, xd, vd),
    }
    for method, (ex, ev) in expected.items():
        _, xs, vs = pdlib.simulate(m, k, b, x, v, h, 1, method=method, x_d=xd, v_d=vd)
        assert xs[1] == pytest.approx(ex, rel=1e-13) and vs[1] == pytest.approx(ev, rel=1e-13)


def test_rk4_local_error_is_fifth_order():
    """One RK4 step against solve_ivp: halving the step divides the local error by about 32."""
    m, k, b, x, v = 1.0, 5.0, 0.7, 1.0, 0.0
    errs = []
    for h in (0.08, 0.04):
        sol = solve_ivp(lambda _, y: [y[1], (-k * y[0] - b * y[1]) / m], (0, h), [x, v],
                        method="DOP853", rtol=1e-13, atol=1e-15)
        _, xs, vs = pdlib.simulate(m, k, b, x, v, h, 1, method="rk4")
        errs.append(np.hypot(xs[1] - sol.y[0, -1], vs[1] - sol.y[1, -1]))
    assert errs[0] / errs[1] == pytest.approx(32, rel=0.15)


def test_batched_equals_one_at_a_time():
    rng = np.random.default_rng(3)
    n = 50
    m, k = rng.uniform(0.5, 2, n), rng.uniform(1, 50, n)
    b = rng.uniform(0, 2, n) * 2 * np.sqrt(k * m)
    x0, v0 = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    for method in METHODS:
        with warnings.catch_warnings():  # a few lightly damped particles are unstable for Euler
            warnings.simplefilter("ignore", RuntimeWarning)
            _, xb, vb = pdlib.simulate(m, k, b, x0, v0, 0.01, 100, method=method, x_d=0.3)
        assert xb.shape == (101, n)
        for j in (0, 17, n - 1):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                _, xj, vj = pdlib.simulate(m[j], k[j], b[j], x0[j], v0[j], 0.01, 100,
                                           method=method, x_d=0.3)
            np.testing.assert_allclose(xb[:, j], xj, rtol=1e-14, atol=1e-15)
            np.testing.assert_allclose(vb[:, j], vj, rtol=1e-14, atol=1e-15)


def test_ten_thousand_particles_in_one_call():
    n = 10_000
    k = np.linspace(1.0, 100.0, n)
    t, x, v = pdlib.simulate(1.0, k, 2 * np.sqrt(k), 1.0, 0.0, 0.01, 100, method="exact")
    assert x.shape == v.shape == (101, n) and t.shape == (101,)
    xa, _ = pdlib.response(t[:, None], 1.0, 0.0, 1.0, k, 2 * np.sqrt(k))
    np.testing.assert_allclose(x, xa, atol=1e-12)


def test_per_particle_targets_and_time_series_targets():
    k = np.array([4.0, 9.0])
    _, x, _ = pdlib.simulate(1.0, k, 2 * np.sqrt(k), 0.0, 0.0, 0.01, 2000, method="exact",
                             x_d=np.array([[1.0, -2.0]]))
    np.testing.assert_allclose(x[-1], [1.0, -2.0], atol=1e-6)
    steps = 10
    xd = np.linspace(0, 1, steps)[:, None] * np.array([1.0, 2.0])
    _, x, _ = pdlib.simulate(1.0, k, 1.0, 0.0, 0.0, 0.01, steps, method="exact", x_d=xd)
    assert x.shape == (steps + 1, 2)


def test_scalar_call_shapes_and_times():
    t, x, v = pdlib.simulate(1.0, 1.0, 1.0, 1.0, 0.0, 0.1, 5)
    assert t.shape == x.shape == v.shape == (6,)
    np.testing.assert_allclose(t, np.arange(6) * 0.1)
    assert x[0] == 1.0 and v[0] == 0.0


GOOD = dict(m=1.0, k=1.0, b=1.0, x0=1.0, v0=0.0, dt=0.01, steps=10)


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(m=0.0), "m must be > 0, got 0.0"),
        (dict(m=-1.0), "m must be > 0"),
        (dict(k=-2.0), "k must be >= 0, got -2.0"),
        (dict(b=-0.1), "b must be >= 0, got -0.1"),
        (dict(x0=np.nan), "x0 must be finite"),
        (dict(v0=np.inf), "v0 must be finite"),
        (dict(k=np.array([1.0, np.nan])), "k must be finite"),
        (dict(dt=0.0), "dt must be > 0, got 0.0"),
        (dict(dt=-0.01), "dt must be > 0"),
        (dict(dt=np.nan), "dt must be finite"),
        (dict(steps=0), "steps must be >= 1, got 0"),
        (dict(steps=2.5), "steps must be an integer"),
        (dict(method="verlet"), "method must be one of explicit_euler, semi_implicit_euler, rk4, "
                                "stable_pd, exact; got 'verlet'"),
        (dict(x_d=np.zeros(7)), "x_d must be a scalar or an array whose first \\(time\\) axis has "
                                "length 1 or steps=10"),
        (dict(v_d=np.zeros((3, 2))), "v_d must be .*got length 3"),
        (dict(x_d=np.nan), "x_d must be finite"),
    ],
)
def test_bad_input(change, match):
    args = dict(GOOD)
    args.update(change)
    with pytest.raises(ValueError, match=match):
        pdlib.simulate(**args)


def test_undamped_semi_implicit_warns_beyond_its_limit():
    with pytest.warns(RuntimeWarning, match="stability limit 2 "):
        pdlib.simulate(1.0, 1.0, 0.0, 1.0, 0.0, 2.0, 10)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pdlib.simulate(1.0, 1.0, 0.0, 1.0, 0.0, 1.99, 10)


def test_warning_counts_the_unstable_particles():
    k = np.array([1.0, 4.0, 9.0])  # dt * omega = 0.9, 1.8, 2.7
    with pytest.warns(RuntimeWarning, match="1 of 3 particles"):
        pdlib.simulate(1.0, k, 0.0, 1.0, 0.0, 0.9, 5)


def test_damper_only_instability_warns():
    with pytest.warns(RuntimeWarning, match="k = 0"):
        pdlib.simulate(1.0, 0.0, 3.0, 0.0, 1.0, 1.0, 5, method="explicit_euler")


def test_update_coefficients_are_linear_in_the_state():
    c = integrators.update_coefficients("rk4", 1.3, 7.0, 0.4, 0.05)
    x, v = integrators.rk4_step(0.3, -0.8, 0.05, 1.3, 7.0, 0.4, 0.2, 0.1)
    assert x == pytest.approx(c.xx * 0.3 + c.xv * -0.8 + c.x_xd * 0.2 + c.x_vd * 0.1, rel=1e-14)
    assert v == pytest.approx(c.vx * 0.3 + c.vv * -0.8 + c.v_xd * 0.2 + c.v_vd * 0.1, rel=1e-14)


def _record_validated_names(monkeypatch):
    """Wrap every public helper of pdlib._validate; return the list of argument names checked.

    A name is counted once per outermost call of a helper that takes it (the name first, or
    ``steps`` for step_count): composite helpers without a name (particle, time_step) reach those
    through the module and are seen there, and a helper built on others counts once.
    """
    names, depth = [], [0]
    for attr, fn in list(vars(_validate).items()):
        public = not attr.startswith("_") and inspect.isfunction(fn)
        if not public or fn.__module__ != _validate.__name__:
            continue
        params = list(inspect.signature(fn).parameters)
        if attr == "step_count":

            def label(args, kw):
                return "steps"
        elif params and params[0] == "name":

            def label(args, kw):
                return args[0] if args else kw["name"]
        else:
            label = None

        def wrapper(*args, _fn=fn, _label=label, **kw):
            if _label is None:
                return _fn(*args, **kw)
            if depth[0] == 0:
                names.append(_label(args, kw))
            depth[0] += 1
            try:
                return _fn(*args, **kw)
            finally:
                depth[0] -= 1

        monkeypatch.setattr(_validate, attr, wrapper)
    return names


SIMULATE_ARGUMENTS = ("m", "k", "b", "x0", "v0", "dt", "steps", "method", "x_d", "v_d")


@pytest.mark.parametrize("method", METHODS)
def test_simulate_validates_each_argument_once(monkeypatch, method):
    names = _record_validated_names(monkeypatch)
    pdlib.simulate([1.0, 2.0], 4.0, 1.0, 1.0, 0.0, 0.01, 20, method=method)
    assert collections.Counter(names) == dict.fromkeys(SIMULATE_ARGUMENTS, 1)


def test_simulate_validates_each_argument_once_when_it_warns(monkeypatch):
    """The instability warning and moving targets take no second look at the arguments."""
    names = _record_validated_names(monkeypatch)
    x_d = np.linspace(0.0, 1.0, 5)[:, None] * np.ones(3)
    with pytest.warns(RuntimeWarning, match="1 of 3 particles"):
        pdlib.simulate(1.0, np.array([1.0, 4.0, 9.0]), 0.0, 1.0, 0.0, 0.9, 5, x_d=x_d, v_d=[0.5])
    assert collections.Counter(names) == dict.fromkeys(SIMULATE_ARGUMENTS, 1)


def test_simulate_unchecked_matches_simulate():
    m, k, b = np.array([1.0, 2.0]), np.array([4.0, 9.0]), np.array([1.0, 0.5])
    x0, v0 = np.array([1.0, -1.0]), np.array([0.0, 2.0])
    x_d, v_d = np.linspace(0.0, 1.0, 30)[:, None], np.asarray(0.2)
    for method in METHODS:
        ref = pdlib.simulate(m, k, b, x0, v0, 0.02, 30, method=method, x_d=x_d, v_d=v_d)
        out = integrators.simulate_unchecked(m, k, b, x0, v0, 0.02, 30, method, x_d, v_d)
        for a, c in zip(ref, out):
            np.testing.assert_array_equal(a, c)


def test_step_names_are_re_exported_from_integrators():
    for name in steps.__all__:
        assert getattr(integrators, name) is getattr(steps, name)
