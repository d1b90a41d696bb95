"""What the grader and a student's kernel say to each other: one schema, imported by both sides.

The grader runs a submission's cells in a kernel of its own, then asks that kernel, one request
at a time, to call a student's function on inputs the grader drew, or to send the value of a
question's answer variable. Requests and replies are Jupyter messages of types of their own
(:data:`REQUEST_TYPE` and :data:`REPLY_TYPE`) on the kernel's shell channel: a cell cannot make
one by printing, and the grader reads nothing else to decide a grade.

A request's content (checked by :func:`check_request`)::

    {"kind": "cases", "nonce": str, "name": str, "cases": [encoded argument list, ...],
     "timeout": float}
    {"kind": "values", "nonce": str, "names": [str, ...]}

A reply's content (checked by :func:`read_reply`)::

    {"nonce": str, "tampered": [str, ...], "note": str,
     "outcomes": [outcome, ...]}                         # for "cases"
     "values": {name: {"defined": bool, "value": encoded}}  # for "values"

where an outcome is ``{"kind": one of KINDS, "seconds": float}`` plus ``"value"`` (encoded) for a
returned value and ``"error"``, ``"cell"``, ``"line"``, ``"code"`` for a raised exception, and
``tampered`` names each part of the kernel's reply machinery found changed since the kernel
started (the grader sends such a submission to review).

Values cross as plain data, never as objects: :func:`encode` turns the values an exercise may
return into JSON (Python and numpy numbers, booleans, strings, ``None``, tuples, lists and
numpy arrays of numbers or booleans). Infinity and NaN survive the trip and tuples stay tuples.
Anything else, including an instance of a subclass of ``str``, ``float``, ``tuple`` or
``numpy.ndarray`` (whose ``__eq__`` could say anything) and any array of strings or bytes, is
replaced by a :class:`Refused` marker naming its type, which the checks report as the wrong
type. :func:`decode` refuses what :func:`encode` cannot have written and keeps to a budget of
items and characters, so that decoding costs the grader little memory whatever it is sent.

The in-notebook checks send their answers through the same round trip, so a student sees
exactly the verdict the grader will give.

Examples
--------
>>> import numpy as np
>>> decode(encode((1.5, float("inf"), np.arange(2))))
(1.5, inf, array([0, 1]))
>>> class Always(str):
...     def __eq__(self, other):
...         return True
>>> decode(encode(Always("critical")))
Refused('Always')
>>> decode(encode(np.zeros(1, "<U25")))
Refused('numpy array of dtype <U25')
"""

from __future__ import annotations

import contextlib
import json
import linecache
import math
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

#: Message type of the grader's requests, and of the kernel's replies.
REQUEST_TYPE = "pdlib_request"
REPLY_TYPE = "pdlib_reply"

#: Largest message the grader's sockets accept, in bytes (``zmq.MAXMSGSIZE``).
MAX_MESSAGE = 8 * 1024**2

#: Deepest nesting of tuples and lists that is transferred.
MAX_DEPTH = 8
#: Most items (numbers, strings, array entries) that one answer may hold.
MAX_ITEMS = 1_000_000
#: Most items that all the answers of one submission may hold together, when decoded.
SUBMISSION_ITEMS = 4_000_000
#: Longest string in an answer, in characters.
MAX_TEXT = 100_000
#: Characters of one reply's encoded outcomes that the kernel sends (beyond them: refused).
ANSWER_LIMIT = 4 * 1024**2

#: Outcome kinds.
KINDS = ("value", "raised", "not implemented", "too slow", "missing")

#: Kinds of numpy arrays that are transferred: booleans and numbers, never strings or bytes.
_ARRAY_KINDS = "biufc"


class Budget:
    """Items left to decode; :func:`decode` refuses to go beyond them.

    Parameters
    ----------
    items : int
        How many numbers, strings and array entries may still be decoded.
    """

    def __init__(self, items: int = MAX_ITEMS):
        self.items = int(items)

    def take(self, n: int) -> None:
        """Spend ``n`` items; a ValueError once the budget is spent."""
        self.items -= int(n)
        if self.items < 0:
            raise ValueError("an answer larger than its budget of items")


@dataclass(frozen=True)
class Refused:
    """A returned value that is not plain data, by the name of its type (or why it was refused)."""

    type_name: str

    def __repr__(self):
        return f"Refused({self.type_name!r})"


def _float(x: float):
    return x if math.isfinite(x) else {"float": repr(x)}


