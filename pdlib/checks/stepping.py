"""The exercise on the stable step of semi-implicit Euler once the particle is damped.

Its reference is :func:`pdlib.stability.max_time_step`; it is registered in
:data:`pdlib.checks.catalogue.CATALOGUE` beside the undamped ``max_stable_dt``.
"""

from __future__ import annotations

import math

from .. import stability
from .catalogue import CATALOGUE
from .engine import Case, Exercise, Mistake


def _case(**kw):
    return Case(kw)


def _ref_semi_implicit_max_dt(m, k, b):
    return float(stability.max_time_step("semi_implicit_euler", m, k, b))


def _omega_zeta(m, k, b):
    return math.sqrt(k / m), b / (2.0 * math.sqrt(k * m))


def _cases_semi_implicit_max_dt(rng):
    out = [_case(m=1.0, k=1.0, b=2.0),      # critical: 2 (sqrt(2) - 1)
           _case(m=2.0, k=8.0, b=16.0),     # zeta = 2: a quarter of the undamped limit
           _case(m=0.5, k=50.0, b=1.0),     # zeta = 0.1
           _case(m=1.0, k=4.0, b=0.0),      # undamped: 2 / omega_0
           _case(m=3.0, k=300.0, b=150.0)]  # zeta = 2.5
    for _ in range(12):
        m, k = float(rng.uniform(0.2, 5)), float(rng.uniform(0.5, 500))
        zeta = float(rng.uniform(0.05, 5.0))
        out.append(_case(m=m, k=k, b=zeta * 2.0 * math.sqrt(k * m)))
    return out


def _undamped(m, k, b):
    return 2.0 / _omega_zeta(m, k, b)[0]


def _explicit(m, k, b):
    return float(stability.max_time_step("explicit_euler", m, k, b))


def _flipped(m, k, b):
    omega, zeta = _omega_zeta(m, k, b)
    return 2.0 * (math.sqrt(zeta * zeta + 1.0) + zeta) / omega


semi_implicit_max_dt = Exercise(
    "semi_implicit_max_dt", ("m", "k", "b"), _ref_semi_implicit_max_dt, _cases_semi_implicit_max_dt,
    "float", notebook="06_discrete_simulation_exercises",
    forbidden=("pdlib.stability.max_time_step", "pdlib.stability.stability_limit",
               "pdlib.stability.max_stiffness", "pdlib.stability.numeric_limit",
               "pdlib.stability.is_stable", "pdlib.stability.is_stable_unchecked"),
    mistakes=[
        Mistake("undamped limit", _undamped,
                "2 / omega_0 is the limit of the undamped spring. Damping does not widen "
                "semi-implicit Euler's stable range, it shrinks it: with u = dt omega_0 an "
                "eigenvalue of the update matrix reaches -1 where u^2 + 4 zeta u - 4 = 0, so "
                "dt < 2 (sqrt(zeta^2 + 1) - zeta) / omega_0."),
        Mistake("explicit Euler", _explicit,
                "that is explicit Euler's limit (2 zeta / omega_0 up to critical damping), for "
                "which damping is what makes any step stable. Semi-implicit Euler moves the "
                "position with the new velocity: stable without damping up to 2 / omega_0, and "
                "damping lowers that to 2 (sqrt(zeta^2 + 1) - zeta) / omega_0."),
        Mistake("sign of zeta", _flipped,
                "your limit grows with damping: 2 (sqrt(zeta^2 + 1) + zeta) / omega_0 is the "
                "other root of u^2 + 4 zeta u - 4 = 0 with its sign flipped. The stable steps "
                "run up to the positive root, u = 2 (sqrt(zeta^2 + 1) - zeta), which falls as "
                "zeta grows."),
    ],
)

CATALOGUE[semi_implicit_max_dt.name] = semi_implicit_max_dt
