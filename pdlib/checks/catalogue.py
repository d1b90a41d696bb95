"""The catalogue of exercises: each one's signature, reference, cases, tolerance and known mistakes.

References are pdlib's own functions, so checks, chapters and tests agree. Cases are fixed
values plus seeded random ones, the same on every run.
"""

from __future__ import annotations

import math

import numpy as np

from .. import analytic, bvp, model, settling, stability, steps
from ..arm import pendulum
from .engine import Case, Exercise, Mistake


def _case(**kw):
    return Case(kw)


def _critical_b(m, k):
    return model.critical_damping(m, k)


def _ref_regime(m, k, b):
    return model.regime(m, k, b)


#: Relative distances from critical damping in the fixed cases: each one is three times or more
#: inside or outside the rule (relative :data:`pdlib.model.CRITICAL_RTOL` = 1e-9) and the looser
#: rules of the catalogued mistakes (1e-7, 1e-6; 3e-7 lies between them), never on a boundary.
_NEAR_CRITICAL = (1e-12, -3e-11, 1e-10, -1e-10, 1e-8, -1e-8, 3e-7, -3e-7, 1e-5, -1e-5)


def _regime_within(rtol):
    """A regime rule that counts b as critical within relative ``rtol`` of 2 sqrt(k m)."""
    def regime(m, k, b):
        bc = 2 * math.sqrt(k * m)
        if abs(b - bc) <= rtol * bc:
            return "critical"
        return "overdamped" if b > bc else "underdamped"
    return regime


def _looser_rule_hint(band, times):
    return (f"you count b as critical when it is within relative {band} of 2 sqrt(k m), a band "
            f"{times} times wider than the rule: b is critical only when "
            f"|b - 2 sqrt(k m)| <= 1e-9 * 2 sqrt(k m) (relative 1e-9, pdlib.model.CRITICAL_RTOL). "
            f"Damping relative 1e-8 away from 2 sqrt(k m) is already over- or underdamped.")


def _cases_regime(rng):
    out = []
    for m, k in [(1.0, 4.0), (2.5, 10.0), (0.3, 50.0)]:
        bc = 2 * math.sqrt(k * m)
        for scale in (0.0, 0.4, 1.0, *(1.0 + d for d in _NEAR_CRITICAL), 1.5, 4.0):
            out.append(_case(m=m, k=k, b=scale * bc))
    for _ in range(12):
        m, k = rng.uniform(0.1, 5.0), rng.uniform(0.1, 100.0)
        out.append(_case(m=float(m), k=float(k), b=float(rng.uniform(0, 3) * 2 * math.sqrt(k * m))))
    return out


def _ref_critical_damping(m, k):
    return _critical_b(m, k)


def _cases_mk(rng, n=15):
    out = [_case(m=1.0, k=1.0), _case(m=2.0, k=8.0), _case(m=0.5, k=3.0)]
    out += [_case(m=float(rng.uniform(0.1, 10)), k=float(rng.uniform(0.1, 500))) for _ in range(n)]
    return out


def _ref_critical_position(t, x0, v0, m, k):
    return np.asarray(analytic.response(t, x0, v0, m, k, _critical_b(m, k))[0], dtype=float)


def _cases_critical_position(rng):
    out = [_case(t=np.linspace(0.0, 5.0, 11), x0=1.0, v0=0.0, m=1.0, k=4.0),
           _case(t=np.linspace(0.0, 3.0, 7), x0=0.0, v0=2.0, m=2.0, k=2.0),
           _case(t=np.array([0.5]), x0=-1.5, v0=4.0, m=1.0, k=9.0)]
    for _ in range(8):
        n = int(rng.integers(3, 30))
        out.append(_case(t=np.sort(rng.uniform(0, 4, n)), x0=float(rng.uniform(-2, 2)),
                         v0=float(rng.uniform(-3, 3)), m=float(rng.uniform(0.2, 5)),
                         k=float(rng.uniform(0.5, 60))))
    return out


def _ref_time_to_within(eps, x0, m, k):
    return float(settling.time_to_within(eps, x0, 0.0, m, k, _critical_b(m, k)))


