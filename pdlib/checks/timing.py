"""Exercises on when the particle gets somewhere: its first crossing, and the setpoint that times it.

``crossing_time`` (Misconception I) accepts ``math.inf`` as an answer, through
:class:`ExerciseWithInfinity`; ``setpoint_for_end_velocity`` (the boundary-value problem) asks
for the spring's anchor that makes the particle pass its target at a given time and speed.
Both are registered in :data:`pdlib.checks.catalogue.CATALOGUE`.
"""

from __future__ import annotations

import math

import numpy as np

from .. import bvp, settling
from ..model import CRITICAL_RTOL
from .catalogue import CATALOGUE
from .engine import Case, Exercise, Mistake


class ExerciseWithInfinity(Exercise):
    """A number exercise whose answer may be ``+inf``, which matches ``+inf`` and nothing else.

    Each answer is compared as the pair (its finite part, whether it is ``+inf``), so that the
    engine's rule that answers be finite still rejects NaN and ``-inf``, and a finite answer
    never matches an infinite one however large it is.
    """

    def _values(self, answer) -> np.ndarray:
        value = float(answer)
        never = value == math.inf
        return np.array([0.0 if never else value, 1.0 if never else 0.0])


def _case(**kw):
    return Case(kw)


def _ref_crossing_time(x0, v0, m, k, b, x_d):
    return float(settling.crossing_time(x0, v0, m, k, b, x_d))


def _critical(m, k, b, rtol=CRITICAL_RTOL):
    """Whether the damping is critical to the rule of pdlib.regime (or to a rule of ``rtol``)."""
    bc = 2.0 * math.sqrt(k * m)
    return abs(b - bc) <= rtol * bc


def _looser_rule_crossing(x0, v0, m, k, b, x_d):
    """Damping within relative 1e-7 of critical taken as critical (a band 100 times too wide)."""
    if k > 0 and _critical(m, k, b, 1e-7):
        b = 2.0 * math.sqrt(k * m)
    return _ref_crossing_time(x0, v0, m, k, b, x_d)


def _exact_rule_crossing(x0, v0, m, k, b, x_d):
    """Only b == 2 sqrt(k m) exactly taken as critical: no tolerance at all."""
    if k == 0 or b == 2.0 * math.sqrt(k * m) or not _critical(m, k, b):
        return _ref_crossing_time(x0, v0, m, k, b, x_d)
    a, w = _flipped(x0, v0, x_d)
    sigma = -b / (2 * m)
    d2 = sigma * sigma - k / m
    if d2 < 0:
        wd = math.sqrt(-d2)
        return math.atan2(a * wd, sigma * a - w) / wd
    delta = math.sqrt(d2)
    fast = sigma - delta
    return math.log1p(2.0 * delta * a / (fast * a - w)) / (2.0 * delta) if w < fast * a else math.inf


def _flipped(x0, v0, x_d):
    """Distance from the target a >= 0 and velocity w in the frame where the particle starts above."""
    side = math.copysign(1.0, x0 - x_d)
    return abs(x0 - x_d), side * v0


def _no_check_crossing(x0, v0, m, k, b, x_d):
    """The root of the closed form, taken in absolute value instead of checked for t > 0."""
    a, w = _flipped(x0, v0, x_d)
    sigma = -b / (2 * m)
    if k == 0 or b * b < 4 * k * m and not _critical(m, k, b):
        return _ref_crossing_time(x0, v0, m, k, b, x_d)
    if _critical(m, k, b):
        return abs(a / (sigma * a - w))
    delta = math.sqrt(sigma * sigma - k / m)
    return abs(math.log(abs((w - (sigma + delta) * a) / (w - (sigma - delta) * a)))) / (2 * delta)


def _slow_rate_crossing(x0, v0, m, k, b, x_d):
    """Overdamped: the critically damped root with the slow rate, e0 + (v0 - s_slow e0) t = 0."""
    if k == 0 or b * b <= 4 * k * m or _critical(m, k, b):
        return _ref_crossing_time(x0, v0, m, k, b, x_d)
    a, w = _flipped(x0, v0, x_d)
    slow = -b / (2 * m) + math.sqrt(b * b / (4 * m * m) - k / m)
    t = a / (slow * a - w)
    return t if t > 0 else math.inf


