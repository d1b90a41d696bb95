"""pdlib.tracking: the reference spline, sample-and-hold tracking, feedforward, the measures.

References used here that pdlib did not write: numpy polynomials and np.interp (the spline),
scipy's solve_ivp restarted on every hold interval (the sampled-data simulation), python-control
(the loops' frequency responses), scipy's quad (the hold's effect on a sinusoid), numpy
(the error measures).
"""

import dataclasses
import inspect
import warnings
from collections import Counter

import control
import matplotlib.pyplot as plt
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad, solve_ivp

import pdlib
from pdlib import _validate
from pdlib import tracking as tr
from pdlib.figures.tracking import feedforward_figure, tracking_zoom_figure

KEYS_T = np.array([0.0, 0.4, 0.9, 1.3, 2.0, 2.5, 3.0])
KEYS_X = np.array([0.0, 0.7, 0.2, 0.9, -0.3, 0.4, 0.1])


def keyed():
    """A generic keyframed motion (not a sinusoid)."""
    return tr.ReferenceMotion(KEYS_T, KEYS_X)


def swing(omega=np.pi, periods=4, keys_per_period=16):
    """A unit sinusoid keyed densely enough that the spline is a sinusoid to about 1e-4."""
    t = np.linspace(0.0, periods * 2 * np.pi / omega, periods * keys_per_period + 1)
    return tr.ReferenceMotion(t, np.sin(omega * t))


# --------------------------------------------------------------------------------------------
# ReferenceMotion
# --------------------------------------------------------------------------------------------


def test_spline_reproduces_a_cubic_and_its_derivatives():
    """A not-a-knot cubic spline is exact on a cubic polynomial (numpy evaluates the truth)."""
    p = np.polynomial.Polynomial([0.3, -1.0, 2.0, -0.7])
    times = np.array([0.0, 0.3, 1.1, 1.7, 2.4])
    ref = tr.ReferenceMotion(times, p(times))
    t = np.linspace(0.0, 2.4, 97)
    np.testing.assert_allclose(ref.position(t), p(t), atol=1e-12)
    np.testing.assert_allclose(ref.velocity(t), p.deriv(1)(t), atol=1e-11)
    np.testing.assert_allclose(ref.acceleration(t), p.deriv(2)(t), atol=1e-10)


def test_spline_passes_through_keyframes_and_is_twice_continuous():
    ref = keyed()
    np.testing.assert_allclose(ref.position(KEYS_T), KEYS_X, atol=1e-14)
    eps = 1e-7
    inner = KEYS_T[1:-1]
    for fn, tol in ((ref.position, 1e-6), (ref.velocity, 1e-5), (ref.acceleration, 1e-4)):
        np.testing.assert_allclose(fn(inner - eps), fn(inner + eps), atol=tol)


def test_two_keyframes_interpolate_linearly():
    ref = tr.ReferenceMotion([1.0, 3.0], [2.0, -1.0])
    t = np.linspace(1.0, 3.0, 11)
    np.testing.assert_allclose(ref.position(t), np.interp(t, [1.0, 3.0], [2.0, -1.0]), atol=1e-14)
    np.testing.assert_allclose(ref.velocity(t), -1.5, atol=1e-14)


def test_end_conditions():
    clamped = tr.ReferenceMotion(KEYS_T, KEYS_X, bc_type="clamped")
    natural = tr.ReferenceMotion(KEYS_T, KEYS_X, bc_type="natural")
    np.testing.assert_allclose(clamped.velocity([0.0, 3.0]), 0.0, atol=1e-13)
    np.testing.assert_allclose(natural.acceleration([0.0, 3.0]), 0.0, atol=1e-12)


def test_vector_keyframes_are_independent_columns():
    values = np.stack([KEYS_X, 2 * KEYS_X**2, -KEYS_X], axis=1)
    ref = tr.ReferenceMotion(KEYS_T, values)
    assert ref.value_shape == (3,) and ref.n_dof == 3
    t = np.linspace(0.0, 3.0, 31)
    for fn in ("position", "velocity", "acceleration"):
        got = getattr(ref, fn)(t)
        assert got.shape == (31, 3)
        for j in range(3):
            col = getattr(tr.ReferenceMotion(KEYS_T, values[:, j]), fn)(t)
            np.testing.assert_allclose(got[:, j], col, rtol=1e-13, atol=1e-13)
    assert ref.position(1.0).shape == (3,)
    assert isinstance(keyed().position(1.0), float)


def test_keyframes_are_copied_and_read_only():
    times, values = KEYS_T.copy(), KEYS_X.copy()
    ref = tr.ReferenceMotion(times, values)
    values[0] = 99.0
    assert ref.position(0.0) == 0.0
    with pytest.raises(ValueError):
        ref.values[0] = 1.0