def _cases_time_to_within(rng):
    out = [_case(eps=0.01, x0=1.0, m=1.0, k=1.0), _case(eps=0.05, x0=1.0, m=1.0, k=4.0),
           _case(eps=0.001, x0=2.0, m=3.0, k=12.0)]
    for _ in range(10):
        x0 = float(rng.uniform(0.1, 5))
        out.append(_case(eps=float(x0 * 10 ** rng.uniform(-6, -0.2)), x0=x0,
                         m=float(rng.uniform(0.2, 5)), k=float(rng.uniform(0.5, 100))))
    return out


def _ref_steady_state(m, k, b, x_d, v_d):
    return float(model.steady_state(m, k, b, x_d, v_d))


def _cases_steady_state(rng):
    out = [_case(m=1.0, k=4.0, b=4.0, x_d=0.0, v_d=-1.0), _case(m=2.0, k=8.0, b=1.0, x_d=0.5, v_d=0.0),
           _case(m=3.0, k=2.0, b=5.0, x_d=-1.0, v_d=2.0)]
    for _ in range(10):
        out.append(_case(m=float(rng.uniform(0.2, 5)), k=float(rng.uniform(0.5, 50)),
                         b=float(rng.uniform(0.1, 20)), x_d=float(rng.uniform(-2, 2)),
                         v_d=float(rng.uniform(-3, 3))))
    return out


def _ref_pd_force(x, v, x_d, v_d, k, b):
    return float(model.pd_force(x, v, x_d, v_d, k, b))


def _cases_pd_force(rng):
    out = [_case(x=1.0, v=0.0, x_d=0.0, v_d=-1.0, k=4.0, b=2.0),
           _case(x=0.0, v=1.0, x_d=2.0, v_d=0.5, k=10.0, b=3.0)]
    for _ in range(12):
        x, v, xd, vd = (float(a) for a in rng.uniform(-2, 2, 4))
        out.append(_case(x=x, v=v, x_d=xd, v_d=vd, k=float(rng.uniform(0.5, 100)),
                         b=float(rng.uniform(0.1, 20))))
    return out


def _ref_arrival_stiffness(x0, v0, T, eps, m):
    return float(bvp.arrival_gains(x0, v0, 0.0, T, eps, m)[0])


def _cases_arrival_stiffness(rng):
    out = [_case(x0=1.0, v0=0.0, T=1.0, eps=0.01, m=1.0), _case(x0=2.0, v0=-1.0, T=0.5, eps=0.05, m=2.0),
           _case(x0=1.0, v0=-1.5, T=1.0, eps=0.1, m=1.0), _case(x0=0.5, v0=1.0, T=2.0, eps=0.02, m=0.5)]
    while len(out) < 14:
        x0 = float(rng.uniform(0.2, 3))
        T = float(rng.uniform(0.2, 3))
        v0 = float(rng.uniform(-1.5, 1.5) * x0 / T)
        eps = float(x0 * 10 ** rng.uniform(-4, -0.5))
        case = _case(x0=x0, v0=v0, T=T, eps=eps, m=float(rng.uniform(0.2, 5)))
        try:
            case.call(_ref_arrival_stiffness)
        except ValueError:
            continue
        out.append(case)
    return out


def _ref_semi_implicit_step(x, v, dt, m, k, b, x_d):
    xn, vn = steps.semi_implicit_euler_step(x, v, dt, m, k, b, x_d, 0.0)
    return float(xn), float(vn)


def _cases_semi_implicit_step(rng):
    out = [_case(x=1.0, v=0.0, dt=0.1, m=1.0, k=4.0, b=1.0, x_d=0.0),
           _case(x=0.0, v=1.0, dt=0.05, m=2.0, k=10.0, b=0.5, x_d=1.0)]
    for _ in range(12):
        out.append(_case(x=float(rng.uniform(-2, 2)), v=float(rng.uniform(-2, 2)),
                         dt=float(rng.uniform(0.001, 0.1)), m=float(rng.uniform(0.2, 5)),
                         k=float(rng.uniform(0.5, 100)), b=float(rng.uniform(0.1, 10)),
                         x_d=float(rng.uniform(-2, 2))))
    return out


def _implicit_damping_step(x, v, dt, m, k, b, x_d):
    """The damper solved implicitly, the spring explicitly: not this exercise's method."""
    v_new = (v + dt * (-k * (x - x_d)) / m) / (1.0 + dt * b / m)
    return x + dt * v_new, v_new


def _ref_max_stable_dt(m, k):
    return float(stability.stability_limit("semi_implicit_euler", 0.0) / model.natural_frequency(m, k))


def _ref_computed_torque(q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g):
    return float(pendulum.computed_torque(q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g))


