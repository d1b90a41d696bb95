"""The checks of ``exercises/03_end_condition_exercises.ipynb``.

The notebook is on when the particle gets somewhere: the time to come within eps, and the first
crossing.

Its exercises and checked questions, in the notebook's order, registered in
:mod:`pdlib.checks.registry` when this module is imported.
"""

from __future__ import annotations

import math

import numpy as np

from ... import model, settling
from ..engine import Exercise, Mistake, case
from ..questions import Hint, Question
from ..registry import register
from ._common import lambert_w

#: The exercise notebook these checks belong to (its stem).
NOTEBOOK = "03_end_condition_exercises"


def _ref_time_to_within(eps, x0, m, k):
    return float(settling.time_to_within(eps, x0, 0.0, m, k, model.critical_damping(m, k)))


def _cases_time_to_within(rng):
    out = [
        case(eps=0.02, x0=1.5, m=2.0, k=8.0),
        case(eps=0.01, x0=1.0, m=1.0, k=1.0),
        case(eps=0.05, x0=1.0, m=1.0, k=4.0),
        case(eps=0.001, x0=2.0, m=3.0, k=12.0),
    ]
    for _ in range(10):
        x0 = float(rng.uniform(0.1, 5))
        out.append(
            case(
                eps=float(x0 * 10 ** rng.uniform(-6, -0.2)),
                x0=x0,
                m=float(rng.uniform(0.2, 5)),
                k=float(rng.uniform(0.5, 100)),
            )
        )
    return out


time_to_within = register(
    Exercise(
        "time_to_within",
        ("eps", "x0", "m", "k"),
        _ref_time_to_within,
        _cases_time_to_within,
        "float",
        rtol=1e-7,
        atol=1e-10,
        notebook=NOTEBOOK,
        lambert_w=True,
        forbidden=("pdlib.settling.time_to_within",),
        answer="the settling time (in s)",
        mistakes=[
            Mistake(
                "W0 branch",
                lambda eps, x0, m, k: (-1 - lambert_w(-eps / (math.e * x0), 0)) / math.sqrt(k / m),
                "you took the principal branch W_0 of the Lambert W function. Its root is not the "
                "arrival time (it is negative); the settling time comes from the lower branch "
                "W_{-1}.",
            ),
            Mistake(
                "pure exponential",
                lambda eps, x0, m, k: math.log(x0 / eps) / math.sqrt(k / m),
                "you solved x0 e^{-g t} = eps, ignoring the (1 + g t) factor of the critically "
                "damped solution: the particle is slower than a pure exponential. Solve x0 e^{-g "
                "t} (1 + g t) = eps (Lambert W, or a root finder).",
            ),
            Mistake(
                "g = k/m",
                lambda eps, x0, m, k: (-1 - lambert_w(-eps / (math.e * x0), -1)) / (k / m),
                "your time corresponds to g = k/m. The critically damped decay rate is g = "
                "sqrt(k/m).",
            ),
        ],
    )
)


def _settling_ratio(factor: float) -> float:
    """t(factor k) / t(k), critically damped from rest: m = 1, k = 4, x0 = 1, eps = 0.01."""
    m, k, x0, eps = 1.0, 4.0, 1.0, 0.01
    times = [
        settling.time_to_within(eps, x0, 0.0, m, s * k, model.critical_damping(m, s * k))
        for s in (1.0, factor)
    ]
    return float(times[1] / times[0])


stiffer_settling_ratio = register(
    Question(
        "stiffer_settling_ratio",
        "number",
        NOTEBOOK,
        reference=lambda: _settling_ratio(2.0),
        rtol=0.005,
        atol=0.0,
        unit="",
        hints=(
            Hint(
                0.5,
                "you halved the time, as if it scaled with 1/k. It scales with 1/g = sqrt(m/k): "
                "doubling k divides it by sqrt(2).",
            ),
            Hint(0.25, "the time scales with 1/g = sqrt(m/k), not with 1/k^2."),
            Hint(
                1.0,
                "stiffer does arrive sooner: the whole critically damped curve is the same shape "
                "in the time g t, with g = sqrt(k/m).",
            ),
            Hint(
                math.sqrt(2.0),
                "that is the inverse: a stiffer spring arrives sooner, so the ratio t(2k) / t(k) "
                "is below 1.",
            ),
            Hint(
                2.0,
                "a stiffer spring arrives sooner, not later: the time scales with 1/g = sqrt(m/k).",
            ),
        ),
    )
)


