"""pdlib.arm: the two-link arm's dynamics, its simulation and the three controllers.

The references here are written from the arm's kinematics alone (link positions and
velocities in the plane) and never from the Lagrangian: kinetic and potential energy summed
over the links, and Newton-Euler force and moment balances for the inverse dynamics. The
simulations are checked against scipy's solve_ivp and the computed-torque error against the
closed-form 1D solution of pdlib.analytic (itself checked against sympy's dsolve).
"""

import dataclasses
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline
from scipy.optimize import fsolve

import pdlib
from pdlib import arm as pa
from pdlib.arm.dynamics import _numeric
from pdlib.tracking import ReferenceMotion

# ------------------------------------------------------------------------------------------
# independent references: planar kinematics, energies and Newton-Euler
# ------------------------------------------------------------------------------------------


def _u(theta):
    return np.stack([np.cos(theta), np.sin(theta)], -1)


def _n(theta):
    return np.stack([-np.sin(theta), np.cos(theta)], -1)


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _geometry(arm):
    p = arm.parameters
    return p["c1"], p["c2"], p["I1"], p["I2"]


def kinematic_energy(arm, q, qd):
    """Kinetic and potential energy summed over the two links, from their motion in the plane."""
    c1, c2, i1, i2 = _geometry(arm)
    th1, th2 = q[..., 0], q[..., 0] + q[..., 1]
    w1, w2 = qd[..., 0], qd[..., 0] + qd[..., 1]
    v1 = c1 * w1[..., None] * _n(th1)
    v2 = arm.l1 * w1[..., None] * _n(th1) + c2 * w2[..., None] * _n(th2)
    kinetic = 0.5 * (
        arm.m1 * np.sum(v1**2, -1) + arm.m2 * np.sum(v2**2, -1) + i1 * w1**2 + i2 * w2**2
    )
    y1 = c1 * np.sin(th1)
    y2 = arm.l1 * np.sin(th1) + c2 * np.sin(th2)
    potential = arm.g * (arm.m1 * y1 + arm.m2 * y2)
    return kinetic, potential


def newton_euler(arm, q, qd, qdd):
    """Joint torques from the links' force and moment balances (no Lagrangian involved)."""
    c1, c2, i1, i2 = _geometry(arm)
    th1, th2 = q[..., 0], q[..., 0] + q[..., 1]
    w1, w2 = qd[..., 0], qd[..., 0] + qd[..., 1]
    a1, a2 = qdd[..., 0], qdd[..., 0] + qdd[..., 1]
    r_c1, r_e = c1 * _u(th1), arm.l1 * _u(th1)
    r_c2 = r_e + c2 * _u(th2)
    acc_e = arm.l1 * (a1[..., None] * _n(th1) - (w1**2)[..., None] * _u(th1))
    acc_c1 = c1 / arm.l1 * acc_e
    acc_c2 = acc_e + c2 * (a2[..., None] * _n(th2) - (w2**2)[..., None] * _u(th2))
    gravity = np.array([0.0, -arm.g])
    # lower link, moments about the elbow: the elbow motor alone turns it
    tau2 = i2 * a2 + _cross(r_c2 - r_e, arm.m2 * (acc_c2 - gravity))
    # both links, moments about the fixed shoulder: the elbow torques are internal
    tau1 = (
        i1 * a1
        + _cross(r_c1, arm.m1 * (acc_c1 - gravity))
        + i2 * a2
        + _cross(r_c2, arm.m2 * (acc_c2 - gravity))
    )
    return np.stack([tau1, tau2], -1)


def random_arms(seed, n=3):
    rng = np.random.default_rng(seed)
    arms = []
    for links in pa.LINKS:
        for g in (9.81, 0.0):
            for _ in range(n):
                m1, m2 = rng.uniform(0.3, 5.0, 2)
                l1, l2 = rng.uniform(0.1, 1.0, 2)
                arms.append(pa.TwoLinkArm(m1, m2, l1, l2, links=links, g=g))
    return arms


def random_states(rng, n):
    q = rng.uniform(-np.pi, np.pi, (n, 2))
    qd = rng.uniform(-5.0, 5.0, (n, 2))
    qdd = rng.uniform(-20.0, 20.0, (n, 2))
    return q, qd, qdd


ARMS = random_arms(seed=3)
ARM_IDS = [f"{a.links}-g{a.g:g}-{i}" for i, a in enumerate(ARMS)]
HUMAN = pa.TwoLinkArm(m1=2.0, m2=1.5, l1=0.3, l2=0.35, links="rod", g=9.81)


def ivp(arm, controller, q0, qd0, t_eval, rtol=1e-11, atol=1e-12):
    def rhs(t, s):
        q, qd = s[:2], s[2:]
        return np.concatenate(
            [qd, arm.forward_dynamics_unchecked(q, qd, controller(t, q, qd))]
        )  # M^-1 (tau - C qd - G)

    sol = solve_ivp(
        rhs,
        (t_eval[0], t_eval[-1]),
        np.r_[q0, qd0],
        t_eval=t_eval,
        method="DOP853",
        rtol=rtol,
        atol=atol,
    )
    assert sol.success
    return sol.y[:2].T, sol.y[2:].T


