"""The checks of ``exercises/01_spring_mass_exercises.ipynb``.

The notebook is on the spring-mass particle: its damping regime, critical damping and the
critically damped motion.

Its exercises and checked questions, in the notebook's order, registered in
:mod:`pdlib.checks.registry` when this module is imported.
"""

from __future__ import annotations

import math

import numpy as np

from ... import analytic, model
from ..engine import Exercise, Mistake, case
from ..questions import Question
from ..registry import register
from ._common import cases_mk

#: The exercise notebook these checks belong to (its stem).
NOTEBOOK = "01_spring_mass_exercises"


def _ref_regime(m, k, b):
    return model.regime(m, k, b)


#: Relative distances from critical damping in the fixed cases: each one is three times or more
#: inside or outside the rule (relative :data:`pdlib.model.CRITICAL_RTOL` = 1e-9) and the looser
#: rules of the catalogued mistakes (1e-7, 1e-6; 3e-7 lies between them), never on a boundary.
_NEAR_CRITICAL = (1e-12, -3e-11, 1e-10, -1e-10, 1e-8, -1e-8, 3e-7, -3e-7, 1e-5, -1e-5)


def _regime_within(rtol):
    """A regime rule that counts b as critical within relative ``rtol`` of 2 sqrt(k m)."""

    def regime(m, k, b):
        if model.is_critical(m, k, b, rtol):
            return "critical"
        return "overdamped" if b > 2 * math.sqrt(k * m) else "underdamped"

    return regime


def _looser_rule_hint(band, times):
    return (
        f"you count b as critical when it is within relative {band} of 2 sqrt(k m), a band "
        f"{times} times wider than the rule: b is critical only when "
        f"|b - 2 sqrt(k m)| <= 1e-9 * 2 sqrt(k m) (relative 1e-9, pdlib.model.CRITICAL_RTOL). "
        f"Damping relative 1e-8 away from 2 sqrt(k m) is already over- or underdamped."
    )


def _cases_regime(rng):
    out = [case(m=2.5, k=10.0, b=3.0)]  # generic: underdamped, b_c = 10
    for m, k in [(1.0, 4.0), (2.5, 10.0), (0.3, 50.0)]:
        bc = 2 * math.sqrt(k * m)
        for scale in (0.0, 0.4, 1.0, *(1.0 + d for d in _NEAR_CRITICAL), 1.5, 4.0):
            out.append(case(m=m, k=k, b=scale * bc))
    for _ in range(12):
        m, k = rng.uniform(0.1, 5.0), rng.uniform(0.1, 100.0)
        out.append(case(m=float(m), k=float(k), b=float(rng.uniform(0, 3) * 2 * math.sqrt(k * m))))
    return out


def _ref_critical_damping(m, k):
    return model.critical_damping(m, k)


def _ref_critical_position(t, x0, v0, m, k):
    return np.asarray(
        analytic.response(t, x0, v0, m, k, model.critical_damping(m, k))[0], dtype=float
    )


def _cases_critical_position(rng):
    out = [
        case(t=np.linspace(0.0, 5.0, 11), x0=1.5, v0=-0.5, m=2.0, k=8.0),
        case(t=np.linspace(0.0, 5.0, 11), x0=1.0, v0=0.0, m=1.0, k=4.0),
        case(t=np.linspace(0.0, 3.0, 7), x0=0.0, v0=2.0, m=2.0, k=2.0),
        case(t=np.array([0.5]), x0=-1.5, v0=4.0, m=1.0, k=9.0),
    ]
    for _ in range(8):
        n = int(rng.integers(3, 30))
        out.append(
            case(
                t=np.sort(rng.uniform(0, 4, n)),
                x0=float(rng.uniform(-2, 2)),
                v0=float(rng.uniform(-3, 3)),
                m=float(rng.uniform(0.2, 5)),
                k=float(rng.uniform(0.5, 60)),
            )
        )
    return out


