"""The checking engine: run a student's function on an exercise's cases and report.

:class:`Exercise` calls the function on each :class:`Case` (made with :func:`case`) under a
time limit per case (``timeout``, :data:`CASE_TIMEOUT` seconds by default), compares the
answers with the reference at the exercise's tolerance, names a known :class:`Mistake` only
when it explains the answers (:meth:`Exercise.explaining_mistake`), and prints or raises
:class:`CheckFailed`. Warnings the student's code raises during a check are summed up in one
line (:func:`warnings_line`); a notebook cell is named as the student sees it
(:func:`pdlib.checks.cells.cell_name`).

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

import math
import re
import warnings
import zlib
from dataclasses import dataclass, field
from typing import Callable, ClassVar, NamedTuple

import numpy as np

from .cells import cell_name, cell_source
from .running import Outcome, run_cases
from .shown import PREVIEW_ITEMS
from .shown import array_problem as _array_problem
from .shown import fmt as _fmt
from .shown import num as _num
from .shown import number_problem as _number_problem
from .shown import pair_problem as _pair_problem
from .shown import refused as _refused
from .shown import what as _what
from .warned import warnings_line

#: Seconds a single case may run before it is stopped, unless a check is given ``timeout``.
CASE_TIMEOUT = 3.0

#: Verdicts: ``review`` is the grader's (scored as judged, listed for the instructor).
STATUSES = ("passed", "failed", "not attempted", "error", "flagged", "review")

#: Fewest cases on which a mistake must differ from the reference before a hint names it.
MIN_TELLING_CASES = 2

#: The forms an answer may take, as every exercise's docstring states them (and the checks accept).
RETURN_RULES = (
    "An array-valued answer may be any array_like of the right shape: it is converted with "
    "numpy.asarray, so a list of floats will do. A pair may be a tuple or any sequence of two "
    "numbers (a list, or a numpy array of two). A number may be a Python or numpy scalar "
    "(a 0-d array counts too)."
)

#: Relative distance within which a wrong number counts as close (a solver stopped early).
CLOSE_RTOL = 1e-4

class CheckFailed(AssertionError):
    """A check found a wrong answer. In a notebook it shows as its message alone."""

    def __init__(self, message: str, status: str = "failed"):
        super().__init__(message)
        self.status = status

    def _render_traceback_(self):  # IPython shows this instead of a traceback
        return [str(self)]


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


def case(**kwargs) -> Case:
    """One case of an exercise, its arguments by name in the exercise's order.

    Examples
    --------
    >>> str(case(m=2.0, k=8.0))
    'm=2.0, k=8.0'
    """
    return Case(kwargs)


@dataclass(frozen=True)
class Mistake:
    """A known wrong answer, written as a function, and the hint it deserves.

    ``detail``, if given, is called with the failing :class:`Case` and its text follows the
    hint (for example the regime of the failing case, where a formula is used outside it).
    """

    name: str
    func: Callable
    hint: str
    detail: Callable[[Case], str] | None = None
    #: For a mistake that is a small shift rather than a formula (a scan stopped one step short):
    #: the relative interval ``(low, high)`` of ``(answer - expected) / |expected|`` it stands
    #: for. ``func`` is then one answer inside it, which the cases must tell from the reference.
    band: tuple[float, float] | None = None

    def agrees(self, exercise: "Exercise", got, wrong, expected) -> bool:
        """Whether the student's ``got`` is this mistake's answer ``wrong`` on one case."""
        if self.band is None:
            return exercise.same_answer(got, wrong)
        if exercise._shape_problem(got, expected) or not exercise._finite(got):
            return False
        g, e = exercise._values(got), exercise._values(expected)
        if not np.all(np.isfinite(e)) or np.any(e == 0):
            return False
        rel = (g - e) / np.abs(e)
        return bool(np.all((self.band[0] <= rel) & (rel <= self.band[1])))

    def message(self, failing: Case) -> str:
        """The hint, with the failing case's detail when the mistake has one."""
        return self.hint + (f" {self.detail(failing)}" if self.detail else "")


