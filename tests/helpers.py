"""Helpers that several test modules share: random particles in every damping regime, and the
grader's sandbox rule. Fixtures stay in ``conftest.py``; what a test imports lives here."""

from __future__ import annotations

import os

import numpy as np
import pytest

from pdlib.exercises import sandbox

#: damping ratios spanning the three regimes, near-critical ones included
ZETAS = (0.0, 0.05, 0.3, 0.9, 1.0 - 1e-8, 1.0, 1.0 + 1e-8, 1.2, 3.0, 40.0)


def particles(seed: int, n: int = 4):
    """``n`` random (m, k, b, x0, v0, x_d, v_d) per damping ratio of :data:`ZETAS`."""
    rng = np.random.default_rng(seed)
    out = []
    for zeta in ZETAS:
        for _ in range(n):
            m = rng.uniform(0.2, 5.0)
            k = rng.uniform(0.5, 200.0)
            b = zeta * 2.0 * np.sqrt(k * m)
            x0, v0, x_d, v_d = rng.uniform(-2.0, 2.0, 4)
            out.append((m, k, b, x0, v0, x_d, v_d))
    return out


def require_sandbox(why_skipped: str = "no sandbox on this machine") -> None:
    """Skip the calling test or fixture where no sandbox can be made, or fail when
    ``PDLIB_REQUIRE_SANDBOX=1`` (as in ``.ci/run``) says one must be there."""
    ok, why = sandbox.available()
    if not ok:
        if os.environ.get("PDLIB_REQUIRE_SANDBOX") == "1":
            pytest.fail(f"PDLIB_REQUIRE_SANDBOX=1 but no sandbox here: {why}")
        pytest.skip(f"{why_skipped}: {why}")