def _cases_computed_torque(rng):
    out = [_case(q=0.3, qd=0.0, q_ref=0.5, qd_ref=0.0, qdd_ref=0.0, kp=25.0, kd=10.0, m=1.0, l=1.0, g=9.81),
           _case(q=1.2, qd=-0.5, q_ref=1.0, qd_ref=0.4, qdd_ref=2.0, kp=100.0, kd=20.0, m=2.0, l=0.5, g=9.81)]
    for _ in range(12):
        q, qd, qr, qdr, qddr = (float(a) for a in rng.uniform(-2, 2, 5))
        out.append(_case(q=q, qd=qd, q_ref=qr, qd_ref=qdr, qdd_ref=qddr, kp=float(rng.uniform(1, 200)),
                         kd=float(rng.uniform(1, 30)), m=float(rng.uniform(0.2, 5)),
                         l=float(rng.uniform(0.1, 2)), g=9.81))
    return out


def _lambert_w(z, branch):
    from scipy.special import lambertw

    return float(np.real(lambertw(z, branch)))


CATALOGUE: dict[str, Exercise] = {}


def _register(ex: Exercise) -> Exercise:
    CATALOGUE[ex.name] = ex
    return ex


damping_regime = _register(Exercise(
    "damping_regime", ("m", "k", "b"), _ref_regime, _cases_regime, "str", choices=model.REGIMES,
    notebook="01_spring_mass_exercises",
    forbidden=("pdlib.model.regime",),
    mistakes=[
        Mistake("no factor 2", lambda m, k, b: _ref_regime(m, k, 2 * b),
                "you seem to compare b with sqrt(k m). Critical damping is b = 2 sqrt(k m): the "
                "discriminant of m s^2 + b s + k is b^2 - 4 k m."),
        Mistake("exact equality", lambda m, k, b: (
            "critical" if b == 2 * math.sqrt(k * m) else ("overdamped" if b > 2 * math.sqrt(k * m) else "underdamped")),
                "the answer differs only for gains within a hair of critical damping. Floating-point "
                "b and 2 sqrt(k m) rarely compare equal: count b as critical when it is within "
                "relative 1e-9 of 2 sqrt(k m)."),
        Mistake("labels swapped", lambda m, k, b: {"overdamped": "underdamped", "underdamped": "overdamped",
                                                  "critical": "critical"}[_ref_regime(m, k, b)],
                "overdamped and underdamped are swapped. More damping than critical (b > 2 sqrt(k m)) "
                "is overdamped: it creeps back without oscillating."),
        Mistake("k/m instead of k m", lambda m, k, b: _ref_regime(1.0, k / m, b),
                "you seem to use 2 sqrt(k/m), which is twice the natural frequency (units 1/s). "
                "Damping b has units kg/s: critical damping is 2 sqrt(k m)."),
        Mistake("looser rule 1e-7", _regime_within(1e-7), _looser_rule_hint("about 1e-7", "100")),
        Mistake("looser rule 1e-6", _regime_within(1e-6), _looser_rule_hint("1e-6 or more", "1000 or more")),
    ],
))

critical_damping = _register(Exercise(
    "critical_damping", ("m", "k"), _ref_critical_damping, lambda rng: _cases_mk(rng), "float",
    notebook="01_spring_mass_exercises",
    forbidden=("pdlib.model.critical_damping", "pdlib.model.critical_damping_unchecked"),
    mistakes=[
        Mistake("no factor 2", lambda m, k: math.sqrt(k * m),
                "your value is half the critical damping: b_c = 2 sqrt(k m), from the zero of the "
                "discriminant b^2 - 4 k m."),
        Mistake("k/m", lambda m, k: 2 * math.sqrt(k / m),
                "2 sqrt(k/m) is twice the natural frequency (units 1/s), not a damping (units kg/s). "
                "Check the units: b_c = 2 sqrt(k m)."),
        Mistake("no root", lambda m, k: 2 * k * m,
                "you dropped the square root: b_c^2 = 4 k m, so b_c = 2 sqrt(k m)."),
    ],
))