# ------------------------------------------------------------------------------------------
# the derivation
# ------------------------------------------------------------------------------------------


def test_derivation_is_cached_and_lambdified_once():
    first = pa.equations()
    assert pa.equations() is first
    assert _numeric() is _numeric()
    HUMAN.mass_matrix([0.1, 0.2])
    pa.TwoLinkArm(links="point").bias([0.1, 0.2], [0.3, 0.4])
    assert pa.equations.cache_info().misses == 1
    assert _numeric.cache_info().misses == 1


def test_symbolic_coriolis_matrix_reproduces_lagranges_velocity_terms():
    import sympy as sp

    eq = pa.equations()
    qd = sp.Matrix(eq.qd)
    assert sp.simplify(eq.coriolis_matrix * qd + eq.gravity - eq.bias) == sp.zeros(2, 1)
    assert sp.simplify(eq.mass_matrix - eq.mass_matrix.T) == sp.zeros(2, 2)


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_mass_matrix_is_symmetric_positive_definite(arm):
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, (500, 2))
    m = arm.mass_matrix(q)
    assert m.shape == (500, 2, 2)
    np.testing.assert_array_equal(m, np.swapaxes(m, -1, -2))
    assert np.all(np.linalg.eigvalsh(m) > 0)
    np.linalg.cholesky(m)  # raises if any is not positive definite
    # the joints are coupled: the off-diagonal entry vanishes only at isolated elbow angles
    assert np.count_nonzero(np.abs(m[:, 0, 1]) < 1e-9 * np.abs(m[:, 1, 1])) == 0


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_energies_match_the_links_kinematics(arm):
    rng = np.random.default_rng(1)
    q, qd, _ = random_states(rng, 300)
    kinetic, potential = kinematic_energy(arm, q, qd)
    m = arm.mass_matrix(q)
    np.testing.assert_allclose(
        0.5 * np.einsum("ni,nij,nj->n", qd, m, qd), kinetic, rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(arm.kinetic_energy(q, qd), kinetic, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(arm.potential_energy(q), potential, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(arm.energy(q, qd), kinetic + potential, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_gravity_torque_is_the_gradient_of_the_potential(arm):
    rng = np.random.default_rng(2)
    q = rng.uniform(-np.pi, np.pi, (200, 2))
    h = 1e-6
    grad = np.stack(
        [
            (
                kinematic_energy(arm, q + h * e, 0 * q)[1]
                - kinematic_energy(arm, q - h * e, 0 * q)[1]
            )
            / (2 * h)
            for e in np.eye(2)
        ],
        -1,
    )
    np.testing.assert_allclose(arm.gravity_torque(q), grad, rtol=1e-7, atol=1e-8 * (1 + arm.g))


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_inverse_dynamics_matches_newton_euler(arm):
    rng = np.random.default_rng(4)
    q, qd, qdd = random_states(rng, 300)
    expected = newton_euler(arm, q, qd, qdd)
    tau = arm.inverse_dynamics(q, qd, qdd)
    scale = 1.0 + np.abs(expected).max()
    np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(arm.forward_dynamics(q, qd, expected), qdd, rtol=1e-9, atol=1e-9)


def test_newton_euler_reference_rejects_a_wrong_model():
    """The reference is sharp enough to catch a plausible slip: the lower link's inertia dropped."""
    arm = pa.TwoLinkArm(m1=2.0, m2=1.5, l1=0.3, l2=0.35, links="rod")
    rng = np.random.default_rng(5)
    q, qd, qdd = random_states(rng, 50)
    point_like = dataclasses.replace(arm, links="point")  # same masses, all at the link ends
    assert (
        np.abs(point_like.inverse_dynamics(q, qd, qdd) - newton_euler(arm, q, qd, qdd)).max() > 1.0
    )


@pytest.mark.parametrize("arm", ARMS[:6], ids=ARM_IDS[:6])
def test_coriolis_matrix_factorisation(arm):
    rng = np.random.default_rng(6)
    q, qd, _ = random_states(rng, 100)
    c = arm.coriolis_matrix(q, qd)
    np.testing.assert_allclose(
        np.einsum("nij,nj->ni", c, qd) + arm.gravity_torque(q),
        arm.bias(q, qd),
        rtol=1e-12,
        atol=1e-12,
    )
    h = 1e-6
    m_dot = (arm.mass_matrix(q + h * qd) - arm.mass_matrix(q - h * qd)) / (2 * h)
    skew = m_dot - 2 * c
    np.testing.assert_allclose(
        skew, -np.swapaxes(skew, -1, -2), atol=1e-7 * (1 + np.abs(m_dot).max())
    )


def test_joint_positions_follow_the_links():
    q = np.array([[0.0, 0.0], [np.pi / 2, -np.pi / 2], [-np.pi / 2, 0.0]])
    pts = HUMAN.joint_positions(q)
    expected = np.array(
        [
            [[0, 0], [0.3, 0], [0.65, 0]],
            [[0, 0], [0, 0.3], [0.35, 0.3]],
            [[0, 0], [0, -0.3], [0, -0.65]],
        ]
    )
    np.testing.assert_allclose(pts, expected, atol=1e-15)


# ------------------------------------------------------------------------------------------
# simulation
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("arm", [ARMS[0], ARMS[6]], ids=[ARM_IDS[0], ARM_IDS[6]])
def test_free_arm_conserves_energy_to_integrator_accuracy(arm):
    rng = np.random.default_rng(7)
    q0 = rng.uniform(-np.pi, np.pi, (4, 2))
    qd0 = rng.uniform(-2.0, 2.0, (4, 2))
    kinetic0, potential0 = kinematic_energy(arm, q0, qd0)
    scale = kinetic0 + (arm.m1 + arm.m2) * arm.g * (arm.l1 + arm.l2) + 1e-300
    drifts = {}
    for dt in (2e-3, 1e-3):
        run = pa.simulate(arm, pa.no_torque, q0, qd0, dt, int(round(1.0 / dt)))
        kinetic, potential = kinematic_energy(arm, run.q, run.qd)
        drifts[dt] = np.max(np.abs(kinetic + potential - kinetic0 - potential0) / scale)
    assert drifts[1e-3] < 1e-7
    assert 10.0 < drifts[2e-3] / drifts[1e-3] < 40.0  # fourth order: halve the step, 1/16 the drift
    # semi-implicit Euler is symplectic: its energy error stays bounded and shrinks with the step
    run = pa.simulate(arm, pa.no_torque, q0, qd0, 1e-3, 1000, method="semi_implicit_euler")
    kinetic, potential = kinematic_energy(arm, run.q, run.qd)
    assert np.max(np.abs(kinetic + potential - kinetic0 - potential0) / scale) < 2e-2


def test_free_arm_matches_solve_ivp():
    rng = np.random.default_rng(8)
    q0, qd0 = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
    run = pa.simulate(HUMAN, pa.no_torque, q0, qd0, 1e-3, 800)
    q_ref, qd_ref = ivp(HUMAN, pa.no_torque, q0, qd0, run.t)
    np.testing.assert_allclose(run.q, q_ref, atol=1e-8)
    np.testing.assert_allclose(run.qd, qd_ref, atol=1e-6)


KEY_T = [0.0, 0.5, 1.0, 1.5]
KEY_Q = np.deg2rad([[-80, 20], [-20, 70], [30, 40], [0, 60]])


def _reference(kind):
    if kind == "spline":
        return CubicSpline(KEY_T, KEY_Q, bc_type="clamped")
    return ReferenceMotion(KEY_T, KEY_Q, bc_type="clamped")


def _gains(arm, q, omega=10.0):
    inertia = np.diag(arm.mass_matrix(q))
    kp = inertia * omega**2
    return kp, pdlib.critical_damping(inertia, kp)


@pytest.mark.parametrize("kind", ["spline", "motion"])
@pytest.mark.parametrize("law", ["pd", "pdg", "scaled", "ct"])
def test_controlled_arm_matches_solve_ivp(kind, law):
    ref = _reference(kind)
    kp, kd = _gains(HUMAN, KEY_Q[0])
    controller = {
        "pd": pa.independent_pd(ref, kp, kd),
        "pdg": pa.gravity_compensated_pd(HUMAN, ref, kp, kd),
        "scaled": pa.inertia_scaled_pd(HUMAN, ref, 10.0),
        "ct": pa.computed_torque(HUMAN, ref, 100.0, 20.0),
    }[law]
    q0, qd0 = KEY_Q[0] + np.deg2rad([10.0, -10.0]), np.array([0.5, 0.0])
    run = pa.simulate(HUMAN, controller, q0, qd0, 2e-3, 500)
    q_ref, qd_ref = ivp(HUMAN, controller, q0, qd0, run.t)
    np.testing.assert_allclose(run.q, q_ref, atol=5e-6)
    np.testing.assert_allclose(run.qd, qd_ref, atol=1e-4)
    for i in (0, 300, 500):
        np.testing.assert_allclose(run.tau[i], controller(run.t[i], run.q[i], run.qd[i]))


def test_convergence_orders_against_solve_ivp():
    ref = _reference("motion")
    kp, kd = _gains(HUMAN, KEY_Q[0])
    controller = pa.independent_pd(ref, kp, kd)
    q0, qd0 = KEY_Q[0], np.zeros(2)
    q_ref, _ = ivp(HUMAN, controller, q0, qd0, np.arange(501) * 2e-3)  # 1 s every 2 ms
    errors = {}
    for method in pa.ARM_METHODS:
        for dt, every in ((4e-3, 2), (2e-3, 1)):
            run = pa.simulate(HUMAN, controller, q0, qd0, dt, 1000 // every // 2, method=method)
            errors[method, dt] = np.abs(run.q - q_ref[::every]).max()

    def order(method):
        return np.log2(errors[method, 4e-3] / errors[method, 2e-3])

    assert 3.5 < order("rk4") < 4.5
    assert 0.8 < order("semi_implicit_euler") < 1.2


def test_batched_simulation_matches_single_runs():
    rng = np.random.default_rng(9)
    q0, qd0 = rng.uniform(-1, 1, (3, 2)), rng.uniform(-1, 1, (3, 2))
    ctrl = pa.computed_torque(HUMAN, _reference("motion"), 100.0, 20.0)
    batch = pa.simulate(HUMAN, ctrl, q0, qd0, 5e-3, 100)
    assert batch.q.shape == (101, 3, 2) and batch.tau.shape == (101, 3, 2)
    for i in range(3):
        one = pa.simulate(HUMAN, ctrl, q0[i], qd0[i], 5e-3, 100)
        np.testing.assert_allclose(batch.q[:, i], one.q, rtol=0, atol=1e-13)


def test_too_large_a_step_warns():
    kp, kd = _gains(HUMAN, KEY_Q[0], omega=60.0)
    with pytest.warns(RuntimeWarning, match="too large"):
        pa.simulate(HUMAN, pa.independent_pd(KEY_Q[0], kp, kd), KEY_Q[0] + 0.1, [0, 0], 0.05, 200)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pa.simulate(HUMAN, pa.independent_pd(KEY_Q[0], kp, kd), KEY_Q[0] + 0.1, [0, 0], 1e-3, 20)


# ------------------------------------------------------------------------------------------
# the controllers
# ------------------------------------------------------------------------------------------


def _one_d(t, e0, ed0, kp, kd):
    return np.stack([pdlib.response(t, e0[j], ed0[j], 1.0, kp[j], kd[j])[0] for j in range(2)], -1)


@pytest.mark.parametrize("arm", [HUMAN, ARMS[1], ARMS[8]], ids=["human", ARM_IDS[1], ARM_IDS[8]])
@pytest.mark.parametrize("zeta", [1.0, 0.3, 2.0])
def test_computed_torque_error_obeys_the_1d_equation(arm, zeta):
    """Exact model: each joint's error is the 1D solution with unit mass, whatever the regime."""
    ref = _reference("motion")
    omega = np.array([10.0, 14.0])
    kp, kd = omega**2, 2 * zeta * omega
    rng = np.random.default_rng(10)
    e0, ed0 = rng.uniform(-0.4, 0.4, 2), rng.uniform(-1.0, 1.0, 2)
    q0 = ref.position(0.0) - e0
    qd0 = ref.velocity(0.0) - ed0
    run = pa.simulate(arm, pa.computed_torque(arm, ref, kp, kd), q0, qd0, 1e-3, 1000)
    err = pa.tracking_error(ref, run.t, run.q)
    np.testing.assert_allclose(err, _one_d(run.t, e0, ed0, kp, kd), rtol=0, atol=1e-9)


def test_computed_torque_with_a_wrong_model_leaves_the_1d_curve():
    ref = _reference("motion")
    wrong = dataclasses.replace(HUMAN, m2=1.2 * HUMAN.m2)
    e0 = np.deg2rad([10.0, -15.0])
    kp, kd = np.full(2, 100.0), np.full(2, 20.0)
    run = pa.simulate(
        HUMAN,
        pa.computed_torque(wrong, ref, kp, kd),
        ref.position(0.0) - e0,
        np.zeros(2),
        2e-3,
        750,
    )
    err = pa.tracking_error(ref, run.t, run.q)
    assert np.abs(err - _one_d(run.t, e0, np.zeros(2), kp, kd)).max() > np.deg2rad(0.5)


def test_independent_pd_sags_to_the_static_equilibrium():
    pose = np.deg2rad([10.0, 40.0])
    kp, kd = _gains(HUMAN, pose)
    run = pa.simulate(HUMAN, pa.independent_pd(pose, kp, kd), pose, [0, 0], 2e-3, 1500)
    rest = fsolve(
        lambda q: kp * (pose - q) - newton_euler(HUMAN, q, 0 * q, 0 * q), pose, xtol=1e-13
    )
    np.testing.assert_allclose(run.q[-1], rest, atol=1e-5)
    assert np.all(pose - rest > np.deg2rad(10.0))  # both joints droop by more than 10 degrees
    start = pose + np.deg2rad([-15.0, -20.0])  # released off the pose, so it has to get there
    held = pa.simulate(
        HUMAN, pa.gravity_compensated_pd(HUMAN, pose, kp, kd), start, [0, 0], 2e-3, 1500
    )
    off = np.abs(held.q - pose).max(axis=1)
    assert off[0] > np.deg2rad(15.0)
    assert np.all(off[1000:] < 1e-4)  # within 1e-4 rad after 2 s, and it stays there
    assert off[-1] < 1e-6 and np.abs(held.qd[-1]).max() < 1e-5


def test_independent_joints_disturb_each_other_and_computed_torque_decouples_them():
    flat = dataclasses.replace(HUMAN, g=0.0)
    swing = ReferenceMotion(
        [0.0, 0.5, 1.0], np.deg2rad([[-30, 60], [40, 60], [-30, 60]]), bc_type="clamped"
    )
    q0 = swing.position(0.0)
    kp, kd = _gains(flat, q0)
    pd = pa.simulate(flat, pa.independent_pd(swing, kp, kd), q0, [0, 0], 2e-3, 500)
    ct = pa.simulate(flat, pa.computed_torque(flat, swing, 100.0, 20.0), q0, [0, 0], 2e-3, 500)
    assert np.abs(pa.tracking_error(swing, pd.t, pd.q)[:, 1]).max() > np.deg2rad(5.0)
    assert np.abs(pa.tracking_error(swing, ct.t, ct.q)).max() < 1e-9


def test_controller_formulas():
    q, qd = np.array([0.3, -0.2]), np.array([0.5, 1.0])
    ref = _reference("motion")
    t = 0.7
    q_d, qd_d, qdd_d = ref.position(t), ref.velocity(t), ref.acceleration(t)
    kp, kd = np.array([30.0, 5.0]), np.array([4.0, 1.0])
    np.testing.assert_allclose(
        pa.independent_pd(ref, kp, kd)(t, q, qd), kp * (q_d - q) + kd * (qd_d - qd)
    )
    np.testing.assert_allclose(
        pa.gravity_compensated_pd(HUMAN, ref, kp, kd)(t, q, qd),
        kp * (q_d - q) + kd * (qd_d - qd) + newton_euler(HUMAN, q, 0 * q, 0 * q),
    )
    accel = qdd_d + kp * (q_d - q) + kd * (qd_d - qd)
    np.testing.assert_allclose(
        pa.computed_torque(HUMAN, ref, kp, kd)(t, q, qd),
        newton_euler(HUMAN, q, qd, accel),
        atol=1e-12,
    )


def test_references_agree():
    spline, motion = _reference("spline"), _reference("motion")
    t = np.linspace(0.0, 1.5, 31)
    for a, b in zip(pa.as_reference(spline)(t), pa.as_reference(motion)(t)):
        np.testing.assert_allclose(a, b, atol=1e-12)
    q, qd, qdd = pa.as_reference([0.1, 0.2])(t)
    assert q.shape == qd.shape == qdd.shape == (31, 2)
    assert np.all(q == [0.1, 0.2]) and np.all(qd == 0) and np.all(qdd == 0)


# ------------------------------------------------------------------------------------------
# bad input
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"m1": 0.0}, "m1 must be > 0"),
        ({"l2": -1.0}, "l2 must be > 0"),
        ({"g": -9.81}, "g must be >= 0"),
        ({"m2": [1.0, 2.0]}, "m2 must be a scalar"),
        ({"l1": np.nan}, "l1 must be finite"),
        ({"links": "beam"}, "links must be one of rod, point"),
    ],
)
def test_bad_arm_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        pa.TwoLinkArm(**kwargs)


def test_bad_states_and_torques():
    with pytest.raises(ValueError, match="q must have a last axis of length 2"):
        HUMAN.mass_matrix([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="q must have a last axis of length 2"):
        HUMAN.gravity_torque(0.1)
    with pytest.raises(ValueError, match="qd must be finite"):
        HUMAN.bias([0.1, 0.2], [np.inf, 0.0])
    with pytest.raises(ValueError, match="tau must be a real number"):
        HUMAN.forward_dynamics([0.1, 0.2], [0.0, 0.0], ["a", "b"])


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        ((HUMAN, pa.no_torque, [0, 0], [0, 0], 0.0, 10), {}, "dt must be > 0"),
        ((HUMAN, pa.no_torque, [0, 0], [0, 0], [0.1, 0.2], 10), {}, "dt must be a scalar"),
        ((HUMAN, pa.no_torque, [0, 0], [0, 0], 0.01, 0), {}, "steps must be >= 1"),
        ((HUMAN, pa.no_torque, [0, 0], [0, 0], 0.01, 2.5), {}, "steps must be an integer"),
        ((HUMAN, pa.no_torque, [0, 0], [0, 0], 0.01, True), {}, "steps must be an integer"),
        (
            (HUMAN, pa.no_torque, [0, 0], [0, 0], 0.01, 10),
            {"method": "euler"},
            "method must be one of",
        ),
        ((HUMAN, pa.no_torque, [0, 0, 0], [0, 0], 0.01, 10), {}, "q0 must have a last axis"),
        ((HUMAN, pa.no_torque, [0, np.nan], [0, 0], 0.01, 10), {}, "q0 must be finite"),
        (
            (HUMAN, pa.no_torque, np.zeros((3, 2)), np.zeros((2, 2)), 0.01, 10),
            {},
            "cannot be broadcast",
        ),
        (("arm", pa.no_torque, [0, 0], [0, 0], 0.01, 10), {}, "arm must be a TwoLinkArm"),
        ((HUMAN, "pd", [0, 0], [0, 0], 0.01, 10), {}, "controller must be callable"),
        (
            (HUMAN, lambda t, q, qd: 0.0, [0, 0], [0, 0], 0.01, 10),
            {},
            "controller must return torques",
        ),
    ],
)
def test_bad_simulate_arguments(args, kwargs, message):
    with pytest.raises(ValueError, match=message):
        pa.simulate(*args, **kwargs)


