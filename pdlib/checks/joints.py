"""The exercise on tuning a joint of the articulated body as the particle of the earlier chapters.

Its reference is :func:`pdlib.arm.control.inertia_scaled_gains`, which
:func:`pdlib.arm.joint_gains` applies to each joint; it is registered in
:data:`pdlib.checks.catalogue.CATALOGUE`.
"""

from __future__ import annotations

import math

from ..arm import control
from .catalogue import CATALOGUE
from .engine import Case, Exercise, Mistake


def _case(**kw):
    return Case(kw)


def _ref_inertia_scaled_gains(inertia, zeta, omega):
    k, b = control.inertia_scaled_gains(inertia, zeta, omega)
    return float(k), float(b)


def _cases_inertia_scaled_gains(rng):
    out = [_case(inertia=2.0, zeta=1.0, omega=3.0),
           _case(inertia=0.5, zeta=0.7, omega=10.0),
           _case(inertia=0.05, zeta=1.2, omega=20.0),
           _case(inertia=4.0, zeta=0.0, omega=2.5)]
    for _ in range(12):
        out.append(_case(inertia=float(10 ** rng.uniform(-2, 1)), zeta=float(rng.uniform(0.1, 2.0)),
                         omega=float(rng.uniform(0.5, 50))))
    return out


inertia_scaled_gains = Exercise(
    "inertia_scaled_gains", ("inertia", "zeta", "omega"), _ref_inertia_scaled_gains,
    _cases_inertia_scaled_gains, "pair", notebook="09_articulated_exercises",
    forbidden=("pdlib.arm.control.inertia_scaled_gains",
               "pdlib.arm.control.inertia_scaled_gains_unchecked"),
    mistakes=[
        Mistake("per unit inertia", lambda inertia, zeta, omega: (omega**2, 2 * zeta * omega),
                "your gains are those of a unit inertia (the per-unit-inertia gains kp, kd of "
                "computed torque). On a joint of inertia I they give the frequency omega / sqrt(I) "
                "and the damping ratio zeta / sqrt(I); scale both: k = I omega^2, "
                "b = 2 zeta omega I."),
        Mistake("b not scaled", lambda inertia, zeta, omega: (inertia * omega**2, 2 * zeta * omega),
                "you scaled the stiffness by the inertia but not the damping. The damping ratio is "
                "b / (2 sqrt(k I)), so with k = I omega^2 the damping is b = 2 zeta omega I."),
        Mistake("k = I omega", lambda inertia, zeta, omega: (inertia * omega, 2 * zeta * omega * inertia),
                "k = I omega has the wrong units (N m s/rad, a damping): the natural frequency is "
                "sqrt(k / I), so the stiffness is k = I omega^2."),
        Mistake("unit-mass critical damping", lambda inertia, zeta, omega: (
                    inertia * omega**2, 2 * zeta * math.sqrt(inertia * omega**2)),
                "you took b = 2 zeta sqrt(k), the critical damping of a unit mass. Critical "
                "damping is 2 sqrt(k I): b = 2 zeta sqrt(k I) = 2 zeta omega I."),
    ],
)

CATALOGUE[inertia_scaled_gains.name] = inertia_scaled_gains
