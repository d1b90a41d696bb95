"""Tracking a keyframed reference motion with a PD controller (the paper's section 6).

An animator's keyframes are interpolated by a cubic spline, :class:`ReferenceMotion`. The spline
is sampled every ``sample_dt`` (the display rate), each sample is held as the controller's target
for one sample interval, and the particle is integrated at the finer step ``dt`` by one of
pdlib's methods (:func:`track`). Three control laws differ in how much of the reference they
feed forward (:data:`FEEDFORWARD`): none, the reference's velocity, or its velocity and its
acceleration.

- :mod:`~pdlib.tracking.reference`: :class:`ReferenceMotion`, the spline through the keyframes.
- :mod:`~pdlib.tracking.simulation`: :func:`track`, sample-and-hold tracking with each law, and
  its result :class:`Tracking`.
- :mod:`~pdlib.tracking.frequency`: :func:`frequency_response` and :func:`frequency_lag`, what
  the three laws do to a sinusoidal reference, hold included, and :func:`stiffness_for_error`,
  the spring a given accuracy needs, and :func:`simulated_response`, the same gain measured by
  integration.
- :mod:`~pdlib.tracking.metrics`: :func:`lag`, :func:`rms_error` and :func:`max_error`, the
  measures of a tracked run.
- :mod:`~pdlib.tracking.sweeps`: :func:`stiffness_sweep`, all three laws measured over a range of
  stiffnesses.
- :mod:`~pdlib.tracking.feedforward`: :func:`ramp_lag`, the lag behind a target moving at
  constant speed, and :func:`feedforward_target`, the target that removes every lag.
"""

from __future__ import annotations

from .feedforward import feedforward_target, ramp_lag
from .frequency import frequency_lag, frequency_response, simulated_response, stiffness_for_error
from .metrics import lag, max_error, rms_error
from .reference import BOUNDARY_CONDITIONS, ReferenceMotion
from .simulation import FEEDFORWARD, SAMPLE_AT, Tracking, track
from .sweeps import StiffnessSweep, stiffness_sweep

__all__ = [
    "FEEDFORWARD",
    "SAMPLE_AT",
    "BOUNDARY_CONDITIONS",
    "ReferenceMotion",
    "Tracking",
    "track",
    "frequency_response",
    "frequency_lag",
    "stiffness_for_error",
    "simulated_response",
    "lag",
    "rms_error",
    "max_error",
    "StiffnessSweep",
    "stiffness_sweep",
    "ramp_lag",
    "feedforward_target",
]