def test_bad_controller_arguments():
    with pytest.raises(ValueError, match="kp must be >= 0"):
        pa.independent_pd([0, 0], -1.0, 1.0)
    with pytest.raises(ValueError, match=r"kd must be a scalar or one gain per joint"):
        pa.independent_pd([0, 0], 1.0, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="model must be a TwoLinkArm"):
        pa.computed_torque("arm", [0, 0], 1.0, 1.0)
    with pytest.raises(ValueError, match="model must be a TwoLinkArm"):
        pa.gravity_compensated_pd(None, [0, 0], 1.0, 1.0)
    with pytest.raises(ValueError, match="must give 2 joint angles"):
        pa.independent_pd(ReferenceMotion([0, 1], [0, 1]), 1.0, 1.0)
    with pytest.raises(ValueError, match="must give 2 joint angles"):
        pa.independent_pd(CubicSpline([0, 1], [[0, 1, 2], [1, 2, 3]]), 1.0, 1.0)
    with pytest.raises(ValueError, match="plain callable"):
        pa.independent_pd(lambda t: np.zeros(2), 1.0, 1.0)
    with pytest.raises(ValueError, match="reference must have a last axis of length 2"):
        pa.independent_pd([0.0, 1.0, 2.0], 1.0, 1.0)
    with pytest.raises(ValueError, match="one row per time"):
        pa.tracking_error([0, 0], [0.0, 1.0], np.zeros((3, 2)))


