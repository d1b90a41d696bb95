"""Checks for the exercise notebooks: ``pdlib.checks.<exercise>(student_function)``.

Each check calls the student's function on fixed and seeded random cases and compares the
answers with pdlib's own implementation (the same function the chapters use) at a stated
tolerance. It then

- prints one line with a tick and the number of cases passed, when every case is right;
- prints "not attempted yet" when the function still raises ``NotImplementedError`` (the
  student version of a notebook runs top to bottom);
- otherwise raises :class:`CheckFailed`, whose message names the case, what was expected and
  what came back, and, when a known mistake explains every answer, which misconception it is.

Checked questions (:mod:`pdlib.checks.questions`) sit beside the functions:
``pdlib.checks.choice(question_id, answer)`` for a multiple choice and
``pdlib.checks.number(question_id, value)`` for a number, with the same three outcomes.

The engine (:mod:`~pdlib.checks.engine`) and the one registry of items
(:mod:`~pdlib.checks.registry`) are apart from the content: one module per exercise notebook
in :mod:`pdlib.checks.content`. A check takes its time limit per case as an argument,
``pdlib.checks.steady_state(f, timeout=10)``; :data:`CASE_TIMEOUT` is the default.
"""

from __future__ import annotations

from . import content, engine, registry  # noqa: F401
from .cells import cell_name  # noqa: F401
from .engine import (  # noqa: F401
    CASE_TIMEOUT,
    STATUSES,
    Case,
    CheckFailed,
    Exercise,
    Mistake,
    case,
)
from .questions import Hint, Question, choice, number  # noqa: F401
from .registry import CATALOGUE, ITEMS, QUESTIONS, Item, register  # noqa: F401

# Every registered exercise is also ``pdlib.checks.<name>``: a new content module (and its
# import line in pdlib.checks.content) is all a new notebook's checks need.
globals().update(CATALOGUE)

__all__ = ["CheckFailed", "CATALOGUE", "STATUSES", *CATALOGUE]