critically_damped_position = _register(Exercise(
    "critically_damped_position", ("t", "x0", "v0", "m", "k"), _ref_critical_position,
    _cases_critical_position, "array", notebook="01_spring_mass_exercises",
    forbidden=("pdlib.analytic.response", "pdlib.analytic.response_unchecked",
               "pdlib.analytic.flow", "pdlib.integrators.simulate",
               "pdlib.integrators.simulate_unchecked"),
    mistakes=[
        Mistake("g = k/m", lambda t, x0, v0, m, k: np.exp(-(k / m) * t) * (x0 + (v0 + x0 * k / m) * t),
                "you used g = k/m. The decay rate of the critically damped particle is g = sqrt(k/m)."),
        Mistake("missing g x0", lambda t, x0, v0, m, k: np.exp(-math.sqrt(k / m) * t) * (x0 + v0 * t),
                "the coefficient of t is v0 + g x0, not v0 alone: without the g x0 term the "
                "initial velocity comes out wrong (check x'(0) = v0)."),
        Mistake("growing exponential", lambda t, x0, v0, m, k: np.exp(math.sqrt(k / m) * t) * (x0 + (v0 - x0 * math.sqrt(k / m)) * t),
                "your solution grows: the repeated root of m s^2 + 2 sqrt(k m) s + k is s = -sqrt(k/m), "
                "a decaying exponential."),
        Mistake("underdamped formula", lambda t, x0, v0, m, k: x0 * np.exp(-math.sqrt(k / m) * t) * np.cos(math.sqrt(k / m) * t),
                "that is an oscillation; at critical damping the frequency sqrt(k/m - g^2) is zero "
                "and the solution is e^{-g t} (x0 + (v0 + g x0) t)."),
    ],
))

time_to_within = _register(Exercise(
    "time_to_within", ("eps", "x0", "m", "k"), _ref_time_to_within, _cases_time_to_within, "float",
    rtol=1e-7, atol=1e-10, notebook="03_end_condition_exercises", lambert_w=True,
    forbidden=("pdlib.settling.time_to_within",),
    mistakes=[
        Mistake("W0 branch", lambda eps, x0, m, k: (-1 - _lambert_w(-eps / (math.e * x0), 0)) / math.sqrt(k / m),
                "you took the principal branch W_0 of the Lambert W function. Its root is not the "
                "arrival time (it is negative); the settling time comes from the lower branch W_{-1}."),
        Mistake("pure exponential", lambda eps, x0, m, k: math.log(x0 / eps) / math.sqrt(k / m),
                "you solved x0 e^{-g t} = eps, ignoring the (1 + g t) factor of the critically damped "
                "solution: the particle is slower than a pure exponential. Solve "
                "x0 e^{-g t} (1 + g t) = eps (Lambert W, or a root finder)."),
        Mistake("g = k/m", lambda eps, x0, m, k: (-1 - _lambert_w(-eps / (math.e * x0), -1)) / (k / m),
                "your time corresponds to g = k/m. The critically damped decay rate is g = sqrt(k/m)."),
    ],
))

steady_state = _register(Exercise(
    "steady_state", ("m", "k", "b", "x_d", "v_d"), _ref_steady_state, _cases_steady_state, "float",
    notebook="05_desired_velocity_exercises",
    forbidden=("pdlib.model.steady_state",),
    mistakes=[
        Mistake("paper's typo b/m", lambda m, k, b, x_d, v_d: x_d + b * v_d / m,
                "your answer is x_d + (b/m) v_d: that is the paper's typo; check the units. "
                "b v_d / m is an acceleration, not a length; at rest the spring force k (x - x_d) "
                "balances b v_d, so the offset is (b/k) v_d."),
        Mistake("ignores v_d", lambda m, k, b, x_d, v_d: x_d,
                "you returned x_d, as if the desired-velocity term had no effect. At rest x' = 0, so "
                "the damper still pushes with b (0 - v_d): the resting point moves by (b/k) v_d "
                "(Misconception III)."),
        Mistake("sign", lambda m, k, b, x_d, v_d: x_d - b * v_d / k,
                "the offset has the wrong sign. At rest -b v_d + k (x - x_d) = 0, so "
                "x = x_d + (b/k) v_d: the particle rests ahead of the target, in the direction of v_d."),
        Mistake("final velocity", lambda m, k, b, x_d, v_d: v_d,
                "you returned v_d, but the question is where the particle rests. v_d is not its "
                "final velocity (that is 0); it only shifts the resting position."),
    ],
))