def _encode(value, depth: int, budget: list[int]):
    kind = type(value)
    budget[0] -= 1
    if budget[0] < 0:
        return {"refused": "an answer too large to transfer"}
    if value is None or kind is bool:
        return value
    if kind is str:
        return value if len(value) <= MAX_TEXT else {"refused": "a string too long to transfer"}
    if kind is Refused:  # already refused, e.g. in the kernel before the answer is sent
        return {"refused": value.type_name}
    if kind is int:
        if value.bit_length() > 4096:
            return {"refused": "an int too large to transfer"}
        return {"int": str(value)}
    if kind is float:
        return _float(value)
    if kind is complex:
        return {"complex": [_float(value.real), _float(value.imag)]}
    if isinstance(value, np.generic) and kind.__module__ == "numpy":
        # numpy's own scalar types only; a string one becomes a str, checked for its length
        return _encode(value.item(), depth, budget)
    if kind is tuple or kind is list:
        if depth >= MAX_DEPTH:
            return {"refused": "an answer nested too deeply"}
        if len(value) > budget[0]:
            return {"refused": "an answer too large to transfer"}
        items = [_encode(v, depth + 1, budget) for v in value]
        return {"tuple": items} if kind is tuple else items
    if kind is np.ndarray:
        if value.dtype.kind not in _ARRAY_KINDS or value.dtype.shape != ():
            return {"refused": f"numpy array of dtype {value.dtype}"}
        budget[0] -= value.size
        if budget[0] < 0:
            return {"refused": "an answer too large to transfer"}
        flat = [_encode(v, depth + 1, [2]) for v in value.ravel().tolist()]
        return {"ndarray": {"dtype": value.dtype.str, "shape": list(value.shape), "data": flat}}
    return {"refused": getattr(kind, "__qualname__", kind.__name__)}


def encode(value):
    """A JSON-ready form of ``value`` (see the module docstring for what is accepted)."""
    return _encode(value, 0, [MAX_ITEMS])


def _decode_float(x):
    if isinstance(x, dict) and set(x) == {"float"} and x["float"] in ("inf", "-inf", "nan"):
        return float(x["float"])
    if type(x) in (int, float) and type(x) is not bool:
        return float(x)
    raise ValueError(f"not an encoded float: {x!r:.80}")


def _dtype(text) -> np.dtype:
    """The dtype an encoded array names, if it is one :func:`encode` can have written."""
    if type(text) is not str or len(text) > 8:
        raise ValueError(f"not an array dtype the checks accept: {text!r:.40}")
    dtype = np.dtype(text)
    if dtype.kind not in _ARRAY_KINDS or dtype.shape != () or dtype.itemsize > 32:
        raise ValueError(f"not an array dtype the checks accept: {dtype}")
    return dtype


def decode(data, budget: Budget | None = None):
    """The value :func:`encode` wrote; a ValueError for anything it cannot have written.

    Parameters
    ----------
    data
        Parsed JSON.
    budget : Budget, optional
        Items that may be decoded (default :data:`MAX_ITEMS`); shared between calls, it bounds
        a whole submission.
    """
    budget = Budget() if budget is None else budget
    budget.take(1)
    if data is None or type(data) is bool:
        return data
    if type(data) is str:
        if len(data) > MAX_TEXT:
            raise ValueError("a string longer than an answer may hold")
        return data
    if type(data) is float:
        return data
    if type(data) is list:
        budget.take(len(data))
        return [decode(v, budget) for v in data]
    if type(data) is not dict or len(data) != 1:
        raise ValueError(f"not an encoded value: {data!r:.80}")
    (tag, body), = data.items()
    if tag == "int" and type(body) is str and len(body) <= 1300:
        return int(body)
    if tag == "float":
        return _decode_float(data)
    if tag == "complex" and type(body) is list and len(body) == 2:
        return complex(_decode_float(body[0]), _decode_float(body[1]))
    if tag == "tuple" and type(body) is list:
        budget.take(len(body))
        return tuple(decode(v, budget) for v in body)
    if tag == "refused" and type(body) is str:
        return Refused(body[:200])
    if tag == "ndarray" and type(body) is dict and set(body) == {"dtype", "shape", "data"}:
        dtype = _dtype(body["dtype"])
        shape, items = body["shape"], body["data"]
        if type(shape) is not list or len(shape) > 32 or type(items) is not list or not all(
                type(n) is int and n >= 0 for n in shape):
            raise ValueError("not an encoded array")
        if math.prod(shape) != len(items):
            raise ValueError("an encoded array whose shape does not match its data")
        budget.take(len(items))
        values = [decode(v, Budget(2)) for v in items]
        if any(type(v) not in (bool, int, float, complex) for v in values):
            raise ValueError("an encoded array with entries that are not numbers")
        return np.array(values, dtype=dtype).reshape(shape)
    raise ValueError(f"not an encoded value: {data!r:.80}")