def _cases_crossing_time(rng):
    out = [_case(x0=1.0, v0=0.0, m=1.0, k=4.0, b=1.0, x_d=0.0),     # underdamped, from rest
           _case(x0=1.0, v0=0.0, m=1.0, k=4.0, b=4.0, x_d=0.0),     # critical, from rest: never
           _case(x0=1.0, v0=-3.0, m=1.0, k=4.0, b=4.0, x_d=0.0),    # critical, thrown at it
           _case(x0=1.0, v0=0.0, m=1.0, k=3.0, b=4.0, x_d=0.0),     # overdamped, modes -1 and -3
           _case(x0=0.5, v0=-2.5, m=1.0, k=3.0, b=4.0, x_d=0.0),    # faster than the fast mode
           _case(x0=0.5, v0=-1.0, m=1.0, k=3.0, b=4.0, x_d=0.0),    # between the modes: never
           _case(x0=-1.0, v0=2.0, m=2.0, k=8.0, b=0.0, x_d=0.0),    # undamped
           _case(x0=2.0, v0=0.0, m=1.0, k=9.0, b=2.0, x_d=0.5),
           _case(x0=1.0, v0=-3.0, m=1.0, k=0.0, b=2.0, x_d=0.0),    # damper alone, carried past
           _case(x0=1.0, v0=-1.0, m=1.0, k=0.0, b=2.0, x_d=0.0),    # damper alone, stops short
           _case(x0=-0.3, v0=-2.0, m=0.5, k=2.0, b=1.0, x_d=0.4),   # moving away first
           _case(x0=2.0, v0=-9.0, m=2.0, k=8.0, b=8.0, x_d=-1.0)]   # critical, x_d != 0
    # Either side of the critical rule (relative 1e-9), never on it: 1e-10 inside, where the
    # critical formula is the answer, and 1e-8 outside, where it is off by about 5e-8.
    for scale in (1.0 + 1e-10, 1.0 + 1e-8, 1.0 - 1e-8):
        out.append(_case(x0=1.0, v0=-3.0, m=1.0, k=4.0, b=4.0 * scale, x_d=0.0))
    out.append(_case(x0=1.0, v0=0.0, m=1.0, k=4.0, b=4.0 * (1.0 - 1e-10), x_d=0.0))  # critical: never
    for _ in range(16):
        m, k = float(rng.uniform(0.2, 5.0)), float(rng.uniform(0.5, 100.0))
        zeta = float(rng.choice([rng.uniform(0.0, 0.9), rng.uniform(1.2, 4.0)]))
        x_d = float(rng.uniform(-1, 1))
        e0 = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.2, 2.0))
        v0 = float(rng.uniform(-6.0, 2.0) * math.sqrt(k / m) * e0)
        out.append(_case(x0=x_d + e0, v0=v0, m=m, k=k, b=zeta * 2 * math.sqrt(k * m), x_d=x_d))
    return out


crossing_time = ExerciseWithInfinity(
    "crossing_time", ("x0", "v0", "m", "k", "b", "x_d"), _ref_crossing_time, _cases_crossing_time,
    "float", rtol=1e-9, atol=1e-12, notebook="03_end_condition_exercises",
    forbidden=("pdlib.settling.crossing_time",),
    mistakes=[
        Mistake("always inf", lambda x0, v0, m, k, b, x_d: math.inf,
                "you returned inf, \"it never gets there\". Misconception I is about coming to "
                "rest on the target, which takes for ever; passing through it does not. An "
                "underdamped particle always crosses, at the first zero of "
                "e^{sigma t} (e0 cos(w_d t) + (v0 - sigma e0) / w_d sin(w_d t)), and a critically "
                "or overdamped one crosses once when it is thrown at the target fast enough."),
        Mistake("never inf", _no_check_crossing,
                "your function returned a finite time where the particle never reaches the "
                "target: the root of your formula lies in the past (t <= 0) or does not exist. "
                "Critically damped, e0 + (v0 + g e0) t = 0 has a root t > 0 only when v0 + g e0 "
                "has the sign opposite to e0; overdamped, only when v0 / e0 is below the fast "
                "root. Otherwise the answer is math.inf."),
        Mistake("ignores v0", lambda x0, v0, m, k, b, x_d: _ref_crossing_time(x0, 0.0, m, k, b, x_d),
                "your answer is the one for a particle released at rest. The initial velocity "
                "decides whether a critically or overdamped particle crosses at all (it must head "
                "for the target fast enough) and when an underdamped one does: keep v0 in the "
                "solution, through (v0 - sigma e0)."),
        Mistake("looser critical rule", _looser_rule_crossing,
                "near critical damping your answer is the critically damped one: you count b as "
                "critical within a band wider than the rule. b is critical only when "
                "|b - 2 sqrt(k m)| <= 1e-9 * 2 sqrt(k m) (relative 1e-9, as damping_regime and "
                "pdlib.regime decide); at relative 1e-8 from 2 sqrt(k m) use the over- or "
                "underdamped formula, whose crossing time differs from the critical one by more "
                "than the check's tolerance."),
        Mistake("exact critical rule", _exact_rule_crossing,
                "near critical damping you used the over- or underdamped formula: floating-point b "
                "and 2 sqrt(k m) rarely compare equal. Count b as critical when it is within "
                "relative 1e-9 of 2 sqrt(k m), as damping_regime does: at relative 1e-10 below it the "
                "particle released at rest is critically damped and never crosses (math.inf)."),
        Mistake("slow rate", _slow_rate_crossing,
                "for the overdamped particle you used its slow root s_slow, as if it were "
                "critically damped at that rate. The slow mode wins late, but the crossing is "
                "decided by the fast one: e(t) = A e^{s_slow t} + B e^{s_fast t} with "
                "A = (v0 - s_fast e0) / (s_slow - s_fast) changes sign iff v0 / e0 < s_fast, at "
                "t = ln((v0 - s_slow e0) / (v0 - s_fast e0)) / (s_slow - s_fast)."),
    ],
)


