"""Calling a student's function on an exercise's cases: :mod:`pdlib.protocol`, by its old name.

Judging the outcomes against the reference is :meth:`pdlib.checks.engine.Exercise.judge`'s
job, in whichever process holds the reference: the student's kernel for the in-notebook checks,
the grader's own process for grading.
"""

from ..protocol import (
    KINDS,
    Outcome,
    TooSlow,
    outcomes_from_json,
    outcomes_to_json,
    run_cases,
    time_limit,
)

__all__ = ["KINDS", "Outcome", "TooSlow", "outcomes_from_json", "outcomes_to_json", "run_cases",
           "time_limit"]
