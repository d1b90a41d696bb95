"""The checks of ``exercises/08_boundary_value_exercises.ipynb``.

The notebook is on the boundary-value problem: the stiffness that arrives on time, and the
setpoint that times it.

Its exercises and checked questions, in the notebook's order, registered in
:mod:`pdlib.checks.registry` when this module is imported.
"""

from __future__ import annotations

import math

from ... import bvp
from ..engine import Exercise, Mistake, case
from ..questions import Hint, Question
from ..registry import register
from ._common import lambert_w

#: The exercise notebook these checks belong to (its stem).
NOTEBOOK = "08_boundary_value_exercises"


def _ref_arrival_stiffness(x0, v0, T, eps, m):
    return float(bvp.arrival_gains(x0, v0, 0.0, T, eps, m)[0])


def _cases_arrival_stiffness(rng):
    out = [
        case(x0=2.0, v0=-1.0, T=0.5, eps=0.05, m=2.0),
        case(x0=1.0, v0=0.0, T=1.0, eps=0.01, m=1.0),
        case(x0=1.0, v0=-1.5, T=1.0, eps=0.1, m=1.0),
        case(x0=0.5, v0=1.0, T=2.0, eps=0.02, m=0.5),
    ]
    while len(out) < 14:
        x0 = float(rng.uniform(0.2, 3))
        T = float(rng.uniform(0.2, 3))
        v0 = float(rng.uniform(-1.5, 1.5) * x0 / T)
        eps = float(x0 * 10 ** rng.uniform(-4, -0.5))
        c = case(x0=x0, v0=v0, T=T, eps=eps, m=float(rng.uniform(0.2, 5)))
        try:
            c.call(_ref_arrival_stiffness)
        except ValueError:
            continue
        out.append(c)
    return out


def _arrival_other_branch(x0, v0, T, eps, m):
    c = 1.0 + v0 * T / x0
    z = -(eps / x0) * math.exp(-c)
    u = -c - lambert_w(z, 0)
    return m * (u / T) ** 2


arrival_stiffness = register(
    Exercise(
        "arrival_stiffness",
        ("x0", "v0", "T", "eps", "m"),
        _ref_arrival_stiffness,
        _cases_arrival_stiffness,
        "float",
        rtol=1e-7,
        atol=1e-10,
        notebook=NOTEBOOK,
        lambert_w=True,
        forbidden=("pdlib.bvp.arrival_gains",),
        answer="the stiffness k (in N/m)",
        mistakes=[
            Mistake(
                "W0 branch",
                lambda x0, v0, T, eps, m: _arrival_other_branch(x0, v0, T, eps, m),
                "you took the principal branch W_0: where it gives a positive exponent, that is "
                "the softer spring whose particle is still approaching at T and crosses the target "
                "after it (elsewhere its exponent is negative). The stiffness whose trajectory "
                "never crosses 0 comes from W_{-1}.",
            ),
            Mistake(
                "ignores v0",
                lambda x0, v0, T, eps, m: _ref_arrival_stiffness(x0, 0.0, T, eps, m),
                "your stiffness is the one for a particle starting at rest: the initial velocity "
                "changes the answer (c = 1 + v0 T / x0 enters the Lambert W argument). This is "
                "Misconception II: arrival time depends on the initial state.",
            ),
            Mistake(
                "returns g",
                lambda x0, v0, T, eps, m: math.sqrt(_ref_arrival_stiffness(x0, v0, T, eps, m) / m),
                "you returned the exponent g; the stiffness is k = m g^2.",
            ),
            Mistake(
                "forgot m",
                lambda x0, v0, T, eps, m: _ref_arrival_stiffness(x0, v0, T, eps, m) / m,
                "you returned g^2; the stiffness is k = m g^2 (multiply by the mass).",
            ),
        ],
    )
)


def _arrival_k(v0: float) -> float:
    """The critically damped stiffness that puts x0 = 1 at eps = 0.05 from 0 at T = 1 (m = 1)."""
    return float(bvp.arrival_gains(1.0, v0, 0.0, 1.0, 0.05, 1.0)[0])


stiffness_moving_away = register(
    Question(
        "stiffness_moving_away",
        "number",
        NOTEBOOK,
        reference=lambda: _arrival_k(2.0),
        rtol=0.001,
        atol=0.0,
        unit="N/m",
        hints=(
            Hint(
                lambda: _arrival_k(0.0),
                "that is the stiffness for a particle starting at rest: the same arrival from "
                "another initial velocity needs another spring (Misconception II).",
            ),
            Hint(
                lambda: _arrival_k(-2.0),
                "that is the stiffness for v0 = -2 m/s, towards the target; this particle moves "
                "away from it, so it needs a stiffer spring.",
            ),
            Hint(
                lambda: math.sqrt(_arrival_k(2.0)),
                "that is the exponent g; the stiffness is k = m g^2.",
            ),
        ),
    )
)


