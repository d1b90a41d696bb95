"""The checking engine: run a student's function on an exercise's cases and report.

:class:`Exercise` calls the function on each :class:`Case` under a time limit of
:data:`CASE_TIMEOUT` seconds, compares the answers with the reference at the exercise's
tolerance, names a known :class:`Mistake` when one explains the answer, prints or raises
:class:`CheckFailed`, and records every outcome as one JSON line in the file named by
:data:`RESULTS_ENV`, if that environment variable is set.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

#: Seconds a single case may run before it is stopped and reported as too slow.
CASE_TIMEOUT = 3.0

#: Environment variable naming the file where outcomes are recorded (JSON lines).
RESULTS_ENV = "PDLIB_CHECK_RESULTS"

STATUSES = ("passed", "failed", "not attempted", "error")


class CheckFailed(AssertionError):
    """A check found a wrong answer. In a notebook it shows as its message alone."""

    def __init__(self, message: str, status: str = "failed"):
        super().__init__(message)
        self.status = status

    def _render_traceback_(self):  # IPython shows this instead of a traceback
        return [str(self)]


class _TooSlow(BaseException):
    """Raised inside the student's function when a case runs past :data:`CASE_TIMEOUT`."""


@contextlib.contextmanager
def _time_limit(seconds: float):
    """Interrupt the block after ``seconds`` (only possible in the main thread on POSIX)."""
    usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable:
        yield
        return

    def alarm(signum, frame):
        raise _TooSlow()

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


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


@dataclass(frozen=True)
class Case:
    """One call of the student's function: keyword arguments in the exercise's order."""

    kwargs: dict

    def call(self, func):
        """Call ``func`` positionally (students may rename parameters), on copies of arrays."""
        return func(*(v.copy() if isinstance(v, np.ndarray) else v for v in self.kwargs.values()))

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
    cases: Callable[[], list[Case]]
    kind: str  # "float", "array", "str", "pair"
    rtol: float = 1e-9
    atol: float = 1e-12
    choices: tuple[str, ...] = ()
    mistakes: list[Mistake] = field(default_factory=list)
    notebook: str = ""

    def _shape_problem(self, got, expected) -> str | None:
        """Describe a wrong type or shape, or return None when the form is right."""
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

    def _hint(self, case: Case, got, student, cases) -> str | None:
        """The hint of the known mistake that explains the student's answers best.

        A mistake must reproduce the wrong answer on the failing case; among those, the one that
        also reproduces the student's answers on the most other cases wins (two mistakes can
        agree on one case and differ on the next).
        """
        candidates = [mk for mk in self.mistakes if self._same(case, mk.func, got)]
        if len(candidates) <= 1:
            return candidates[0].hint if candidates else None
        answers = []
        for other in cases:
            try:
                with _time_limit(CASE_TIMEOUT):
                    answers.append((other, other.call(student)))
            except BaseException:
                continue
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
        try:
            passed = self._run(student)
        except CheckFailed as exc:
            _record(self.name, exc.status, str(exc))
            raise
        if passed is None:
            message = (f"… {self.name}: not attempted yet. Replace the line "
                       f"raise NotImplementedError(...) with your solution, then run this cell again.")
            print(message)
            _record(self.name, "not attempted", message)
            return
        message = f"✔ {self.name}: all {passed} cases passed ({self.tolerance()})."
        print(message)
        _record(self.name, "passed", message)

    def _run(self, student) -> int | None:
        head = f"✘ {self.name} is not right yet."
        if not callable(student):
            raise CheckFailed(f"{head}\nThe check needs your function itself: call "
                              f"pdlib.checks.{self.name}({self.name}), without parentheses after "
                              f"the name; got {type(student).__name__} {_fmt(student)}.")
        cases = self.cases()
        for case in cases:
            expected = case.call(self.reference)
            start = time.perf_counter()
            try:
                with _time_limit(CASE_TIMEOUT):
                    got = case.call(student)
            except NotImplementedError:
                return None
            except _TooSlow:
                raise CheckFailed(f"{head}\nFor {self.name}({case}) your function was still running "
                                  f"after {CASE_TIMEOUT:g} s and was stopped. Look for a loop that "
                                  f"never ends, or a very small time step.") from None
            except Exception as exc:
                raise CheckFailed(f"{head}\nFor {self.name}({case}) your function raised "
                                  f"{type(exc).__name__}: {exc}", status="error") from None
            elapsed = time.perf_counter() - start
            if elapsed > CASE_TIMEOUT:  # no alarm available (e.g. not the main thread)
                raise CheckFailed(f"{head}\nFor {self.name}({case}) your function took "
                                  f"{elapsed:.1f} s (the limit is {CASE_TIMEOUT:g} s).")
            problem = self._shape_problem(got, expected)
            if problem:
                raise CheckFailed(f"{head}\nFor {self.name}({case}) {problem}.")
            if self.kind != "str" and not np.all(np.isfinite(self._values(got))):
                raise CheckFailed(f"{head}\nFor {self.name}({case}) your function returned "
                                  f"{_fmt(got)}, which is not finite (NaN or infinity); expected "
                                  f"{_fmt(expected)}.")
            if not self._matches(got, expected):
                hint = self._hint(case, got, student, cases)
                lines = [head, f"For {self.name}({case})",
                         f"  expected {_fmt(expected)}",
                         f"  but got  {_fmt(got)}"
                         + ("" if self.kind == "str" else f"   (compared {self.tolerance()})")]
                if hint:
                    lines.append(f"Hint: {hint}")
                raise CheckFailed("\n".join(lines))
        return len(cases)
