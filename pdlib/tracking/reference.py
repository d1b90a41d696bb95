"""The reference motion: keyframes interpolated by a cubic spline."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from .. import _validate

#: Boundary conditions accepted by :class:`ReferenceMotion`.
BOUNDARY_CONDITIONS = ("not-a-knot", "natural", "clamped")

#: Times this close to the ends of a reference (relative to its duration, or to 1 s for shorter
#: ones) count as inside it.
SPAN_RTOL = 1e-9


class ReferenceMotion:
    """A reference motion through keyframes, interpolated by a cubic spline.

    The spline (:class:`scipy.interpolate.CubicSpline`) passes through every keyframe and is
    twice continuously differentiable, so the reference has a position, a velocity and an
    acceleration at every time between the first and the last keyframe.

    Parameters
    ----------
    times : array_like, shape (n_keys,)
        Keyframe times (s), strictly increasing; at least two.
    values : array_like, shape (n_keys,) or (n_keys, n_dof)
        Keyframe values: one number per keyframe, or one row of ``n_dof`` numbers (for example
        the joint angles of a pose).
    bc_type : {'not-a-knot', 'natural', 'clamped'}, optional
        End conditions of the spline: ``'not-a-knot'`` (default, scipy's), ``'natural'`` (zero
        acceleration at both ends) or ``'clamped'`` (zero velocity at both ends: the motion
        starts and ends at rest).

    Raises
    ------
    ValueError
        Fewer than two keyframes, times not strictly increasing, values of the wrong shape,
        NaN or infinite entries, an unknown ``bc_type``.

    Examples
    --------
    >>> ref = ReferenceMotion([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], bc_type="clamped")
    >>> float(ref.position(1.0)), float(ref.velocity(0.0))
    (1.0, 0.0)
    >>> ReferenceMotion([0.0, 1.0], [[0.0, 1.0], [2.0, 3.0]]).position([0.0, 0.5]).shape
    (2, 2)
    """

    __slots__ = ("_times", "_values", "_bc_type", "_spline")

    def __init__(self, times, values, bc_type="not-a-knot"):
        times = _validate.real_array("times", times)
        if times.ndim != 1:
            raise ValueError(
                f"times must be a 1-D array of keyframe times, got shape {times.shape}"
            )
        if times.size < 2:
            raise ValueError(f"at least two keyframes are needed, got {times.size}")
        gaps = np.diff(times)
        if np.any(gaps <= 0):
            i = int(np.argmax(gaps <= 0))
            raise ValueError(
                f"times must be strictly increasing; times[{i + 1}] = {float(times[i + 1])!r} does "
                f"not come after times[{i}] = {float(times[i])!r}"
            )
        values = _validate.real_array("values", values)
        if values.ndim not in (1, 2) or values.shape[0] != times.size or 0 in values.shape:
            raise ValueError(
                f"values must have shape (n_keys,) or (n_keys, n_dof) with n_keys = len(times) = "
                f"{times.size} and n_dof >= 1; got shape {values.shape}"
            )
        bc_type = _validate.one_of("bc_type", bc_type, BOUNDARY_CONDITIONS, quote=True)
        times, values = times.copy(), values.copy()  # our own read-only copies, never the caller's
        times.setflags(write=False)
        values.setflags(write=False)
        self._times, self._values, self._bc_type = times, values, bc_type
        self._spline = CubicSpline(times, values, axis=0, bc_type=bc_type)

    @property
    def times(self) -> np.ndarray:
        """Keyframe times (s), read-only."""
        return self._times

    @property
    def values(self) -> np.ndarray:
        """Keyframe values, shape ``(n_keys,)`` or ``(n_keys, n_dof)``, read-only."""
        return self._values

    @property
    def bc_type(self) -> str:
        """The spline's end conditions."""
        return self._bc_type

    @property
    def start(self) -> float:
        """Time of the first keyframe (s)."""
        return float(self._times[0])

    @property
    def end(self) -> float:
        """Time of the last keyframe (s)."""
        return float(self._times[-1])

    @property
    def duration(self) -> float:
        """``end - start`` (s)."""
        return self.end - self.start

    @property
    def value_shape(self) -> tuple[int, ...]:
        """Shape of the reference at one time: ``()`` or ``(n_dof,)``."""
        return self._values.shape[1:]

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom (1 for scalar keyframes)."""
        return int(self._values.shape[1]) if self._values.ndim == 2 else 1

    def position(self, t):
        """Reference position at times ``t`` (s); shape ``t.shape + value_shape``."""
        return self._eval(t, 0)

    def velocity(self, t):
        """Reference velocity at times ``t`` (s); shape ``t.shape + value_shape``."""
        return self._eval(t, 1)

    def acceleration(self, t):
        """Reference acceleration at times ``t`` (s); shape ``t.shape + value_shape``."""
        return self._eval(t, 2)

    def _eval(self, t, nu):
        t = _validate.real_array("t", t)
        slack = SPAN_RTOL * max(self.duration, 1.0)
        outside = (t < self.start - slack) | (t > self.end + slack)
        if outside.any():
            raise ValueError(
                f"t must lie within the keyframes' span [{self.start!r}, {self.end!r}] s (the "
                f"spline is not extrapolated); got {float(t[outside].flat[0])!r}"
            )
        return _validate.unwrap(self.derivative_unchecked(np.clip(t, self.start, self.end), nu))

    def derivative_unchecked(self, t, nu=0):
        """The spline's ``nu``-th derivative at times ``t`` (an array, always).

        Arguments are trusted: validated by the caller (``t`` real and within
        ``[start, end]``, ``nu`` one of 0, 1, 2).
        """
        return self._spline(t, nu)

    def __repr__(self) -> str:
        return (
            f"ReferenceMotion({self._times.size} keyframes on "
            f"[{self.start:g}, {self.end:g}] s, "
            f"value shape {self.value_shape}, bc_type={self._bc_type!r})"
        )


def check_reference(reference) -> ReferenceMotion:
    """Return ``reference`` if it is a :class:`ReferenceMotion`, else raise naming its type."""
    if not isinstance(reference, ReferenceMotion):
        raise ValueError(
            f"reference must be a pdlib.tracking.ReferenceMotion, got {type(reference).__name__}"
        )
    return reference


__all__ = ["BOUNDARY_CONDITIONS", "SPAN_RTOL", "ReferenceMotion", "check_reference"]
