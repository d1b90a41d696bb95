"""The checking engine: run a student's function on an exercise's cases and report.

:class:`Exercise` calls the function on each :class:`Case` under a time limit of
:data:`CASE_TIMEOUT` seconds, compares the answers with the reference at the exercise's
tolerance, names a known :class:`Mistake` when one explains the answer, prints or raises
:class:`CheckFailed`, and records every outcome as one JSON line in the file named by
:data:`RESULTS_ENV`, if that environment variable is set.

Answers are accepted in the forms :data:`RETURN_RULES` states. Values in messages are
abbreviated: a sequence of more than :data:`PREVIEW_ITEMS` numbers shows only its ends.

Examples
--------
>>> _fmt(np.linspace(0.0, 5.0, 11))
'array(shape=(11,)) [0.0, 0.5, 1.0, ..., 4.0, 4.5, 5.0]'
>>> _fmt([1.0, 2.0])
'[1.0, 2.0]'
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

STATUSES = ("passed", "failed", "not attempted", "error", "flagged", "review")

#: The forms an answer may take, as every exercise's docstring states them (and the checks accept).
RETURN_RULES = (
    "An array-valued answer may be any array_like of the right shape: it is converted with "
    "numpy.asarray, so a list of floats will do. A pair may be a tuple or any sequence of two "
    "numbers (a list, or a numpy array of two). A number may be a Python or numpy scalar "
    "(a 0-d array counts too)."
)

#: Sequences longer than this are shown in messages by their first and last few items.
PREVIEW_ITEMS = 6

#: Relative distance within which a wrong number counts as close (a solver stopped early).
CLOSE_RTOL = 1e-4

_PREVIEW_ENDS = 3
_MAX_CHARS = 240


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


def _clip(text: str) -> str:
    return text if len(text) <= _MAX_CHARS else text[: _MAX_CHARS - 3] + "..."


def _items(values: list, open_: str, close: str) -> str:
    """``values`` formatted between brackets, the middle left out when there are many."""
    if len(values) > PREVIEW_ITEMS:
        shown = [_fmt(v) for v in values[:_PREVIEW_ENDS]] + ["..."] + [_fmt(v) for v in values[-_PREVIEW_ENDS:]]
    else:
        shown = [_fmt(v) for v in values]
    return open_ + ", ".join(shown) + ("," if close == ")" and len(values) == 1 else "") + close


def _fmt(value: Any) -> str:
    """A short readable form of ``value`` for a message: long sequences show only their ends.

    Examples
    --------
    >>> _fmt(list(range(11)))
    'list(len=11) [0, 1, 2, ..., 8, 9, 10]'
    >>> _fmt((np.float64(0.5), 2))
    '(0.5, 2)'
    >>> _fmt(np.zeros((2, 4)))
    'array(shape=(2, 4)) [0.0, 0.0, 0.0, ..., 0.0, 0.0, 0.0]'
    """
    if isinstance(value, np.ndarray):
        if value.ndim == 0:
            return f"array(shape=()) {_fmt(value[()])}"
        if value.ndim == 1 or value.size > PREVIEW_ITEMS:
            return _clip(f"array(shape={value.shape}) {_items(value.ravel().tolist(), '[', ']')}")
        return _clip(f"array(shape={value.shape}) {_nested(value.tolist())}")
    if isinstance(value, (bool, np.bool_)):
        return repr(bool(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, (complex, np.complexfloating)):
        return repr(complex(value))
    if isinstance(value, (list, tuple)):
        open_, close = ("[", "]") if isinstance(value, list) else ("(", ")")
        label = f"{type(value).__name__}(len={len(value)}) " if len(value) > PREVIEW_ITEMS else ""
        return _clip(label + _items(list(value), open_, close))
    return _clip(repr(value))


def _what(value) -> str:
    """``value`` with its type named, unless the short form already names it."""
    text = _fmt(value)
    name = type(value).__name__
    return text if isinstance(value, np.ndarray) or text.startswith(name + "(") else f"{name} {text}"


def _nested(values) -> str:
    """A small nested list (a 2-d array of at most :data:`PREVIEW_ITEMS` numbers)."""
    if isinstance(values, list):
        return "[" + ", ".join(_nested(v) for v in values) + "]"
    return _fmt(values)


def _num(x: float) -> str:
    """A tolerance as people write it: ``1e-9``, ``2.5e-5``, ``0.01``, ``0``."""
    if x != 0 and abs(x) < 1e-3:
        mantissa, exponent = f"{x:e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    return f"{x:g}"


def _complex_problem(got, lambert_w: bool) -> str:
    """Why a complex answer is refused where a real number is expected, and what to do."""
    parts = np.asarray(got)
    real = np.all(parts.imag == 0)
    text = (f"expected real numbers, got the complex values {_fmt(got)}" if parts.ndim else
            f"expected a real number (float), got the complex value {_fmt(got)}")
    if lambert_w:
        text += (": scipy.special.lambertw returns a complex number (complex dtype) even where "
                 "W_k of a real argument is real (W_0 for z >= -1/e, W_{-1} for -1/e <= z < 0)")
        if real:
            return text + "; take its real part, lambertw(z, k).real"
        return text + ("; a non-zero imaginary part means the argument is outside that real range "
                       "(below -1/e, or positive for W_{-1}): check the argument and the branch")
    if real:
        return text + ", whose imaginary part is 0: return its real part, value.real"
    return text + ("; a real answer has no imaginary part: look for the square root or logarithm "
                   "of a negative number")


def _number_problem(got, lambert_w: bool = False) -> str | None:
    """Describe why ``got`` is not a single real number, or return None."""
    if isinstance(got, np.ndarray) and got.ndim == 0:
        got = got[()]
    if isinstance(got, (complex, np.complexfloating)):
        return _complex_problem(got, lambert_w)
    if isinstance(got, (bool, np.bool_)) or not isinstance(got, (int, float, np.integer, np.floating)):
        return f"expected a single number (a Python or numpy scalar), got {_what(got)}"
    return None


def _array_problem(got, shape: tuple, lambert_w: bool = False) -> str | None:
    """Describe why ``got`` is not an array_like of numbers of ``shape``, or return None."""
    what = _what(got)
    if got is None or isinstance(got, (str, bytes)):
        return f"expected an array of numbers of shape {shape}, got {what}"
    try:
        arr = np.asarray(got)
    except (ValueError, TypeError) as exc:
        return (f"expected an array of numbers of shape {shape}, got {what}, which numpy.asarray "
                f"cannot turn into an array ({str(exc).split('.')[0]}): give every row the same "
                f"length and fill it with numbers")
    if arr.dtype.kind == "c":
        return "in the returned array, " + _complex_problem(arr, lambert_w)
    if arr.dtype.kind not in "iuf":
        return (f"expected an array of numbers of shape {shape}, got {what}, which numpy.asarray "
                f"turns into an array of dtype {arr.dtype}, not of numbers")
    if arr.shape != shape:
        return f"expected an array of shape {shape} (one value per time), got shape {arr.shape}"
    return None


def _pair_problem(got, lambert_w: bool = False) -> str | None:
    """Describe why ``got`` is not a sequence of two real numbers, or return None."""
    if isinstance(got, np.ndarray):
        ok = got.ndim == 1 and len(got) == 2
    else:
        ok = isinstance(got, (tuple, list)) and len(got) == 2
    if not ok:
        return (f"expected a tuple of two numbers (or any sequence of two: a list, a numpy array "
                f"of two), got {_what(got)}")
    for part in got:
        problem = _number_problem(part, lambert_w)
        if problem:
            return "in the returned pair, " + problem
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
    #: Whether a solution may use the Lambert W function (a complex answer then names ``.real``).
    lambert_w: bool = False

    def cases(self, seed: int | None = None) -> list[Case]:
        """The cases: fixed ones plus random ones from ``seed``.

        Without a seed the random cases are the same on every run (the in-notebook check);
        the grader passes a fresh seed for every grading run.
        """
        key = sum(map(ord, self.name))
        rng = np.random.default_rng(key if seed is None else [int(seed), zlib.crc32(self.name.encode())])
        return self.make_cases(rng)

    def _shape_problem(self, got, expected) -> str | None:
        """Describe a wrong type or shape, or return None when the form is right.

        The forms accepted are those of :data:`RETURN_RULES`.
        """
        refused = _refused(got)
        if refused:
            return (f"your function returned an instance of {refused}, which is not plain data: "
                    f"return Python or numpy numbers, strings, tuples, lists or numpy arrays")
        if self.kind == "str":
            if not isinstance(got, str):
                return f"expected a string (one of {', '.join(map(repr, self.choices))}), got {_what(got)}"
            if got not in self.choices:
                return f"expected one of {', '.join(map(repr, self.choices))}, got {got!r}"
            return None
        if self.kind == "float":
            return _number_problem(got, self.lambert_w)
        if self.kind == "pair":
            return _pair_problem(got, self.lambert_w)
        if self.kind == "array":
            return _array_problem(got, np.shape(expected), self.lambert_w)
        raise AssertionError(self.kind)

    def _values(self, answer) -> np.ndarray:
        if self.kind == "pair":
            return np.array([float(answer[0]), float(answer[1])])
        return np.asarray(answer, dtype=float)

    def _within(self, got, expected, rtol: float) -> bool:
        g, e = self._values(got), self._values(expected)
        return bool(np.all(np.abs(g - e) <= self.atol + rtol * np.abs(e)))

    def _matches(self, got, expected) -> bool:
        if self.kind == "str":
            return got == expected
        return self._within(got, expected, self.rtol)

    def _close(self, got, expected) -> bool:
        """Whether a wrong number is within :data:`CLOSE_RTOL`, far tighter than a real mistake."""
        if self.kind == "str" or self.rtol >= CLOSE_RTOL or self.rtol == self.atol == 0:
            return False
        return self._within(got, expected, CLOSE_RTOL)

    def _close_hint(self) -> str:
        return (f"your answer is close to the expected one (within relative {_num(CLOSE_RTOL)}) but "
                f"not within this check's tolerance (relative {_num(self.rtol)}, absolute "
                f"{_num(self.atol)}). That is typical of a root finder stopped too early (brentq, "
                f"newton or fsolve with their default tolerances: pass e.g. xtol=1e-14, rtol=1e-14) "
                f"or of a time step too coarse: tighten the tolerance or the step, or use the "
                f"closed form.")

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
        return f"to within relative {_num(self.rtol)}, absolute {_num(self.atol)}"

    def _difference(self, got, expected) -> str:
        """Where a long array answer is farthest from the expected one (it is shown abbreviated)."""
        if self.kind != "array" or np.size(expected) <= PREVIEW_ITEMS:
            return ""
        g, e = self._values(got), self._values(expected)
        excess = np.abs(g - e) - (self.atol + self.rtol * np.abs(e))
        index = np.unravel_index(int(np.argmax(excess)), e.shape)
        at = index[0] if len(index) == 1 else index
        return f"\n  worst at index {at}: expected {_fmt(e[index])}, got {_fmt(g[index])}"

    def __call__(self, student) -> None:
        """Check ``student`` on the fixed cases: print the verdict, or raise :class:`CheckFailed`."""
        head = f"✘ {self.name} is not right yet."
        if not callable(student):
            message = (f"{head}\nThe check needs your function itself: call "
                       f"pdlib.checks.{self.name}({self.name}), without parentheses after "
                       f"the name; got {_what(student)}.")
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
        first case that went wrong decides the message. A function that raised is shown with
        the line of its own code that raised (:meth:`Outcome.where`).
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
                if hint is None and self._close(got, expected):
                    hint = self._close_hint()
                lines = [head, f"For {call}",
                         f"  expected {_fmt(expected)}",
                         f"  but got  {_fmt(got)}"
                         + ("" if self.kind == "str" else f"   (compared {self.tolerance()})")
                         + ("" if self.kind == "str" else self._difference(got, expected))]
                if hint:
                    lines.append(f"Hint: {hint}")
                return Verdict("failed", "\n".join(lines))
        return Verdict("passed", f"✔ {self.name}: all {len(cases)} cases passed ({self.tolerance()}).")


class Verdict(NamedTuple):
    """A check's status (one of :data:`STATUSES`) and the message that explains it."""

    status: str
    message: str