@pytest.mark.parametrize(
    "times, values, kw, match",
    [
        (
            [0.0, 1.0, 1.0],
            [0, 1, 2],
            {},
            r"times must be strictly increasing; times\[2\] = 1.0 "
            r"does not come after times\[1\] = 1.0",
        ),
        ([0.0, 2.0, 1.0], [0, 1, 2], {}, r"times must be strictly increasing; times\[2\]"),
        ([0.0], [1.0], {}, "at least two keyframes are needed, got 1"),
        ([], [], {}, "at least two keyframes are needed, got 0"),
        ([[0.0, 1.0]], [0, 1], {}, "times must be a 1-D array"),
        (
            [0.0, 1.0],
            [0, 1, 2],
            {},
            r"values must have shape \(n_keys,\) or \(n_keys, n_dof\) "
            r"with n_keys = len\(times\) = 2",
        ),
        ([0.0, 1.0], np.zeros((2, 2, 2)), {}, "values must have shape"),
        ([0.0, 1.0], np.zeros((2, 0)), {}, "values must have shape"),
        ([0.0, np.nan], [0, 1], {}, "times must be finite"),
        ([0.0, 1.0], [0, np.inf], {}, "values must be finite"),
        ([0.0, 1.0], ["a", "b"], {}, "values must be a real number"),
        (
            [0.0, 1.0],
            [0, 1],
            {"bc_type": "periodic"},
            "bc_type must be one of 'not-a-knot', 'natural', 'clamped'; got 'periodic'",
        ),
    ],
)
def test_reference_bad_input(times, values, kw, match):
    with pytest.raises(ValueError, match=match):
        tr.ReferenceMotion(times, values, **kw)


def test_reference_is_not_extrapolated():
    ref = keyed()
    with pytest.raises(ValueError, match=r"t must lie within the keyframes' span \[0.0, 3.0\] s"):
        ref.position(3.5)
    with pytest.raises(ValueError, match="t must lie within"):
        ref.velocity([-0.1, 1.0])
    assert ref.position(3.0 + 1e-12) == pytest.approx(KEYS_X[-1])  # rounding at the end is fine


# --------------------------------------------------------------------------------------------
# track: what it simulates
# --------------------------------------------------------------------------------------------


def _held_ivp(ref, m, k, b, sample_dt, feedforward, sample_at, n_per):
    """The sampled-data system integrated by solve_ivp, restarted on every hold interval."""
    n = int(np.floor(ref.duration / sample_dt + 1e-9))
    state = [ref.position(ref.start), ref.velocity(ref.start)]
    xs = [state[0]]
    for j in range(n):
        t0 = ref.start + j * sample_dt
        s = t0 + (sample_dt if sample_at == "end" else 0.0)
        r, rd, rdd = ref.position(s), ref.velocity(s), ref.acceleration(s)
        vd = 0.0 if feedforward == "none" else rd
        ad = rdd if feedforward == "acceleration" else 0.0

        def rhs(_, y):
            return [y[1], (k * (r - y[0]) + b * (vd - y[1]) + m * ad) / m]

        grid = t0 + sample_dt * np.arange(1, n_per + 1) / n_per
        sol = solve_ivp(
            rhs, (t0, t0 + sample_dt), state, t_eval=grid, method="DOP853", rtol=1e-12, atol=1e-13
        )
        xs.extend(sol.y[0])
        state = sol.y[:, -1]
    return np.array(xs)


@pytest.mark.parametrize("feedforward", tr.FEEDFORWARD)
@pytest.mark.parametrize("sample_at", tr.SAMPLE_AT)
def test_exact_tracking_is_the_sampled_data_system(feedforward, sample_at):
    """Sample-and-hold as documented: sample j of the reference drives interval j."""
    ref, m, k, b, dt, sample_dt = keyed(), 1.5, 300.0, 20.0, 0.01, 0.05
    run = tr.track(
        ref, m, k, b, dt, sample_dt, feedforward=feedforward, method="exact", sample_at=sample_at
    )
    expected = _held_ivp(ref, m, k, b, sample_dt, feedforward, sample_at, n_per=5)
    assert run.x.shape == expected.shape == (301,)
    np.testing.assert_allclose(run.x, expected, atol=1e-9)
    np.testing.assert_allclose(run.t, np.arange(301) * dt, atol=1e-12)
    np.testing.assert_allclose(run.x_ref, ref.position(run.t), atol=1e-14)
    np.testing.assert_allclose(run.v_ref, ref.velocity(run.t), atol=1e-14)
    first = sample_dt if sample_at == "end" else 0.0
    np.testing.assert_allclose(run.t_samples, first + sample_dt * np.arange(60), atol=1e-12)


def test_acceleration_feedforward_with_a_fine_step_tracks_the_reference():
    """Stated tolerance: 1 mm, on a motion of about 1 m at up to ~4 m/s, dt = sample_dt = 0.1 ms.

    The error is first order in the step (the held target is at most one step old and
    semi-implicit Euler is first order): halving the step halves it.
    """
    ref = keyed()
    m, k = 2.0, 800.0
    b = pdlib.critical_damping(m, k)
    speed = np.max(np.abs(ref.velocity(np.linspace(0, 3, 3001))))
    errors = []
    for dt in (2e-4, 1e-4):
        run = tr.track(ref, m, k, b, dt, dt, feedforward="acceleration")
        errors.append(tr.max_error(run))
    assert errors[1] < 1e-3
    assert errors[1] < speed * 1e-4 * 2  # within two steps' worth of motion
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.15)
    none = tr.max_error(tr.track(ref, m, k, b, 1e-4, 1e-4, feedforward="none"))
    assert none > 50 * errors[1]