pd_force = _register(Exercise(
    "pd_force", ("x", "v", "x_d", "v_d", "k", "b"), _ref_pd_force, _cases_pd_force, "float",
    notebook="05_desired_velocity_exercises",
    forbidden=("pdlib.model.pd_force", "pdlib.model.pd_force_unchecked"),
    mistakes=[
        Mistake("ignores v_d", lambda x, v, x_d, v_d, k, b: k * (x_d - x) - b * v,
                "your force ignores the desired velocity: the damper acts on the velocity error, "
                "b (v_d - v)."),
        Mistake("spring sign", lambda x, v, x_d, v_d, k, b: k * (x - x_d) + b * (v_d - v),
                "the spring pushes the wrong way: it must pull the particle towards x_d, "
                "k (x_d - x)."),
        Mistake("damper sign", lambda x, v, x_d, v_d, k, b: k * (x_d - x) + b * (v - v_d),
                "the damper has the wrong sign: it must oppose the velocity error, b (v_d - v)."),
        Mistake("per unit mass", lambda x, v, x_d, v_d, k, b: k * (x_d - x) * b,
                "the spring and damper terms are added, not multiplied: k (x_d - x) + b (v_d - v)."),
    ],
))

arrival_stiffness = _register(Exercise(
    "arrival_stiffness", ("x0", "v0", "T", "eps", "m"), _ref_arrival_stiffness, _cases_arrival_stiffness,
    "float", rtol=1e-7, atol=1e-10, notebook="08_boundary_value_exercises", lambert_w=True,
    forbidden=("pdlib.bvp.arrival_gains",),
    mistakes=[
        Mistake("W0 branch", lambda x0, v0, T, eps, m: _arrival_other_branch(x0, v0, T, eps, m),
                "you took the principal branch W_0: where it gives a positive exponent, that is the "
                "softer spring whose particle is still approaching at T and crosses the target "
                "after it (elsewhere its exponent is negative). The stiffness whose trajectory never "
                "crosses 0 comes from W_{-1}."),
        Mistake("ignores v0", lambda x0, v0, T, eps, m: _ref_arrival_stiffness(x0, 0.0, T, eps, m),
                "your stiffness is the one for a particle starting at rest: the initial velocity "
                "changes the answer (c = 1 + v0 T / x0 enters the Lambert W argument). This is "
                "Misconception II: arrival time depends on the initial state."),
        Mistake("returns g", lambda x0, v0, T, eps, m: math.sqrt(_ref_arrival_stiffness(x0, v0, T, eps, m) / m),
                "you returned the exponent g; the stiffness is k = m g^2."),
        Mistake("forgot m", lambda x0, v0, T, eps, m: _ref_arrival_stiffness(x0, v0, T, eps, m) / m,
                "you returned g^2; the stiffness is k = m g^2 (multiply by the mass)."),
    ],
))


def _arrival_other_branch(x0, v0, T, eps, m):
    c = 1.0 + v0 * T / x0
    z = -(eps / x0) * math.exp(-c)
    u = -c - _lambert_w(z, 0)
    return m * (u / T) ** 2


semi_implicit_euler_step = _register(Exercise(
    "semi_implicit_euler_step", ("x", "v", "dt", "m", "k", "b", "x_d"), _ref_semi_implicit_step,
    _cases_semi_implicit_step, "pair", rtol=1e-12, atol=1e-14, notebook="06_discrete_simulation_exercises",
    forbidden=("pdlib.steps.semi_implicit_euler_step", "pdlib.steps.update_coefficients",
               "pdlib.integrators.simulate", "pdlib.integrators.simulate_unchecked"),
    mistakes=[
        Mistake("explicit Euler", lambda x, v, dt, m, k, b, x_d: (
            x + dt * v, v + dt * (-k * (x - x_d) - b * v) / m),
                "that is explicit Euler: you moved the position with the old velocity. Semi-implicit "
                "Euler updates the velocity first and moves the position with the new velocity."),
        Mistake("position first", lambda x, v, dt, m, k, b, x_d: (
            x + dt * v, v + dt * (-k * (x + dt * v - x_d) - b * v) / m),
                "you moved the position first and computed the force at the new position. This "
                "exercise's method computes the force at the old state, updates the velocity, then "
                "moves the position with the new velocity."),
        Mistake("no mass", lambda x, v, dt, m, k, b, x_d: _ref_semi_implicit_step(x, v, dt, 1.0, k, b, x_d),
                "the acceleration is force divided by mass: a = (-k (x - x_d) - b v) / m."),
        Mistake("swapped return", lambda x, v, dt, m, k, b, x_d: _ref_semi_implicit_step(x, v, dt, m, k, b, x_d)[::-1],
                "you returned (v_new, x_new); return the position first: (x_new, v_new)."),
        Mistake("implicit damping", _implicit_damping_step,
                "you treated the damper implicitly, v_new = (v - dt k (x - x_d) / m) / (1 + dt b / m), "
                "with the damping force taken at the new velocity (as stable PD does). Semi-implicit "
                "Euler takes the whole force, spring and damper, at the old state: "
                "v_new = v + dt (-k (x - x_d) - b v) / m, then x_new = x + dt v_new."),
    ],
))

