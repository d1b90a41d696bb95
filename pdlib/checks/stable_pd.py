"""The exercise on stable PD's stiffness limit when the damping gain is held fixed.

Its reference is :func:`pdlib.stability.stable_pd_max_stiffness`: stable PD (followed by the
semi-implicit position update of :func:`pdlib.steps.stable_pd_step`) is stable exactly while
``b > 1.5 k dt - 2 m / dt``. "Unconditionally stable" is one of the wrong answers, so the check
accepts ``math.inf`` as a value (:class:`pdlib.checks.timing.ExerciseWithInfinity`). It is
registered in :data:`pdlib.checks.catalogue.CATALOGUE`.
"""

from __future__ import annotations

import math

from .. import stability
from .catalogue import CATALOGUE
from .engine import Case, Mistake
from .timing import ExerciseWithInfinity


def _case(**kw):
    return Case(kw)


def _ref_stable_pd_max_stiffness(m, b, dt):
    return float(stability.stable_pd_max_stiffness(m, b, dt))


def _cases_stable_pd_max_stiffness(rng):
    out = [_case(m=1.0, b=10.0, dt=1 / 60),     # the chapter's 60 Hz run
           _case(m=2.0, b=0.5, dt=0.01),
           _case(m=0.1, b=40.0, dt=1 / 60),     # b dt > 2 m: semi-implicit Euler has no stable k
           _case(m=1.0, b=0.0, dt=0.1),         # undamped: k < 4 m / (3 dt^2)
           _case(m=3.0, b=200.0, dt=1 / 30)]
    for _ in range(12):
        out.append(_case(m=float(rng.uniform(0.1, 10.0)), b=float(rng.uniform(0.0, 100.0)),
                         dt=float(1.0 / rng.uniform(20.0, 480.0))))
    return out


stable_pd_max_stiffness = ExerciseWithInfinity(
    "stable_pd_max_stiffness", ("m", "b", "dt"), _ref_stable_pd_max_stiffness,
    _cases_stable_pd_max_stiffness, "float", rtol=1e-9, atol=1e-12,
    notebook="06_discrete_simulation_exercises",
    forbidden=("pdlib.stability.stable_pd_max_stiffness", "pdlib.stability.max_stiffness",
               "pdlib.stability.stability_limit", "pdlib.stability.max_time_step",
               "pdlib.stability.numeric_limit", "pdlib.stability.is_stable",
               "pdlib.stability.is_stable_unchecked"),
    mistakes=[
        Mistake("unconditionally stable", lambda m, b, dt: math.inf,
                "you returned inf: stable PD is not unconditionally stable. With the damping gain b "
                "fixed, one step has 1 + tr M + det M = (4 m + 2 b dt - 3 k dt^2) / (m + b dt), which "
                "turns negative (an eigenvalue passes -1) once k > (4 m + 2 b dt) / (3 dt^2). Only a "
                "damping gain growing like 1.5 k dt keeps every stiffness stable."),
        Mistake("semi-implicit Euler", lambda m, b, dt: (4.0 * m - 2.0 * b * dt) / dt**2,
                "that is semi-implicit Euler's limit at this damping gain, (4 m - 2 b dt) / dt^2, "
                "which falls as b grows. Stable PD puts the spring at the predicted position "
                "x + dt v and solves the damper implicitly; its step has "
                "1 + tr M + det M = (4 m + 2 b dt - 3 k dt^2) / (m + b dt), so damping raises its "
                "limit: k < (4 m + 2 b dt) / (3 dt^2)."),
        Mistake("explicit position update", lambda m, b, dt: (4.0 * m + 2.0 * b * dt) / dt**2,
                "your limit is three times too large: k < (b + 2 m / dt) / (0.5 dt) is the bound "
                "b > 0.5 k dt - 2 m / dt of stable PD followed by an explicit position update "
                "(the old velocity). pdlib's stable PD moves the position with the new velocity, "
                "which gives b > 1.5 k dt - 2 m / dt, so k < (4 m + 2 b dt) / (3 dt^2)."),
        Mistake("damping ignored", lambda m, b, dt: 4.0 * m / (3.0 * dt**2),
                "4 m / (3 dt^2) is the limit without damping (h omega < 2 / sqrt(3)). With the "
                "damping gain b the limit grows: k < (4 m + 2 b dt) / (3 dt^2)."),
    ],
)

CATALOGUE[stable_pd_max_stiffness.name] = stable_pd_max_stiffness
