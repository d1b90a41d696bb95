"""How values and answer forms are shown in the checks' messages.

:func:`fmt` gives a short readable form of a value (a long sequence shows only its ends);
:func:`what` names its type too; the ``*_problem`` functions say why an answer is not of the
form an exercise asks for (a number, a pair, an array of a shape), or return None.

Examples
--------
>>> fmt(np.linspace(0.0, 5.0, 11))
'array(shape=(11,)) [0.0, 0.5, 1.0, ..., 4.0, 4.5, 5.0]'
>>> fmt([1.0, 2.0])
'[1.0, 2.0]'
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .transfer import Refused

#: Sequences longer than this are shown in messages by their first and last few items.
PREVIEW_ITEMS = 6


_PREVIEW_ENDS = 3
_MAX_CHARS = 240


def _clip(text: str) -> str:
    return text if len(text) <= _MAX_CHARS else text[: _MAX_CHARS - 3] + "..."


def _items(values: list, open_: str, close: str) -> str:
    """``values`` formatted between brackets, the middle left out when there are many."""
    if len(values) > PREVIEW_ITEMS:
        shown = (
            [fmt(v) for v in values[:_PREVIEW_ENDS]]
            + ["..."]
            + [fmt(v) for v in values[-_PREVIEW_ENDS:]]
        )
    else:
        shown = [fmt(v) for v in values]
    return open_ + ", ".join(shown) + ("," if close == ")" and len(values) == 1 else "") + close


def fmt(value: Any) -> str:
    """A short readable form of ``value`` for a message: long sequences show only their ends.

    Examples
    --------
    >>> fmt(list(range(11)))
    'list(len=11) [0, 1, 2, ..., 8, 9, 10]'
    >>> fmt((np.float64(0.5), 2))
    '(0.5, 2)'
    >>> fmt(np.zeros((2, 4)))
    'array(shape=(2, 4)) [0.0, 0.0, 0.0, ..., 0.0, 0.0, 0.0]'
    """
    if isinstance(value, np.ndarray):
        if value.ndim == 0:
            return f"array(shape=()) {fmt(value[()])}"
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


def what(value) -> str:
    """``value`` with its type named, unless the short form already names it."""
    text = fmt(value)
    name = type(value).__name__
    return (
        text if isinstance(value, np.ndarray) or text.startswith(name + "(") else f"{name} {text}"
    )


def _nested(values) -> str:
    """A small nested list (a 2-d array of at most :data:`PREVIEW_ITEMS` numbers)."""
    if isinstance(values, list):
        return "[" + ", ".join(_nested(v) for v in values) + "]"
    return fmt(values)


def num(x: float) -> str:
    """A tolerance as people write it: ``1e-9``, ``2.5e-5``, ``0.01``, ``0``."""
    if x != 0 and abs(x) < 1e-3:
        mantissa, exponent = f"{x:e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    return f"{x:g}"


def complex_problem(got, lambert_w: bool) -> str:
    """Why a complex answer is refused where a real number is expected, and what to do."""
    parts = np.asarray(got)
    real = np.all(parts.imag == 0)
    text = (
        f"expected real numbers, got the complex values {fmt(got)}"
        if parts.ndim
        else f"expected a real number (float), got the complex value {fmt(got)}"
    )
    if lambert_w:
        text += (
            ": scipy.special.lambertw returns a complex number (complex dtype) even where "
            "W_k of a real argument is real (W_0 for z >= -1/e, W_{-1} for -1/e <= z < 0)"
        )
        if real:
            return text + "; take its real part, lambertw(z, k).real"
        return text + (
            "; a non-zero imaginary part means the argument is outside that real range "
            "(below -1/e, or positive for W_{-1}): check the argument and the branch"
        )
    if real:
        return text + ", whose imaginary part is 0: return its real part, value.real"
    return text + (
        "; a real answer has no imaginary part: look for the square root or logarithm "
        "of a negative number"
    )


def number_problem(got, lambert_w: bool = False) -> str | None:
    """Describe why ``got`` is not a single real number, or return None."""
    if isinstance(got, np.ndarray) and got.ndim == 0:
        got = got[()]
    if isinstance(got, (complex, np.complexfloating)):
        return complex_problem(got, lambert_w)
    if isinstance(got, (bool, np.bool_)) or not isinstance(
        got, (int, float, np.integer, np.floating)
    ):
        return f"expected a single number (a Python or numpy scalar), got {what(got)}"
    return None


def array_problem(got, shape: tuple, lambert_w: bool = False) -> str | None:
    """Describe why ``got`` is not an array_like of numbers of ``shape``, or return None."""
    shown = what(got)
    if got is None or isinstance(got, (str, bytes)):
        return f"expected an array of numbers of shape {shape}, got {shown}"
    try:
        arr = np.asarray(got)
    except (ValueError, TypeError) as exc:
        return (
            f"expected an array of numbers of shape {shape}, got {shown}, which numpy.asarray "
            f"cannot turn into an array ({str(exc).split('.')[0]}): give every row the same "
            f"length and fill it with numbers"
        )
    if arr.dtype.kind == "c":
        return "in the returned array, " + complex_problem(arr, lambert_w)
    if arr.dtype.kind not in "iuf":
        return (
            f"expected an array of numbers of shape {shape}, got {shown}, which numpy.asarray "
            f"turns into an array of dtype {arr.dtype}, not of numbers"
        )
    if arr.shape != shape:
        return f"expected an array of shape {shape} (one value per time), got shape {arr.shape}"
    return None


def pair_problem(got, lambert_w: bool = False) -> str | None:
    """Describe why ``got`` is not a sequence of two real numbers, or return None."""
    if isinstance(got, np.ndarray):
        ok = got.ndim == 1 and len(got) == 2
    else:
        ok = isinstance(got, (tuple, list)) and len(got) == 2
    if not ok:
        return (
            f"expected a tuple of two numbers (or any sequence of two: a list, a numpy array "
            f"of two), got {what(got)}"
        )
    for part in got:
        problem = number_problem(part, lambert_w)
        if problem:
            return "in the returned pair, " + problem
    return None


def refused(value) -> str:
    """The type name of a refused value in ``value`` (top level or one level down), or ''."""
    if isinstance(value, Refused):
        return value.type_name
    if isinstance(value, (tuple, list)):
        return next((v.type_name for v in value if isinstance(v, Refused)), "")
    return ""
