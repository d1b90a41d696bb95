"""The checks of ``exercises/07_tracking_exercises.ipynb``.

The notebook is on following a moving target: the lag behind a ramp, the target that removes it,
a held swing.

Its exercises and checked questions, in the notebook's order, registered in
:mod:`pdlib.checks.registry` when this module is imported.
"""

from __future__ import annotations

import math

import numpy as np

from ...tracking import feedforward, frequency
from ..engine import Exercise, Mistake, case
from ..registry import register

#: The exercise notebook these checks belong to (its stem).
NOTEBOOK = "07_tracking_exercises"


def _ref_ramp_lag(m, k, b, speed):
    return float(feedforward.ramp_lag(m, k, b, speed))


def _cases_ramp_lag(rng):
    out = [
        case(m=2.0, k=10.0, b=3.0, speed=-1.5),  # underdamped, moving towards -x
        case(m=1.0, k=4.0, b=4.0, speed=0.5),  # critically damped: lag 2 speed / omega_0
        case(m=0.5, k=50.0, b=2.0, speed=3.0),
        case(m=3.0, k=2.0, b=12.0, speed=0.8),
    ]  # overdamped
    for _ in range(12):
        out.append(
            case(
                m=float(rng.uniform(0.2, 5)),
                k=float(rng.uniform(0.5, 200)),
                b=float(rng.uniform(0.1, 30)),
                speed=float(rng.uniform(-5, 5)),
            )
        )
    return out


ramp_lag = register(
    Exercise(
        "ramp_lag",
        ("m", "k", "b", "speed"),
        _ref_ramp_lag,
        _cases_ramp_lag,
        "float",
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.tracking.feedforward.ramp_lag",
            "pdlib.model.steady_state",
            "pdlib.tracking.frequency.frequency_lag",
        ),
        answer="the lag L (in m)",
        mistakes=[
            Mistake(
                "b/m slip",
                lambda m, k, b, speed: b * speed / m,
                "your lag is b speed / m, the b/m slip of Misconception III again; check the "
                "units: b speed / m is an acceleration, not a length. At constant speed the "
                "spring must supply the damper's force, k L = b speed, so L = (b/k) speed.",
            ),
            Mistake(
                "mass for damping",
                lambda m, k, b, speed: m * speed / k,
                "you used the mass where the damping belongs (m speed / k is not a length). The "
                "particle moves at constant speed once it trails, so nothing accelerates and the "
                "mass drops out: the spring balances the damper, k L = b speed.",
            ),
            Mistake(
                "one over omega",
                lambda m, k, b, speed: speed / math.sqrt(k / m),
                "speed / omega_0 is the distance covered in 1/omega_0, a guess from the time "
                "scale. The lag time is b/k (from k L = b speed): 2 / omega_0 at critical "
                "damping, twice yours, and different again for any other damping.",
            ),
            Mistake(
                "mass over damping",
                lambda m, k, b, speed: m * speed / b,
                "m speed / b is a length, but not this one: it is the distance covered in the "
                "damper's time m/b. At constant speed nothing accelerates and the mass drops out; "
                "the spring balances the damper, k L = b speed, so L = (b/k) speed.",
            ),
        ],
    )
)


def _ref_feedforward_target(r, r_dot, r_ddot, m, k, b):
    return np.asarray(feedforward.feedforward_target(r, r_dot, r_ddot, m, k, b), dtype=float)


def _swing(t, amplitude, omega, phase, drift):
    """A sinusoid on a ramp, with its velocity and acceleration."""
    arg = omega * t + phase
    return (
        amplitude * np.sin(arg) + drift * t,
        amplitude * omega * np.cos(arg) + drift,
        -amplitude * omega**2 * np.sin(arg),
    )


def _cases_feedforward_target(rng):
    t = np.linspace(0.0, 2.0, 9)
    out = [
        case(r=0.5 * t**2, r_dot=t.copy(), r_ddot=np.ones_like(t), m=2.0, k=50.0, b=5.0),
        case(r=2.0 * t, r_dot=np.full_like(t, 2.0), r_ddot=np.zeros_like(t), m=1.0, k=4.0, b=4.0),
    ]
    r, r_dot, r_ddot = _swing(t, 1.0, 3.0, 0.0, 0.0)
    out.append(case(r=r, r_dot=r_dot, r_ddot=r_ddot, m=0.5, k=100.0, b=2.0))
    for _ in range(8):
        n = int(rng.integers(3, 25))
        t = np.sort(rng.uniform(0.0, 3.0, n))
        r, r_dot, r_ddot = _swing(
            t,
            rng.uniform(0.2, 2.0),
            rng.uniform(0.5, 8.0),
            rng.uniform(0, 2 * np.pi),
            rng.uniform(-1.0, 1.0),
        )
        out.append(
            case(
                r=r,
                r_dot=r_dot,
                r_ddot=r_ddot,
                m=float(rng.uniform(0.2, 5)),
                k=float(rng.uniform(1, 500)),
                b=float(rng.uniform(0.1, 40)),
            )
        )
    return out