@pytest.mark.parametrize("sample_at, sign", [("start", 1.0), ("end", -1.0)])
def test_acceleration_feedforward_leaves_only_the_half_interval_shift_of_the_hold(sample_at, sign):
    """On a parabola held every T = 10 ms, a spring slow against the hold (omega_0 T = 0.1):
    the error is the hold's shift of half an interval, e = -+ v_ref T / 2, to within 1 %."""
    t = np.linspace(0.0, 1.0, 6)
    ref = tr.ReferenceMotion(t, 1.5 * t**2)  # not-a-knot reproduces the parabola
    T = 0.01
    run = tr.track(
        ref, 1.0, 100.0, 20.0, T / 10, T, "acceleration", method="exact", sample_at=sample_at
    )
    late = run.t > 0.5  # after the start-up transient
    shift = -sign * run.v_ref[late] * T / 2
    assert np.max(np.abs(run.error[late] - shift)) < 0.01 * np.max(np.abs(shift))


def test_velocity_beats_none_on_lag_for_a_range_of_stiffnesses():
    """On a generic keyed motion, at display rate, for critically damped springs of every
    stiffness from soft to stiff: the desired-velocity term shortens the lag."""
    ref = tr.ReferenceMotion(
        np.concatenate([KEYS_T, KEYS_T[1:] + 3.0]), np.concatenate([KEYS_X, KEYS_X[1:]])
    )
    ks = np.geomspace(20.0, 5000.0, 8)
    for sample_at in tr.SAMPLE_AT:
        sweep = tr.stiffness_sweep(
            ref, 1.0, ks, 1 / 240, 1 / 60, sample_at=sample_at, max_lag=0.45, start=1.5, stop=5.5
        )
        assert np.all(sweep.lag["velocity"] < sweep.lag["none"]), sweep.lag
        assert np.all(np.abs(sweep.lag["velocity"]) < np.abs(sweep.lag["none"]))
        assert np.all(sweep.rms["velocity"] < sweep.rms["none"])
        # full feedforward leaves only the hold's shift of half a sample interval
        shift = (-0.5 if sample_at == "end" else 0.5) / 60
        np.testing.assert_allclose(sweep.lag["acceleration"], shift, atol=2e-4)
        # without feedforward the lag shrinks as the spring stiffens
        assert np.all(np.diff(sweep.lag["none"]) < 0)


def test_sampling_at_the_end_leads_by_one_interval():
    """The 'end' targets are the 'start' targets one interval earlier, so the motion is too."""
    ref = swing()
    for ff in tr.FEEDFORWARD:
        lags = [
            tr.lag(
                tr.track(ref, 1.0, 400.0, 40.0, 0.005, 0.02, ff, method="exact", sample_at=at),
                max_lag=0.4,
                start=2.0,
                stop=6.0,
            )
            for at in ("start", "end")
        ]
        assert lags[0] - lags[1] == pytest.approx(0.02, abs=1e-5)


def test_vector_reference_tracks_each_dof_with_its_own_gains():
    values = np.stack([KEYS_X, -KEYS_X, 0.5 * KEYS_X + 0.2], axis=1)
    ref = tr.ReferenceMotion(KEYS_T, values)
    k = np.array([100.0, 400.0, 900.0])
    b = pdlib.critical_damping(1.0, k)
    run = tr.track(ref, 1.0, k, b, 0.005, 0.02, feedforward="acceleration")
    assert run.x.shape == (601, 3) and run.x_ref.shape == (601, 3)
    for j in range(3):
        one = tr.track(
            tr.ReferenceMotion(KEYS_T, values[:, j]),
            1.0,
            k[j],
            b[j],
            0.005,
            0.02,
            feedforward="acceleration",
        )
        np.testing.assert_allclose(run.x[:, j], one.x, rtol=1e-12, atol=1e-13)
    # a column of stiffnesses against a 3-dof reference: batch (n_k, n_dof)
    ks = np.array([[50.0], [500.0]])
    batch = tr.track(
        ref, 1.0, ks, pdlib.critical_damping(1.0, ks), 0.005, 0.02, "velocity", method="exact"
    )
    assert batch.x.shape == (601, 2, 3) and batch.error.shape == (601, 2, 3)
    assert tr.lag(batch, max_lag=0.3).shape == (2, 3)
    assert tr.rms_error(batch).shape == (2, 3)
    single = tr.track(
        ref, 1.0, 500.0, pdlib.critical_damping(1.0, 500.0), 0.005, 0.02, "velocity", method="exact"
    )
    np.testing.assert_allclose(batch.x[:, 1], single.x, rtol=1e-12, atol=1e-13)


def test_custom_initial_state_and_a_run_shorter_than_the_reference():
    ref = keyed()  # 3 s long: 0.7 s intervals fit four times
    run = tr.track(ref, 1.0, 100.0, 20.0, 0.07, 0.7, x0=1.0, v0=-2.0, method="exact")
    assert run.t[-1] == pytest.approx(2.8) and run.x.shape == (41,)
    assert run.x[0] == 1.0 and run.v[0] == -2.0


# --------------------------------------------------------------------------------------------
# Frequency response: the prediction
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("zeta", [0.3, 1.0, 2.5])
def test_frequency_response_matches_python_control(zeta):
    m, k = 1.3, 70.0
    b = zeta * pdlib.critical_damping(m, k)
    omegas = np.array([0.5, 2.0, 7.0, 20.0])
    den = [m, b, k]
    systems = {
        "none": control.tf([k], den),
        "velocity": control.tf([b, k], den),
        "acceleration": control.tf(den, den),
    }
    for mode, sys in systems.items():
        mag, phase, _ = control.frequency_response(sys, omegas)
        phase = np.unwrap(phase)
        h = tr.frequency_response(m, k, b, omegas, mode)
        np.testing.assert_allclose(np.abs(h), mag, rtol=1e-10)
        np.testing.assert_allclose(
            tr.frequency_lag(m, k, b, omegas, mode), -phase / omegas, rtol=1e-10, atol=1e-14
        )


