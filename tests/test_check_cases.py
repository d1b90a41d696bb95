"""The checks' fixed cases avoid coincidences, so a hint never names a mistake by chance.

Over the whole catalogue: every catalogued mistake differs from the reference, and every two
mistakes of an exercise differ from each other, on at least two fixed cases (the cases that do
not depend on the seed); and each exercise's first fixed case, the one a failing message shows
first, is generic: no scalar parameter equal to 0 or 1, m != k, k != b. A new mistake or case
that collides fails here.
"""

import itertools

import numpy as np
import pytest

from pdlib import checks
from pdlib.checks.engine import MIN_TELLING_CASES

EXERCISES = list(checks.CATALOGUE.values())


def _same_case(a, b) -> bool:
    if list(a.kwargs) != list(b.kwargs):
        return False
    for x, y in zip(a.kwargs.values(), b.kwargs.values()):
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if np.shape(x) != np.shape(y) or not np.array_equal(x, y):
                return False
        elif x != y:
            return False
    return True


def fixed_cases(ex):
    """The cases that two seeds share at the start: the fixed ones."""
    one, two = ex.cases(seed=1), ex.cases(seed=2)
    n = 0
    while n < min(len(one), len(two)) and _same_case(one[n], two[n]):
        n += 1
    assert n >= 2, f"{ex.name} has fewer than two fixed cases"
    return one[:n]


def _answers(ex, func, cases):
    out = []
    for c in cases:
        try:
            out.append(("value", checks.engine._quiet(c.call, func)))
        except Exception as exc:  # a mistake undefined on a case differs from everything there
            out.append(("raised", type(exc).__name__))
    return out


def _differ(ex, a, b) -> bool:
    if a[0] != b[0]:
        return True
    if a[0] == "raised":
        return False
    return not ex.same_answer(a[1], b[1])


def _telling(ex, first, second, cases) -> int:
    return sum(
        _differ(ex, a, b) for a, b in zip(_answers(ex, first, cases), _answers(ex, second, cases))
    )


PAIRS = [(ex, mk) for ex in EXERCISES for mk in ex.mistakes]
MISTAKE_PAIRS = [(ex, a, b) for ex in EXERCISES for a, b in itertools.combinations(ex.mistakes, 2)]


@pytest.mark.parametrize("ex, mistake", PAIRS, ids=lambda v: getattr(v, "name", None))
def test_each_mistake_differs_from_the_reference_on_two_fixed_cases(ex, mistake):
    n = _telling(ex, ex.reference, mistake.func, fixed_cases(ex))
    assert n >= MIN_TELLING_CASES, f"{ex.name}: {mistake.name} differs on {n} fixed case(s)"


@pytest.mark.parametrize("ex, a, b", MISTAKE_PAIRS, ids=lambda v: getattr(v, "name", None))
def test_each_two_mistakes_differ_on_two_fixed_cases(ex, a, b):
    n = _telling(ex, a.func, b.func, fixed_cases(ex))
    assert n >= MIN_TELLING_CASES, f"{ex.name}: {a.name} and {b.name} differ on {n} fixed case(s)"


@pytest.mark.parametrize("ex", EXERCISES, ids=lambda e: e.name)
def test_the_first_fixed_case_is_generic(ex):
    first = ex.cases()[0].kwargs
    scalars = {
        k: v for k, v in first.items() if isinstance(v, (int, float)) and not isinstance(v, bool)
    }
    assert not [k for k, v in scalars.items() if v in (0, 1)], (ex.name, first)
    if "m" in scalars and "k" in scalars:
        assert scalars["m"] != scalars["k"], (ex.name, first)
    if "k" in scalars and "b" in scalars:
        assert scalars["k"] != scalars["b"], (ex.name, first)