underdamped_at_target = register(
    Question(
        "underdamped_at_target",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c", "d"),
        key="61bfb22c534068691385098d37e2c3ca8d864b83a8ba697f273ab520388b09bd",
        feedback={
            "020bd75abf6bc63dc3f8d7850b99fddb64bb46e3fb7d36d247ec79bd1d4f51b5":
                "Misconception I is about coming to rest at x_d, not about passing it: an "
                "underdamped particle released from rest first passes through its target about a "
                "quarter of a damped period later, and again and again after that.",
            "cd745db4d8c0befb272ea18fbca534bc64a056e66de2e957d853aab1e74cec94":
                "That is Misconception I itself: the PD equation is an initial-value problem whose "
                "solution approaches x_d only as t goes to infinity. Each time this particle is at "
                "x_d its velocity is not zero, so it does not stop there.",
            "d845838fbb04afac2c2fc8f13efec53cb6f8b49b3ca2cbb46ba60b5349655f53":
                "Passing once and creeping back is what an overdamped or critically damped "
                "particle thrown hard at its target does. An underdamped one oscillates: it passes "
                "x_d infinitely many times, each time with less speed, and never stops there.",
        },
    )
)


def _ref_crossing_time(x0, v0, m, k, b, x_d):
    return float(settling.crossing_time(x0, v0, m, k, b, x_d))


def _critical(m, k, b, rtol=model.CRITICAL_RTOL):
    """Whether the damping is critical to pdlib's rule (or, for a mistake, of ``rtol``)."""
    return bool(model.is_critical(m, k, b, rtol))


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
    return (
        math.log1p(2.0 * delta * a / (fast * a - w)) / (2.0 * delta) if w < fast * a else math.inf
    )


def _flipped(x0, v0, x_d):
    """Distance a >= 0 from the target and velocity w, in the frame where the start is above."""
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


def _underdamped_everywhere(x0, v0, m, k, b, x_d):
    """The underdamped crossing formula, NaN (or inf) wherever the damping is not underdamped."""
    a, w = _flipped(x0, v0, x_d)
    sigma = -b / (2 * m)
    wd = np.sqrt(np.float64(k / m - sigma * sigma))
    return float(np.arctan2(a * wd, sigma * a - w) / wd)


def _regime_of(c) -> str:
    """The regime of a failing case, in the words of the underdamped formula's hint."""
    m, k, b = c.kwargs["m"], c.kwargs["k"], c.kwargs["b"]
    if k == 0:
        return f"This case has no spring (k = 0, b = {b:g}): the damper alone, no oscillation."
    bc = 2.0 * math.sqrt(k * m)
    regime = model.regime(m, k, b)
    relation = {"critical": "=", "overdamped": ">", "underdamped": "<"}[regime]
    return (
        f"This case is {regime}: b = {b:.10g} {relation} 2 sqrt(k m) = {bc:.10g}; use the "
        f"{regime} solution there."
    )


def _cases_crossing_time(rng):
    out = [
        case(x0=1.5, v0=-0.5, m=2.0, k=8.0, b=2.5, x_d=0.3),  # generic: underdamped
        case(x0=1.0, v0=0.0, m=1.0, k=4.0, b=1.0, x_d=0.0),  # underdamped, from rest
        case(x0=1.0, v0=0.0, m=1.0, k=4.0, b=4.0, x_d=0.0),  # critical, from rest: never
        case(x0=1.0, v0=-3.0, m=1.0, k=4.0, b=4.0, x_d=0.0),  # critical, thrown at it
        case(x0=1.0, v0=0.0, m=1.0, k=3.0, b=4.0, x_d=0.0),  # overdamped, modes -1 and -3
        case(x0=0.5, v0=-2.5, m=1.0, k=3.0, b=4.0, x_d=0.0),  # faster than the fast mode
        case(x0=0.5, v0=-1.0, m=1.0, k=3.0, b=4.0, x_d=0.0),  # between the modes: never
        case(x0=-1.0, v0=2.0, m=2.0, k=8.0, b=0.0, x_d=0.0),  # undamped
        case(x0=2.0, v0=0.0, m=1.0, k=9.0, b=2.0, x_d=0.5),
        case(x0=1.0, v0=-3.0, m=1.0, k=0.0, b=2.0, x_d=0.0),  # damper alone, carried past
        case(x0=1.0, v0=-1.0, m=1.0, k=0.0, b=2.0, x_d=0.0),  # damper alone, stops short
        case(x0=-0.3, v0=-2.0, m=0.5, k=2.0, b=1.0, x_d=0.4),  # moving away first
        case(x0=2.0, v0=-9.0, m=2.0, k=8.0, b=8.0, x_d=-1.0),
    ]  # critical, x_d != 0
    # Either side of the critical rule (relative 1e-9), never on it: 1e-10 inside, where the
    # critical formula is the answer, and 1e-8 outside, where it is off by about 5e-8.
    for scale in (1.0 + 1e-10, 1.0 + 1e-8, 1.0 - 1e-8):
        out.append(case(x0=1.0, v0=-3.0, m=1.0, k=4.0, b=4.0 * scale, x_d=0.0))
    out.append(
        case(x0=1.0, v0=0.0, m=1.0, k=4.0, b=4.0 * (1.0 - 1e-10), x_d=0.0)
    )  # critical: never
    out.append(case(x0=-1.5, v0=0.0, m=2.0, k=8.0, b=8.0 * (1.0 - 1e-10), x_d=0.5))  # never
    for _ in range(16):
        m, k = float(rng.uniform(0.2, 5.0)), float(rng.uniform(0.5, 100.0))
        zeta = float(rng.choice([rng.uniform(0.0, 0.9), rng.uniform(1.2, 4.0)]))
        x_d = float(rng.uniform(-1, 1))
        e0 = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.2, 2.0))
        v0 = float(rng.uniform(-6.0, 2.0) * math.sqrt(k / m) * e0)
        out.append(case(x0=x_d + e0, v0=v0, m=m, k=k, b=zeta * 2 * math.sqrt(k * m), x_d=x_d))
    return out