@pytest.mark.parametrize("zeta", [0.3, 1.0, 2.5])
def test_simulated_response_matches_python_control(zeta):
    """The integrated-and-fitted gain against python-control's evaluation of N(s) / D(s)."""
    m, k = 1.3, 70.0
    b = zeta * pdlib.critical_damping(m, k)
    den = [m, b, k]
    systems = {
        "none": control.tf([k], den),
        "velocity": control.tf([b, k], den),
        "acceleration": control.tf(den, den),
    }
    for mode, sys in systems.items():
        for omega in (0.5, 7.0):
            mag, phase, _ = control.frequency_response(sys, [omega])
            h = tr.simulated_response(m, k, b, omega, mode)
            assert h == pytest.approx(mag[0] * np.exp(1j * phase[0]), abs=1e-8)


def test_simulated_response_sees_a_wrong_law():
    """Velocity feedforward and none differ at the measured precision by far more than it."""
    h_none = tr.simulated_response(1.0, 25.0, 10.0, np.pi, "none")
    h_vel = tr.simulated_response(1.0, 25.0, 10.0, np.pi, "velocity")
    assert abs(h_none - h_vel) > 0.1
    assert abs(h_vel - complex(tr.frequency_response(1.0, 25.0, 10.0, np.pi, "velocity"))) < 1e-8


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(k=0.0), "k must be > 0, got 0.0"),
        (dict(b=0.0), "b must be > 0, got 0.0"),
        (dict(m=[1.0, 2.0]), "m must be a scalar"),
        (dict(omega=-1.0), "omega must be > 0"),
        (dict(feedforward="full"), "feedforward must be one of 'none', 'velocity', 'acceleration'"),
        (dict(periods=0), "periods must be an integer >= 1, got 0"),
        (dict(periods=1.5), "periods must be an integer >= 1, got 1.5"),
        (dict(rtol=0.0), "rtol must be > 0"),
    ],
)
def test_simulated_response_bad_input(kw, match):
    args = dict(m=1.0, k=1.0, b=1.0, omega=1.0)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        tr.simulated_response(**args)


def test_hold_factor_is_the_average_of_the_sample_delay():
    """Held over [s, s + T), a sample of e^{i W t} taken at s is e^{i W t} e^{-i W tau} with the
    age tau spread evenly over [0, T): its fundamental is the average of e^{-i W tau}."""
    m, k, b, W, T = 1.0, 50.0, 3.0, 4.0, 0.1
    re = quad(lambda tau: np.cos(W * tau), 0, T)[0] / T
    im = quad(lambda tau: -np.sin(W * tau), 0, T)[0] / T
    start = complex(re, im)
    loop = tr.frequency_response(m, k, b, W, "velocity")
    assert tr.frequency_response(m, k, b, W, "velocity", T, "start") == pytest.approx(loop * start)
    end = start * np.exp(1j * W * T)  # sampled one interval later
    assert tr.frequency_response(m, k, b, W, "velocity", T, "end") == pytest.approx(loop * end)


@pytest.mark.parametrize("k", [30.0, 300.0, 3000.0])
def test_measured_lag_and_error_on_a_swing_match_the_prediction(k):
    W, T = np.pi, 1 / 60
    ref = swing(W)
    b = pdlib.critical_damping(1.0, k)
    for mode in tr.FEEDFORWARD:
        run = tr.track(ref, 1.0, k, b, T / 4, T, mode, method="exact")
        measured = tr.lag(run, max_lag=0.45, start=2.0, stop=6.0)
        assert measured == pytest.approx(tr.frequency_lag(1.0, k, b, W, mode, T), abs=2e-5)
        rms = tr.rms_error(run, start=2.0, stop=6.0)
        h = tr.frequency_response(1.0, k, b, W, mode, T)
        assert rms == pytest.approx(abs(h - 1) / np.sqrt(2), rel=2e-3)


def test_low_frequency_lags():
    """Critically damped: none trails by about 2 / omega_0, velocity by about 2 W^2 / omega_0^3."""
    m, k, W = 1.0, 400.0, 0.05
    w0, b = 20.0, pdlib.critical_damping(m, k)
    assert tr.frequency_lag(m, k, b, W, "none") == pytest.approx(2 / w0, rel=1e-5)
    assert tr.frequency_lag(m, k, b, W, "velocity") == pytest.approx(2 * W**2 / w0**3, rel=1e-4)
    assert tr.frequency_lag(m, k, b, W, "acceleration") == 0.0


@pytest.mark.parametrize("m, omega", [(1.0, 1.0), (2.5, 3.0)])
@pytest.mark.parametrize("eps", [0.3, 0.05, 0.002])
def test_stiffness_for_error_matches_the_closed_forms(m, omega, eps):
    """Critically damped, no hold: |H - 1| = Omega^2 / (Omega^2 + w0^2) with velocity feedforward,
    Omega sqrt(Omega^2 + 4 w0^2) / (Omega^2 + w0^2) without; solved for w0^2 by hand."""
    k_vel = m * omega**2 * (1 - eps) / eps
    k_none = m * omega**2 * (2 + np.sqrt(4 - 3 * eps**2) - eps**2) / eps**2
    assert tr.stiffness_for_error(m, omega, eps, "velocity") == pytest.approx(k_vel, rel=1e-10)
    assert tr.stiffness_for_error(m, omega, eps, "none") == pytest.approx(k_none, rel=1e-10)


