"""The exercise on where a pendulum under plain joint PD comes to rest: short of its reference.

Its reference is :func:`pdlib.arm.pendulum.rest_angle`, the root of
``kp (q_ref - q) = m g l sin q``; it is registered in :data:`pdlib.checks.catalogue.CATALOGUE`.
"""

from __future__ import annotations

import math

from ..arm import pendulum
from .catalogue import CATALOGUE
from .engine import Case, Exercise, Mistake

G = 9.81


def _case(**kw):
    return Case(kw)


def _ref_pendulum_rest_angle(q_ref, kp, m, l, g):
    return float(pendulum.rest_angle(q_ref, kp, m, l, g))


def _gravity_pushing_up(q_ref, kp, m, l, g):
    """The resting angle of ``kp (q_ref - q) = -m g l sin q``: measured from the upward vertical,
    that is the pendulum's own equation."""
    return math.pi + _ref_pendulum_rest_angle(q_ref - math.pi, kp, m, l, g)


def _cases_pendulum_rest_angle(rng):
    out = [_case(q_ref=math.pi / 2, kp=4 * G * 0.5, m=1.0, l=0.5, g=G),   # held horizontal
           _case(q_ref=0.3, kp=50.0, m=2.0, l=0.8, g=G),                  # a small angle
           _case(q_ref=-2.5, kp=60.0, m=1.5, l=1.2, g=G),                 # above the horizontal
           _case(q_ref=3.0, kp=100.0, m=1.0, l=1.5, g=G),                 # nearly upright
           _case(q_ref=1.0, kp=5.0, m=0.2, l=0.4, g=1.62),                # on the Moon
           _case(q_ref=1.0, kp=10.0, m=1.0, l=1.0, g=0.0)]                # no gravity: no sag
    for _ in range(12):
        m, l = float(rng.uniform(0.2, 5.0)), float(rng.uniform(0.2, 2.0))
        kp = m * G * max(l, 1.0) * float(rng.uniform(1.3, 10.0))
        out.append(_case(q_ref=float(rng.uniform(-3.0, 3.0)), kp=kp, m=m, l=l, g=G))
    return out


pendulum_rest_angle = Exercise(
    "pendulum_rest_angle", ("q_ref", "kp", "m", "l", "g"), _ref_pendulum_rest_angle,
    _cases_pendulum_rest_angle, "float", rtol=1e-9, atol=1e-10, notebook="09_articulated_exercises",
    forbidden=("pdlib.arm.pendulum.rest_angle",),
    mistakes=[
        Mistake("no sag", lambda q_ref, kp, m, l, g: q_ref,
                "you returned q_ref, as if the joint were the particle of the earlier chapters with "
                "nothing else pushing on it. Gravity pulls with the torque -m g l sin q, and at rest "
                "the spring has to carry it: kp (q_ref - q) = m g l sin q. The pendulum sags short "
                "of its reference, the way a constant force moves a spring's resting point by F/k; "
                "only gravity compensation removes the sag."),
        Mistake("small angle", lambda q_ref, kp, m, l, g: kp * q_ref / (kp + m * g * l),
                "you replaced sin q by q (the small-angle approximation), which gives "
                "kp q_ref / (kp + m g l). At these angles sin q is far from q: solve "
                "kp (q_ref - q) = m g l sin q itself, for example with scipy.optimize.brentq between "
                "q_ref - m g l / kp and q_ref + m g l / kp (|sin q| <= 1 keeps the root there)."),
        Mistake("gravity at the reference", lambda q_ref, kp, m, l, g: q_ref - m * g * l * math.sin(q_ref) / kp,
                "you evaluated the weight's torque at the reference angle: q = q_ref - m g l "
                "sin(q_ref) / kp. The load depends on where the pendulum actually rests, at q, not "
                "at q_ref; that is one step of a fixed-point iteration, not its solution. Solve "
                "kp (q_ref - q) = m g l sin q for q."),
        Mistake("gravity sign", _gravity_pushing_up,
                "your pendulum rests beyond its reference, pushed away from the downward vertical: "
                "the gravity torque has the wrong sign. With q measured from hanging straight down, "
                "gravity's torque is -m g l sin q (it pulls towards q = 0), so at rest "
                "kp (q_ref - q) = + m g l sin q."),
        Mistake("no lever arm", lambda q_ref, kp, m, l, g: _ref_pendulum_rest_angle(q_ref, kp, m, 1.0, g),
                "the weight m g acts at the distance l from the pivot, so its torque is "
                "m g l sin q (N m), not m g sin q (N)."),
    ],
)

CATALOGUE[pendulum_rest_angle.name] = pendulum_rest_angle
