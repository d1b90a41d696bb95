"""The checking engine: run a student's function on an exercise's cases and report.

:class:`Exercise` calls the function on each :class:`Case` under a time limit of
:data:`CASE_TIMEOUT` seconds, compares the answers with the reference at the exercise's
tolerance, names a known :class:`Mistake` when one explains the answer, prints or raises
:class:`CheckFailed`, and records every outcome as one JSON line in the file named by
:data:`RESULTS_ENV`, if that environment variable is set.
"""

from __future__ import annotations

import json
import os
import zlib
from dataclasses import dataclass, field
from typing import Any, Callable, NamedTuple

import numpy as np

from .running import Outcome, run_cases
from .transfer import Refused

#: Seconds a single case may run before it is stopped and reported as too slow.
CASE_TIMEOUT = 3.0

#: Environment variable naming the file where outcomes are recorded (JSON lines).
RESULTS_ENV = "PDLIB_CHECK_RESULTS"

STATUSES = ("passed", "failed", "not attempted", "error", "flagged")


class CheckFailed(AssertionError):
    """A check found a wrong answer. In a notebook it shows as its message alone."""

    def __init__(self, message: str, status: str = "failed"):
        super().__init__(message)
        self.status = status

    def _render_traceback_(self):  # IPython shows this instead of a traceback
        return [str(self)]


def _record(exercise: str, status: str, message: str) -> None:
    path = os.environ.get(RESULTS_ENV)
    if path:
        with open(path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps({"exercise": exercise, "status": status, "message": message}) + "\n")


def _fmt(value: Any) -> str:
    if isinstance(value, np.ndarray):
        with np.printoptions(precision=10, threshold=8, edgeitems=3):
            return f"array(shape={value.shape}) {np.array2string(value, separator=', ')}"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, tuple):
        return "(" + ", ".join(_fmt(v) for v in value) + ")"
    return repr(value)


def _number_problem(got) -> str | None:
    """Describe why ``got`` is not a single real number, or return None."""
    if isinstance(got, np.ndarray) and got.ndim == 0:
        got = got[()]
    if isinstance(got, (bool, np.bool_)) or not isinstance(got, (int, float, np.integer, np.floating)):
        return f"expected a single number (float), got {type(got).__name__} {_fmt(got)}"
    return None


def _refused(value) -> str:
    """The type name of a refused value in ``value`` (top level or one level down), or ''."""
    if isinstance(value, Refused):
        return value.type_name
    if isinstance(value, (tuple, list)):
        return next((v.type_name for v in value if isinstance(v, Refused)), "")
    return ""


@dataclass(frozen=True)
class Case:
    """One call of the student's function: keyword arguments in the exercise's order."""

    kwargs: dict

    def call(self, func):
        """Call ``func`` positionally (students may rename parameters), on copies of arrays."""
        return func(*(v.copy() if isinstance(v, np.ndarray) else v for v in self.kwargs.values()))

    def args(self) -> list:
        """The arguments in the exercise's order."""
        return list(self.kwargs.values())

    def __str__(self):
        return ", ".join(f"{k}={_fmt(v)}" for k, v in self.kwargs.items())


@dataclass(frozen=True)
class Mistake:
    """A known wrong answer, written as a function, and the hint it deserves."""

    name: str
    func: Callable
    hint: str


