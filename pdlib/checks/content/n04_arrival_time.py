"""The checks of ``exercises/04_arrival_time_exercises.ipynb``.

The notebook is on Misconception II: one set of gains drives several keyframe segments.

Its exercises and checked questions, in the notebook's order, registered in
:mod:`pdlib.checks.registry` when this module is imported.
"""

from __future__ import annotations

import math

import numpy as np

from ... import analytic, bvp, settling
from ..engine import Exercise, Mistake, case
from ..questions import Question
from ..registry import register

#: The exercise notebook these checks belong to (its stem).
NOTEBOOK = "04_arrival_time_exercises"


closer_start_settles = register(
    Question(
        "closer_start_settles",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c", "d"),
        key="d80a737bd0572bcc854ecbc7392819a63fcb0704c00b7d1e82a9481ff898abca",
        feedback={
            "38307fc96ec2a3ddf18ffdfd2d467aeb93c81878d2d88e0c4f008617aa588892":
                "That is Misconception II: the gains alone do not set the arrival time. With the "
                "same spring, the time to settle within eps depends on where (and how fast) the "
                "particle starts.",
            "3d3eadfc08b39260b6b77d6a0310dc2b8d7d0064785a87c98396641ebb6c6e09":
                "The distance decays exponentially, not linearly: starting ten times closer saves "
                "a roughly fixed amount of time (about ln(10) / g, less the polynomial factor's "
                "help), not nine tenths of it.",
            "ffd52ea1cb0dfe2637cc191391a008410462946a534305f907323e07021e828e":
                "Both start at rest, so neither has a run-up; the particle that starts farther "
                "away has to shrink its distance by a larger factor before it is within eps, and "
                "takes longer.",
        },
    )
)


#: Points of the time grid on which the first entry into the band is located (a wrong answer).
_ENTRY_GRID = 20001


def _arrays(*values):
    return (np.asarray(v, dtype=float) for v in values)


def _settling_times(x0, v0, x_d, m, k, b, eps):
    """The settling time of every segment, as pdlib computes it."""
    return np.atleast_1d(
        np.asarray(settling.time_to_within(eps, x0, v0, m, k, b, x_d), dtype=float)
    )


def _ref_slowest_segment(x0, v0, x_d, m, k, b, eps):
    return int(np.argmax(_settling_times(x0, v0, x_d, m, k, b, eps)))


def _first_entry_times(x0, v0, x_d, m, k, b, eps):
    """The first time each segment is within ``eps`` of its target (on a fine grid)."""
    x0, v0, x_d = _arrays(x0, v0, x_d)
    settle = _settling_times(x0, v0, x_d, m, k, b, eps)
    t = settle[:, None] * np.linspace(0.0, 1.0, _ENTRY_GRID)[None, :]
    x, _ = analytic.response(t, x0[:, None], v0[:, None], m, k, b, x_d[:, None])
    inside = np.abs(x - x_d[:, None]) <= eps
    first = t[np.arange(settle.size), inside.argmax(axis=1)]
    return np.where(inside.any(axis=1), first, settle)


def _slowest_by_first_entry(x0, v0, x_d, m, k, b, eps):
    return int(np.argmax(_first_entry_times(x0, v0, x_d, m, k, b, eps)))


def _slowest_towards_origin(x0, v0, x_d, m, k, b, eps):
    return int(
        np.argmax(_settling_times(x0, v0, np.zeros_like(np.asarray(x_d, float)), m, k, b, eps))
    )


def _keyframes(x0, v0, x_d, m, k, b, eps):
    return case(
        x0=np.array(x0, float),
        v0=np.array(v0, float),
        x_d=np.array(x_d, float),
        m=m,
        k=k,
        b=b,
        eps=eps,
    )


def _well_separated(case, margin=1.05):
    """Whether the slowest segment settles clearly last: a grid-based solution finds it too."""
    times = np.sort(case.call(_settling_times))
    return bool(np.all(np.isfinite(times)) and times[-1] > margin * times[-2] > 0)