def test_stiffness_for_error_with_a_hold_gives_that_error_in_simulation():
    W, T, target = np.pi, 1 / 60, 0.06
    ref = swing(W)
    for mode in ("none", "velocity"):
        k = tr.stiffness_for_error(1.0, W, target, mode, sample_dt=T)
        run = tr.track(ref, 1.0, k, pdlib.critical_damping(1.0, k), T / 4, T, mode, method="exact")
        assert tr.rms_error(run, 2.0, 6.0) == pytest.approx(target / np.sqrt(2), rel=2e-3)


def test_stiffness_for_error_below_the_holds_own_error():
    """Sampled at the end of each interval, the law without feedforward at omega_0 = 4 / T
    cancels the hold's lead, so an error of a fifth of the hold's is reachable; the softest
    spring that reaches it is returned, checked against a dense scan and a simulation."""
    W, T = np.pi, 1 / 60
    hold_only = abs(tr.frequency_response(1.0, 1.0, 2.0, W, "acceleration", T) - 1)
    target = 0.2 * hold_only
    k = tr.stiffness_for_error(1.0, W, target, "none", sample_dt=T)
    scan = np.geomspace(W**2, k, 20001)[:-1]
    errors = np.abs(tr.frequency_response(1.0, scan, 2 * np.sqrt(scan), W, "none", T) - 1)
    assert np.all(errors > target)  # nothing softer reaches it
    h = tr.frequency_response(1.0, k, 2 * np.sqrt(k), W, "none", T)
    assert abs(h - 1) == pytest.approx(target, rel=1e-10)
    assert 14400 < k < 57600  # between lag = T (error = the hold's) and lag = T / 2 (none)
    with pytest.raises(ValueError, match="no stiffness"):
        tr.stiffness_for_error(1.0, W, target, "none", sample_dt=T, sample_at="start")


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(feedforward="acceleration"), "feedforward must be one of 'none', 'velocity'"),
        (
            dict(error=0.01, sample_dt=0.1, sample_at="start"),
            "no stiffness between m \\* omega\\*\\*2 = 1 and k_max",
        ),
        (
            dict(error=0.01, feedforward="velocity", sample_dt=0.1),
            "no stiffness between m \\* omega\\*\\*2 = 1 and k_max",
        ),
        (dict(error=0.0), "error must be > 0"),
        (dict(k_max=0.5), "k_max must be > m \\* omega\\*\\*2"),
        (dict(m=[1.0, 2.0]), "m must be a scalar"),
    ],
)
def test_stiffness_for_error_bad_input(kw, match):
    args = dict(m=1.0, omega=1.0, error=0.1)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        tr.stiffness_for_error(**args)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(omega=0.0), "omega must be > 0, got 0.0"),
        (dict(omega=-1.0), "omega must be > 0"),
        (dict(feedforward="full"), "feedforward must be one of 'none', 'velocity', 'acceleration'"),
        (dict(sample_dt=-0.1), "sample_dt must be >= 0"),
        (dict(omega=40.0, sample_dt=0.1), r"omega \* sample_dt must be < pi"),
        (dict(sample_at="middle"), "sample_at must be one of 'end', 'start'; got 'middle'"),
        (dict(m=0.0), "m must be > 0"),
    ],
)
def test_frequency_bad_input(kw, match):
    args = dict(m=1.0, k=1.0, b=1.0, omega=1.0)
    args.update(kw)
    for fn in (tr.frequency_response, tr.frequency_lag):
        with pytest.raises(ValueError, match=match):
            fn(**args)


# --------------------------------------------------------------------------------------------
# The measures
# --------------------------------------------------------------------------------------------


def _shifted(run, shifts):
    """The run with x replaced by the reference delayed by each shift (one column each)."""
    ref = run.reference
    x = np.stack([ref.position(np.clip(run.t - s, ref.start, ref.end)) for s in shifts], axis=1)
    return dataclasses.replace(run, x=x, x_ref=run.x_ref[:, None])


def test_lag_recovers_a_known_shift():
    run = tr.track(keyed(), 1.0, 100.0, 20.0, 0.001, 0.01, method="exact")
    shifts = np.array([-0.123, 0.0, 0.0456, 0.2])
    got = tr.lag(_shifted(run, shifts), max_lag=0.3)
    np.testing.assert_allclose(got, shifts, atol=1e-6)


def test_error_measures_against_numpy():
    run = tr.track(keyed(), 1.0, 100.0, 20.0, 0.001, 0.01, method="exact")
    err = run.x - keyed().position(run.t)
    span = run.t[-1] - run.t[0]
    assert tr.rms_error(run) == pytest.approx(
        np.sqrt(np.trapezoid(err**2, run.t) / span), rel=1e-12
    )
    assert tr.max_error(run) == pytest.approx(np.max(np.abs(err)), rel=1e-12)
    sel = (run.t >= 1.0) & (run.t <= 2.0)
    assert tr.rms_error(run, 1.0, 2.0) == pytest.approx(
        np.sqrt(np.trapezoid(err[sel] ** 2, run.t[sel]) / (run.t[sel][-1] - run.t[sel][0])),
        rel=1e-12,
    )
    assert tr.max_error(run, 1.0, 2.0) == pytest.approx(np.max(np.abs(err[sel])), rel=1e-12)
    assert tr.max_error(run) >= tr.rms_error(run) > 0


