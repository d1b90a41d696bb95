"""Plain data across a process boundary: a student's answers as values, never as objects.

The grader runs a submission in a kernel of its own and asks that kernel to call the student's
functions on inputs the grader drew. What comes back must be data the grader can compare in its
own process, not objects whose methods the student wrote. :func:`encode` turns the values an
exercise may return into JSON: Python and numpy numbers, booleans, strings, ``None``, tuples,
lists and numpy arrays of numbers, booleans or strings. Infinity and NaN survive the trip and
tuples stay tuples. Anything else, including an instance of a subclass of ``str``, ``float``,
``tuple`` or ``numpy.ndarray`` (whose ``__eq__`` could say anything), is replaced by a
:class:`Refused` marker naming its type, which the checks report as the wrong type.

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
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

#: Deepest nesting of tuples and lists that is transferred.
MAX_DEPTH = 8

#: Most numbers (array entries included) that one answer may hold.
MAX_ITEMS = 1_000_000

_ARRAY_KINDS = "biufcU"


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
    if value is None or kind is bool or kind is str:
        return value
    if kind is Refused:  # already refused, e.g. in the kernel before the answer is sent
        return {"refused": value.type_name}
    if kind is int:
        return {"int": str(value)}
    if kind is float:
        return _float(value)
    if kind is complex:
        return {"complex": [_float(value.real), _float(value.imag)]}
    if isinstance(value, np.generic) and kind.__module__ == "numpy":
        return _encode(value.item(), depth, budget)  # numpy's own scalar types only
    if kind is tuple or kind is list:
        if depth >= MAX_DEPTH:
            return {"refused": "an answer nested too deeply"}
        items = [_encode(v, depth + 1, budget) for v in value]
        return {"tuple": items} if kind is tuple else items
    if kind is np.ndarray:
        if value.dtype.kind not in _ARRAY_KINDS:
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
    raise ValueError(f"not an encoded float: {x!r}")


def decode(data):
    """The value :func:`encode` wrote; a ValueError for anything it cannot have written."""
    if data is None or type(data) in (bool, str):
        return data
    if type(data) is float:
        return data
    if type(data) is list:
        return [decode(v) for v in data]
    if type(data) is not dict or len(data) != 1:
        raise ValueError(f"not an encoded value: {data!r:.80}")
    (tag, body), = data.items()
    if tag == "int" and type(body) is str:
        return int(body)
    if tag == "float":
        return _decode_float(data)
    if tag == "complex" and type(body) is list and len(body) == 2:
        return complex(_decode_float(body[0]), _decode_float(body[1]))
    if tag == "tuple" and type(body) is list:
        return tuple(decode(v) for v in body)
    if tag == "refused" and type(body) is str:
        return Refused(body)
    if tag == "ndarray" and type(body) is dict:
        dtype = np.dtype(body["dtype"])
        if dtype.kind not in _ARRAY_KINDS:
            raise ValueError(f"not an array dtype the checks accept: {dtype}")
        items = [decode(v) for v in body["data"]]
        return np.array(items, dtype=dtype).reshape([int(n) for n in body["shape"]])
    raise ValueError(f"not an encoded value: {data!r:.80}")


def dumps(value) -> str:
    """:func:`encode`, as a JSON string."""
    return json.dumps(encode(value), allow_nan=False)


def loads(text: str):
    """:func:`decode` of a JSON string."""
    return decode(json.loads(text))
