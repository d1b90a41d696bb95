"""pdlib: the PD-controlled particle of Allen & Faloutsos, executable.

The top level re-exports what the chapters use most; the modules hold the rest:

- :mod:`pdlib.model`: the particle's parameters (natural frequency, damping ratio, regime,
  critical damping, steady state);
- :mod:`pdlib.analytic`: closed-form motion in every regime;
- :mod:`pdlib.steps`: the one-step map of each integration method;
- :mod:`pdlib.integrators`: the batched :func:`simulate` over those maps;
- :mod:`pdlib.stability`: update matrices and stability limits of those methods;
- :mod:`pdlib.settling`: the time after which the particle stays within a distance of its target;
- :mod:`pdlib.tracking`: keyframed reference motions tracked by a PD controller;
- :mod:`pdlib.lambertw` and :mod:`pdlib.bvp`: the boundary-value solve for exact arrival times;
- :mod:`pdlib.keyframes`: keyframes reached exactly on time, one solved spring per segment;
- :mod:`pdlib.arm` (with :mod:`pdlib.arm.pendulum`): articulated bodies and computed-torque control;
- :mod:`pdlib.checks` and :mod:`pdlib.exercises`: the exercises' checks, student versions, grader;
- :mod:`pdlib.figures`: one function per figure of the paper.
"""

from . import (
    analytic,
    arm,
    bvp,
    integrators,
    keyframes,
    lambertw,
    model,
    settling,
    stability,
    steps,
    tracking,
)
from .analytic import response
from .bvp import arrival_gains, arrival_gains_with_velocity, reachable_end_velocities
from .integrators import METHODS, Trajectory, simulate
from .model import critical_damping, damping_ratio, natural_frequency, regime, steady_state
from .settling import time_to_within
from .stability import stability_limit
from .tracking import ReferenceMotion, track

__all__ = [
    "analytic",
    "arm",
    "bvp",
    "integrators",
    "keyframes",
    "lambertw",
    "model",
    "steps",
    "settling",
    "stability",
    "tracking",
    "response",
    "simulate",
    "Trajectory",
    "METHODS",
    "natural_frequency",
    "damping_ratio",
    "critical_damping",
    "regime",
    "steady_state",
    "time_to_within",
    "stability_limit",
    "arrival_gains",
    "arrival_gains_with_velocity",
    "reachable_end_velocities",
    "ReferenceMotion",
    "track",
]

__version__ = "0.1.0"