def test_measures_bad_input():
    run = tr.track(keyed(), 1.0, 100.0, 20.0, 0.001, 0.01)
    with pytest.raises(ValueError, match="tracking must be a pdlib.tracking.Tracking, got tuple"):
        tr.rms_error((run.t, run.x))
    with pytest.raises(ValueError, match=r"start and stop must lie within \[0.0, 3.0\] s"):
        tr.max_error(run, start=-1.0)
    with pytest.raises(ValueError, match="must hold at least 3 grid times"):
        tr.rms_error(run, start=2.0, stop=1.0)
    with pytest.raises(ValueError, match="max_lag must be > 0"):
        tr.lag(run, max_lag=0.0)
    with pytest.raises(ValueError, match="leaves no window"):
        tr.lag(run, max_lag=2.0)
    with pytest.raises(ValueError, match=r"start and stop must lie within \[0.5, 2.5\] s"):
        tr.lag(run, max_lag=0.5, start=0.1)
    with pytest.raises(ValueError, match="grid must be an integer >= 3"):
        tr.lag(run, grid=2)


def test_stiffness_sweep_is_track_and_measure_per_stiffness():
    ref, ks = swing(), np.array([40.0, 900.0])
    sweep = tr.stiffness_sweep(ref, 1.0, ks, 0.005, 0.02, max_lag=0.4, start=2.0, stop=6.0)
    np.testing.assert_allclose(sweep.b, pdlib.critical_damping(1.0, ks))
    for i, k in enumerate(ks):
        for mode in tr.FEEDFORWARD:
            run = tr.track(ref, 1.0, k, sweep.b[i], 0.005, 0.02, mode, method="exact")
            assert sweep.lag[mode][i] == pytest.approx(tr.lag(run, 0.4, 2.0, 6.0), abs=1e-9)
            assert sweep.rms[mode][i] == pytest.approx(tr.rms_error(run, 2.0, 6.0), rel=1e-10)
            assert sweep.max[mode][i] == pytest.approx(tr.max_error(run, 2.0, 6.0), rel=1e-10)
    with pytest.raises(ValueError, match="stiffnesses must be > 0"):
        tr.stiffness_sweep(ref, 1.0, [0.0, 1.0], 0.005, 0.02)
    with pytest.raises(ValueError, match="feedforward must be one of"):
        tr.stiffness_sweep(ref, 1.0, [1.0], 0.005, 0.02, feedforward=("none", "jerk"))


# --------------------------------------------------------------------------------------------
# track: bad input
# --------------------------------------------------------------------------------------------

GOOD = dict(m=1.0, k=100.0, b=20.0, dt=0.01, sample_dt=0.05)


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(sample_dt=0.005), r"sample_dt must be >= dt .*got sample_dt = 0.005, dt = 0.01"),
        (
            dict(sample_dt=0.025),
            r"sample_dt must be a whole number of steps dt; got "
            r"sample_dt / dt = 2.5",
        ),
        (
            dict(feedforward="full"),
            "feedforward must be one of 'none', 'velocity', 'acceleration'; got 'full'",
        ),
        (dict(feedforward=None), "feedforward must be one of"),
        (dict(method="verlet"), "method must be one of"),
        (dict(sample_at="middle"), "sample_at must be one of 'end', 'start'; got 'middle'"),
        (
            dict(sample_dt=5.0),
            r"the reference lasts 3.0 s, less than one sample interval "
            r"sample_dt = 5.0 s",
        ),
        (dict(k=0.0, feedforward="acceleration"), "k must be > 0 with feedforward='acceleration'"),
        (dict(m=0.0), "m must be > 0, got 0.0"),
        (dict(k=-1.0), "k must be >= 0, got -1.0"),
        (dict(b=np.nan), "b must be finite"),
        (dict(dt=0.0), "dt must be > 0, got 0.0"),
        (dict(dt=[0.01, 0.02]), "dt must be a scalar"),
        (dict(sample_dt=-1.0), "sample_dt must be > 0"),
        (
            dict(k=np.ones(2)),
            r"m, k, b \(shapes \(\), \(2,\), \(\)\) do not broadcast with the "
            r"reference's value shape \(3,\)",
        ),
        (dict(x0=np.nan), "x0 must be finite"),
    ],
)
def test_track_bad_input(change, match):
    ref = (
        tr.ReferenceMotion(KEYS_T, np.stack([KEYS_X] * 3, axis=1))
        if "k" in change and np.ndim(change["k"])
        else keyed()
    )
    args = dict(GOOD)
    args.update(change)
    with pytest.raises(ValueError, match=match):
        tr.track(ref, **args)


def test_track_needs_a_reference_motion():
    with pytest.raises(
        ValueError, match="reference must be a pdlib.tracking.ReferenceMotion, got ndarray"
    ):
        tr.track(KEYS_X, **GOOD)