@dataclass
class Exercise:
    """One exercise: its signature, reference, cases, comparison and known mistakes."""

    name: str
    params: tuple[str, ...]
    reference: Callable
    make_cases: Callable[[np.random.Generator], list[Case]]
    kind: str  # "float", "array", "str", "pair"
    rtol: float = 1e-9
    atol: float = 1e-12
    choices: tuple[str, ...] = ()
    mistakes: list[Mistake] = field(default_factory=list)
    notebook: str = ""
    #: Points a correct answer earns in the gradebook.
    points: int = 1
    #: Dotted pdlib names a solution may not use: the reference itself and its equivalents.
    forbidden: tuple[str, ...] = ()

    def cases(self, seed: int | None = None) -> list[Case]:
        """The cases: fixed ones plus random ones from ``seed``.

        Without a seed the random cases are the same on every run (the in-notebook check);
        the grader passes a fresh seed for every grading run.
        """
        key = sum(map(ord, self.name))
        rng = np.random.default_rng(key if seed is None else [int(seed), zlib.crc32(self.name.encode())])
        return self.make_cases(rng)

    def _shape_problem(self, got, expected) -> str | None:
        """Describe a wrong type or shape, or return None when the form is right."""
        refused = _refused(got)
        if refused:
            return (f"your function returned an instance of {refused}, which is not plain data: "
                    f"return Python or numpy numbers, strings, tuples, lists or numpy arrays")
        if self.kind == "str":
            if not isinstance(got, str):
                return f"expected a string (one of {', '.join(map(repr, self.choices))}), got {type(got).__name__} {_fmt(got)}"
            if got not in self.choices:
                return f"expected one of {', '.join(map(repr, self.choices))}, got {got!r}"
            return None
        if self.kind == "float":
            return _number_problem(got)
        if self.kind == "pair":
            if not isinstance(got, (tuple, list)) or len(got) != 2:
                return f"expected a tuple of two numbers (x_new, v_new), got {type(got).__name__} {_fmt(got)}"
            for part in got:
                problem = _number_problem(part)
                if problem:
                    return "in the returned pair, " + problem
            return None
        if self.kind == "array":
            arr = np.asarray(expected)
            if not isinstance(got, np.ndarray):
                return (f"expected a numpy array of shape {arr.shape} (one value per time), got "
                        f"{type(got).__name__} {_fmt(got)}")
            if got.shape != arr.shape:
                return f"expected an array of shape {arr.shape}, got shape {got.shape}"
            if not np.issubdtype(got.dtype, np.number):
                return f"expected an array of numbers, got dtype {got.dtype}"
            return None
        raise AssertionError(self.kind)

    def _values(self, answer) -> np.ndarray:
        if self.kind == "pair":
            return np.array([float(answer[0]), float(answer[1])])
        return np.asarray(answer, dtype=float)

    def _matches(self, got, expected) -> bool:
        if self.kind == "str":
            return got == expected
        g, e = self._values(got), self._values(expected)
        return bool(np.all(np.abs(g - e) <= self.atol + self.rtol * np.abs(e)))

    def _hint(self, case: Case, got, answers) -> str | None:
        """The hint of the known mistake that explains the student's answers best.

        A mistake must reproduce the wrong answer on the failing case; among those, the one that
        also reproduces the student's answers on the most other cases wins (two mistakes can
        agree on one case and differ on the next). ``answers`` pairs each case with the value
        the student's function returned on it.
        """
        candidates = [mk for mk in self.mistakes if self._same(case, mk.func, got)]
        if len(candidates) <= 1:
            return candidates[0].hint if candidates else None
        return max(candidates, key=lambda mk: sum(self._same(c, mk.func, a) for c, a in answers)).hint

    def _same(self, case: Case, func, got) -> bool:
        """Whether ``func`` gives the answer ``got`` on ``case``."""
        try:
            wrong = case.call(func)
        except Exception:
            return False
        return self._shape_problem(wrong, got) is None and self._shape_problem(got, wrong) is None \
            and self._matches(got, wrong)

    def tolerance(self) -> str:
        if self.kind == "str":
            return "exactly"
        return f"to within relative {self.rtol:g}, absolute {self.atol:g}"

    def __call__(self, student) -> None:
        """Check ``student`` on the fixed cases: print the verdict, or raise :class:`CheckFailed`."""
        head = f"✘ {self.name} is not right yet."
        if not callable(student):
            message = (f"{head}\nThe check needs your function itself: call "
                       f"pdlib.checks.{self.name}({self.name}), without parentheses after "
                       f"the name; got {type(student).__name__} {_fmt(student)}.")
            _record(self.name, "failed", message)
            raise CheckFailed(message)
        cases = self.cases()
        verdict = self.judge(cases, run_cases(student, [c.args() for c in cases], CASE_TIMEOUT))
        _record(self.name, verdict.status, verdict.message)
        if verdict.status in ("passed", "not attempted"):
            print(verdict.message)
            return
        raise CheckFailed(verdict.message, status=verdict.status)

    def judge(self, cases: list[Case], outcomes: list[Outcome]) -> "Verdict":
        """The verdict on a student's outcomes, one per case, against the reference.

        Runs wherever the reference runs: the in-notebook check calls it in the student's
        kernel, the grader in its own process on outcomes sent back from the submission's kernel.
        ``not attempted`` only when every case raised ``NotImplementedError``; otherwise the
        first case that went wrong decides the message.
        """
        head = f"✘ {self.name} is not right yet."
        if outcomes and all(o.kind == "missing" for o in outcomes):
            return Verdict("error", f"{head}\nThe notebook defines no function named {self.name}.")
        if all(o.kind == "not implemented" for o in outcomes):
            return Verdict("not attempted", f"… {self.name}: not attempted yet. Replace the line "
                           f"raise NotImplementedError(...) with your solution, then run this cell again.")
        answers = [(c, o.value) for c, o in zip(cases, outcomes) if o.kind == "value"]
        for case, outcome in zip(cases, outcomes):
            call = f"{self.name}({case})"
            if outcome.kind == "not implemented":
                return Verdict("failed", f"{head}\nFor {call} your function raised NotImplementedError, "
                               f"though it answers other cases: the solution is incomplete.")
            if outcome.kind == "too slow":
                return Verdict("failed", f"{head}\nFor {call} your function was still running after "
                               f"{CASE_TIMEOUT:g} s and was stopped. Look for a loop that never "
                               f"ends, or a very small time step.")
            if outcome.kind == "raised":
                where = outcome.where()
                return Verdict("error", f"{head}\nFor {call} your function raised {outcome.error}"
                               + (f"\n  at {where}" if where else ""))
            got, expected = outcome.value, case.call(self.reference)
            problem = self._shape_problem(got, expected)
            if problem:
                return Verdict("failed", f"{head}\nFor {call} {problem}.")
            if self.kind != "str" and not np.all(np.isfinite(self._values(got))):
                return Verdict("failed", f"{head}\nFor {call} your function returned {_fmt(got)}, "
                               f"which is not finite (NaN or infinity); expected {_fmt(expected)}.")
            if not self._matches(got, expected):
                hint = self._hint(case, got, answers)
                lines = [head, f"For {call}",
                         f"  expected {_fmt(expected)}",
                         f"  but got  {_fmt(got)}"
                         + ("" if self.kind == "str" else f"   (compared {self.tolerance()})")]
                if hint:
                    lines.append(f"Hint: {hint}")
                return Verdict("failed", "\n".join(lines))
        return Verdict("passed", f"✔ {self.name}: all {len(cases)} cases passed ({self.tolerance()}).")


class Verdict(NamedTuple):
    """A check's status (one of :data:`STATUSES`) and the message that explains it."""

    status: str
    message: str
