"""Checked questions beside the exercises' functions: ``pdlib.checks.choice`` and ``.number``.

An exercise notebook asks a question in a markdown cell and takes the answer in a code cell of
its own, a variable named after the question::

    stiffer_settling_ratio = None      # the student writes the answer here
    pdlib.checks.number("stiffer_settling_ratio", stiffer_settling_ratio)

A :class:`Question` is either

- ``"choice"``: a multiple choice among short labels (``"a"``, ``"b"``, ...) whose texts are in
  the notebook. The right option is stored only as its salted SHA-256 hash, :attr:`Question.key`
  (see :func:`key`), and the feedback on each wrong option, which names the misconception
  behind it, is keyed by that option's hash too. Reading pdlib's source therefore does not show
  which option is right. This deters reading; it does not stop a determined student, who can
  try every option against the check (there are only a few), or hash them as :func:`key` does;
- ``"number"``: a real number compared with a value pdlib computes (``reference``, never a
  copied number) to within ``rtol`` and ``atol``, with a :class:`Hint` for known wrong values,
  as the exercises have their :class:`~pdlib.checks.engine.Mistake`\\ s. The expected value is
  never shown: it is the answer.

:meth:`Question.judge` turns an answer (plain data, as :mod:`pdlib.checks.transfer` carries it)
into an :class:`~pdlib.checks.engine.Verdict`: ``None`` is ``not attempted`` (the student
version of a notebook sets every answer to ``None``), the right answer ``passed``, anything else
``failed`` with a message that says why. The in-notebook checks call it in the student's kernel;
the grader calls it in its own process on the value the kernel sent back. The questions
themselves are written in the content modules (:mod:`pdlib.checks.content`), which fill
:data:`QUESTIONS`.

Examples
--------
>>> len(key("elbow_overshoot", "a"))
64
>>> QUESTIONS["stiffer_settling_ratio"].judge(None).status
'not attempted'
>>> QUESTIONS["stiffer_settling_ratio"].judge(0.5).status
'failed'
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass, field
from typing import Callable, ClassVar

import numpy as np

from . import transfer
from .engine import CheckFailed, Verdict
from .registry import QUESTIONS
from .registry import register as _register

#: Mixed into every hash (with the question's id), so that keys differ between questions.
SALT = "pdlib.checks.questions: salted keys deter reading, they do not stop guessing"

KINDS = ("choice", "number")

_HEX = re.compile(r"[0-9a-f]{64}")


def key(question_id: str, option: str) -> str:
    """The salted SHA-256 hash that stands for ``option`` of the question ``question_id``.

    For instructors writing a question: store ``key(id, right_option)`` as the question's
    ``key`` and ``key(id, wrong_option)`` as the keys of ``feedback``, never the options
    themselves (compute them once, in a shell, and paste the hex digests).

    Parameters
    ----------
    question_id : str
        The question's id.
    option : str
        One of its options, as the notebook labels it (``"a"``).

    Returns
    -------
    str
        64 hexadecimal digits.

    Examples
    --------
    >>> key("q", "a") == key("q", "a") != key("q", "b")
    True
    >>> key("q", "a") != key("r", "a")
    True
    """
    return hashlib.sha256(f"{SALT}\x00{question_id}\x00{option}".encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class Hint:
    """A known wrong value of a number question and the hint it deserves.

    ``value`` is a number or a function of no arguments that computes it with pdlib.
    """

    value: float | Callable[[], float]
    hint: str

    def resolve(self) -> float:
        """The wrong value, computed."""
        return float(self.value() if callable(self.value) else self.value)


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


@dataclass
class Question:
    """One checked question of an exercise notebook (see the module docstring).

    Attributes
    ----------
    id : str
        Its name: a Python identifier, also the name of the notebook's answer variable.
    kind : str
        ``"choice"`` or ``"number"``.
    notebook : str
        Stem of the exercise notebook that asks it.
    points : int
        Points a right answer earns in the gradebook.
    options : tuple of str
        Choice: the options' labels, as the notebook shows them.
    key : str
        Choice: :func:`key` of the right option.
    feedback : dict
        Choice: :func:`key` of each wrong option -> the feedback it gets, naming the
        misconception.
    reference : callable or float
        Number: the expected value, or a function of no arguments that computes it with pdlib.
    rtol, atol : float
        Number: the tolerance, ``|answer - expected| <= atol + rtol |expected|``.
    hints : tuple of Hint
        Number: known wrong values.
    unit : str
        Number: the unit the answer is given in, for messages.
    """

    family: ClassVar[str] = "question"

    id: str
    kind: str
    notebook: str
    points: int = 1
    options: tuple[str, ...] = ()
    key: str = ""
    feedback: dict[str, str] = field(default_factory=dict)
    reference: Callable[[], float] | float | None = None
    rtol: float = 1e-3
    atol: float = 0.0
    hints: tuple[Hint, ...] = ()
    unit: str = ""

    def __post_init__(self):
        if not self.id.isidentifier():
            raise ValueError(f"a question's id is its answer variable's name, not {self.id!r}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, not {self.kind!r}")
        if self.kind == "choice":
            if len(set(self.options)) != len(self.options) or len(self.options) < 2:
                raise ValueError(f"{self.id}: a choice needs at least two distinct options")
            if not _HEX.fullmatch(self.key) or not all(_HEX.fullmatch(k) for k in self.feedback):
                raise ValueError(f"{self.id}: keys are SHA-256 hex digests of key(id, option)")
        elif self.reference is None:
            raise ValueError(f"{self.id}: a number question needs a reference")

    @property
    def name(self) -> str:
        """The :class:`~pdlib.checks.registry.Item` name: the id."""
        return self.id

    def check(self, answer) -> None:
        """:class:`~pdlib.checks.registry.Item`'s check: :func:`choice` or :func:`number`."""
        _check(self.id, answer, self.kind)

    def expected(self) -> float:
        """Number: the right value, computed."""
        return float(self.reference() if callable(self.reference) else self.reference)

    def form(self) -> str:
        """What an answer looks like, for messages."""
        if self.kind == "choice":
            options = ", ".join(map(repr, self.options))
            return f"the letter of one option, as a string: one of {options}"
        return "a number" + (f", in {self.unit}" if self.unit else "")

    def tolerance(self) -> str:
        """How a number is compared, for messages."""
        absolute = f", absolute {self.atol:g}" if self.atol else ""
        return f"to within relative {self.rtol:g}" + absolute

    def judge(self, value) -> Verdict:
        """The verdict on ``value``, the answer as plain data (see the module docstring).

        Parameters
        ----------
        value : object
            The answer after a :mod:`pdlib.checks.transfer` round trip: ``None``, a string, a
            number, ..., or a :class:`~pdlib.checks.transfer.Refused` marker.

        Returns
        -------
        pdlib.checks.engine.Verdict
        """
        head = f"✘ {self.id} is not right yet."
        if value is None:
            return Verdict("not attempted",
                           f"… {self.id}: not attempted yet. Replace None with your "
                           f"answer ({self.form()}), then run this cell again.")
        if isinstance(value, transfer.Refused):
            return Verdict("failed", f"{head}\nYour answer is an instance of {value.type_name}, "
                                     f"which is not plain data: give {self.form()}.")
        if self.kind == "choice":
            return self._judge_choice(value, head)
        return self._judge_number(value, head)

    def _judge_choice(self, value, head: str) -> Verdict:
        if type(value) is not str:
            return Verdict("failed", f"{head}\nThe answer must be {self.form()}; got "
                                     f"{type(value).__name__} {_shown(value)}.")
        text = value.strip().strip("()").strip().casefold()
        option = next((o for o in self.options if o.casefold() == text), None)
        if option is None:
            return Verdict("failed", f"{head}\n{value!r} is not an option of {self.id}: "
                                     f"the options are {', '.join(map(repr, self.options))}.")
        digest = key(self.id, option)
        if digest == self.key:
            return Verdict("passed", f"✔ {self.id}: ({option}) is right.")
        return Verdict("failed", f"{head}\nYou chose ({option}). "
                                 + self.feedback.get(digest, "That is not the right option."))

    def _judge_number(self, value, head: str) -> Verdict:
        if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
            value = value[()].item()
        if type(value) is str:
            return Verdict("failed", f"{head}\nThe answer must be {self.form()}, not a string: "
                                     f"write it without quotes (got {_shown(value)}).")
        if type(value) is complex:
            return Verdict("failed", f"{head}\nThe answer must be a real number; got the complex "
                                     f"value {_shown(value)}.")
        if type(value) not in (int, float):
            return Verdict("failed", f"{head}\nThe answer must be {self.form()}; got "
                                     f"{type(value).__name__} {_shown(value)}.")
        if not math.isfinite(value):
            return Verdict("failed", f"{head}\nYour answer {value!r} is not finite.")
        value = float(value)
        if self._within(value, self.expected()):
            return Verdict("passed",
                           f"✔ {self.id}: right ({value:g}, compared {self.tolerance()}).")
        hint = next((h.hint for h in self.hints if self._within(value, h.resolve())), None)
        return Verdict("failed", f"{head}\nYour answer {value:g} is not the expected value "
                                 f"(compared {self.tolerance()})."
                                 + (f"\nHint: {hint}" if hint else ""))

    def _within(self, value: float, expected: float) -> bool:
        return abs(value - expected) <= self.atol + self.rtol * abs(expected)


