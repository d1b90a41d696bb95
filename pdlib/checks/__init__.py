"""Checks for the exercise notebooks: ``pdlib.checks.<exercise>(student_function)``.

Each check calls the student's function on fixed and seeded random cases and compares the
answers with pdlib's own implementation (the same function the chapters use) at a stated
tolerance. It then

- prints one line with a tick and the number of cases passed, when every case is right;
- prints "not attempted yet" when the function still raises ``NotImplementedError`` (the
  student version of a notebook runs top to bottom);
- otherwise raises :class:`CheckFailed`, whose message names the case, what was expected and
  what came back, and, when the answer matches a known mistake, which misconception it shows.

Every outcome is also appended as one JSON line to the file named by the environment variable
``PDLIB_CHECK_RESULTS``, if it is set; the grader (``python -m pdlib.exercises grade``) reads it.

Checked questions (:mod:`pdlib.checks.questions`) sit beside the functions:
``pdlib.checks.choice(question_id, answer)`` for a multiple choice and
``pdlib.checks.number(question_id, value)`` for a number, with the same three outcomes.
"""

from __future__ import annotations

import sys
import types

from . import engine
from .catalogue import (
    CATALOGUE,
    arrival_stiffness,
    computed_torque,
    critical_damping,
    critically_damped_position,
    damping_regime,
    max_stable_dt,
    pd_force,
    semi_implicit_euler_step,
    steady_state,
    time_to_within,
)
from .arrival import slowest_segment, stiffness_for_deadline
from .engine import RESULTS_ENV, STATUSES, Case, CheckFailed, Exercise, Mistake
from .engine_springs import lerp_max_stable_rate, smooth_damp_lag, smooth_time_for_deadline
from .hold import held_swing_lag
from .joints import inertia_scaled_gains
from .offset import position_with_target
from .sag import pendulum_rest_angle
from .stable_pd import stable_pd_max_stiffness
from .stepping import semi_implicit_max_dt
from .timing import ExerciseWithInfinity, crossing_time, setpoint_for_end_velocity
from .tracking import feedforward_target, ramp_lag
from . import question_bank
from .questions import QUESTIONS, Hint, Question, choice, number


class _ChecksModule(types.ModuleType):
    """``pdlib.checks.CASE_TIMEOUT`` reads and sets the engine's time limit per case (seconds)."""

    @property
    def CASE_TIMEOUT(self) -> float:
        return engine.CASE_TIMEOUT

    @CASE_TIMEOUT.setter
    def CASE_TIMEOUT(self, seconds: float) -> None:
        engine.CASE_TIMEOUT = seconds

    def __dir__(self):
        return sorted({*super().__dir__(), "CASE_TIMEOUT"})


sys.modules[__name__].__class__ = _ChecksModule

__all__ = ["CheckFailed", "CATALOGUE", "STATUSES", *CATALOGUE]
