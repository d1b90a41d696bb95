"""The checks of ``exercises/06_discrete_simulation_exercises.ipynb``.

The notebook is on discrete simulation: one semi-implicit Euler step and the stable steps and
stiffnesses.

Its exercises and checked questions, in the notebook's order, registered in
:mod:`pdlib.checks.registry` when this module is imported.
"""

from __future__ import annotations

import math

from ... import model, stability, steps
from ..engine import CLOSE_RTOL, Exercise, Mistake, case
from ..questions import Hint, Question
from ..registry import register
from ._common import cases_mk

#: The exercise notebook these checks belong to (its stem).
NOTEBOOK = "06_discrete_simulation_exercises"


def _ref_semi_implicit_step(x, v, dt, m, k, b, x_d):
    xn, vn = steps.semi_implicit_euler_step(x, v, dt, m, k, b, x_d, 0.0)
    return float(xn), float(vn)


def _cases_semi_implicit_step(rng):
    out = [
        case(x=0.7, v=-0.4, dt=0.05, m=2.0, k=10.0, b=0.5, x_d=1.5),
        case(x=1.0, v=0.0, dt=0.1, m=1.0, k=4.0, b=1.0, x_d=0.0),
        case(x=0.0, v=1.0, dt=0.05, m=2.0, k=10.0, b=0.5, x_d=1.0),
    ]
    for _ in range(12):
        out.append(
            case(
                x=float(rng.uniform(-2, 2)),
                v=float(rng.uniform(-2, 2)),
                dt=float(rng.uniform(0.001, 0.1)),
                m=float(rng.uniform(0.2, 5)),
                k=float(rng.uniform(0.5, 100)),
                b=float(rng.uniform(0.1, 10)),
                x_d=float(rng.uniform(-2, 2)),
            )
        )
    return out


def _implicit_damping_step(x, v, dt, m, k, b, x_d):
    """The damper solved implicitly, the spring explicitly: not this exercise's method."""
    v_new = (v + dt * (-k * (x - x_d)) / m) / (1.0 + dt * b / m)
    return x + dt * v_new, v_new


semi_implicit_euler_step = register(
    Exercise(
        "semi_implicit_euler_step",
        ("x", "v", "dt", "m", "k", "b", "x_d"),
        _ref_semi_implicit_step,
        _cases_semi_implicit_step,
        "pair",
        rtol=1e-12,
        atol=1e-14,
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.steps.semi_implicit_euler_step",
            "pdlib.steps.update_coefficients",
            "pdlib.integrators.simulate",
            "pdlib.integrators.simulate_unchecked",
        ),
        answer="the new state (x_new, v_new)",
        mistakes=[
            Mistake(
                "explicit Euler",
                lambda x, v, dt, m, k, b, x_d: (x + dt * v, v + dt * (-k * (x - x_d) - b * v) / m),
                "that is explicit Euler: you moved the position with the old velocity. "
                "Semi-implicit Euler updates the velocity first and moves the position with the "
                "new velocity.",
            ),
            Mistake(
                "position first",
                lambda x, v, dt, m, k, b, x_d: (
                    x + dt * v,
                    v + dt * (-k * (x + dt * v - x_d) - b * v) / m,
                ),
                "you moved the position first and computed the force at the new position. This "
                "exercise's method computes the force at the old state, updates the velocity, then "
                "moves the position with the new velocity.",
            ),
            Mistake(
                "no mass",
                lambda x, v, dt, m, k, b, x_d: _ref_semi_implicit_step(x, v, dt, 1.0, k, b, x_d),
                "the acceleration is force divided by mass: a = (-k (x - x_d) - b v) / m.",
            ),
            Mistake(
                "swapped return",
                lambda x, v, dt, m, k, b, x_d: _ref_semi_implicit_step(x, v, dt, m, k, b, x_d)[
                    ::-1
                ],
                "you returned (v_new, x_new); return the position first: (x_new, v_new).",
            ),
            Mistake(
                "implicit damping",
                _implicit_damping_step,
                "you treated the damper implicitly, v_new = (v - dt k (x - x_d) / m) / (1 + dt b / "
                "m), with the damping force taken at the new velocity (as stable PD does). "
                "Semi-implicit Euler takes the whole force, spring and damper, at the old state: "
                "v_new = v + dt (-k (x - x_d) - b v) / m, then x_new = x + dt v_new.",
            ),
        ],
    )
)