# ------------------------------------------------------------------------------------------
# figures
# ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tracked_runs():
    ref = _reference("motion")
    kp, kd = _gains(HUMAN, KEY_Q[0])
    q0 = KEY_Q[0] + np.deg2rad([10.0, -10.0])
    laws = {
        "independent PD": pa.independent_pd(ref, kp, kd),
        "PD + gravity": pa.gravity_compensated_pd(HUMAN, ref, kp, kd),
        "computed torque": pa.computed_torque(HUMAN, ref, 100.0, 20.0),
    }
    return ref, {name: pa.simulate(HUMAN, law, q0, [0, 0], 5e-3, 300) for name, law in laws.items()}


def test_tracking_error_figure_draws_the_errors(tracked_runs):
    from pdlib.figures.arm import CONTROLLER_COLORS, tracking_error_figure

    ref, runs = tracked_runs
    t = runs["computed torque"].t
    predicted = np.stack([np.exp(-t), np.exp(-2 * t)], -1)
    fig = tracking_error_figure(runs, ref, predicted=predicted)
    assert len(fig.axes) == 2
    for j, ax in enumerate(fig.axes):
        for line, (name, run) in zip(ax.lines, runs.items()):
            x, y = line.get_data()
            np.testing.assert_allclose(y, np.rad2deg(pa.tracking_error(ref, run.t, run.q)[:, j]))
            assert line.get_color() == CONTROLLER_COLORS[name]
        dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
        np.testing.assert_allclose(dashed[0].get_data()[1], np.rad2deg(predicted[:, j]))
        assert "(deg)" in ax.get_ylabel()
    assert "(s)" in fig.axes[-1].get_xlabel()
    with pytest.raises(ValueError, match="predicted must have shape"):
        tracking_error_figure(runs, ref, predicted=predicted[:-1])
    with pytest.raises(ValueError, match="must be an ArmTrajectory"):
        tracking_error_figure({"x": np.zeros(3)}, ref)