def _ref_setpoint(x0, v0, x_d, v_d, T, m):
    return float(bvp.arrival_gains_with_velocity(x0, v0, x_d, v_d, T, m)[2])


def _cases_setpoint(rng):
    out = [_case(x0=0.0, v0=3.0, x_d=1.0, v_d=0.1, T=1.0, m=1.0),     # two springs: the stiffer
           _case(x0=0.0, v0=0.0, x_d=1.0, v_d=0.8, T=1.0, m=2.0),     # from rest
           _case(x0=1.0, v0=0.0, x_d=0.0, v_d=-0.5, T=1.0, m=2.0),
           _case(x0=0.0, v0=1.0, x_d=1.0, v_d=0.5, T=1.0, m=1.0),
           _case(x0=0.0, v0=-0.5, x_d=1.0, v_d=0.6, T=2.0, m=1.0),    # starts moving away
           _case(x0=0.0, v0=3.0, x_d=1.0, v_d=-0.5, T=1.0, m=1.0),    # passes x_d going back
           _case(x0=0.5, v0=-3.0, x_d=-0.5, v_d=-0.25, T=0.8, m=0.5)]  # two springs, going down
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
        case = _case(x0=x0, v0=v0, x_d=x0 + D, v_d=v_d, T=T, m=float(rng.uniform(0.2, 5.0)))
        try:
            case.call(_ref_setpoint)
        except ValueError:
            continue
        out.append(case)
    return out


setpoint_for_end_velocity = Exercise(
    "setpoint_for_end_velocity", ("x0", "v0", "x_d", "v_d", "T", "m"), _ref_setpoint, _cases_setpoint,
    "float", rtol=1e-7, atol=1e-10, notebook="08_boundary_value_exercises",
    forbidden=("pdlib.bvp.arrival_gains_with_velocity", "pdlib.bvp.setpoint", "pdlib.bvp.end_velocity"),
    mistakes=[
        Mistake("aims at x_d", lambda x0, v0, x_d, v_d, T, m: x_d,
                "you returned x_d, the spring anchored at the target. That particle never reaches "
                "x_d in finite time (Misconception I) and would arrive at rest; to pass x_d at T "
                "with velocity v_d the anchor must lie beyond it: s = x0 + (D - e^{-u} v0 T) / "
                "(1 - (1 + u) e^{-u}) with D = x_d - x0, u = g T, and g fixed by v(T) = v_d."),
        Mistake("ignores v0", lambda x0, v0, x_d, v_d, T, m: _ref_setpoint(x0, 0.0, x_d, v_d, T, m),
                "your setpoint is the one for a particle starting at rest. The initial velocity "
                "enters both x(T) = x_d (through the e^{-u} v0 T term of the setpoint) and v(T): "
                "Misconception II, the timing depends on the initial state."),
        Mistake("sign of v_d", lambda x0, v0, x_d, v_d, T, m: _ref_setpoint(x0, v0, x_d, -v_d, T, m),
                "your setpoint makes the particle pass x_d with velocity -v_d: the sign of the end "
                "velocity is flipped. Solve v(T) = v_d, with v measured along +x like x0 and x_d."),
        Mistake("soft spring", lambda x0, v0, x_d, v_d, T, m: float(
                    bvp.arrival_gains_with_velocity(x0, v0, x_d, v_d, T, m, solution="soft")[2]),
                "two critically damped springs meet this request (the particle already moves "
                "towards x_d faster than (x_d - x0) / T, so v(T) is not monotone in g) and you "
                "took the softer one. This exercise asks for the stiffer: the larger exponent g."),
    ],
)

CATALOGUE.update({ex.name: ex for ex in (crossing_time, setpoint_for_end_velocity)})