explicit_euler_energy = register(
    Question(
        "explicit_euler_energy",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c", "d"),
        key="bdd8b52754fc3717181363751382ae35f116b12efc325da61a596e8fa4980838",
        feedback={
            "3cff4ff31a02d236bdaeb4c0806e32940d732faf3048d185cc0eca67866a20b1":
                "The other way around: explicit Euler, which moves the position with the old "
                "velocity, gains energy at every step; semi-implicit Euler keeps it bounded while "
                "dt omega < 2.",
            "e5321f6f552a9021115211498ec615a872173a0672a5fc15481d8d13288dd508":
                "Neither method damps an undamped spring: explicit Euler's energy grows by the "
                "factor 1 + (dt omega)^2 every step, and semi-implicit Euler's stays within a band "
                "around its start (its step has determinant 1: it preserves area in phase space).",
            "f9cc612c96ad877db73cb41a4b58dc27471f5ee1e96f977ead5353254d7a8ca2":
                "The order of the two updates matters: explicit Euler moves the position with the "
                "old velocity, and each of its steps multiplies omega^2 x^2 + v^2 by exactly 1 + "
                "(dt omega)^2, so its energy grows without bound.",
        },
    )
)


def _ref_max_stable_dt(m, k):
    return float(
        stability.stability_limit("semi_implicit_euler", 0.0) / model.natural_frequency(m, k)
    )


max_stable_dt = register(
    Exercise(
        "max_stable_dt",
        ("m", "k"),
        _ref_max_stable_dt,
        lambda rng: cases_mk(rng),
        "float",
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.stability.stability_limit",
            "pdlib.stability.max_stiffness",
            "pdlib.stability.is_stable",
        ),
        answer="the largest stable step (in s)",
        mistakes=[
            Mistake(
                "inverted",
                lambda m, k: 2 * math.sqrt(k / m),
                "your value has units 1/s: the limit is dt * omega < 2 with omega = sqrt(k/m), "
                "so dt < 2 sqrt(m/k).",
            ),
            Mistake(
                "no factor 2",
                lambda m, k: math.sqrt(m / k),
                "off by a factor 2: the undamped semi-implicit Euler map is stable while "
                "dt sqrt(k/m) < 2 (its trace 2 - (dt omega)^2 must stay above -2).",
            ),
            Mistake(
                "RK4 limit",
                lambda m, k: 2 * math.sqrt(2) * math.sqrt(m / k),
                "2 sqrt(2) / omega is RK4's limit, not semi-implicit Euler's, which is 2 / omega.",
            ),
            Mistake(
                "explicit Euler",
                lambda m, k: 0.0,
                "explicit Euler has no stable step for an undamped spring, but semi-implicit Euler "
                "does: dt < 2 / omega.",
            ),
            Mistake(
                "one step short",
                lambda m, k: 0.99 * _ref_max_stable_dt(m, k),
                "your step lies just below the limit (by less than 5 %): a scan over time steps "
                "that returns the last step still stable stops one step short of it, and a finer "
                "grid only moves it closer. The limit is where the update matrix's eigenvalues "
                "leave the unit circle: solve for it, dt = 2 sqrt(m/k).",
                band=(-0.05, -CLOSE_RTOL),
            ),
            Mistake(
                "one step long",
                lambda m, k: 1.01 * _ref_max_stable_dt(m, k),
                "your step lies just above the limit (by less than 5 %): a scan over time steps "
                "that returns the first unstable step, or counts one step too many, lands one step "
                "past it. The limit is where the update matrix's eigenvalues leave the unit "
                "circle: solve for it, dt = 2 sqrt(m/k).",
                band=(CLOSE_RTOL, 0.05),
            ),
        ],
    )
)


def _stiffest_at_60hz() -> float:
    """The stiffest k/m semi-implicit Euler steps stably at 60 Hz without damping (1/s^2)."""
    return float(stability.max_stiffness("semi_implicit_euler", 0.0, 1.0 / 60.0))