damping_regime = register(
    Exercise(
        "damping_regime",
        ("m", "k", "b"),
        _ref_regime,
        _cases_regime,
        "str",
        choices=model.REGIMES,
        notebook=NOTEBOOK,
        forbidden=("pdlib.model.regime",),
        answer="the regime's name",
        mistakes=[
            Mistake(
                "no factor 2",
                lambda m, k, b: _ref_regime(m, k, 2 * b),
                "you seem to compare b with sqrt(k m). Critical damping is b = 2 sqrt(k m): the "
                "discriminant of m s^2 + b s + k is b^2 - 4 k m.",
            ),
            Mistake(
                "exact equality",
                lambda m, k, b: (
                    "critical"
                    if b == 2 * math.sqrt(k * m)
                    else ("overdamped" if b > 2 * math.sqrt(k * m) else "underdamped")
                ),
                "the answer differs only for gains within a hair of critical damping. "
                "Floating-point b and 2 sqrt(k m) rarely compare equal: count b as critical when "
                "it is within relative 1e-9 of 2 sqrt(k m).",
            ),
            Mistake(
                "labels swapped",
                lambda m, k, b: {
                    "overdamped": "underdamped",
                    "underdamped": "overdamped",
                    "critical": "critical",
                }[_ref_regime(m, k, b)],
                "overdamped and underdamped are swapped. More damping than critical (b > 2 sqrt(k "
                "m)) is overdamped: it creeps back without oscillating.",
            ),
            Mistake(
                "k/m instead of k m",
                lambda m, k, b: _ref_regime(1.0, k / m, b),
                "you seem to use 2 sqrt(k/m), which is twice the natural frequency (units 1/s). "
                "Damping b has units kg/s: critical damping is 2 sqrt(k m).",
            ),
            Mistake(
                "looser rule 1e-7", _regime_within(1e-7), _looser_rule_hint("about 1e-7", "100")
            ),
            Mistake(
                "looser rule 1e-6",
                _regime_within(1e-6),
                _looser_rule_hint("1e-6 or more", "1000 or more"),
            ),
        ],
    )
)


elbow_overshoot = register(
    Question(
        "elbow_overshoot",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c", "d"),
        key="c6869b9283186291d56c2b3fd25aa53eeac95b63cc0f8055ba99cb17a9195540",
        feedback={
            "17fa6787af3f797d3f1cc659412ee0f4297f3fd6552b3b3e59cba198c64ebb42":
                "A few percent is the overshoot of a clearly underdamped spring (4.6 % at zeta = "
                "0.7). The overshoot, exp(-pi zeta / sqrt(1 - zeta^2)) of the distance, collapses "
                "as zeta approaches 1: at zeta = 0.999 it is about 3e-31, nothing anyone could "
                "see.",
            "81ddd203c37d4ebc4616ad46ca51d3cdb8135fe76d230b01e4b6a3622120d550":
                "Strictly, zeta < 1 is underdamped: the particle does cross the target, by about "
                "3e-31 of the distance. Critical damping is a single value, not a band, which is "
                "why code that sorts gains into regimes needs a tolerance.",
            "de8241bb42fc2ada461c4decdb505c401fbe9dc484b6423c6c1e07905c2d671b":
                "It does oscillate around the target, but the oscillation decays like exp(-zeta "
                "omega_0 t) and its first overshoot is already about 3e-31 of the distance: to the "
                "eye it settles like the critically damped spring.",
        },
    )
)


critical_damping = register(
    Exercise(
        "critical_damping",
        ("m", "k"),
        _ref_critical_damping,
        lambda rng: cases_mk(rng),
        "float",
        notebook=NOTEBOOK,
        forbidden=("pdlib.model.critical_damping", "pdlib.model.critical_damping_unchecked"),
        answer="the critical damping b_c (in kg/s)",
        mistakes=[
            Mistake(
                "no factor 2",
                lambda m, k: math.sqrt(k * m),
                "your value is half the critical damping: b_c = 2 sqrt(k m), from the zero of the "
                "discriminant b^2 - 4 k m.",
            ),
            Mistake(
                "k/m",
                lambda m, k: 2 * math.sqrt(k / m),
                "2 sqrt(k/m) is twice the natural frequency (units 1/s), not a damping (units "
                "kg/s). Check the units: b_c = 2 sqrt(k m).",
            ),
            Mistake(
                "no root",
                lambda m, k: 2 * k * m,
                "you dropped the square root: b_c^2 = 4 k m, so b_c = 2 sqrt(k m).",
            ),
            Mistake(
                "power precedence",
                lambda m, k: 2 * (k * m) ** 1 / 2,
                "** binds tighter than / in Python: (k * m) ** 1/2 is ((k * m) ** 1) / 2, that is "
                "k m / 2, so your 2 * (k * m) ** 1/2 is k m. Write the square root as "
                "(k * m) ** 0.5 or math.sqrt(k * m): b_c = 2 sqrt(k m).",
            ),
        ],
    )
)