crossing_time = register(
    Exercise(
        "crossing_time",
        ("x0", "v0", "m", "k", "b", "x_d"),
        _ref_crossing_time,
        _cases_crossing_time,
        "float",
        rtol=1e-9,
        atol=1e-12,
        notebook=NOTEBOOK,
        forbidden=("pdlib.settling.crossing_time",),
        allow_infinity=True,
        answer="the first crossing time (in s, or math.inf)",
        mistakes=[
            Mistake(
                "always inf",
                lambda x0, v0, m, k, b, x_d: math.inf,
                'you returned inf, "it never gets there". Misconception I is about coming to '
                "rest on the target, which takes for ever; passing through it does not. An "
                "underdamped particle always crosses, at the first zero of "
                "e^{sigma t} (e0 cos(w_d t) + (v0 - sigma e0) / w_d sin(w_d t)), and a critically "
                "or overdamped one crosses once when it is thrown at the target fast enough.",
            ),
            Mistake(
                "never inf",
                _no_check_crossing,
                "your function returned a finite time where the particle never reaches the "
                "target: the root of your formula lies in the past (t <= 0) or does not exist. "
                "Critically damped, e0 + (v0 + g e0) t = 0 has a root t > 0 only when v0 + g e0 "
                "has the sign opposite to e0; overdamped, only when v0 / e0 is below the fast "
                "root. Otherwise the answer is math.inf.",
            ),
            Mistake(
                "ignores v0",
                lambda x0, v0, m, k, b, x_d: _ref_crossing_time(x0, 0.0, m, k, b, x_d),
                "your answer is the one for a particle released at rest. The initial velocity "
                "decides whether a critically or overdamped particle crosses at all (it must head "
                "for the target fast enough) and when an underdamped one does: keep v0 in the "
                "solution, through (v0 - sigma e0).",
            ),
            Mistake(
                "looser critical rule",
                _looser_rule_crossing,
                "near critical damping your answer is the critically damped one: you count b as "
                "critical within a band wider than the rule. b is critical only when "
                "|b - 2 sqrt(k m)| <= 1e-9 * 2 sqrt(k m) (relative 1e-9, as damping_regime and "
                "pdlib.regime decide); at relative 1e-8 from 2 sqrt(k m) use the over- or "
                "underdamped formula, whose crossing time differs from the critical one by more "
                "than the check's tolerance.",
            ),
            Mistake(
                "exact critical rule",
                _exact_rule_crossing,
                "near critical damping you used the over- or underdamped formula: floating-point b "
                "and 2 sqrt(k m) rarely compare equal. Count b as critical when it is within "
                "relative 1e-9 of 2 sqrt(k m), as damping_regime does: at relative 1e-10 below it "
                "the particle released at rest is critically damped and never crosses (math.inf).",
            ),
            Mistake(
                "slow rate",
                _slow_rate_crossing,
                "for the overdamped particle you used its slow root s_slow, as if it were "
                "critically damped at that rate. The slow mode wins late, but the crossing is "
                "decided by the fast one: e(t) = A e^{s_slow t} + B e^{s_fast t} with "
                "A = (v0 - s_fast e0) / (s_slow - s_fast) changes sign iff v0 / e0 < s_fast, at "
                "t = ln((v0 - s_slow e0) / (v0 - s_fast e0)) / (s_slow - s_fast).",
            ),
            Mistake(
                "underdamped formula everywhere",
                _underdamped_everywhere,
                "you used the underdamped formula t = atan2(e0 w_d, sigma e0 - v0) / w_d in every "
                "regime. It holds only while b < 2 sqrt(k m); otherwise w_d = sqrt(k/m - sigma^2) "
                "is not real (NaN) and the particle does not oscillate: it crosses once, at the "
                "root of the critically or overdamped solution, or never (math.inf).",
                detail=_regime_of,
            ),
        ],
    )
)