def test_track_warns_when_the_integrator_is_unstable():
    with pytest.warns(RuntimeWarning, match="semi_implicit_euler is unstable"):
        tr.track(keyed(), 1.0, 1e6, 2e3, 0.01, 0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tr.track(keyed(), 1.0, 1e6, 2e3, 0.01, 0.05, method="exact")


def test_track_validates_each_argument_once(monkeypatch):
    """One call of track checks each of its arguments once, however deep the call goes.

    Every public helper of pdlib._validate is wrapped to record the argument it checks: its
    ``name`` argument, or m, k, b for ``particle``, dt for ``time_step``, steps for
    ``step_count``. A helper called by another helper is part of that one check and is not
    recorded again. The helpers without an argument name (``broadcast``, which checks that
    arguments fit together, ``unwrap`` and ``describe``, which shape results and messages)
    record nothing. ``reference`` has no helper: it is checked by its type (isinstance), so it
    must not appear in the record; ``method`` is checked by pdlib.steps.check_method, which
    uses ``one_of``.
    """
    ref = keyed()  # built before recording: the constructor checks times and values
    record = Counter()
    depth = [0]
    implied = {"particle": ("m", "k", "b"), "time_step": ("dt",), "step_count": ("steps",)}

    def recording(helper, fn):
        signature = inspect.signature(fn)

        def wrapper(*args, **kwargs):
            if depth[0] == 0:
                bound = signature.bind(*args, **kwargs).arguments
                record.update(implied.get(helper, (bound["name"],) if "name" in bound else ()))
            depth[0] += 1
            try:
                return fn(*args, **kwargs)
            finally:
                depth[0] -= 1

        return wrapper

    helpers = [
        name
        for name, fn in inspect.getmembers(_validate, inspect.isfunction)
        if not name.startswith("_") and fn.__module__ == _validate.__name__
    ]
    for name in (
        "real_array",
        "positive",
        "nonnegative",
        "time_step",
        "step_count",
        "one_of",
        "scalar",
        "particle",
    ):
        assert name in helpers
    for name in helpers:
        monkeypatch.setattr(_validate, name, recording(name, getattr(_validate, name)))

    run = tr.track(
        ref,
        m=1.5,
        k=300.0,
        b=20.0,
        dt=0.01,
        sample_dt=0.05,
        feedforward="velocity",
        method="exact",
        sample_at="start",
        x0=0.1,
        v0=-0.2,
    )
    arguments = [p for p in inspect.signature(tr.track).parameters if p != "reference"]
    assert record == Counter(arguments), record
    assert run.x.shape == (301,) and run.x[0] == 0.1 and run.v[0] == -0.2


# --------------------------------------------------------------------------------------------
# The figures draw what pdlib computes
# --------------------------------------------------------------------------------------------


def test_tracking_zoom_figure_draws_the_run():
    run = tr.track(keyed(), 1.0, 3600.0, 120.0, 0.001, 0.1, method="exact")
    fig = tracking_zoom_figure(run, zoom=(0.6, 1.0))
    top, pos, vel = fig.axes
    t, x = top.lines[2].get_data()
    np.testing.assert_allclose(t, run.t[::100])
    np.testing.assert_allclose(x, run.x[::100])
    t, x = pos.lines[-1].get_data()
    inside = (run.t >= 0.6) & (run.t <= 1.0)
    np.testing.assert_allclose(x, run.x[inside])
    np.testing.assert_allclose(vel.lines[-1].get_data()[1], run.v[inside])
    for ax in fig.axes:
        assert "(s)" in ax.get_xlabel() and ("(m)" in ax.get_ylabel() or "(m/s)" in ax.get_ylabel())
    plt.close(fig)
    with pytest.raises(ValueError, match="zoom must be"):
        tracking_zoom_figure(run, zoom=(1.0, 0.5))
    batch = tr.track(keyed(), 1.0, [100.0, 200.0], 20.0, 0.01, 0.05)
    with pytest.raises(ValueError, match="single scalar particle"):
        tracking_zoom_figure(batch)


def test_feedforward_figure_draws_the_sweep():
    ks = np.array([50.0, 500.0, 5000.0])
    sweep = tr.stiffness_sweep(swing(), 1.0, ks, 0.005, 0.02, max_lag=0.4, start=2.0, stop=6.0)
    fig = feedforward_figure(sweep, omega=np.pi)
    ax_lag, ax_err = fig.axes
    measured = {line.get_label(): line.get_data() for line in ax_lag.lines}
    for mode in tr.FEEDFORWARD:
        k, lag_ms = measured[f"{mode}: measured"]
        np.testing.assert_allclose(k, ks)
        np.testing.assert_allclose(lag_ms, 1e3 * sweep.lag[mode])
    errs = {line.get_label(): line.get_data()[1] for line in ax_err.lines}
    np.testing.assert_allclose(errs["velocity: measured"], sweep.rms["velocity"])
    assert "(ms)" in ax_lag.get_ylabel() and "(m)" in ax_err.get_ylabel()
    assert "(N/m)" in ax_err.get_xlabel()
    plt.close(fig)


# --------------------------------------------------------------------------------------------
# the lag behind a ramp, and the target that removes it
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("m, k, b", [(1.0, 4.0, 4.0), (2.0, 30.0, 3.0), (0.5, 10.0, 12.0)])
def test_ramp_lag_is_the_late_gap_of_an_exact_simulation(m, k, b):
    """Integrated exactly, the ramp held at the middle of each step: the gap tends to b c / k."""
    speed, dt = -1.7, 1e-3
    steps = int(round(40 * max(b / k, 2 * m / b, np.sqrt(m / k)) / dt))
    t_mid = (np.arange(steps) + 0.5) * dt
    run = pdlib.simulate(
        m, k, b, x0=0.3, v0=0.0, dt=dt, steps=steps, method="exact", x_d=speed * t_mid
    )
    gap = speed * run.t[-1] - run.x[-1]
    assert tr.ramp_lag(m, k, b, speed) == pytest.approx(gap, rel=1e-6)


def test_ramp_lag_against_sympy():
    t = sp.symbols("t", positive=True)
    x = sp.Function("x")
    for m, k, b, c in [(1, 4, 3, 2), (1, 4, 5, -1), (2, 9, sp.Rational(1, 2), 3)]:
        ode = sp.Eq(m * x(t).diff(t, 2) + b * x(t).diff(t) + k * (x(t) - c * t), 0)
        sol = sp.dsolve(ode, ics={x(0): 0, x(t).diff(t).subs(t, 0): 0}).rhs
        late = sp.limit(c * t - sol, t, sp.oo)
        assert float(late) == pytest.approx(
            tr.ramp_lag(float(m), float(k), float(b), float(c)), rel=1e-14
        )


def test_ramp_lag_is_the_low_frequency_lag_time_the_speed():
    m, k, b, speed = 1.3, 25.0, 4.0, 0.8
    slow = tr.frequency_lag(m, k, b, 1e-4, "none")
    assert tr.ramp_lag(m, k, b, speed) == pytest.approx(speed * slow, rel=1e-6)
    np.testing.assert_allclose(
        tr.ramp_lag(m, [1.0, 2.0], b, [[1.0], [-1.0]]), [[4.0, 2.0], [-4.0, -2.0]]
    )


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(k=0.0), "k must be > 0"),
        (dict(b=0.0), "b must be > 0"),
        (dict(m=-1.0), "m must be > 0"),
        (dict(speed=np.nan), "speed must be finite"),
    ],
)
def test_ramp_lag_bad_input(kw, match):
    args = dict(m=1.0, k=4.0, b=4.0, speed=1.0)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        tr.ramp_lag(**args)