def test_arm_poses_figure_draws_the_simulated_poses(tracked_runs):
    from pdlib.figures.arm import arm_poses_figure

    ref, runs = tracked_runs
    times = [0.0, 0.5, 1.5]
    fig = arm_poses_figure(HUMAN, runs, ref, times)
    assert len(fig.axes) == 3
    for ax, run in zip(fig.axes, runs.values()):
        solid = [ln for ln in ax.lines if ln.get_linestyle() == "-"]
        dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
        assert len(solid) == len(dashed) == len(times)
        for line, dline, when in zip(solid, dashed, times):
            i = int(round(when / 5e-3))
            np.testing.assert_allclose(
                np.stack(line.get_data(), -1), HUMAN.joint_positions(run.q[i])
            )
            np.testing.assert_allclose(
                np.stack(dline.get_data(), -1), HUMAN.joint_positions(ref.position(run.t[i]))
            )
        assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"


def test_animation_frames_and_offline_html(tracked_runs):
    import base64
    import io
    import re

    from PIL import Image

    from pdlib.figures.arm import animation_html, arm_animation

    ref, runs = tracked_runs
    anim = arm_animation(HUMAN, runs, ref, frames=12)
    idx = np.rint(np.linspace(0, 300, 12)).astype(int)
    anim._draw_frame(5)
    arms = [ln for ln in anim._fig.axes[0].lines if ln.get_label() in runs]
    for line, run in zip(arms, runs.values()):
        np.testing.assert_allclose(
            np.stack(line.get_data(), -1), HUMAN.joint_positions(run.q[idx[5]])
        )
    html = animation_html(anim)
    frames = re.findall(r'data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
    assert len(frames) == 12
    for data in frames[:3]:
        image = Image.open(io.BytesIO(base64.b64decode(data)))
        assert image.mode == "P" and len(image.getcolors()) <= 6 * 3 + 8
    assert not re.search(r"https?://", html)  # nothing is fetched from the network
    assert 'class="fa' not in html
    assert len(html) < 80_000  # 12 small palette frames and the player
    with pytest.raises(ValueError, match="frames must be an integer >= 2"):
        arm_animation(HUMAN, runs, ref, frames=1)
    with pytest.raises(ValueError, match="colors must be a sequence of matplotlib colours"):
        animation_html(anim, colors=["not a colour"])


def test_forward_dynamics_broadcasts_a_batch_of_torques_over_one_pose():
    rng = np.random.default_rng(11)
    q, qd, tau = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-5, 5, (4, 2))
    batch = HUMAN.forward_dynamics(q, qd, tau)
    assert batch.shape == (4, 2)
    for row, t in zip(batch, tau):
        np.testing.assert_allclose(row, HUMAN.forward_dynamics(q, qd, t), rtol=1e-14, atol=1e-13)
        np.testing.assert_allclose(HUMAN.inverse_dynamics(q, qd, row), t, rtol=1e-12, atol=1e-12)


