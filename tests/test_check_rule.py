"""The critical-damping rule has one home, pdlib.model.is_critical, and everything decides by it."""

import math

import mpmath
import numpy as np
import pytest

from pdlib import model, settling
from pdlib.checks.content import n01_spring_mass, n03_end_condition

OFFSETS = (0.0, 1e-12, -5e-10, 2e-9, -2e-9, 1e-8, -1e-7, 3e-7, 1e-3)


def _critical_high_precision(m, k, b, rtol):
    """|b - 2 sqrt(k m)| <= rtol 2 sqrt(k m), in 50 digits (an independent reference)."""
    with mpmath.workdps(50):
        bc = 2 * mpmath.sqrt(mpmath.mpf(k) * mpmath.mpf(m))
        return abs(mpmath.mpf(b) - bc) <= mpmath.mpf(rtol) * bc


@pytest.mark.parametrize("m, k", [(2.0, 8.0), (0.3, 50.0), (5.0, 0.7)])
@pytest.mark.parametrize("rtol", [model.CRITICAL_RTOL, 1e-7])
def test_is_critical_is_the_stated_rule(m, k, rtol):
    bc = 2.0 * math.sqrt(k * m)
    for d in OFFSETS:
        b = bc * (1.0 + d)
        if abs(abs(d) - rtol) < 1e-12:
            continue  # on the edge, rounding decides
        assert model.is_critical(m, k, b, rtol) == _critical_high_precision(m, k, b, rtol), d
    bs = bc * (1.0 + np.array(OFFSETS))
    assert list(model.is_critical(m, k, bs)) == [model.is_critical(m, k, b) for b in bs]


def test_regime_crossing_time_and_the_checks_decide_by_it():
    m, k = 2.0, 8.0
    bc = 2.0 * math.sqrt(k * m)
    for d in OFFSETS:
        b = bc * (1.0 + d)
        critical = model.is_critical(m, k, b)
        assert (model.regime(m, k, b) == "critical") == critical
        assert n03_end_condition._critical(m, k, b) == critical
        # released at rest, a critically damped particle never crosses; an underdamped one does
        t = settling.crossing_time(1.0, 0.0, m, k, b, 0.0)
        if critical or b > bc:
            assert t == math.inf, d
        else:
            assert math.isfinite(t), d
        wide = n01_spring_mass._regime_within(1e-7)(m, k, b)
        assert (wide == "critical") == model.is_critical(m, k, b, 1e-7)