def _quiet(func, *args):
    """``func(*args)`` with numpy's floating-point warnings silenced (a mistake's own NaN)."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return func(*args)


@dataclass
class Exercise:
    """One exercise: its signature, reference, cases, comparison and known mistakes.

    The attributes below the first six are keywords. ``allow_infinity`` accepts ``math.inf``
    as an answer, which matches ``math.inf`` and nothing else (NaN and ``-inf`` stay not
    finite); ``answer`` says in the exercise's words what is returned (``"the gains (k, b)"``),
    for the messages on a wrong type. ``rtol = atol = 0`` compares exactly (an index).
    """

    family: ClassVar[str] = "exercise"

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
    #: Whether ``math.inf`` is an answer (it matches ``math.inf`` only).
    allow_infinity: bool = False
    #: What the function returns, in the exercise's words, for messages on a wrong type.
    answer: str = ""

    def cases(self, seed: int | None = None) -> list[Case]:
        """The cases: fixed ones plus random ones from ``seed``.

        Without a seed the random cases are the same on every run (the in-notebook check);
        the grader passes a fresh seed for every grading run.
        """
        key = sum(map(ord, self.name))
        rng = np.random.default_rng(
            key if seed is None else [int(seed), zlib.crc32(self.name.encode())]
        )
        return self.make_cases(rng)

    def _expected_words(self) -> str:
        return f"{self.answer}: " if self.answer else ""

    def _shape_problem(self, got, expected) -> str | None:
        """Describe a wrong type or shape, or return None when the form is right.

        The forms accepted are those of :data:`RETURN_RULES`.
        """
        refused = _refused(got)
        if refused in ("dict", "set", "frozenset") and self.kind in ("pair", "float"):
            shape = "two numbers, in that order" if self.kind == "pair" else "a single number"
            asked = self.answer or ("a tuple of two numbers" if self.kind == "pair" else "a number")
            named = re.search(r"\(([^()]*,[^()]*)\)", asked) if self.kind == "pair" else None
            fix = f"return {named[1]}" if named else "return the values themselves"
            return (
                f"your function returned a {refused}, but the exercise asks for {asked} "
                f"({shape}): {fix}, a tuple, not a {refused} of them"
            )
        if refused:
            return (
                f"your function returned an instance of {refused}, which is not plain data: "
                f"return Python or numpy numbers, strings, tuples, lists or numpy arrays"
            )
        if self.kind == "str":
            if not isinstance(got, str):
                return (
                    f"expected {self._expected_words()}a string (one of "
                    f"{', '.join(map(repr, self.choices))}), got {_what(got)}"
                )
            if got not in self.choices:
                return f"expected one of {', '.join(map(repr, self.choices))}, got {got!r}"
            return None
        if self.kind == "float":
            problem = _number_problem(got, self.lambert_w)
        elif self.kind == "pair":
            problem = _pair_problem(got, self.lambert_w)
        elif self.kind == "array":
            problem = _array_problem(got, np.shape(expected), self.lambert_w)
        else:
            raise AssertionError(self.kind)
        if problem and problem.startswith("expected ") and self.answer:
            problem = f"expected {self.answer}, that is " + problem[len("expected ") :]
        return problem

    def _values(self, answer) -> np.ndarray:
        if self.kind == "pair":
            values = np.array([float(answer[0]), float(answer[1])])
        else:
            values = np.asarray(answer, dtype=float)
        if not self.allow_infinity:
            return values
        # (finite part, whether +inf): +inf matches +inf only; NaN and -inf stay not finite
        never = values == math.inf
        return np.stack([np.where(never, 0.0, values), never.astype(float)])

    def _within(self, got, expected, rtol: float) -> bool:
        g, e = self._values(got), self._values(expected)
        return bool(np.all(np.abs(g - e) <= self.atol + rtol * np.abs(e)))

    def _matches(self, got, expected) -> bool:
        if self.kind == "str":
            return got == expected
        return self._within(got, expected, self.rtol)

    def _finite(self, answer) -> bool:
        return self.kind == "str" or bool(np.all(np.isfinite(self._values(answer))))

    def same_answer(self, a, b) -> bool:
        """Whether two answers agree at this exercise's tolerance (NaN agrees with NaN).

        Answers of a wrong form agree with nothing.
        """
        if self._shape_problem(a, b) or self._shape_problem(b, a):
            return False
        if self.kind == "str":
            return a == b
        va, vb = self._values(a), self._values(b)
        if va.shape != vb.shape:
            return False
        nan_a, nan_b = np.isnan(va), np.isnan(vb)
        if np.any(nan_a != nan_b):
            return False
        ok = np.abs(va - vb) <= self.atol + self.rtol * np.abs(vb)
        return bool(np.all(ok | nan_a))

    def _close(self, got, expected) -> bool:
        """Whether a wrong number is within :data:`CLOSE_RTOL`, far tighter than a real mistake."""
        if self.kind == "str" or self.rtol >= CLOSE_RTOL or self.rtol == self.atol == 0:
            return False
        return self._within(got, expected, CLOSE_RTOL)

    def _close_hint(self) -> str:
        return (
            f"your answer is close to the expected one (within relative {_num(CLOSE_RTOL)}) but "
            f"not within this check's tolerance (relative {_num(self.rtol)}, absolute "
            f"{_num(self.atol)}). That is typical of a root finder stopped too early (brentq, "
            f"newton or fsolve with their default tolerances: pass e.g. xtol=1e-14, rtol=1e-14) "
            f"or of a time step too coarse: tighten the tolerance or the step, or use the "
            f"closed form."
        )

    def explaining_mistake(self, cases: list[Case], outcomes: list[Outcome]) -> Mistake | None:
        """The catalogued mistake that explains the student's answers, or None.

        A mistake explains them only when the student's answer equals the mistake's on *every*
        case where the mistake and the reference differ (a mistake that raises is matched by a
        function that raises), with at least :data:`MIN_TELLING_CASES` such cases. One case
        where they coincide by chance (m = k = 1, x0 = 0, k = b) is never enough.
        """
        best, best_agreed = None, -1
        references = [_quiet(c.call, self.reference) for c in cases]
        for mistake in self.mistakes:
            telling = agreed = 0
            for c, outcome, expected in zip(cases, outcomes, references):
                try:
                    wrong = _quiet(c.call, mistake.func)
                except Exception:
                    telling += 1
                    if outcome.kind != "raised":
                        break
                    continue
                same = outcome.kind == "value" and mistake.agrees(
                    self, outcome.value, wrong, expected
                )
                agreed += same
                if self.same_answer(wrong, expected):
                    continue
                telling += 1
                if not same:
                    break
            else:
                # of two that explain the answers, the one that also agrees on more cases wins
                # (a rule of 1e-6 beats one of 1e-7 that it contains)
                if telling >= MIN_TELLING_CASES and agreed > best_agreed:
                    best, best_agreed = mistake, agreed
        return best

    def tolerance(self) -> str:
        if self.kind == "str" or self.rtol == self.atol == 0:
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

    def check(self, student, timeout: float = CASE_TIMEOUT) -> None:
        """:class:`~pdlib.checks.registry.Item`'s check: the same as calling the exercise."""
        self(student, timeout=timeout)

    def __call__(self, student, timeout: float = CASE_TIMEOUT) -> None:
        """Check ``student`` on the fixed cases: print the verdict, or raise :class:`CheckFailed`.

        Parameters
        ----------
        student : callable
            The student's function.
        timeout : float, optional
            Seconds each case may run (:data:`CASE_TIMEOUT` by default).
        """
        head = f"✘ {self.name} is not right yet."
        if not callable(student):
            raise CheckFailed(
                f"{head}\nThe check needs your function itself: call "
                f"pdlib.checks.{self.name}({self.name}), without parentheses after "
                f"the name; got {_what(student)}."
            )
        if not (
            isinstance(timeout, (int, float))
            and not isinstance(timeout, bool)
            and math.isfinite(timeout)
            and timeout > 0
        ):
            raise ValueError(f"timeout must be a finite number of seconds > 0, got {timeout!r}")
        cases = self.cases()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            outcomes = run_cases(student, [c.args() for c in cases], timeout)
        verdict = self.judge(cases, outcomes, timeout=timeout)
        note = warnings_line(caught)
        message = verdict.message + (f"\nYour code raised {note}" if note else "")
        if verdict.status in ("passed", "not attempted"):
            print(message)
            return
        raise CheckFailed(message, status=verdict.status)

    def judge(
        self, cases: list[Case], outcomes: list[Outcome], timeout: float = CASE_TIMEOUT
    ) -> "Verdict":
        """The verdict on a student's outcomes, one per case, against the reference.

        Runs wherever the reference runs: the in-notebook check calls it in the student's
        kernel, the grader in its own process on outcomes sent back from the submission's kernel.
        ``not attempted`` only when every case raised ``NotImplementedError``; otherwise the
        first case that went wrong decides the message. A function that raised is shown with
        the line of its own code that raised, in the cell named as the student sees it.
        ``timeout`` is the limit per case the outcomes were obtained with (for the message).
        """
        head = f"✘ {self.name} is not right yet."
        if outcomes and all(o.kind == "missing" for o in outcomes):
            return Verdict("error", f"{head}\nThe notebook defines no function named {self.name}.")
        if all(o.kind == "not implemented" for o in outcomes):
            return Verdict(
                "not attempted",
                f"… {self.name}: not attempted yet. Replace the line "
                f"raise NotImplementedError(...) with your solution, then run this "
                f"cell again.",
            )
        for case_, outcome in zip(cases, outcomes):
            call = f"{self.name}({case_})"
            if outcome.kind == "not implemented":
                return Verdict(
                    "failed",
                    f"{head}\nFor {call} your function raised "
                    f"NotImplementedError, though it answers other cases: the "
                    f"solution is incomplete.",
                )
            if outcome.kind == "too slow":
                return Verdict(
                    "failed",
                    f"{head}\nFor {call} your function was still running "
                    f"after {timeout:g} s and was stopped. Look for a loop that never "
                    f"ends, or a very small time step.",
                )
            if outcome.kind == "raised":
                where = _where(outcome)
                return Verdict(
                    "error",
                    f"{head}\nFor {call} your function raised {outcome.error}"
                    + (f"\n  at {where}" if where else ""),
                )
            got, expected = outcome.value, case_.call(self.reference)
            problem = self._shape_problem(got, expected)
            if problem:
                return Verdict("failed", f"{head}\nFor {call} {problem}.")
            if not self._finite(got):
                mistake = self.explaining_mistake(cases, outcomes)
                return Verdict(
                    "failed",
                    f"{head}\nFor {call} your function returned {_fmt(got)}, "
                    f"which is not finite (NaN or infinity); expected {_fmt(expected)}."
                    + (f"\nHint: {mistake.message(case_)}" if mistake else ""),
                )
            if not self._matches(got, expected):
                mistake = self.explaining_mistake(cases, outcomes)
                hint = mistake.message(case_) if mistake else None
                if hint is None and self._close(got, expected):
                    hint = self._close_hint()
                lines = [
                    head,
                    f"For {call}",
                    f"  expected {_fmt(expected)}",
                    f"  but got  {_fmt(got)}"
                    + ("" if self.kind == "str" else f"   (compared {self.tolerance()})")
                    + ("" if self.kind == "str" else self._difference(got, expected)),
                ]
                if hint:
                    lines.append(f"Hint: {hint}")
                return Verdict("failed", "\n".join(lines))
        return Verdict(
            "passed", f"✔ {self.name}: all {len(cases)} cases passed ({self.tolerance()})."
        )


def _where(outcome: Outcome) -> str:
    """``'In [4] (def f(x):), line 3: return x / 0'``, or ``''`` when the line is unknown."""
    if not outcome.line:
        return ""
    cell = f"{cell_name(outcome.cell, cell_source(outcome.cell))}, " if outcome.cell else ""
    return f"{cell}line {outcome.line}: {outcome.code.strip()}"


class Verdict(NamedTuple):
    """A check's status (one of :data:`STATUSES`) and the message that explains it."""

    status: str
    message: str