def _check(question_id, answer, kind: str) -> None:
    """Judge ``answer`` in this process; print the verdict or raise :class:`CheckFailed`."""
    question = QUESTIONS.get(question_id) if isinstance(question_id, str) else None
    if question is None:
        message = (f"✘ There is no question {question_id!r}: copy the check cell's first argument "
                   f"from the notebook.")
        raise CheckFailed(message)
    if question.kind != kind:
        message = (f"✘ {question.id} is a {question.kind} question: check it with "
                   f'pdlib.checks.{question.kind}("{question.id}", {question.id}).')
        raise CheckFailed(message)
    verdict = question.judge(transfer.decode(transfer.encode(answer)))
    if verdict.status in ("passed", "not attempted"):
        print(verdict.message)
        return
    raise CheckFailed(verdict.message, status=verdict.status)


def choice(question_id: str, answer) -> None:
    """Check the answer to a multiple-choice question: ``pdlib.checks.choice("id", id)``.

    Prints ``✔ ...`` for the right option and ``… not attempted yet`` for ``None``; raises
    :class:`~pdlib.checks.CheckFailed` for a wrong option (with feedback that names the
    misconception behind it), an unknown option (naming the options) or an answer that is not a
    string. The answer makes the same :mod:`pdlib.checks.transfer` round trip as the grader's,
    so an instance of a class of your own is refused.

    Parameters
    ----------
    question_id : str
        The question's id, as the check cell gives it.
    answer : str or None
        The label of the option chosen (``"b"``; case and surrounding blanks do not matter).
    """
    _check(question_id, answer, "choice")


def number(question_id: str, value) -> None:
    """Check the answer to a numeric question: ``pdlib.checks.number("id", id)``.

    Prints ``✔ ...`` when ``value`` is within the question's tolerance of the value pdlib
    computes, ``… not attempted yet`` for ``None``; otherwise raises
    :class:`~pdlib.checks.CheckFailed`, with a hint when the value is a known wrong one.

    Parameters
    ----------
    question_id : str
        The question's id, as the check cell gives it.
    value : float or None
        A real number (a Python or numpy scalar).
    """
    _check(question_id, value, "number")


def questions_of(notebook: str) -> list[str]:
    """The ids of an exercise notebook's questions (by its stem), in :data:`QUESTIONS` order."""
    return [qid for qid, q in QUESTIONS.items() if notebook and q.notebook == notebook]


def register(question: Question) -> Question:
    """Add ``question`` to :data:`QUESTIONS` (a name may be used once) and return it.

    The one registry's :func:`pdlib.checks.registry.register`, restricted to questions.
    """
    if not isinstance(question, Question):
        raise TypeError(f"question must be a Question, not {type(question).__name__}")
    return _register(question)