units_catch = register(
    Question(
        "units_catch",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c", "d"),
        key="84f445355567e5a557462a21307fc4cad50dac6e69a06801c30113293ba7bb46",
        feedback={
            "305cbd32b902ebc21e29dc69f1768e0ba3f27bfa282cf9717ae261024d374672":
                "2 m sqrt(k) has units kg^(3/2)/s, not kg/s: a unit check catches it.",
            "3955f5573eb9b93d863b4cd1f64036ba50f1f41bd9de23d12f3c8b9c3fa41d08":
                "2 k m has units kg^2/s^2, not kg/s: a unit check catches it.",
            "faf2076c558999808beb09d3330c20ec53d14257baef8eeb7c34c940c422900c":
                "2 sqrt(k/m) has units 1/s (it is twice the natural frequency): a unit check "
                "catches it. Damping b has units kg/s, as sqrt(k m) does.",
        },
    )
)


critically_damped_position = register(
    Exercise(
        "critically_damped_position",
        ("t", "x0", "v0", "m", "k"),
        _ref_critical_position,
        _cases_critical_position,
        "array",
        notebook=NOTEBOOK,
        forbidden=(
            "pdlib.analytic.response",
            "pdlib.analytic.response_unchecked",
            "pdlib.analytic.flow",
            "pdlib.integrators.simulate",
            "pdlib.integrators.simulate_unchecked",
        ),
        answer="the positions x(t), one per time in t",
        mistakes=[
            Mistake(
                "g = k/m",
                lambda t, x0, v0, m, k: np.exp(-(k / m) * t) * (x0 + (v0 + x0 * k / m) * t),
                "you used g = k/m. The decay rate of the critically damped particle is g = "
                "sqrt(k/m).",
            ),
            Mistake(
                "missing g x0",
                lambda t, x0, v0, m, k: np.exp(-math.sqrt(k / m) * t) * (x0 + v0 * t),
                "the coefficient of t is v0 + g x0, not v0 alone: without the g x0 term the "
                "initial velocity comes out wrong (check x'(0) = v0).",
            ),
            Mistake(
                "growing exponential",
                lambda t, x0, v0, m, k: (
                    np.exp(math.sqrt(k / m) * t) * (x0 + (v0 - x0 * math.sqrt(k / m)) * t)
                ),
                "your solution grows: the repeated root of m s^2 + 2 sqrt(k m) s + k is s = "
                "-sqrt(k/m), a decaying exponential.",
            ),
            Mistake(
                "underdamped formula",
                lambda t, x0, v0, m, k: (
                    x0 * np.exp(-math.sqrt(k / m) * t) * np.cos(math.sqrt(k / m) * t)
                ),
                "that is an oscillation; at critical damping the frequency sqrt(k/m - g^2) is zero "
                "and the solution is e^{-g t} (x0 + (v0 + g x0) t).",
            ),
            Mistake(
                "ignores v0",
                lambda t, x0, v0, m, k: (
                    np.exp(-math.sqrt(k / m) * t) * (x0 + math.sqrt(k / m) * x0 * t)
                ),
                "your motion is the one released at rest: the initial velocity v0 is missing. The "
                "coefficient of t is v0 + g x0, so that x'(0) = v0.",
            ),
        ],
    )
)


crossing_velocity = register(
    Question(
        "crossing_velocity",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c", "d"),
        key="d53fc74e5d66742078224b5f16d7db2651040947b1e060477a2e5842e69b7922",
        feedback={
            "3d7925a36b9cd310f21b82677c3c54fea62d15ac9b6f0bef3d6efb593047cad8":
                "'Critically damped never overshoots' holds for a particle released from rest, not "
                "for every start: x(t) = e^{-g t} (x0 + (v0 + g x0) t) is zero at t = -x0 / (v0 + "
                "g x0), which is positive when the particle is thrown at the target fast enough.",
            "81e3743d062e547fab67968219114570b95a069c48682fbf485b5475490e7323":
                "The coefficient of t in the critically damped solution is v0 + g x0 with g = "
                "sqrt(k/m), not v0 + 2 g x0: check x'(0) = v0 by differentiating e^{-g t} (x0 + "
                "(v0 + g x0) t).",
            "9232e6a7eb2ab8684e156295f4342a572fb82cfafcd2a91a06e77103cf27126c":
                "A gentle push towards the target is not enough: the zero of x0 + (v0 + g x0) t, t "
                "= -x0 / (v0 + g x0), is positive only when v0 + g x0 < 0, that is v0 < -g x0.",
        },
    )
)
