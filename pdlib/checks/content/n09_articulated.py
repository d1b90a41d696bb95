"""The checks of ``exercises/09_articulated_exercises.ipynb``.

The notebook is on the articulated body: computed torque, inertia-scaled gains and the sag under
gravity.

Its exercises and checked questions, in the notebook's order, registered in
:mod:`pdlib.checks.registry` when this module is imported.
"""

from __future__ import annotations

import math

from ...arm import control, pendulum
from ..engine import Exercise, Mistake, case
from ..questions import Question
from ..registry import register

#: The exercise notebook these checks belong to (its stem).
NOTEBOOK = "09_articulated_exercises"


def _ref_computed_torque(q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g):
    return float(pendulum.computed_torque(q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g))


def _gravity_torque(angle, m, length, g):
    """The torque that holds the pendulum still at ``angle``: ``m g l sin(angle)``."""
    return float(pendulum.inverse_dynamics(angle, 0.0, m, length, g))


def _gravity_at(angle, q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g):
    """The computed torque with its gravity term taken at ``angle`` rather than at ``q``."""
    return _ref_computed_torque(q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, 0.0) + (
        _gravity_torque(angle, m, length, g)
    )


def _cases_computed_torque(rng):
    out = [
        case(
            q=-0.7,
            qd=0.3,
            q_ref=-0.2,
            qd_ref=-0.6,
            qdd_ref=-1.5,
            kp=60.0,
            kd=14.0,
            m=1.5,
            l=0.8,
            g=9.81,
        ),
        case(
            q=0.3,
            qd=0.0,
            q_ref=0.5,
            qd_ref=0.0,
            qdd_ref=0.0,
            kp=25.0,
            kd=10.0,
            m=1.0,
            l=1.0,
            g=9.81,
        ),
        case(
            q=1.2,
            qd=-0.5,
            q_ref=1.0,
            qd_ref=0.4,
            qdd_ref=2.0,
            kp=100.0,
            kd=20.0,
            m=2.0,
            l=0.5,
            g=9.81,
        ),
    ]
    for _ in range(12):
        q, qd, qr, qdr, qddr = (float(a) for a in rng.uniform(-2, 2, 5))
        out.append(
            case(
                q=q,
                qd=qd,
                q_ref=qr,
                qd_ref=qdr,
                qdd_ref=qddr,
                kp=float(rng.uniform(1, 200)),
                kd=float(rng.uniform(1, 30)),
                m=float(rng.uniform(0.2, 5)),
                l=float(rng.uniform(0.1, 2)),
                g=9.81,
            )
        )
    return out


computed_torque = register(
    Exercise(
        "computed_torque",
        ("q", "qd", "q_ref", "qd_ref", "qdd_ref", "kp", "kd", "m", "l", "g"),
        _ref_computed_torque,
        _cases_computed_torque,
        "float",
        notebook=NOTEBOOK,
        forbidden=("pdlib.arm.pendulum.computed_torque",),
        answer="the torque (in N m)",
        mistakes=[
            Mistake(
                "no gravity compensation",
                lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g: _ref_computed_torque(
                    q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, 0.0
                ),
                "missing gravity compensation: without + m g l sin(q) the pendulum sags below its "
                "reference, and the error no longer obeys e'' + kd e' + kp e = 0.",
            ),
            Mistake(
                "independent PD",
                lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g: (
                    kp * (q_ref - q) + kd * (qd_ref - qd)
                ),
                "that is plain joint PD, with no model: computed torque multiplies the desired "
                "acceleration by the inertia m l^2 and adds the gravity torque m g l sin(q).",
            ),
            Mistake(
                "no feedforward",
                lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g: _ref_computed_torque(
                    q, qd, q_ref, qd_ref, 0.0, kp, kd, m, length, g
                ),
                "the reference acceleration qdd_ref is missing: without it the joint lags a moving "
                "reference (feedforward, as in the tracking chapter).",
            ),
            Mistake(
                "gravity at reference",
                lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g: _gravity_at(
                    q_ref, q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g
                ),
                "you compensate gravity at the reference angle; the exact law cancels the gravity "
                "torque at the actual angle, m g l sin(q).",
            ),
            Mistake(
                "small angle",
                lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g: (
                    _ref_computed_torque(q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, 0.0)
                    + m * g * length * q
                ),
                "you compensate gravity with m g l q, the small-angle approximation sin q = q. It "
                "holds only near the bottom (at q = 0.3 rad, q overstates sin q by 1.5 %, at 1.2 "
                "rad by 29 %): the leftover torque m g l (sin q - q) acts on the joint, and the "
                "error no longer obeys e'' + kd e' + kp e = 0. Cancel the gravity torque exactly: "
                "m g l sin(q).",
            ),
            Mistake(
                "error sign",
                # the feedback of q_ref on q: the reference and the state swap places
                lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g: (
                    _ref_computed_torque(q_ref, qd_ref, q, qd, qdd_ref, kp, kd, m, length, 0.0)
                    + _gravity_torque(q, m, length, g)
                ),
                "the error terms have the wrong sign: with e = q_ref - q the feedback is "
                "kp (q_ref - q) + kd (qd_ref - qd).",
            ),
            Mistake(
                "degrees",
                lambda q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g: _gravity_at(
                    math.radians(q), q, qd, q_ref, qd_ref, qdd_ref, kp, kd, m, length, g
                ),
                "you converted q to radians before the sine (math.radians, or * pi / 180), as if "
                "it were in degrees. The angles here are in radians already, and math.sin takes "
                "radians: the gravity torque is m g l sin(q).",
            ),
        ],
    )
)


