"""pdlib.bvp.arrival_gains against scipy.optimize.brentq on the same arrival equation.

1,000,000 random feasible requests (x0, v0, x_d, T, eps, m), solved by pdlib in one vectorized
call. The alternative is what a user would write without the closed form: brentq on
``exp(-g T) (e0 + (v0 + g e0) T) = sign(e0) eps`` for one request at a time, with plain-float
``math.exp`` and the bracket on which that function is monotone (from ``g = max(0, -v0 / e0)``,
doubling the upper end until the sign changes). brentq runs on the first 20,000 requests (a
million would take minutes); throughput is requests per second of each, the best of 5 timings for
pdlib and of 3 for brentq within this one run (the machine may be shared). The residual of a
solution is ``|e(T) - sign(e0) eps| / eps`` for the particle driven by the returned gains
(``g = sqrt(k / m)``), evaluated in extended precision so that it measures the gains and not the
evaluation.

Targets: at least 500x brentq's throughput, at least 10 million solves per second, and a worst
relative residual of at most 1e-12.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

import pdlib.bvp as bvp

from ._timing import best_of

N, N_BRENTQ = 1_000_000, 20_000
TARGET_RATIO, TARGET_RATE, TARGET_RESIDUAL = 500.0, 1e7, 1e-12


def requests(n=N, seed=0):
    """``n`` feasible requests: start 0.05 to 2 m from the target, speeds up to 2 m/s either way,
    T from 0.1 to 2 s, and eps from 1e-4 to 0.999 of the largest reachable distance."""
    rng = np.random.default_rng(seed)
    e0 = rng.uniform(0.05, 2.0, n) * rng.choice([-1.0, 1.0], n)
    x_d = rng.uniform(-1.0, 1.0, n)
    x0 = x_d + e0
    v0 = rng.uniform(-2.0, 2.0, n)
    T = rng.uniform(0.1, 2.0, n)
    m = rng.uniform(0.5, 2.0, n)
    limit = bvp.arrival_distance_limit(x0, v0, x_d, T).eps
    eps = limit * np.exp(rng.uniform(np.log(1e-4), np.log(0.999), n))
    return x0, v0, x_d, T, eps, m


def residual(g, x0, v0, x_d, T, eps):
    """Relative miss ``|e(T) - sign(e0) eps| / eps`` in extended precision."""
    ld = np.longdouble
    g, e0, v0, T, eps = (np.asarray(a, dtype=ld) for a in (g, np.subtract(x0, x_d), v0, T, eps))
    e_T = np.exp(-g * T) * (e0 + (v0 + g * e0) * T)
    return np.asarray(np.abs(e_T - np.sign(e0) * eps) / eps, dtype=float)


def brentq_exponent(x0, v0, x_d, T, eps):
    """The no-crossing exponent of one request by brentq (plain floats)."""
    e0 = x0 - x_d
    target = math.copysign(eps, e0)

    def f(g):
        return math.exp(-g * T) * (e0 + (v0 + g * e0) * T) - target

    lo = max(0.0, -v0 / e0)  # |e(T)| decreases in g from here on
    hi = lo + 1.0 / T
    while (f(hi) > 0) == (e0 > 0):
        hi *= 2.0
    return brentq(f, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps)


def run() -> float:
    x0, v0, x_d, T, eps, m = requests()

    def with_pdlib():
        return bvp.arrival_gains(x0, v0, x_d, T, eps, m)

    with_pdlib()  # first touch of the output memory
    t_pd, (k, _) = best_of(with_pdlib, 5)
    g_pd = np.sqrt(k / m)

    sub = [a[:N_BRENTQ].tolist() for a in (x0, v0, x_d, T, eps)]

    def with_brentq():
        return np.array([brentq_exponent(*r) for r in zip(*sub)])

    t_bq, g_bq = best_of(with_brentq, 3)

    rate_pd, rate_bq = N / t_pd, N_BRENTQ / t_bq
    ratio = rate_pd / rate_bq
    res_pd = residual(g_pd, x0, v0, x_d, T, eps).max()
    res_bq = residual(g_bq, *(a[:N_BRENTQ] for a in (x0, v0, x_d, T, eps))).max()
    agree = np.max(np.abs(g_pd[:N_BRENTQ] / g_bq - 1.0))

    def verdict(ok):
        return "met" if ok else "NOT met"

    print(f"arrival_gains, {N:,} feasible requests in one call: {t_pd * 1e3:.1f} ms = "
          f"{rate_pd / 1e6:.1f} million/s (target >= {TARGET_RATE / 1e6:g} million/s: "
          f"{verdict(rate_pd >= TARGET_RATE)}); brentq one at a time on {N_BRENTQ:,} of them: "
          f"{t_bq:.2f} s = {rate_bq / 1e3:.0f} thousand/s -> throughput ratio {ratio:.0f}x "
          f"(target >= {TARGET_RATIO:g}x: {verdict(ratio >= TARGET_RATIO)})")
    print(f"  worst relative residual: pdlib {res_pd:.2e} over {N:,} (target <= "
          f"{TARGET_RESIDUAL:g}: {verdict(res_pd <= TARGET_RESIDUAL)}), brentq {res_bq:.2e} over "
          f"{N_BRENTQ:,}; largest relative difference of the two exponents {agree:.1e}")
    return ratio


if __name__ == "__main__":
    run()