def _ref_setpoint(x0, v0, x_d, v_d, T, m):
    return float(bvp.arrival_gains_with_velocity(x0, v0, x_d, v_d, T, m)[2])


def _cases_setpoint(rng):
    out = [
        case(x0=0.5, v0=-3.0, x_d=-0.5, v_d=-0.25, T=0.8, m=0.5),  # generic: two springs
        case(x0=0.0, v0=3.0, x_d=1.0, v_d=0.1, T=1.0, m=1.0),  # two springs: the stiffer
        case(x0=0.0, v0=0.0, x_d=1.0, v_d=0.8, T=1.0, m=2.0),  # from rest
        case(x0=1.0, v0=0.0, x_d=0.0, v_d=-0.5, T=1.0, m=2.0),
        case(x0=0.0, v0=1.0, x_d=1.0, v_d=0.5, T=1.0, m=1.0),
        case(x0=0.0, v0=-0.5, x_d=1.0, v_d=0.6, T=2.0, m=1.0),  # starts moving away
        case(x0=0.0, v0=3.0, x_d=1.0, v_d=-0.5, T=1.0, m=1.0),  # passes x_d going back
        case(x0=0.5, v0=-3.0, x_d=-0.5, v_d=-0.25, T=0.8, m=0.5),
    ]  # two springs, going down
    while len(out) < 18:
        x0 = float(rng.uniform(-2, 2))
        D = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 3.0))
        T = float(rng.uniform(0.3, 3.0))
        v0 = float(rng.uniform(-1.5, 2.5) * D / T)
        reach = bvp.reachable_end_velocities(x0, v0, x0 + D, T)
        v_d = float(reach.low + rng.uniform(0.1, 0.9) * (reach.high - reach.low))
        extreme = reach.high if D > 0 else reach.low
        if (reach.high_closed or reach.low_closed) and abs(v_d - extreme) < 0.1 * abs(extreme):
            continue  # the two springs nearly coincide: the request is ill-conditioned
        c = case(x0=x0, v0=v0, x_d=x0 + D, v_d=v_d, T=T, m=float(rng.uniform(0.2, 5.0)))
        try:
            c.call(_ref_setpoint)
        except ValueError:
            continue
        out.append(c)
    return out


setpoint_for_end_velocity = register(
    Exercise(
        "setpoint_for_end_velocity",
        ("x0", "v0", "x_d", "v_d", "T", "m"),
        _ref_setpoint,
        _cases_setpoint,
        "float",
        rtol=1e-7,
        atol=1e-10,
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.bvp.arrival_gains_with_velocity",
            "pdlib.bvp.setpoint",
            "pdlib.bvp.end_velocity",
        ),
        answer="the setpoint s (in m)",
        mistakes=[
            Mistake(
                "aims at x_d",
                lambda x0, v0, x_d, v_d, T, m: x_d,
                "you returned x_d, the spring anchored at the target. That particle never reaches "
                "x_d in finite time (Misconception I) and would arrive at rest; to pass x_d at T "
                "with velocity v_d the anchor must lie beyond it: s = x0 + (D - e^{-u} v0 T) / "
                "(1 - (1 + u) e^{-u}) with D = x_d - x0, u = g T, and g fixed by v(T) = v_d.",
            ),
            Mistake(
                "ignores v0",
                lambda x0, v0, x_d, v_d, T, m: _ref_setpoint(x0, 0.0, x_d, v_d, T, m),
                "your setpoint is the one for a particle starting at rest. The initial velocity "
                "enters both x(T) = x_d (through the e^{-u} v0 T term of the setpoint) and v(T): "
                "Misconception II, the timing depends on the initial state.",
            ),
            Mistake(
                "sign of v_d",
                lambda x0, v0, x_d, v_d, T, m: _ref_setpoint(x0, v0, x_d, -v_d, T, m),
                "your setpoint makes the particle pass x_d with velocity -v_d: the sign of the end "
                "velocity is flipped. Solve v(T) = v_d, with v measured along +x like x0 and x_d.",
            ),
            Mistake(
                "soft spring",
                lambda x0, v0, x_d, v_d, T, m: float(
                    bvp.arrival_gains_with_velocity(x0, v0, x_d, v_d, T, m, solution="soft")[2]
                ),
                "two critically damped springs meet this request (the particle already moves "
                "towards x_d faster than (x_d - x0) / T, so v(T) is not monotone in g) and you "
                "took the softer one. This exercise asks for the stiffer: the larger exponent g.",
            ),
        ],
    )
)