def test_feedforward_target_applies_the_force_of_the_acceleration_law():
    """On the reference (x = r, v = r'), both laws push with m r'', the force keeping it there."""
    rng = np.random.default_rng(40)
    r, r_dot, r_ddot = rng.uniform(-2, 2, (3, 50))
    m, k, b = rng.uniform(0.2, 5, 50), rng.uniform(0.5, 300, 50), rng.uniform(0, 30, 50)
    folded = pdlib.model.pd_force(
        r, r_dot, tr.feedforward_target(r, r_dot, r_ddot, m, k, b), 0.0, k, b
    )
    law = pdlib.model.pd_force(r, r_dot, r + m * r_ddot / k, r_dot, k, b)  # track's "acceleration"
    np.testing.assert_allclose(folded, m * r_ddot, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(law, m * r_ddot, rtol=1e-12, atol=1e-12)


def test_feedforward_target_gives_the_trajectory_of_tracks_acceleration_law():
    """Fed the same held samples, the folded target and track's law are the same constant force."""
    m, k, b = 1.5, 400.0, 30.0
    ref = keyed()
    run = tr.track(
        ref, m, k, b, dt=0.001, sample_dt=0.01, feedforward="acceleration", method="exact"
    )
    samples = np.repeat(run.t_samples, run.n_sub)
    target = tr.feedforward_target(
        ref.position(samples), ref.velocity(samples), ref.acceleration(samples), m, k, b
    )
    np.testing.assert_allclose(k * target, k * run.x_d + b * run.v_d, rtol=1e-12, atol=1e-9)
    again = pdlib.simulate(
        m, k, b, run.x[0], run.v[0], run.dt, len(samples), method="exact", x_d=target
    )
    np.testing.assert_allclose(again.x, run.x, rtol=1e-9, atol=1e-11)


def test_feedforward_target_follows_the_reference_exactly():
    """solve_ivp with the continuous target stays on r(t) = sin(3t) + 0.4 t^2 from a start on it."""
    m, k, b = 0.8, 50.0, 2.0

    def r(t):
        return np.sin(3 * t) + 0.4 * t * t, 3 * np.cos(3 * t) + 0.8 * t, -9 * np.sin(3 * t) + 0.8

    def rhs(t, y):
        x_d = tr.feedforward_target(*r(t), m, k, b)
        return [y[1], (-k * (y[0] - x_d) - b * y[1]) / m]

    t = np.linspace(0.0, 5.0, 501)
    sol = solve_ivp(
        rhs, (0.0, 5.0), list(r(0.0)[:2]), t_eval=t, method="DOP853", rtol=1e-12, atol=1e-12
    )
    assert np.max(np.abs(sol.y[0] - r(t)[0])) < 1e-8
    lagging = solve_ivp(
        lambda s, y: [y[1], (-k * (y[0] - r(s)[0]) - b * y[1]) / m],
        (0.0, 5.0),
        list(r(0.0)[:2]),
        t_eval=t,
        rtol=1e-10,
        atol=1e-12,
    )
    assert np.max(np.abs(lagging.y[0] - r(t)[0])) > 1e-2  # without it the particle trails


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(k=0.0), "k must be > 0"),
        (dict(b=-1.0), "b must be >= 0"),
        (dict(r_dot=np.zeros(3)), "cannot be broadcast"),
        (dict(r="x"), "r must be a real number"),
    ],
)
def test_feedforward_target_bad_input(kw, match):
    args = dict(r=np.zeros(2), r_dot=np.ones(2), r_ddot=np.zeros(2), m=1.0, k=4.0, b=4.0)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        tr.feedforward_target(**args)