def dumps(value) -> str:
    """:func:`encode`, as a JSON string."""
    return json.dumps(encode(value), allow_nan=False)


def loads(text: str):
    """:func:`decode` of a JSON string."""
    return decode(json.loads(text))


# --- calling a student's function on cases --------------------------------------------------

_PDLIB = str(Path(__file__).resolve().parent)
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
    :class:`Refused` marker); ``error`` the exception as ``"Type: message"``; ``cell`` and
    ``line`` locate the line of the student's code that raised (``cell`` is the execution count
    ``[n]`` shown beside the cell, 0 when unknown) and ``code`` is that line; ``note`` says why
    a case has no value when the reason is not the case's own (e.g. an uninterruptible call).
    """

    kind: str
    value: Any = None
    error: str = ""
    cell: int = 0
    line: int = 0
    code: str = ""
    seconds: float = 0.0
    note: str = ""

    def where(self) -> str:
        """``'cell [4], line 3: return x / 0'``, or ``''`` when the line is unknown."""
        if not self.line:
            return ""
        cell = f"cell [{self.cell}], " if self.cell else ""
        return f"{cell}line {self.line}: {self.code.strip()}"


def _is_library(filename: str) -> bool:
    path = os.path.realpath(filename)
    return path.startswith(_PDLIB) or path.startswith(_LIBRARY)


def cell_of_line(lineno: int, code: str) -> int:
    """The ``[n]`` of the latest cell of this kernel whose line ``lineno`` reads ``code``, or 0.

    Parameters
    ----------
    lineno : int
        The line within its cell (from 1), as a traceback gives it.
    code : str
        The text of that line; compared without the spaces around it.

    Returns
    -------
    int
        The execution count of the latest cell in IPython's input history whose line
        ``lineno`` is ``code``; 0 outside IPython, for a blank ``code``, for a ``lineno``
        below 1, or when no cell matches.

    Examples
    --------
    >>> cell_of_line(1, "x = 1")  # outside a kernel the cell is unknown
    0
    """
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
        if 0 < lineno <= len(lines) and lines[lineno - 1].strip() == code.strip():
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
    return Outcome("raised", error=error, cell=cell_of_line(frame.lineno, code),
                   line=frame.lineno, code=code, seconds=seconds)


def run_cases(func, args_list, timeout: float, progress=None) -> list[Outcome]:
    """Call ``func(*args)`` for every ``args`` in ``args_list``, each under ``timeout`` seconds.

    Arrays are copied before each call, so a function that writes into its inputs cannot change
    the next case. Every case is tried, whatever the earlier ones did, except that after a case
    that ran out of time the rest are marked too slow without being run. ``progress``, if given,
    is called with no argument before each case.
    """
    out = []
    for args in args_list:
        if progress is not None:
            progress()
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
        out.append(Outcome("value", value=decode(encode(got)), seconds=elapsed))
    return out


def outcome_rows(outcomes: list[Outcome]) -> list[dict]:
    """The outcomes as the plain rows of a reply (values through :func:`encode`)."""
    rows = []
    for o in outcomes:
        row = {"kind": o.kind, "seconds": o.seconds}
        if o.kind == "value":
            row["value"] = encode(o.value)
        if o.kind == "raised":
            row.update(error=o.error[:2000], cell=o.cell, line=o.line, code=o.code[:500])
        if o.note:
            row["note"] = o.note[:500]
        rows.append(row)
    return rows


def _decode_answer(data, budget: Budget | None):
    """:func:`decode` of one answer: at most :data:`MAX_ITEMS` items, charged to ``budget``."""
    own = Budget(MAX_ITEMS)
    value = decode(data, own)
    if budget is not None:
        budget.take(MAX_ITEMS - own.items)
    return value


def read_outcomes(rows, count: int, budget: Budget | None = None) -> list[Outcome]:
    """Read the rows :func:`outcome_rows` made for ``count`` cases; a ValueError otherwise.

    Each value may hold :data:`MAX_ITEMS` items; all of them together are charged to
    ``budget`` (a submission's, say) when one is given.
    """
    if type(rows) is not list or len(rows) != count:
        raise ValueError(f"expected {count} outcomes")
    out = []
    for row in rows:
        if type(row) is not dict or row.get("kind") not in KINDS:
            raise ValueError("an outcome of an unknown kind")
        seconds = float(row.get("seconds", 0.0))
        note = str(row.get("note", ""))[:500]
        if row["kind"] == "value":
            out.append(Outcome("value", value=_decode_answer(row.get("value"), budget),
                               seconds=seconds))
        elif row["kind"] == "raised":
            out.append(Outcome("raised", error=str(row.get("error", ""))[:2000],
                               cell=int(row.get("cell", 0)), line=int(row.get("line", 0)),
                               code=str(row.get("code", ""))[:500], seconds=seconds))
        else:
            out.append(Outcome(row["kind"], seconds=seconds, note=note))
    return out


def outcomes_to_json(outcomes: list[Outcome]) -> str:
    """The outcomes as one JSON string (see :func:`outcome_rows`)."""
    return json.dumps(outcome_rows(outcomes), allow_nan=False)


def outcomes_from_json(text: str, count: int) -> list[Outcome]:
    """Read what :func:`outcomes_to_json` wrote for ``count`` cases; a ValueError otherwise."""
    return read_outcomes(json.loads(text), count)


def value_row(namespace: dict, name: str) -> dict:
    """The answer variable ``name`` of ``namespace`` as the plain row of a reply."""
    defined = name in namespace
    return {"defined": defined, "value": encode(namespace.get(name)) if defined else None}


def read_value(row, budget: Budget | None = None) -> tuple[bool, Any]:
    """Read what :func:`value_row` made: (whether the name is defined, its value).

    Raises
    ------
    ValueError
        For anything :func:`value_row` cannot have made.
    """
    if (type(row) is not dict or set(row) != {"defined", "value"}
            or type(row["defined"]) is not bool):
        raise ValueError("not an answer value")
    return row["defined"], _decode_answer(row["value"], budget)


# --- requests and replies --------------------------------------------------------------------

def cases_request(nonce: str, name: str, cases: list, timeout: float) -> dict:
    """The content of a request to call function ``name`` on ``cases`` (encoded argument lists)."""
    return {"kind": "cases", "nonce": nonce, "name": name, "cases": cases,
            "timeout": float(timeout)}


def values_request(nonce: str, names: list[str]) -> dict:
    """The content of a request for the values of the answer variables ``names``."""
    return {"kind": "values", "nonce": nonce, "names": list(names)}


def check_request(content) -> dict:
    """A request's content, checked for its shape; a ValueError naming the rule broken."""
    if type(content) is not dict or content.get("kind") not in ("cases", "values"):
        raise ValueError("a request's kind must be 'cases' or 'values'")
    if type(content.get("nonce")) is not str:
        raise ValueError("a request needs a nonce (a string)")
    if content["kind"] == "cases":
        if type(content.get("name")) is not str or not content["name"].isidentifier():
            raise ValueError("a cases request needs the function's name (an identifier)")
        if type(content.get("cases")) is not list:
            raise ValueError("a cases request needs its cases (a list)")
        if type(content.get("timeout")) is not float or not content["timeout"] > 0:
            raise ValueError("a cases request needs a timeout (seconds > 0)")
    elif type(content.get("names")) is not list or not all(
            type(n) is str and n.isidentifier() for n in content["names"]):
        raise ValueError("a values request needs the answer variables' names (identifiers)")
    return content


@dataclass
class Reply:
    """A reply, read: what the grader judges.

    Attributes
    ----------
    outcomes : list of Outcome, or None
        For a cases request.
    values : dict, or None
        For a values request: name -> (defined, value).
    tampered : list of str
        The parts of the kernel's reply machinery found changed.
    note : str
        What the kernel said about the request (e.g. a case that could not be interrupted).
    """

    outcomes: list | None = None
    values: dict | None = None
    tampered: list | None = None
    note: str = ""


def read_reply(content, request: dict, budget: Budget | None = None) -> Reply:
    """Read the content of a reply to ``request``; a ValueError for anything malformed.

    Parameters
    ----------
    content : dict
        The reply's content, parsed.
    request : dict
        The request it answers (its nonce must come back, its cases say how many outcomes).
    budget : Budget, optional
        Items that may be decoded, shared by every reply of one submission.
    """
    if type(content) is not dict or content.get("nonce") != request["nonce"]:
        raise ValueError("a reply that does not answer the request")
    tampered = content.get("tampered", [])
    if type(tampered) is not list or not all(type(t) is str for t in tampered):
        raise ValueError("a reply whose integrity report is malformed")
    reply = Reply(tampered=[t[:200] for t in tampered[:50]],
                  note=str(content.get("note", ""))[:500])
    if request["kind"] == "cases":
        reply.outcomes = read_outcomes(content.get("outcomes"), len(request["cases"]), budget)
    else:
        values = content.get("values")
        if type(values) is not dict or set(values) != set(request["names"]):
            raise ValueError("a reply without the values asked for")
        reply.values = {n: read_value(values[n], budget) for n in request["names"]}
    return reply