gravity_sag = register(
    Question(
        "gravity_sag",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c", "d"),
        key="7ff0d860f3c9468b0f01e868cbdc2010b8220a943c359dae304017061f74e0a7",
        feedback={
            "415c34e0e844097f4ced6096f7146932ea1b0b046c8bf194ec87b6e4915658e0":
                "With kd > 0 the damper takes energy out of every swing: the pendulum comes to "
                "rest, only not at q_ref.",
            "4384fd0c07d95e1dc6b2472642713a847f1263a907cb8476fbdee87ea338aea1":
                "Without the gravity term the PD part must hold the pendulum up by itself, and a "
                "spring pushes only when it is stretched: at rest kp (q_ref - q) = (g/l) sin q, so "
                "q cannot be q_ref (unless sin q_ref = 0). A steady-state error, like "
                "Misconception III's offset.",
            "eb6fad23269c5559384fb8c77500901d1dae55dc9eea97c2ce550fb081e27e80":
                "A stiffer spring needs less stretch to give the same torque: the offset, roughly "
                "(g/l) sin(q_ref) / kp, shrinks as kp grows. It never vanishes, though.",
        },
    )
)


def _ref_inertia_scaled_gains(inertia, zeta, omega):
    k, b = control.inertia_scaled_gains(inertia, zeta, omega)
    return float(k), float(b)


def _cases_inertia_scaled_gains(rng):
    out = [
        case(inertia=0.5, zeta=0.7, omega=10.0),
        case(inertia=2.0, zeta=1.0, omega=3.0),
        case(inertia=0.05, zeta=1.2, omega=20.0),
        case(inertia=4.0, zeta=0.0, omega=2.5),
    ]
    for _ in range(12):
        out.append(
            case(
                inertia=float(10 ** rng.uniform(-2, 1)),
                zeta=float(rng.uniform(0.1, 2.0)),
                omega=float(rng.uniform(0.5, 50)),
            )
        )
    return out


inertia_scaled_gains = register(
    Exercise(
        "inertia_scaled_gains",
        ("inertia", "zeta", "omega"),
        _ref_inertia_scaled_gains,
        _cases_inertia_scaled_gains,
        "pair",
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.arm.control.inertia_scaled_gains",
            "pdlib.arm.control.inertia_scaled_gains_unchecked",
        ),
        answer="the gains (k, b)",
        mistakes=[
            Mistake(
                "per unit inertia",
                lambda inertia, zeta, omega: (omega**2, 2 * zeta * omega),
                "your gains are those of a unit inertia (the per-unit-inertia gains kp, kd of "
                "computed torque). On a joint of inertia I they give the frequency omega / sqrt(I) "
                "and the damping ratio zeta / sqrt(I); scale both: k = I omega^2, "
                "b = 2 zeta omega I.",
            ),
            Mistake(
                "b not scaled",
                lambda inertia, zeta, omega: (inertia * omega**2, 2 * zeta * omega),
                "you scaled the stiffness by the inertia but not the damping. The damping ratio is "
                "b / (2 sqrt(k I)), so with k = I omega^2 the damping is b = 2 zeta omega I.",
            ),
            Mistake(
                "k = I omega",
                lambda inertia, zeta, omega: (inertia * omega, 2 * zeta * omega * inertia),
                "k = I omega has the wrong units (N m s/rad, a damping): the natural frequency is "
                "sqrt(k / I), so the stiffness is k = I omega^2.",
            ),
            Mistake(
                "unit-mass critical damping",
                lambda inertia, zeta, omega: (
                    inertia * omega**2,
                    2 * zeta * math.sqrt(inertia * omega**2),
                ),
                "you took b = 2 zeta sqrt(k), the critical damping of a unit mass. Critical "
                "damping is 2 sqrt(k I): b = 2 zeta sqrt(k I) = 2 zeta omega I.",
            ),
        ],
    )
)


