"""Helpers shared by the content modules: the Lambert W function's real branch, and (m, k) cases."""

from __future__ import annotations

import numpy as np

from ..engine import case


def lambert_w(z, branch):
    """The real value of the Lambert W function's ``branch`` at ``z`` (scipy's, real part)."""
    from scipy.special import lambertw

    return float(np.real(lambertw(z, branch)))


def cases_mk(rng, n=15):
    """Cases of a mass and a stiffness: three fixed (the first generic), ``n`` random ones."""
    out = [case(m=2.0, k=8.0), case(m=0.5, k=3.0), case(m=1.0, k=1.0)]
    out += [case(m=float(rng.uniform(0.1, 10)), k=float(rng.uniform(0.1, 500))) for _ in range(n)]
    return out
