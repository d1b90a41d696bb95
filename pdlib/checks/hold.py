"""The exercise on the lag behind a swinging reference that is sampled and held every frame.

Its reference is :func:`pdlib.tracking.frequency.frequency_lag` with ``sample_at="end"``, the
tracking chapter's hold: the lag of the control law minus half a frame. It is registered in
:data:`pdlib.checks.catalogue.CATALOGUE`.
"""

from __future__ import annotations

import math

from ..tracking import frequency
from .catalogue import CATALOGUE
from .engine import Case, Exercise, Mistake

#: The control laws the exercise asks about, as :func:`pdlib.tracking.track` names them.
LAWS = ("none", "velocity", "acceleration")


def _case(**kw):
    return Case(kw)


def _lag(m, k, b, omega, sample_dt, feedforward, sample_at="end"):
    return float(frequency.frequency_lag(m, k, b, omega, feedforward, sample_dt, sample_at))


def _ref_held_swing_lag(m, k, b, omega, sample_dt, feedforward):
    return _lag(m, k, b, omega, sample_dt, feedforward)


def _cases_held_swing_lag(rng):
    out = [_case(m=1.0, k=100.0, b=20.0, omega=2.0, sample_dt=0.1, feedforward=law) for law in LAWS]
    out += [_case(m=2.0, k=50.0, b=4.0, omega=3.0, sample_dt=1 / 60, feedforward="velocity"),   # under
            _case(m=0.5, k=10.0, b=8.0, omega=math.pi, sample_dt=1 / 60, feedforward="none"),   # over
            _case(m=1.0, k=3600.0, b=120.0, omega=math.pi, sample_dt=1 / 60, feedforward="acceleration")]
    for _ in range(12):
        m, k = float(rng.uniform(0.2, 5.0)), float(rng.uniform(5.0, 5000.0))
        sample_dt = float(1.0 / rng.uniform(15.0, 240.0))
        out.append(_case(m=m, k=k, b=float(rng.uniform(0.2, 2.5)) * 2.0 * math.sqrt(k * m),
                         omega=float(rng.uniform(0.2, 1.5 / sample_dt)), sample_dt=sample_dt,
                         feedforward=str(rng.choice(LAWS))))
    return out


held_swing_lag = Exercise(
    "held_swing_lag", ("m", "k", "b", "omega", "sample_dt", "feedforward"), _ref_held_swing_lag,
    _cases_held_swing_lag, "float", rtol=1e-9, atol=1e-12, notebook="07_tracking_exercises",
    forbidden=("pdlib.tracking.frequency.frequency_lag", "pdlib.tracking.frequency.frequency_response"),
    mistakes=[
        Mistake("no hold", lambda m, k, b, omega, sample_dt, feedforward: _lag(m, k, b, omega, 0.0, feedforward),
                "your lag is the control law's alone, as if the controller saw the spline itself. "
                "It sees each sample held for a frame T, and the sample is the reference at the end "
                "of the frame: on average T/2 ahead. The hold multiplies H by e^{i omega T / 2} "
                "sinc, so subtract T/2 from the law's lag; no choice of gains removes that part."),
        Mistake("hold behind", lambda m, k, b, omega, sample_dt, feedforward:
                _lag(m, k, b, omega, sample_dt, feedforward, "start"),
                "you made the hold delay the reference by half a frame, which is the hold of a "
                "sample taken at the start of its frame. Here each frame holds the sample at its "
                "end, the reference T - sigma ahead at the time sigma into the frame: on average "
                "T/2 ahead, so the lag is the law's lag minus T/2."),
        Mistake("whole frame", lambda m, k, b, omega, sample_dt, feedforward:
                _lag(m, k, b, omega, 0.0, feedforward) - sample_dt,
                "you shifted by a whole frame. The held sample is T - sigma ahead at the time sigma "
                "into its frame, and sigma runs evenly through [0, T): the average lead is T/2, "
                "not T."),
        Mistake("ignores feedforward", lambda m, k, b, omega, sample_dt, feedforward:
                _lag(m, k, b, omega, sample_dt, "none"),
                "your lag is the one of the law without feedforward, whatever law was asked for. "
                "The velocity law has H = (k + b s) / (m s^2 + b s + k) and full feedforward H = 1 "
                "(no lag of its own: only the hold's -T/2 is left), with s = i omega."),
        Mistake("radians", lambda m, k, b, omega, sample_dt, feedforward:
                omega * _lag(m, k, b, omega, sample_dt, feedforward),
                "your answer is the phase lag in radians. A lag in seconds is the phase divided by "
                "the angular frequency: -arg(H) / omega."),
    ],
)

CATALOGUE[held_swing_lag.name] = held_swing_lag