feedforward_target = register(
    Exercise(
        "feedforward_target",
        ("r", "r_dot", "r_ddot", "m", "k", "b"),
        _ref_feedforward_target,
        _cases_feedforward_target,
        "array",
        notebook=NOTEBOOK,
        forbidden=("pdlib.tracking.feedforward.feedforward_target",),
        answer="the targets x_d, one per sample of r",
        mistakes=[
            Mistake(
                "no inertia",
                lambda r, r_dot, r_ddot, m, k, b: r + b * r_dot / k,
                "the inertia term m r'' / k is missing: without it the particle falls behind "
                "whenever the reference accelerates. Putting x = r into "
                "m x'' + b x' + k (x - x_d) = 0 gives x_d = r + (b r' + m r'') / k.",
            ),
            Mistake(
                "divided by m",
                lambda r, r_dot, r_ddot, m, k, b: r + (b * r_dot + m * r_ddot) / m,
                "you divided by the mass. The correction is the force b r' + m r'' that the "
                "spring k (x_d - r) must supply, so it is divided by the stiffness: "
                "x_d = r + (b r' + m r'') / k (a force over m is an acceleration, not a length).",
            ),
            Mistake(
                "sign",
                lambda r, r_dot, r_ddot, m, k, b: r - (b * r_dot + m * r_ddot) / k,
                "the correction has the wrong sign: the target must run ahead of the reference, "
                "in the direction it moves and accelerates, so that the spring pulls the particle "
                "along: x_d = r + (b r' + m r'') / k.",
            ),
            Mistake(
                "acceleration law without v_d",
                lambda r, r_dot, r_ddot, m, k, b: r + m * r_ddot / k,
                "that is the target r + m r'' / k of the acceleration law, which is right only "
                "together with the desired velocity v_d = r'. Here the damper acts on x' alone "
                "(no v_d), so its drag b r' must be folded into the target too: + b r' / k.",
            ),
        ],
    )
)


#: The control laws the exercise asks about, as :func:`pdlib.tracking.track` names them.
LAWS = ("none", "velocity", "acceleration")


def _lag(m, k, b, omega, sample_dt, feedforward, sample_at="end"):
    return float(frequency.frequency_lag(m, k, b, omega, feedforward, sample_dt, sample_at))


def _ref_held_swing_lag(m, k, b, omega, sample_dt, feedforward):
    return _lag(m, k, b, omega, sample_dt, feedforward)


def _cases_held_swing_lag(rng):
    out = [case(m=2.0, k=50.0, b=4.0, omega=3.0, sample_dt=1 / 60, feedforward="none")]  # generic
    out += [case(m=1.0, k=100.0, b=20.0, omega=2.0, sample_dt=0.1, feedforward=law) for law in LAWS]
    out += [
        case(m=2.0, k=50.0, b=4.0, omega=3.0, sample_dt=1 / 60, feedforward="velocity"),  # under
        case(m=0.5, k=10.0, b=8.0, omega=math.pi, sample_dt=1 / 60, feedforward="none"),  # over
        case(m=1.0, k=3600.0, b=120.0, omega=math.pi, sample_dt=1 / 60, feedforward="acceleration"),
    ]
    for _ in range(12):
        m, k = float(rng.uniform(0.2, 5.0)), float(rng.uniform(5.0, 5000.0))
        sample_dt = float(1.0 / rng.uniform(15.0, 240.0))
        out.append(
            case(
                m=m,
                k=k,
                b=float(rng.uniform(0.2, 2.5)) * 2.0 * math.sqrt(k * m),
                omega=float(rng.uniform(0.2, 1.5 / sample_dt)),
                sample_dt=sample_dt,
                feedforward=str(rng.choice(LAWS)),
            )
        )
    return out


held_swing_lag = register(
    Exercise(
        "held_swing_lag",
        ("m", "k", "b", "omega", "sample_dt", "feedforward"),
        _ref_held_swing_lag,
        _cases_held_swing_lag,
        "float",
        rtol=1e-9,
        atol=1e-12,
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.tracking.frequency.frequency_lag",
            "pdlib.tracking.frequency.frequency_response",
        ),
        answer="the lag (in s)",
        mistakes=[
            Mistake(
                "no hold",
                lambda m, k, b, omega, sample_dt, feedforward: _lag(
                    m, k, b, omega, 0.0, feedforward
                ),
                "your lag is the control law's alone, as if the controller saw the spline itself. "
                "It sees each sample held for a frame T, and the sample is the reference at the "
                "end of the frame: on average T/2 ahead. The hold multiplies H by e^{i omega T / "
                "2} sinc, so subtract T/2 from the law's lag; no choice of gains removes that "
                "part.",
            ),
            Mistake(
                "hold behind",
                lambda m, k, b, omega, sample_dt, feedforward: _lag(
                    m, k, b, omega, sample_dt, feedforward, "start"
                ),
                "you made the hold delay the reference by half a frame, which is the hold of a "
                "sample taken at the start of its frame. Here each frame holds the sample at its "
                "end, the reference T - sigma ahead at the time sigma into the frame: on average "
                "T/2 ahead, so the lag is the law's lag minus T/2.",
            ),
            Mistake(
                "whole frame",
                lambda m, k, b, omega, sample_dt, feedforward: (
                    _lag(m, k, b, omega, 0.0, feedforward) - sample_dt
                ),
                "you shifted by a whole frame. The held sample is T - sigma ahead at the time "
                "sigma into its frame, and sigma runs evenly through [0, T): the average lead is "
                "T/2, not T.",
            ),
            Mistake(
                "ignores feedforward",
                lambda m, k, b, omega, sample_dt, feedforward: _lag(
                    m, k, b, omega, sample_dt, "none"
                ),
                "your lag is the one of the law without feedforward, whatever law was asked for. "
                "The velocity law has H = (k + b s) / (m s^2 + b s + k) and full feedforward H = 1 "
                "(no lag of its own: only the hold's -T/2 is left), with s = i omega.",
            ),
            Mistake(
                "radians",
                lambda m, k, b, omega, sample_dt, feedforward: (
                    omega * _lag(m, k, b, omega, sample_dt, feedforward)
                ),
                "your answer is the phase lag in radians. A lag in seconds is the phase divided by "
                "the angular frequency: -arg(H) / omega.",
            ),
        ],
    )
)
