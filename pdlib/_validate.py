"""Argument checks shared by pdlib's public functions.

Every public function validates its inputs once, here, with messages that name the argument and
the rule it broke; internal code then trusts the values.
"""

from __future__ import annotations

import numpy as np


def _describe(arr: np.ndarray, bad: np.ndarray) -> str:
    """A short description of the offending value(s) for an error message."""
    if arr.ndim == 0:
        return repr(float(arr))
    return f"an array containing {float(arr[bad].flat[0])!r}"


def _real(name: str, value) -> tuple[np.ndarray, float]:
    """:func:`real_array` and the smallest entry (``inf`` for an empty array)."""
    try:
        arr = np.asarray(value)
    except Exception as exc:  # pragma: no cover - numpy raises for ragged input
        raise ValueError(f"{name} must be a real number or array of real numbers") from exc
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise ValueError(f"{name} must be a real number or array of real numbers, got {value!r}")
    if np.iscomplexobj(arr):
        raise ValueError(f"{name} must be real, got a complex value")
    arr = arr.astype(float, copy=False)  # read-only use: callers never write into their inputs
    if not arr.size:
        return arr, np.inf
    # min and max propagate NaN and reach any infinity, without a temporary mask
    lo, hi = arr.min(), arr.max()
    if not (np.isfinite(lo) and np.isfinite(hi)):
        bad = ~np.isfinite(arr)
        raise ValueError(f"{name} must be finite (no NaN or infinity), got {_describe(arr, bad)}")
    return arr, lo


def real_array(name: str, value) -> np.ndarray:
    """Convert ``value`` to a float array; reject complex, non-numeric, NaN and infinite entries."""
    return _real(name, value)[0]


def positive(name: str, value) -> np.ndarray:
    """A finite float array whose entries are all > 0."""
    arr, lo = _real(name, value)
    if not lo > 0:
        raise ValueError(f"{name} must be > 0, got {_describe(arr, arr <= 0)}")
    return arr


def nonnegative(name: str, value) -> np.ndarray:
    """A finite float array whose entries are all >= 0."""
    arr, lo = _real(name, value)
    if not lo >= 0:
        raise ValueError(f"{name} must be >= 0, got {_describe(arr, arr < 0)}")
    return arr


def time_step(dt) -> float:
    """A time step: one finite number > 0."""
    dt = positive("dt", dt)
    if dt.ndim:
        raise ValueError(f"dt must be a scalar, got an array of shape {dt.shape}")
    return float(dt)


def step_count(steps) -> int:
    """A number of steps: an integer >= 1 (not a bool, not a float)."""
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)):
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    return int(steps)


def particle(m, k, b) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate the particle's mass, stiffness and damping (m > 0, k >= 0, b >= 0)."""
    return positive("m", m), nonnegative("k", k), nonnegative("b", b)


def broadcast(**arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Broadcast named arrays together, naming them if their shapes are incompatible."""
    try:
        return tuple(np.broadcast_arrays(*arrays.values()))
    except ValueError as exc:
        shapes = ", ".join(f"{n}: {np.shape(a)}" for n, a in arrays.items())
        raise ValueError(f"arguments cannot be broadcast together ({shapes})") from exc


def one_of(name: str, value, options, *, quote: bool = False) -> str:
    """Return ``value`` if it is one of the strings ``options``, else raise naming them all.

    ``quote=True`` prints the options with quotes (for names that read as prose otherwise).
    """
    if not isinstance(value, str) or value not in options:
        listed = ", ".join(map(repr, options)) if quote else ", ".join(options)
        raise ValueError(f"{name} must be one of {listed}; got {value!r}")
    return value


def scalar(name: str, arr: np.ndarray) -> float:
    """The one number held by a validated 0-d array; a ValueError naming ``name`` otherwise."""
    if np.ndim(arr):
        raise ValueError(f"{name} must be a scalar, got an array of shape {np.shape(arr)}")
    return float(arr)


def unwrap(arr, kind=float):
    """A result as the user expects it: a Python ``kind`` for a 0-d array, the array otherwise.

    ``kind`` is ``float`` (default), ``complex``, ``bool``, ``int`` or ``str``.
    """
    arr = np.asarray(arr)
    return kind(arr) if arr.ndim == 0 else arr


def describe(arr: np.ndarray, bad: np.ndarray) -> str:
    """The offending value of a validated array ``arr`` at the mask ``bad``, for an error message.

    A repr of the number for a 0-d array, ``"an array containing ..."`` with the first bad entry
    otherwise (the wording of every message here).
    """
    return _describe(arr, bad)


def positive_scalar(name: str, value) -> float:
    """One finite number > 0, as a float: :func:`positive`, then :func:`scalar`."""
    return scalar(name, positive(name, value))


def nonnegative_scalar(name: str, value) -> float:
    """One finite number >= 0, as a float: :func:`nonnegative`, then :func:`scalar`."""
    return scalar(name, nonnegative(name, value))


def real_scalar(name: str, value) -> float:
    """One finite real number, as a float: :func:`real_array`, then :func:`scalar`."""
    return scalar(name, real_array(name, value))