stiffest_at_60hz = register(
    Question(
        "stiffest_at_60hz",
        "number",
        NOTEBOOK,
        reference=_stiffest_at_60hz,
        rtol=0.001,
        atol=0.0,
        unit="1/s^2",
        hints=(
            Hint(
                120.0,
                "that is the largest natural frequency omega_0 = sqrt(k/m) (rad/s); the stiffness "
                "per unit mass is its square.",
            ),
            Hint(3600.0, "that is (1/dt)^2: the limit is dt omega_0 < 2, so k/m < (2/dt)^2."),
            Hint(28800.0, "(2 sqrt(2) / dt)^2 is RK4's limit, not semi-implicit Euler's."),
            Hint(
                0.0,
                "explicit Euler has no stable step for an undamped spring; semi-implicit Euler "
                "does, dt omega_0 < 2.",
            ),
        ),
    )
)


damping_and_step = register(
    Question(
        "damping_and_step",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c"),
        key="c836d443c07a0aaca733a352a0d7c56e33f048b245de185c9d2e5f4f12759039",
        feedback={
            "1dc0f3d16846a1dd3753638feedea42f079c419a89da1a1e386455c5d8bfd125":
                "That is the continuous system's intuition: damping stabilises the ODE. But the "
                "damper of semi-implicit Euler is explicit, computed from the old velocity, and it "
                "adds to the step's overshoot: at a fixed damping ratio the stable step gets "
                "shorter, and so the stiffest stable spring gets softer.",
            "5717633bcd974c88fcb5c9e98047bd8fecc6652713c502d2a93854de7374327c":
                "The limit depends on the damping ratio too, not on k/m alone: with zeta > 0 the "
                "stable step of semi-implicit Euler is shorter than the undamped 2 / omega_0 (the "
                "next exercise finds by how much).",
        },
    )
)


def _ref_semi_implicit_max_dt(m, k, b):
    return float(stability.max_time_step("semi_implicit_euler", m, k, b))


def _omega_zeta(m, k, b):
    return math.sqrt(k / m), b / (2.0 * math.sqrt(k * m))


def _cases_semi_implicit_max_dt(rng):
    out = [
        case(m=2.0, k=18.0, b=3.0),  # generic: zeta = 0.25
        case(m=1.0, k=1.0, b=2.0),  # critical: 2 (sqrt(2) - 1)
        case(m=2.0, k=8.0, b=16.0),  # zeta = 2: a quarter of the undamped limit
        case(m=0.5, k=50.0, b=1.0),  # zeta = 0.1
        case(m=1.0, k=4.0, b=0.0),  # undamped: 2 / omega_0
        case(m=3.0, k=300.0, b=150.0),
    ]  # zeta = 2.5
    for _ in range(12):
        m, k = float(rng.uniform(0.2, 5)), float(rng.uniform(0.5, 500))
        zeta = float(rng.uniform(0.05, 5.0))
        out.append(case(m=m, k=k, b=zeta * 2.0 * math.sqrt(k * m)))
    return out


def _undamped(m, k, b):
    return 2.0 / _omega_zeta(m, k, b)[0]


def _explicit(m, k, b):
    return float(stability.max_time_step("explicit_euler", m, k, b))


def _flipped(m, k, b):
    omega, zeta = _omega_zeta(m, k, b)
    return 2.0 * (math.sqrt(zeta * zeta + 1.0) + zeta) / omega


semi_implicit_max_dt = register(
    Exercise(
        "semi_implicit_max_dt",
        ("m", "k", "b"),
        _ref_semi_implicit_max_dt,
        _cases_semi_implicit_max_dt,
        "float",
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.stability.max_time_step",
            "pdlib.stability.stability_limit",
            "pdlib.stability.max_stiffness",
            "pdlib.stability.numeric_limit",
            "pdlib.stability.is_stable",
            "pdlib.stability.is_stable_unchecked",
        ),
        answer="the largest stable step (in s)",
        mistakes=[
            Mistake(
                "undamped limit",
                _undamped,
                "2 / omega_0 is the limit of the undamped spring. Damping does not widen "
                "semi-implicit Euler's stable range, it shrinks it: with u = dt omega_0 an "
                "eigenvalue of the update matrix reaches -1 where u^2 + 4 zeta u - 4 = 0, so "
                "dt < 2 (sqrt(zeta^2 + 1) - zeta) / omega_0.",
            ),
            Mistake(
                "explicit Euler",
                _explicit,
                "that is explicit Euler's limit (2 zeta / omega_0 up to critical damping), for "
                "which damping is what makes any step stable. Semi-implicit Euler moves the "
                "position with the new velocity: stable without damping up to 2 / omega_0, and "
                "damping lowers that to 2 (sqrt(zeta^2 + 1) - zeta) / omega_0.",
            ),
            Mistake(
                "sign of zeta",
                _flipped,
                "your limit grows with damping: 2 (sqrt(zeta^2 + 1) + zeta) / omega_0 is the "
                "other root of u^2 + 4 zeta u - 4 = 0 with its sign flipped. The stable steps "
                "run up to the positive root, u = 2 (sqrt(zeta^2 + 1) - zeta), which falls as "
                "zeta grows.",
            ),
        ],
    )
)