G = 9.81


def _ref_pendulum_rest_angle(q_ref, kp, m, length, g):
    return float(pendulum.rest_angle(q_ref, kp, m, length, g))


def _gravity_pushing_up(q_ref, kp, m, length, g):
    """The resting angle of ``kp (q_ref - q) = -m g l sin q``: measured from the upward vertical,
    that is the pendulum's own equation."""
    return math.pi + _ref_pendulum_rest_angle(q_ref - math.pi, kp, m, length, g)


def _cases_pendulum_rest_angle(rng):
    out = [
        case(q_ref=0.3, kp=50.0, m=2.0, l=0.8, g=G),  # a small angle
        case(q_ref=math.pi / 2, kp=4 * G * 0.5, m=1.0, l=0.5, g=G),  # held horizontal
        case(q_ref=-2.5, kp=60.0, m=1.5, l=1.2, g=G),  # above the horizontal
        case(q_ref=3.0, kp=100.0, m=1.0, l=1.5, g=G),  # nearly upright
        case(q_ref=1.0, kp=5.0, m=0.2, l=0.4, g=1.62),  # on the Moon
        case(q_ref=1.0, kp=10.0, m=1.0, l=1.0, g=0.0),
    ]  # no gravity: no sag
    for _ in range(12):
        m, length = float(rng.uniform(0.2, 5.0)), float(rng.uniform(0.2, 2.0))
        kp = m * G * max(length, 1.0) * float(rng.uniform(1.3, 10.0))
        out.append(case(q_ref=float(rng.uniform(-3.0, 3.0)), kp=kp, m=m, l=length, g=G))
    return out


pendulum_rest_angle = register(
    Exercise(
        "pendulum_rest_angle",
        ("q_ref", "kp", "m", "l", "g"),
        _ref_pendulum_rest_angle,
        _cases_pendulum_rest_angle,
        "float",
        rtol=1e-9,
        atol=1e-10,
        notebook=NOTEBOOK,
        forbidden=("pdlib.arm.pendulum.rest_angle",),
        answer="the resting angle (in rad)",
        mistakes=[
            Mistake(
                "no sag",
                lambda q_ref, kp, m, length, g: q_ref,
                "you returned q_ref, as if the joint were the particle of the earlier chapters "
                "with nothing else pushing on it. Gravity pulls with the torque -m g l sin q, and "
                "at rest the spring has to carry it: kp (q_ref - q) = m g l sin q. The pendulum "
                "sags short of its reference, the way a constant force moves a spring's resting "
                "point by F/k; only gravity compensation removes the sag.",
            ),
            Mistake(
                "small angle",
                lambda q_ref, kp, m, length, g: kp * q_ref / (kp + m * g * length),
                "you replaced sin q by q (the small-angle approximation), which gives kp q_ref / "
                "(kp + m g l). At these angles sin q is far from q: solve kp (q_ref - q) = m g l "
                "sin q itself, for example with scipy.optimize.brentq between q_ref - m g l / kp "
                "and q_ref + m g l / kp (|sin q| <= 1 keeps the root there).",
            ),
            Mistake(
                "gravity at the reference",
                lambda q_ref, kp, m, length, g: q_ref - m * g * length * math.sin(q_ref) / kp,
                "you evaluated the weight's torque at the reference angle: q = q_ref - m g l "
                "sin(q_ref) / kp. The load depends on where the pendulum actually rests, at q, not "
                "at q_ref; that is one step of a fixed-point iteration, not its solution. Solve "
                "kp (q_ref - q) = m g l sin q for q.",
            ),
            Mistake(
                "gravity sign",
                _gravity_pushing_up,
                "your pendulum rests beyond its reference, pushed away from the downward vertical: "
                "the gravity torque has the wrong sign. With q measured from hanging straight "
                "down, gravity's torque is -m g l sin q (it pulls towards q = 0), so at rest kp "
                "(q_ref - q) = + m g l sin q.",
            ),
            Mistake(
                "no lever arm",
                lambda q_ref, kp, m, length, g: _ref_pendulum_rest_angle(q_ref, kp, m, 1.0, g),
                "the weight m g acts at the distance l from the pivot, so its torque is "
                "m g l sin q (N m), not m g sin q (N).",
            ),
            Mistake(
                "degrees",
                lambda q_ref, kp, m, length, g: math.degrees(
                    _ref_pendulum_rest_angle(q_ref, kp, m, length, g)
                ),
                "your angle is in degrees. q_ref is in radians, and so is the answer (math.sin and "
                "numpy measure angles in radians): return the angle without math.degrees or "
                "* 180 / pi.",
            ),
        ],
    )
)
