"""The exercises on game-engine springs: SmoothDamp's smooth time, its lag, the Euler lerp.

References are :mod:`pdlib.engines`: :func:`~pdlib.engines.smooth_time_for_deadline`,
:func:`~pdlib.engines.ramp_lag` (in continuous time) and
:func:`~pdlib.engines.euler_lerp_rate_limit`. The notebook's predict-then-run question on the
overshoot guard is in :mod:`pdlib.checks.question_bank`. The exercises are registered in
:data:`pdlib.checks.catalogue.CATALOGUE`.
"""

from __future__ import annotations

import math

from scipy.special import lambertw

from .. import engines
from .catalogue import CATALOGUE
from .engine import Case, Exercise, Mistake

_NOTEBOOK = "10_engine_springs_exercises"


def _case(**kw):
    return Case(kw)


def _ref_smooth_time_for_deadline(T, eps):
    return float(engines.smooth_time_for_deadline(T, eps))


def _cases_deadline(rng):
    out = [_case(T=1.0, eps=0.01), _case(T=0.5, eps=0.05), _case(T=2.0, eps=1e-3),
           _case(T=0.25, eps=0.2), _case(T=3.0, eps=0.5)]
    out += [_case(T=float(rng.uniform(0.05, 5.0)), eps=float(10 ** rng.uniform(-6, -0.3)))
            for _ in range(12)]
    return out


def _omega_is_one_over(T, eps):
    """omega = 1 / smooth_time taken for the engine's 2 / smooth_time."""
    return 0.5 * _ref_smooth_time_for_deadline(T, eps)


def _principal_branch(T, eps):
    """The branch W_0 instead of W_{-1}: u = -1 - W_0(-eps / e)."""
    return 2.0 * T / (-1.0 - lambertw(-eps / math.e, 0).real)  # negative: u < 0 on W_0


smooth_time_for_deadline = Exercise(
    "smooth_time_for_deadline", ("T", "eps"), _ref_smooth_time_for_deadline, _cases_deadline,
    "float", rtol=1e-8, atol=1e-12, notebook=_NOTEBOOK, lambert_w=True,
    forbidden=("pdlib.engines.smooth_time_for_deadline", "pdlib.settling.time_to_within"),
    mistakes=[
        Mistake("smooth time is the time", lambda T, eps: T,
                "you took the smooth time to be the time it takes to arrive, as the engine's "
                "documentation suggests. From rest, at t = smooth_time the particle still has "
                "(1 + 2) e^{-2}, about 41 %, of the way to go. With omega = 2 / smooth_time the "
                "distance is (1 + omega t) e^{-omega t}: solve (1 + u) e^{-u} = eps for "
                "u = omega T "
                "(u = -1 - W_{-1}(-eps / e)), then smooth_time = 2 T / u."),
        Mistake("omega = 1 / smooth time", _omega_is_one_over,
                "your answer is half the right one: you used omega = 1 / smooth_time. The engine's "
                "spring has omega = 2 / smooth_time (k = omega^2, b = 2 omega), so "
                "smooth_time = 2 T / u with u = omega T."),
        Mistake("principal branch", _principal_branch,
                "you used the principal branch W_0 of the Lambert function. (1 + u) e^{-u} = eps "
                "with u >= 0 puts -(1 + u) <= -1, which is the branch W_{-1}: "
                "u = -1 - W_{-1}(-eps / e)."),
    ],
)


def _ref_smooth_damp_lag(speed, smooth_time):
    return float(engines.ramp_lag(speed, smooth_time))


def _cases_lag(rng):
    out = [_case(speed=2.0, smooth_time=0.3), _case(speed=-1.5, smooth_time=0.1),
           _case(speed=10.0, smooth_time=1.0), _case(speed=0.25, smooth_time=2.5)]
    out += [_case(speed=float(rng.uniform(-20, 20)), smooth_time=float(rng.uniform(0.01, 3.0)))
            for _ in range(12)]
    return out


smooth_damp_lag = Exercise(
    "smooth_damp_lag", ("speed", "smooth_time"), _ref_smooth_damp_lag, _cases_lag, "float",
    rtol=1e-9, atol=1e-12, notebook=_NOTEBOOK, forbidden=("pdlib.engines.ramp_lag",),
    mistakes=[
        Mistake("b over k with omega = 1 / smooth time",
                lambda speed, smooth_time: 2.0 * speed * smooth_time,
                "your lag is twice the right one. The ramp lag of a critically damped particle is "
                "speed * b / k = speed * 2 / omega, and the engine's omega is 2 / smooth_time, not "
                "1 / smooth_time: the lag is speed * smooth_time."),
        Mistake("no lag", lambda speed, smooth_time: 0.0,
                "a PD particle with no velocity feedforward trails a moving target: its damper "
                "brakes it, and the spring only pulls when it is behind. At steady speed the "
                "forces balance at k * lag = b * speed."),
        Mistake("lag in time", lambda speed, smooth_time: smooth_time,
                "that is the lag in seconds; the question asks for the distance, speed times "
                "that time."),
    ],
)


def _ref_lerp_max_stable_rate(dt):
    return float(engines.euler_lerp_rate_limit(dt))


def _cases_rate(rng):
    out = [_case(dt=1 / 60), _case(dt=1 / 30), _case(dt=1 / 144), _case(dt=0.1)]
    out += [_case(dt=float(1.0 / rng.uniform(10.0, 500.0))) for _ in range(10)]
    return out


lerp_max_stable_rate = Exercise(
    "lerp_max_stable_rate", ("dt",), _ref_lerp_max_stable_rate, _cases_rate, "float",
    rtol=1e-9, atol=1e-12, notebook=_NOTEBOOK, forbidden=("pdlib.engines.euler_lerp_rate_limit",),
    mistakes=[
        Mistake("monotone limit", lambda dt: 1.0 / dt,
                "1 / dt is where the lerp stops approaching from one side (rate dt <= 1). Past it "
                "the value overshoots and oscillates, but the factor 1 - rate dt still has size "
                "below 1 up to rate dt = 2: it is stable until 2 / dt."),
        Mistake("the spring's limit", lambda dt: (2.0 / dt) ** 2,
                "(2 / dt)^2 is the limit on k / m of semi-implicit Euler for an undamped spring, "
                "a second-order equation. The lerp is first order: its rate enters the step as "
                "rate dt itself, and the factor 1 - rate dt has size below 1 until rate = 2 / dt."),
        Mistake("rate times dt", lambda dt: 2.0 * dt,
                "your limit is 2 dt, which is not a rate (1/s). The step multiplies the distance "
                "by 1 - rate dt, and |1 - rate dt| < 1 means rate < 2 / dt."),
    ],
)

for _exercise in (smooth_time_for_deadline, smooth_damp_lag, lerp_max_stable_rate):
    CATALOGUE[_exercise.name] = _exercise