def _ref_stable_pd_max_stiffness(m, b, dt):
    return float(stability.stable_pd_max_stiffness(m, b, dt))


def _cases_stable_pd_max_stiffness(rng):
    out = [
        case(m=2.0, b=5.0, dt=1 / 60),  # generic
        case(m=1.0, b=10.0, dt=1 / 60),  # the chapter's 60 Hz run
        case(m=2.0, b=0.5, dt=0.01),
        case(m=0.1, b=40.0, dt=1 / 60),  # b dt > 2 m: semi-implicit Euler has no stable k
        case(m=1.0, b=0.0, dt=0.1),  # undamped: k < 4 m / (3 dt^2)
        case(m=3.0, b=200.0, dt=1 / 30),
    ]
    for _ in range(12):
        out.append(
            case(
                m=float(rng.uniform(0.1, 10.0)),
                b=float(rng.uniform(0.0, 100.0)),
                dt=float(1.0 / rng.uniform(20.0, 480.0)),
            )
        )
    return out


stable_pd_max_stiffness = register(
    Exercise(
        "stable_pd_max_stiffness",
        ("m", "b", "dt"),
        _ref_stable_pd_max_stiffness,
        _cases_stable_pd_max_stiffness,
        "float",
        rtol=1e-9,
        atol=1e-12,
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.stability.stable_pd_max_stiffness",
            "pdlib.stability.max_stiffness",
            "pdlib.stability.stability_limit",
            "pdlib.stability.max_time_step",
            "pdlib.stability.numeric_limit",
            "pdlib.stability.is_stable",
            "pdlib.stability.is_stable_unchecked",
        ),
        allow_infinity=True,
        answer="the largest stable stiffness (in N/m, or math.inf)",
        mistakes=[
            Mistake(
                "unconditionally stable",
                lambda m, b, dt: math.inf,
                "you returned inf: stable PD is not unconditionally stable. With the damping gain "
                "b fixed, one step has 1 + tr M + det M = (4 m + 2 b dt - 3 k dt^2) / (m + b dt), "
                "which turns negative (an eigenvalue passes -1) once k > (4 m + 2 b dt) / (3 "
                "dt^2). Only a damping gain growing like 1.5 k dt keeps every stiffness stable.",
            ),
            Mistake(
                "semi-implicit Euler",
                lambda m, b, dt: (4.0 * m - 2.0 * b * dt) / dt**2,
                "that is semi-implicit Euler's limit at this damping gain, (4 m - 2 b dt) / dt^2, "
                "which falls as b grows. Stable PD puts the spring at the predicted position "
                "x + dt v and solves the damper implicitly; its step has "
                "1 + tr M + det M = (4 m + 2 b dt - 3 k dt^2) / (m + b dt), so damping raises its "
                "limit: k < (4 m + 2 b dt) / (3 dt^2).",
            ),
            Mistake(
                "explicit position update",
                lambda m, b, dt: (4.0 * m + 2.0 * b * dt) / dt**2,
                "your limit is three times too large: k < (b + 2 m / dt) / (0.5 dt) is the bound "
                "b > 0.5 k dt - 2 m / dt of stable PD followed by an explicit position update "
                "(the old velocity). pdlib's stable PD moves the position with the new velocity, "
                "which gives b > 1.5 k dt - 2 m / dt, so k < (4 m + 2 b dt) / (3 dt^2).",
            ),
            Mistake(
                "damping ignored",
                lambda m, b, dt: 4.0 * m / (3.0 * dt**2),
                "4 m / (3 dt^2) is the limit without damping (h omega < 2 / sqrt(3)). With the "
                "damping gain b the limit grows: k < (4 m + 2 b dt) / (3 dt^2).",
            ),
        ],
    )
)