def test_the_public_kernels_agree_with_the_validated_methods():
    q, qd, tau = np.array([0.4, -0.3]), np.array([1.0, 2.0]), np.array([0.5, -1.5])
    np.testing.assert_array_equal(HUMAN.mass_matrix_unchecked(q), HUMAN.mass_matrix(q))
    np.testing.assert_array_equal(HUMAN.gravity_torque_unchecked(q), HUMAN.gravity_torque(q))
    np.testing.assert_array_equal(
        HUMAN.forward_dynamics_unchecked(q, qd, tau), HUMAN.forward_dynamics(q, qd, tau)
    )
    np.testing.assert_array_equal(
        HUMAN.inverse_dynamics_unchecked(q, qd, tau), HUMAN.inverse_dynamics(q, qd, tau)
    )


def test_inertia_scaled_gains_give_the_particle_its_frequency_and_damping_ratio():
    rng = np.random.default_rng(12)
    inertia, zeta, omega = rng.uniform(0.01, 5, 30), rng.uniform(0, 3, 30), rng.uniform(0.5, 40, 30)
    k, b = pa.inertia_scaled_gains(inertia, zeta, omega)
    np.testing.assert_allclose(pdlib.natural_frequency(inertia, k), omega, rtol=1e-14)
    np.testing.assert_allclose(pdlib.damping_ratio(inertia, k, b), zeta, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(b, 2 * zeta * omega * inertia, rtol=1e-14)
    one = pa.inertia_scaled_gains(2.0, 0.5, 3.0)
    assert one == (18.0, 6.0) and all(isinstance(g, float) for g in one)
    with pytest.raises(ValueError, match="inertia must be > 0"):
        pa.inertia_scaled_gains(0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="omega must be > 0"):
        pa.inertia_scaled_gains(1.0, 1.0, 0.0)


def test_joint_gains_are_the_inertia_scaled_gains_of_the_diagonal_inertias():
    q = np.array([0.3, -1.1])
    inertia = np.diagonal(HUMAN.mass_matrix(q))
    for omega, zeta in ((4.0, 1.0), (np.array([3.0, 6.0]), np.array([0.7, 1.2]))):
        kp, kd = pa.joint_gains(HUMAN, q, omega, zeta)
        k, b = pa.inertia_scaled_gains(inertia, zeta, omega)
        np.testing.assert_array_equal(kp, k)
        np.testing.assert_array_equal(kd, b)
        np.testing.assert_array_equal(
            kd, zeta * pdlib.critical_damping(inertia, inertia * omega**2)
        )


# ------------------------------------------------------------------------------------------
# inertia-scaled gains
# ------------------------------------------------------------------------------------------


def distal_inertias(arm, q):
    """Each joint's moment of inertia of the links beyond it, the joints further out locked.

    Written from the links' geometry (parallel-axis theorem), and cross-checked against the
    diagonal of the mass matrix that Newton-Euler gives for unit joint accelerations.
    """
    c1, c2, i1, i2 = _geometry(arm)
    r_c2 = arm.l1 * _u(q[..., 0]) + c2 * _u(q[..., 0] + q[..., 1])
    shoulder = i1 + arm.m1 * c1**2 + i2 + arm.m2 * np.sum(r_c2**2, -1)
    elbow = np.broadcast_to(i2 + arm.m2 * c2**2, shoulder.shape)
    zero = np.zeros_like(q)
    columns = [
        newton_euler(arm, q, zero, np.eye(2)[j] + zero) - newton_euler(arm, q, zero, zero)
        for j in range(2)
    ]
    np.testing.assert_allclose(
        np.stack([columns[0][..., 0], columns[1][..., 1]], -1),
        np.stack([shoulder, elbow], -1),
        rtol=1e-12,
    )
    return np.stack([shoulder, elbow], -1)


@pytest.mark.parametrize("arm", ARMS, ids=ARM_IDS)
def test_inertia_scaled_pd_gives_every_joint_its_ratio_and_frequency_in_every_pose(arm):
    """Gains probed from the torques: k_i = omega^2 I_i(q), b_i = 2 zeta omega I_i(q)."""
    rng = np.random.default_rng(13)
    omega, zeta = np.array([6.0, 9.0]), np.array([1.0, 0.6])
    offset, rate = np.array([0.1, -0.2]), np.array([0.3, 0.5])
    for q in rng.uniform(-np.pi, np.pi, (5, 2)):
        kp = pa.inertia_scaled_pd(arm, q + offset, omega, zeta)(0.0, q, np.zeros(2)) / offset
        kd = pa.inertia_scaled_pd(arm, q, omega, zeta)(0.0, q, -rate) / rate
        inertia = distal_inertias(arm, q)
        np.testing.assert_allclose(kp, omega**2 * inertia, rtol=1e-12)
        np.testing.assert_allclose(pdlib.damping_ratio(inertia, kp, kd), zeta, rtol=1e-12)
        np.testing.assert_allclose(pdlib.natural_frequency(inertia, kp), omega, rtol=1e-12)


def test_inertia_scaled_pd_tracks_the_1d_curve_where_the_joints_decouple():
    """Small shoulder steps of the weightless arm with the elbow where M_12 = 0."""
    flat = dataclasses.replace(HUMAN, g=0.0)
    c2, i2 = HUMAN.parameters["c2"], HUMAN.parameters["I2"]
    elbow = np.arccos(-(i2 + HUMAN.m2 * c2**2) / (HUMAN.m2 * c2 * HUMAN.l1))  # M_12 = 0
    assert np.isclose(newton_euler(flat, np.array([0.0, elbow]), np.zeros(2), np.eye(2)[1])[0], 0.0)
    pose, step = np.array([0.3, elbow]), 1e-3
    kp, kd = _gains(flat, [0.3, 0.0])  # tuned for the straight arm
    curve = pdlib.response(np.arange(501) * 2e-3, step, 0.0, 1.0, 100.0, 20.0)[0]
    deviation = {}
    for name, law in (
        ("scaled", pa.inertia_scaled_pd(flat, pose, 10.0)),
        ("fixed", pa.independent_pd(pose, kp, kd)),
    ):
        run = pa.simulate(flat, law, pose - [step, 0.0], [0.0, 0.0], 2e-3, 500)
        deviation[name] = np.abs(pose[0] - run.q[:, 0] - curve).max() / step
    assert deviation["scaled"] < 1e-4 and deviation["fixed"] > 0.05


def test_joint_gains_of_a_batch_of_poses_are_the_gains_of_each_pose():
    q = np.random.default_rng(14).uniform(-np.pi, np.pi, (4, 3, 2))
    kp, kd = pa.joint_gains(HUMAN, q, 7.0, [1.0, 0.5])
    assert kp.shape == kd.shape == (4, 3, 2)
    for idx in np.ndindex(4, 3):
        one = pa.joint_gains(HUMAN, q[idx], 7.0, [1.0, 0.5])
        np.testing.assert_array_equal(kp[idx], one[0])
        np.testing.assert_array_equal(kd[idx], one[1])
    batch = pa.simulate(
        HUMAN, pa.inertia_scaled_pd(HUMAN, KEY_Q[0], 7.0), q[0], np.zeros((3, 2)), 5e-3, 20
    )
    for i in range(3):
        one = pa.simulate(
            HUMAN, pa.inertia_scaled_pd(HUMAN, KEY_Q[0], 7.0), q[0, i], [0, 0], 5e-3, 20
        )
        np.testing.assert_allclose(batch.q[:, i], one.q, rtol=0, atol=1e-13)


def test_bad_inertia_scaled_pd_arguments():
    with pytest.raises(ValueError, match="model must be a TwoLinkArm"):
        pa.inertia_scaled_pd("arm", [0, 0], 10.0)
    with pytest.raises(ValueError, match="omega must be > 0"):
        pa.inertia_scaled_pd(HUMAN, [0, 0], 0.0)
    with pytest.raises(ValueError, match="zeta must be >= 0"):
        pa.inertia_scaled_pd(HUMAN, [0, 0], 10.0, zeta=-0.5)
    with pytest.raises(ValueError, match="omega must be a scalar or one value per joint"):
        pa.inertia_scaled_pd(HUMAN, [0, 0], [10.0, 10.0, 10.0])
    with pytest.raises(ValueError, match="plain callable"):
        pa.inertia_scaled_pd(HUMAN, lambda t: np.zeros(2), 10.0)
    with pytest.raises(ValueError, match="q must have a last axis of length 2"):
        pa.joint_gains(HUMAN, [0.0, 0.0, 0.0], 10.0)
