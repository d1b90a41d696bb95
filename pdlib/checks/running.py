"""Calling a student's function on an exercise's cases, and carrying what happened as plain data.

:func:`run_cases` tries *every* case under a time limit and keeps one :class:`Outcome` per case:
the value returned (through :mod:`pdlib.checks.transfer`, so only plain data survives), or the
exception raised with the line of the student's code that raised it, or that the case ran too
long. Judging the outcomes against the reference is :meth:`pdlib.checks.engine.Exercise.judge`'s
job, in whichever process holds the reference: the student's kernel for the in-notebook checks,
the grader's own process for grading (:func:`reply` is the kernel's side of that exchange).
A checked question's answer is a value, not a function: :func:`reply_value` sends it as data.
"""

from __future__ import annotations

import contextlib
import json
import linecache
import os
import signal
import sys
import threading
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import transfer

#: Outcome kinds.
KINDS = ("value", "raised", "not implemented", "too slow", "missing")

_PDLIB = str(Path(__file__).resolve().parents[1])
_LIBRARY = tuple({os.path.realpath(p) for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)})


class TooSlow(BaseException):
    """Raised inside the student's function when a case runs past its time limit."""


@contextlib.contextmanager
def time_limit(seconds: float):
    """Interrupt the block after ``seconds`` (only possible in the main thread on POSIX)."""
    usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable:
        yield
        return

    def alarm(signum, frame):
        raise TooSlow()

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@dataclass(frozen=True)
class Outcome:
    """What one call of the student's function did.

    ``kind`` is one of :data:`KINDS`; ``value`` the returned value (plain data or a
    :class:`~pdlib.checks.transfer.Refused` marker); ``error`` the exception as ``"Type: message"``;
    ``cell`` and ``line`` locate the line of the student's code that raised (``cell`` is the
    execution count ``[n]`` shown beside the cell, 0 when unknown) and ``code`` is that line.
    """

    kind: str
    value: Any = None
    error: str = ""
    cell: int = 0
    line: int = 0
    code: str = ""
    seconds: float = 0.0

    def where(self) -> str:
        """``'cell [4], line 3: return x / 0'``, or ``''`` when the line is unknown."""
        if not self.line:
            return ""
        cell = f"cell [{self.cell}], " if self.cell else ""
        return f"{cell}line {self.line}: {self.code.strip()}"


def _is_library(filename: str) -> bool:
    path = os.path.realpath(filename)
    return path.startswith(_PDLIB) or path.startswith(_LIBRARY)


def _execution_count(filename: str, lineno: int, code: str) -> int:
    """The ``[n]`` of the notebook cell whose line ``lineno`` reads ``code`` (0 if unknown)."""
    try:
        from IPython import get_ipython  # only inside a kernel
    except ImportError:  # pragma: no cover - IPython is installed with the book
        return 0
    shell = get_ipython()
    if shell is None or not code.strip():
        return 0
    history = shell.history_manager.input_hist_raw
    for n in range(len(history) - 1, 0, -1):
        lines = history[n].splitlines()
        if lineno <= len(lines) and lines[lineno - 1].strip() == code.strip():
            return n
    return 0