max_stable_dt = _register(Exercise(
    "max_stable_dt", ("m", "k"), _ref_max_stable_dt, lambda rng: _cases_mk(rng), "float",
    notebook="06_discrete_simulation_exercises",
    forbidden=("pdlib.stability.stability_limit", "pdlib.stability.max_stiffness",
               "pdlib.stability.is_stable"),
    mistakes=[
        Mistake("inverted", lambda m, k: 2 * math.sqrt(k / m),
                "your value has units 1/s: the limit is dt * omega < 2 with omega = sqrt(k/m), "
                "so dt < 2 sqrt(m/k)."),
        Mistake("no factor 2", lambda m, k: math.sqrt(m / k),
                "off by a factor 2: the undamped semi-implicit Euler map is stable while "
                "dt sqrt(k/m) < 2 (its trace 2 - (dt omega)^2 must stay above -2)."),
        Mistake("RK4 limit", lambda m, k: 2 * math.sqrt(2) * math.sqrt(m / k),
                "2 sqrt(2) / omega is RK4's limit, not semi-implicit Euler's, which is 2 / omega."),
        Mistake("explicit Euler", lambda m, k: 0.0,
                "explicit Euler has no stable step for an undamped spring, but semi-implicit Euler "
                "does: dt < 2 / omega."),
    ],
))

computed_torque = _register(Exercise(
    "computed_torque", ("q", "qd", "q_ref", "qd_ref", "qdd_ref", "kp", "kd", "m", "l", "g"),
    _ref_computed_torque, _cases_computed_torque, "float", notebook="09_articulated_exercises",
    forbidden=("pdlib.arm.pendulum.computed_torque",),
    mistakes=[
        Mistake("no gravity compensation", lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g:
                m * l * l * (qdd_ref + kd * (qd_ref - qd) + kp * (q_ref - q)),
                "missing gravity compensation: without + m g l sin(q) the pendulum sags below its "
                "reference, and the error no longer obeys e'' + kd e' + kp e = 0."),
        Mistake("independent PD", lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g:
                kp * (q_ref - q) + kd * (qd_ref - qd),
                "that is plain joint PD, with no model: computed torque multiplies the desired "
                "acceleration by the inertia m l^2 and adds the gravity torque m g l sin(q)."),
        Mistake("no feedforward", lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g:
                m * l * l * (kd * (qd_ref - qd) + kp * (q_ref - q)) + m * g * l * math.sin(q),
                "the reference acceleration qdd_ref is missing: without it the joint lags a moving "
                "reference (feedforward, as in the tracking chapter)."),
        Mistake("gravity at reference", lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g:
                m * l * l * (qdd_ref + kd * (qd_ref - qd) + kp * (q_ref - q)) + m * g * l * math.sin(q_ref),
                "you compensate gravity at the reference angle; the exact law cancels the gravity "
                "torque at the actual angle, m g l sin(q)."),
        Mistake("small angle", lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g:
                m * l * l * (qdd_ref + kd * (qd_ref - qd) + kp * (q_ref - q)) + m * g * l * q,
                "you compensate gravity with m g l q, the small-angle approximation sin q = q. It "
                "holds only near the bottom (at q = 0.3 rad, q overstates sin q by 1.5 %, at 1.2 rad "
                "by 29 %): the leftover torque m g l (sin q - q) acts on the joint, and the error no "
                "longer obeys e'' + kd e' + kp e = 0. Cancel the gravity torque exactly: m g l sin(q)."),
        Mistake("error sign", lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, l, g:
                m * l * l * (qdd_ref + kd * (qd - qd_ref) + kp * (q - q_ref)) + m * g * l * math.sin(q),
                "the error terms have the wrong sign: with e = q_ref - q the feedback is "
                "kp (q_ref - q) + kd (qd_ref - qd)."),
    ],
))