def _cases_slowest_segment(rng):
    b_light = 0.3 * 2.0 * math.sqrt(4.0 * 1.0)  # damping ratio 0.3 for m = 1, k = 4
    out = [
        # generic, underdamped (zeta = 0.3): the first into the band is not the last to stay
        # (the third case's keyframes with m and k doubled: the same motion)
        _keyframes(
            [0.0, 1.0, 2.0, -1.0],
            [1.0, 0.0, -1.0, -0.5],
            [0.5, -0.5, 1.9, 0.0],
            2.0,
            8.0,
            0.3 * 2.0 * math.sqrt(8.0 * 2.0),
            0.01,
        ),
        # the chapter's keyframes, critically damped: the farthest is not the slowest
        _keyframes(
            [1.0, 0.3, -1.5, 1.0], [0.0, 0.0, 2.0, -2.5], [0.0, 0.0, 0.0, 0.0], 1.0, 4.0, 4.0, 0.01
        ),
        # targets away from the origin: the distance that counts is x0 - x_d
        _keyframes(
            [2.0, -1.0, 0.5, 1.2], [0.0, 1.0, -0.5, 0.5], [1.6, 0.2, -0.6, 0.0], 2.0, 8.0, 8.0, 0.02
        ),
        # underdamped: the first segment into the band is not the last to stay in it
        _keyframes(
            [0.0, 1.0, 2.0, -1.0],
            [1.0, 0.0, -1.0, -0.5],
            [0.5, -0.5, 1.9, 0.0],
            1.0,
            4.0,
            b_light,
            0.01,
        ),
        # overdamped: a slow start away from the target costs more than a long way at rest
        _keyframes(
            [0.5, 3.0, -0.2, 1.0, 0.0],
            [2.0, 0.0, -1.5, 0.0, -3.0],
            [0.0, 1.0, 0.0, 0.0, 0.5],
            1.0,
            2.0,
            6.0,
            0.01,
        ),
    ]
    while len(out) < 16:
        n = int(rng.integers(3, 7))
        m, k = float(rng.uniform(0.3, 4.0)), float(rng.uniform(1.0, 100.0))
        zeta = float(rng.choice([1.0, rng.uniform(0.15, 0.8), rng.uniform(1.3, 3.0)]))
        x_d = rng.uniform(-2.0, 2.0, n)
        x0 = x_d + rng.choice([-1.0, 1.0], n) * rng.uniform(0.1, 2.0, n)
        v0 = rng.uniform(-3.0, 3.0, n) * math.sqrt(k / m)
        case = _keyframes(
            x0, v0, x_d, m, k, zeta * 2.0 * math.sqrt(k * m), float(rng.uniform(0.005, 0.05))
        )
        if _well_separated(case):
            out.append(case)
    return out


slowest_segment = register(
    Exercise(
        "slowest_segment",
        ("x0", "v0", "x_d", "m", "k", "b", "eps"),
        _ref_slowest_segment,
        _cases_slowest_segment,
        "float",
        rtol=0.0,
        atol=0.0,
        notebook=NOTEBOOK,
        forbidden=("pdlib.settling.time_to_within",),
        answer="the index of the slowest segment (counted from 0)",
        mistakes=[
            Mistake(
                "farthest",
                lambda x0, v0, x_d, m, k, b, eps: int(np.argmax(np.abs(np.subtract(x0, x_d)))),
                "you picked the segment that starts farthest from its target. With the same gains "
                "the settling time still depends on the whole initial state: a segment that starts "
                "nearer but moving away from its target (or thrown past it) can settle later. "
                "Compute every segment's settling time from its own (x0 - x_d, v0) and compare "
                "those (Misconception II).",
            ),
            Mistake(
                "fastest start",
                lambda x0, v0, x_d, m, k, b, eps: int(np.argmax(np.abs(v0))),
                "you picked the segment with the largest initial speed |v0|. The speed alone does "
                "not decide: heading for the target shortens the approach, heading away lengthens "
                "it, and the distance x0 - x_d counts as well. Compute every segment's settling "
                "time from its whole initial state (Misconception II).",
            ),
            Mistake(
                "first",
                lambda x0, v0, x_d, m, k, b, eps: 0,
                "you returned 0, the first segment, on a case where another one settles later. "
                "Which segment is slowest depends on the initial states: compute each settling "
                "time.",
            ),
            Mistake(
                "last",
                lambda x0, v0, x_d, m, k, b, eps: len(x0) - 1,
                "you returned the last index, on a case where another segment settles later. Which "
                "segment is slowest depends on the initial states: compute each settling time.",
            ),
            Mistake(
                "first entry",
                _slowest_by_first_entry,
                "you compared the first times each segment comes within eps of its target. An "
                "underdamped particle enters the band and leaves it again on its overshoot; it has "
                "settled only after its last exit, from which on |x - x_d| <= eps for ever.",
            ),
            Mistake(
                "towards the origin",
                _slowest_towards_origin,
                "your segments all seem to head for 0: you measured the distance from the origin "
                "instead of from each segment's own target. By the change of variable of the "
                "non-zero-target chapter a segment is the motion towards 0 from (x0 - x_d, v0).",
            ),
            Mistake(
                "counted from 1",
                lambda x0, v0, x_d, m, k, b, eps: (
                    _ref_slowest_segment(x0, v0, x_d, m, k, b, eps) + 1
                ),
                "your index is one too large: Python counts from 0, so the first segment is index "
                "0 and the last len(x0) - 1. numpy.argmax already returns such an index: do not "
                "add 1.",
            ),
        ],
    )
)


def _segment_stiffness(x0, v0, x_d, m, eps, deadline):
    """Each segment's critically damped stiffness that puts it at ``eps`` at the deadline."""
    k, _ = bvp.arrival_gains(x0, v0, x_d, deadline, eps, m)
    return np.atleast_1d(np.asarray(k, dtype=float))