def _raised(exc: BaseException, seconds: float) -> Outcome:
    """An outcome for an exception, located at the innermost line of the student's own code."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if not _is_library(f.filename)]
    error = f"{type(exc).__name__}: {exc}"
    if not frames:
        return Outcome("raised", error=error, seconds=seconds)
    frame = frames[-1]
    code = frame.line or linecache.getline(frame.filename, frame.lineno)
    return Outcome("raised", error=error, cell=_execution_count(frame.filename, frame.lineno, code),
                   line=frame.lineno, code=code, seconds=seconds)


def run_cases(func, args_list, timeout: float) -> list[Outcome]:
    """Call ``func(*args)`` for every ``args`` in ``args_list``, each under ``timeout`` seconds.

    Arrays are copied before each call, so a function that writes into its inputs cannot change
    the next case. Every case is tried, whatever the earlier ones did, except that after a case
    that ran out of time the rest are marked too slow without being run.
    """
    out = []
    for args in args_list:
        if out and out[-1].kind == "too slow":  # one stopped case decides; do not wait again
            out.append(Outcome("too slow"))
            continue
        start = time.perf_counter()
        try:
            with time_limit(timeout):
                got = func(*(a.copy() if isinstance(a, (np.ndarray, list)) else a for a in args))
        except NotImplementedError:
            out.append(Outcome("not implemented", seconds=time.perf_counter() - start))
            continue
        except TooSlow:
            out.append(Outcome("too slow", seconds=time.perf_counter() - start))
            continue
        except Exception as exc:
            out.append(_raised(exc, time.perf_counter() - start))
            continue
        elapsed = time.perf_counter() - start
        if elapsed > timeout:  # no alarm available (e.g. not the main thread)
            out.append(Outcome("too slow", seconds=elapsed))
            continue
        out.append(Outcome("value", value=transfer.decode(transfer.encode(got)), seconds=elapsed))
    return out


def outcomes_to_json(outcomes: list[Outcome]) -> str:
    """The outcomes as one JSON string (values through :func:`pdlib.checks.transfer.encode`)."""
    rows = []
    for o in outcomes:
        row = {"kind": o.kind, "seconds": o.seconds}
        if o.kind == "value":
            row["value"] = transfer.encode(o.value)
        if o.kind == "raised":
            row.update(error=o.error[:2000], cell=o.cell, line=o.line, code=o.code[:500])
        rows.append(row)
    return json.dumps(rows, allow_nan=False)


def outcomes_from_json(text: str, count: int) -> list[Outcome]:
    """Read what :func:`outcomes_to_json` wrote for ``count`` cases; a ValueError otherwise."""
    rows = json.loads(text)
    if type(rows) is not list or len(rows) != count:
        raise ValueError(f"expected {count} outcomes")
    out = []
    for row in rows:
        if type(row) is not dict or row.get("kind") not in KINDS:
            raise ValueError("an outcome of an unknown kind")
        seconds = float(row.get("seconds", 0.0))
        if row["kind"] == "value":
            out.append(Outcome("value", value=transfer.decode(row.get("value")), seconds=seconds))
        elif row["kind"] == "raised":
            out.append(Outcome("raised", error=str(row.get("error", "")), cell=int(row.get("cell", 0)),
                               line=int(row.get("line", 0)), code=str(row.get("code", "")),
                               seconds=seconds))
        else:
            out.append(Outcome(row["kind"], seconds=seconds))
    return out


def reply(name: str, namespace: dict, cases_json: str, timeout: float, mark: str) -> None:
    """The kernel's side of grading: call ``namespace[name]`` on the cases, print the outcomes.

    ``cases_json`` is a JSON list of encoded argument lists. One line is printed, ``mark``
    followed by the outcomes as JSON (every outcome ``missing`` when no function of that name
    exists).
    """
    cases = [transfer.decode(c) for c in json.loads(cases_json)]
    func = namespace.get(name)
    if not callable(func):
        outcomes = [Outcome("missing")] * len(cases)
    else:
        outcomes = run_cases(func, cases, timeout)
    print(mark + outcomes_to_json(outcomes), flush=True)


def reply_value(name: str, namespace: dict, mark: str) -> None:
    """The kernel's side of grading a checked question: send the answer variable ``name``.

    One line is printed, ``mark`` followed by ``{"defined": bool, "value": ...}`` as JSON:
    whether ``namespace`` holds ``name``, and its value through
    :func:`pdlib.checks.transfer.encode` (so an object of a class the student wrote arrives as a
    :class:`~pdlib.checks.transfer.Refused` marker, never as the object).
    """
    defined = name in namespace
    value = transfer.encode(namespace.get(name)) if defined else None
    print(mark + json.dumps({"defined": defined, "value": value}, allow_nan=False), flush=True)


def value_from_json(text: str) -> tuple[bool, Any]:
    """Read what :func:`reply_value` wrote: (whether the name is defined, its value).

    Raises
    ------
    ValueError
        For anything :func:`reply_value` cannot have written.
    """
    data = json.loads(text)
    if type(data) is not dict or set(data) != {"defined", "value"} or type(data["defined"]) is not bool:
        raise ValueError("not an answer value")
    return data["defined"], transfer.decode(data["value"])
