"""pdlib.pendulum: computed torque turns the pendulum's angle error into the 1D PD particle."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pdlib
from pdlib.arm import pendulum


def test_computed_torque_gives_the_particle_error_dynamics():
    m, length, g, kp, kd = 1.5, 0.8, 9.81, 40.0, 9.0
    def q_ref(t):
        return 0.6 * np.sin(1.3 * t)

    def qd_ref(t):
        return 0.6 * 1.3 * np.cos(1.3 * t)

    def qdd_ref(t):
        return -0.6 * 1.3**2 * np.sin(1.3 * t)

    def rhs(t, y):
        q, qd = y
        tau = pendulum.computed_torque(q, qd, q_ref(t), qd_ref(t), qdd_ref(t), kp, kd, m, length, g)
        return [qd, (tau - m * g * length * np.sin(q)) / (m * length * length)]

    q0, qd0 = 1.0, -0.5
    t = np.linspace(0, 3, 61)
    sol = solve_ivp(rhs, (0, 3), [q0, qd0], t_eval=t, method="DOP853", rtol=1e-11, atol=1e-12)
    e = q_ref(t) - sol.y[0]
    e_expected, _ = pdlib.response(t, q_ref(0) - q0, qd_ref(0) - qd0, 1.0, kp, kd)
    np.testing.assert_allclose(e, e_expected, atol=1e-8)


def test_inverse_dynamics_holds_still():
    assert pendulum.inverse_dynamics(np.pi / 2, 0.0, 2.0, 0.5, 9.81) == pytest.approx(
        2.0 * 9.81 * 0.5
    )
    assert pendulum.inverse_dynamics(0.0, 0.0, 2.0, 0.5, 9.81) == 0.0


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(m=0.0), "m must be > 0"),
        (dict(length=-1.0), "length must be > 0"),
        (dict(kp=-1.0), "kp must be >= 0"),
        (dict(q=np.nan), "q must be finite"),
    ],
)
def test_bad_input(kw, match):
    args = dict(
        q=0.1, qd=0.0, q_ref=0.0, qd_ref=0.0, qdd_ref=0.0, kp=1.0, kd=1.0, m=1.0, length=1.0, g=9.81
    )
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        pendulum.computed_torque(**args)


def test_the_pendulum_law_lives_beside_the_arms_own():
    assert pendulum.computed_torque is not pdlib.arm.computed_torque
    assert pdlib.arm.pendulum is pendulum
    tau = pendulum.computed_torque(0.3, 0.0, 0.5, 0.0, 0.0, 25.0, 10.0, 1.0, 1.0, 9.81)
    assert type(tau) is float
    batch = pendulum.computed_torque(
        np.array([0.3, 0.4]), 0.0, 0.5, 0.0, 0.0, 25.0, 10.0, 1.0, 1.0, 9.81
    )
    assert batch.shape == (2,) and batch[0] == tau


def test_rest_angle_is_where_the_spring_carries_the_weight():
    """Against brentq on the torque balance, element by element, and a damped PD run (solve_ivp)."""
    from scipy.optimize import brentq

    rng = np.random.default_rng(9)
    m, length = rng.uniform(0.2, 5.0, 40), rng.uniform(0.2, 2.0, 40)
    kp = m * 9.81 * length * rng.uniform(1.05, 20.0, 40)
    q_ref = rng.uniform(-3.1, 3.1, 40)
    q = pendulum.rest_angle(q_ref, kp, m, length, 9.81)
    for i in range(40):

        def net(a):
            return kp[i] * (q_ref[i] - a) - m[i] * 9.81 * length[i] * np.sin(a)

        expected = brentq(net, -10.0, 10.0, xtol=1e-15)
        assert q[i] == pytest.approx(expected, abs=1e-12)
    assert np.all(
        np.abs(q) <= np.abs(q_ref) + 1e-15
    )  # short of the reference, towards hanging down

    m1, l1, kp1, kd1, ref = 1.5, 0.8, 60.0, 12.0, 2.0

    def rhs(t, y):
        return [
            y[1],
            (kp1 * (ref - y[0]) - kd1 * y[1] - m1 * 9.81 * l1 * np.sin(y[0])) / (m1 * l1 * l1),
        ]

    sol = solve_ivp(rhs, (0, 30), [ref, 0.0], method="DOP853", rtol=1e-11, atol=1e-12)
    assert sol.y[0, -1] == pytest.approx(pendulum.rest_angle(ref, kp1, m1, l1, 9.81), abs=1e-8)


def test_rest_angle_edges_and_bad_input():
    assert pendulum.rest_angle(1.2, 5.0, 1.0, 1.0, 0.0) == 1.2  # no gravity: no sag
    assert pendulum.rest_angle(0.0, 50.0, 1.0, 1.0, 9.81) == 0.0  # hanging straight down
    assert type(pendulum.rest_angle(1.0, 50.0, 1.0, 1.0, 9.81)) is float
    assert pendulum.rest_angle(np.zeros((2, 3)), 50.0, 1.0, 1.0, 9.81).shape == (2, 3)
    with pytest.raises(ValueError, match=r"kp must be > m g l .* got kp = 5.0 with m g l = 9.81"):
        pendulum.rest_angle(1.0, 5.0, 1.0, 1.0, 9.81)
    with pytest.raises(ValueError, match="g must be >= 0"):
        pendulum.rest_angle(1.0, 5.0, 1.0, 1.0, -9.81)