def _ref_stiffness_for_deadline(x0, v0, x_d, m, eps, deadline):
    return float(np.max(_segment_stiffness(x0, v0, x_d, m, eps, deadline)))


def _one_segment(pick):
    """The stiffness of the one segment that ``pick(x0, v0, x_d)`` chooses, alone."""

    def stiffness(x0, v0, x_d, m, eps, deadline):
        return float(_segment_stiffness(x0, v0, x_d, m, eps, deadline)[pick(x0, v0, x_d)])

    return stiffness


def _ignoring_v0(x0, v0, x_d, m, eps, deadline):
    return _ref_stiffness_for_deadline(
        x0, np.zeros_like(np.asarray(v0, float)), x_d, m, eps, deadline
    )


def _softest(x0, v0, x_d, m, eps, deadline):
    return float(np.min(_segment_stiffness(x0, v0, x_d, m, eps, deadline)))


def _segments(x0, v0, x_d, m, eps, deadline):
    return case(
        x0=np.array(x0, float),
        v0=np.array(v0, float),
        x_d=np.array(x_d, float),
        m=m,
        eps=eps,
        deadline=deadline,
    )


def _cases_stiffness_for_deadline(rng):
    out = [
        # the farthest segment decides, but its velocity still counts
        _segments(
            [0.2, 2.5, -1.0, 0.0], [0.5, 0.3, -0.2, 0.0], [0.0, 0.0, 0.0, -0.8], 2.0, 0.02, 0.5
        ),
        # at rest, and two moving away: the fast start away from the target decides
        _segments([1.0, 0.0, -0.5], [0.0, -0.5, -6.0], [0.0, 1.5, 0.5], 1.0, 0.01, 1.0),
        # from rest, the first segment neither the softest nor the stiffest
        _segments([1.0, 2.0, 0.4], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 1.5, 0.02, 0.8),
        # the first segment decides; the second is farther
        _segments([-1.0, 3.0, 0.5], [-8.0, 0.0, 1.0], [0.0, 1.0, 0.0], 0.5, 0.005, 2.0),
        _segments([1.0, 2.0], [0.0, 0.0], [0.0, 0.0], 1.0, 0.01, 2.0),  # from rest: the farther
    ]
    while len(out) < 16:
        n = int(rng.integers(2, 7))
        x_d = rng.uniform(-2.0, 2.0, n)
        e0 = rng.choice([-1.0, 1.0], n) * rng.uniform(0.2, 2.0, n)
        deadline = float(rng.uniform(0.3, 3.0))
        away = np.where(rng.uniform(size=n) < 0.25, 0.0, rng.uniform(0.0, 3.0, n))
        v0 = np.sign(e0) * away * np.abs(e0) / deadline  # at rest or moving away from the target
        out.append(
            _segments(
                x_d + e0,
                v0,
                x_d,
                float(rng.uniform(0.2, 5.0)),
                float(rng.uniform(0.005, 0.05)),
                deadline,
            )
        )
    return out


stiffness_for_deadline = register(
    Exercise(
        "stiffness_for_deadline",
        ("x0", "v0", "x_d", "m", "eps", "deadline"),
        _ref_stiffness_for_deadline,
        _cases_stiffness_for_deadline,
        "float",
        rtol=1e-8,
        atol=1e-10,
        notebook=NOTEBOOK,
        forbidden=("pdlib.bvp.arrival_gains", "pdlib.settling.time_to_within"),
        lambert_w=True,
        answer="the stiffness k (in N/m)",
        mistakes=[
            Mistake(
                "first segment",
                _one_segment(lambda x0, v0, x_d: 0),
                "your stiffness gets the first segment in on time, but not every segment: the same "
                "spring is slower on a segment that starts farther away or moving away from its "
                "target. Solve for each segment's stiffness and take the largest; the worst "
                "segment decides (Misconception II).",
            ),
            Mistake(
                "farthest segment",
                _one_segment(lambda x0, v0, x_d: int(np.argmax(np.abs(x0 - x_d)))),
                "you solved for the segment that starts farthest from its target. From rest that "
                "one would decide, but here a nearer segment that starts moving away needs a "
                "stiffer spring. Solve every segment with its own (x0 - x_d, v0) and take the "
                "largest.",
            ),
            Mistake(
                "ignores v0",
                _ignoring_v0,
                "your stiffness is the one for segments that all start at rest. A segment still "
                "moving away from its target at the keyframe (carried by the previous segment) "
                "needs a stiffer spring: e(T) = e^{-g T} (e0 + (v0 + g e0) T) keeps v0 "
                "(Misconception II: the arrival time depends on the initial state, not only on the "
                "gains).",
            ),
            Mistake(
                "softest",
                _softest,
                "you took the smallest of the segments' stiffnesses: that spring gets only the "
                "easiest segment there by the deadline. Every segment must settle in time, so the "
                "largest stiffness decides.",
            ),
        ],
    )
)
