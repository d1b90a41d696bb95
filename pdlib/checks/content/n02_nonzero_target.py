"""The checks of ``exercises/02_nonzero_target_exercises.ipynb``.

The notebook is on a target away from the origin.

Its exercises and checked questions, in the notebook's order, registered in
:mod:`pdlib.checks.registry` when this module is imported.
"""

from __future__ import annotations

import math

import numpy as np

from ... import analytic
from ..engine import Exercise, Mistake, case
from ..registry import register

#: The exercise notebook these checks belong to (its stem).
NOTEBOOK = "02_nonzero_target_exercises"


def _ref_position_with_target(t, x0, v0, m, k, b, x_d):
    x, _ = analytic.response(t, x0, v0, m, k, b, x_d)
    return np.asarray(x, dtype=float)


def _towards_origin(t, y0, v0, m, k, b):
    """The motion towards a target at the origin from ``(y0, v0)``."""
    p00, p01, _, _ = analytic.flow(np.asarray(t, dtype=float), m, k, b)
    return p00 * y0 + p01 * v0


def _cases_position_with_target(rng):
    out = [
        case(t=np.linspace(0.0, 4.0, 9), x0=0.2, v0=0.5, m=1.5, k=6.0, b=1.2, x_d=0.8),  # under
        case(t=np.linspace(0.0, 3.0, 7), x0=2.0, v0=-1.0, m=2.0, k=8.0, b=8.0, x_d=0.5),  # critical
        case(t=np.linspace(0.0, 5.0, 11), x0=-1.0, v0=2.0, m=1.0, k=3.0, b=4.0, x_d=-2.5),  # over
        case(t=np.array([0.0, 0.1, 0.7, 2.0]), x0=0.0, v0=0.0, m=0.5, k=20.0, b=2.0, x_d=-1.0),
    ]
    for _ in range(10):
        m, k = float(rng.uniform(0.2, 5.0)), float(rng.uniform(0.5, 100.0))
        zeta = float(rng.choice([1.0, rng.uniform(0.0, 0.8), rng.uniform(1.3, 4.0)]))
        t = np.sort(rng.uniform(0.0, 8.0 / math.sqrt(k / m), int(rng.integers(3, 15))))
        out.append(
            case(
                t=t,
                x0=float(rng.uniform(-2, 2)),
                v0=float(rng.uniform(-5, 5)),
                m=m,
                k=k,
                b=zeta * 2.0 * math.sqrt(k * m),
                x_d=float(rng.uniform(-3, 3)),
            )
        )
    return out


position_with_target = register(
    Exercise(
        "position_with_target",
        ("t", "x0", "v0", "m", "k", "b", "x_d"),
        _ref_position_with_target,
        _cases_position_with_target,
        "array",
        rtol=1e-9,
        atol=1e-12,
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.analytic.response",
            "pdlib.analytic.response_unchecked",
            "pdlib.analytic.forced",
            "pdlib.integrators.simulate",
            "pdlib.integrators.simulate_unchecked",
            "pdlib.steps.exact_step",
        ),
        answer="the positions x(t), one per time in t",
        mistakes=[
            Mistake(
                "not shifted back",
                lambda t, x0, v0, m, k, b, x_d: _towards_origin(t, x0 - x_d, v0, m, k, b),
                "your curve settles at 0, not at x_d: you returned y(t) = x(t) - x_d, the motion "
                "measured from the target. Shift it back: x(t) = x_d + y(t), where y is the motion "
                "towards 0 from (x0 - x_d, v0).",
            ),
            Mistake(
                "velocity shifted",
                lambda t, x0, v0, m, k, b, x_d: (
                    x_d + _towards_origin(t, x0 - x_d, v0 - x_d, m, k, b)
                ),
                "you shifted the initial velocity as well. x_d is a constant, so y' = x' - 0 = x': "
                "the shifted start is (x0 - x_d, v0), and only the position moves.",
            ),
            Mistake(
                "start not shifted",
                lambda t, x0, v0, m, k, b, x_d: x_d + _towards_origin(t, x0, v0, m, k, b),
                "your curve starts at x0 + x_d: you added x_d to the motion towards 0 from (x0, "
                "v0). The particle starts at the distance x0 - x_d from its target, so the motion "
                "towards 0 must start at y0 = x0 - x_d before x_d is added back.",
            ),
            Mistake(
                "sign",
                lambda t, x0, v0, m, k, b, x_d: -x_d + _towards_origin(t, x0 + x_d, v0, m, k, b),
                "you shifted the wrong way, with y = x + x_d: then k (x - x_d) = k (y - 2 x_d) and "
                "a constant is left over. The change of variable is y = x - x_d: start at y0 = x0 "
                "- x_d and return x = x_d + y, which settles at x_d.",
            ),
            Mistake(
                "target ignored",
                lambda t, x0, v0, m, k, b, x_d: _towards_origin(t, x0, v0, m, k, b),
                "that is the motion towards the origin from (x0, v0): the target is missing, and "
                "the curve settles at 0 instead of x_d. Write x = x_d + y with y the motion "
                "towards 0 from (x0 - x_d, v0).",
            ),
        ],
    )
)
