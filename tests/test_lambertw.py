"""pdlib.lambertw against scipy.special.lambertw and 50-digit mpmath, over both real branches.

scipy is the reference wherever it is itself accurate to 1e-14, which is everywhere except within
about 1e-4 of the branch point -1/e (there its own error reaches 1e-8 on W_0 and 1e-4 on W_{-1},
see ``test_scipy_is_not_a_reference_next_to_the_branch_point``); there, and for the extremes of
the double range, mpmath at 50 digits is.
"""

import importlib

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import lambertw as scipy_w

from pdlib.lambertw import BRANCH_POINT, lambertw, lambertw_negexp

lw = importlib.import_module("pdlib.lambertw")  # the module, for its private constants

EPS = np.finfo(float).eps
SPACING = abs(np.spacing(BRANCH_POINT))


def exact(z, branch):
    """W_branch(z) at the double z, to 50 digits, rounded to a double."""
    if z == BRANCH_POINT:  # just below -1/e: the value at the true branch point
        return -1.0
    with mpmath.workdps(50):
        return float(mpmath.lambertw(mpmath.mpf(float(z)), branch).real)


def exact_negexp(q, branch):
    with mpmath.workdps(50):
        return float(mpmath.lambertw(-mpmath.exp(-1 - mpmath.mpf(float(q))), branch).real)


def rel_err(w, ref):
    w, ref = np.asarray(w, float), np.asarray(ref, float)
    return np.where(ref == 0, np.abs(w), np.abs(w - ref) / np.where(ref == 0, 1.0, np.abs(ref)))


# -- the constants are what they claim to be -------------------------------------------------


def test_one_over_e_two_word_split():
    with mpmath.workdps(50):
        total = mpmath.mpf(lw._INV_E_HI) + mpmath.mpf(lw._INV_E_LO)
        assert abs(total - mpmath.exp(-1)) < mpmath.mpf(10) ** -32
        assert BRANCH_POINT == -1.0 / np.e and BRANCH_POINT < -mpmath.exp(-1)


def test_branch_point_series_coefficients_derived_with_sympy():
    s = sp.symbols("s")
    a = sp.symbols(f"a2:{len(lw._SERIES_S) + 1}")
    y = 1 + s + sum(ai * s ** (i + 2) for i, ai in enumerate(a))
    expansion = sp.expand(sp.series(y - 1 - sp.log(y) - s**2 / 2, s, 0, len(a) + 3).removeO())
    solved = {}
    for n, ai in enumerate(a, start=3):
        solved[ai] = sp.solve(expansion.coeff(s, n).subs(solved), ai)[0]
    derived = [sp.Integer(1)] + [solved[ai] for ai in a[: len(lw._SERIES_S) - 1]]
    assert derived[:4] == [1, sp.Rational(1, 3), sp.Rational(1, 36), sp.Rational(-1, 270)]
    assert [float(c) for c in derived] == list(lw._SERIES_S)


def test_zero_series_coefficients_are_n_to_the_n_minus_1_over_n_factorial():
    t = sp.symbols("t")
    series = sp.series(-sp.LambertW(-t), t, 0, len(lw._SERIES_T) + 1).removeO()
    expected = [series.coeff(t, n) for n in range(1, len(lw._SERIES_T) + 1)]
    assert expected == [sp.Integer(n) ** (n - 1) / sp.factorial(n) for n in range(1, 9)]
    assert [float(c) for c in expected] == list(lw._SERIES_T)


# -- against scipy where scipy is accurate ----------------------------------------------------


def _negative_grid():
    far = -np.logspace(-300, np.log10(1 / np.e - 1e-4), 1500)
    return far[far <= -1e-300]


@pytest.mark.parametrize("branch", [0, -1])
def test_negative_axis_matches_scipy_to_1e14(branch):
    z = np.concatenate(
        [_negative_grid(), -np.random.default_rng(1).uniform(1e-12, 1 / np.e - 1e-4, 3000)]
    )
    ours = lambertw(z, branch)
    ref = scipy_w(z, branch)
    assert np.all(ref.imag == 0)
    assert np.max(rel_err(ours, ref.real)) <= 1e-14


def test_positive_axis_matches_scipy_to_1e14():
    z = np.concatenate(
        [np.logspace(-300, 307, 3000), np.random.default_rng(2).uniform(0, 20, 3000)]
    )
    assert np.max(rel_err(lambertw(z), scipy_w(z).real)) <= 1e-14


# -- against mpmath everywhere, including next to -1/e and next to 0 --------------------------


def _near_branch_point(count=400):
    steps = np.unique(np.round(np.logspace(0, 15, count)))
    return np.concatenate([[BRANCH_POINT], np.nextafter(BRANCH_POINT, 0) + SPACING * (steps - 1)])


@pytest.mark.parametrize("branch", [0, -1])
def test_next_to_the_branch_point_matches_mpmath(branch):
    z = _near_branch_point()
    ours = lambertw(z, branch)
    ref = np.array([exact(v, branch) for v in z])
    assert np.max(rel_err(ours, ref)) <= 4 * EPS
    assert np.all(ours <= -1) if branch == -1 else np.all(ours >= -1)


@pytest.mark.parametrize("branch", [0, -1])
def test_next_to_zero_matches_mpmath(branch):
    z = -np.logspace(-320, -1, 300)  # down into the subnormal range
    ours = lambertw(z, branch)
    ref = np.array([exact(v, branch) for v in z])
    normal = np.abs(ref) >= np.finfo(float).tiny
    assert np.max(rel_err(ours[normal], ref[normal])) <= 4 * EPS
    # subnormal W_0(z) ~ z: exact to the subnormal's own resolution
    assert np.all(np.abs(ours[~normal] - ref[~normal]) <= 2 * np.finfo(float).smallest_subnormal)


def test_positive_extremes_match_mpmath():
    z = np.concatenate(
        [np.logspace(-320, -290, 20), np.logspace(300, 308, 20), [np.finfo(float).max]]
    )
    ref = np.array([exact(v, 0) for v in z])
    normal = ref >= np.finfo(float).tiny
    assert np.max(rel_err(lambertw(z)[normal], ref[normal])) <= 4 * EPS


def test_scipy_is_not_a_reference_next_to_the_branch_point():
    """Why the tests above use mpmath there: scipy's own error, and ours at the same points."""
    z = np.nextafter(BRANCH_POINT, 0) + SPACING * np.array([1e3, 1e5, 1e7])
    for branch, scipy_floor in ((0, 1e-12), (-1, 1e-7)):
        ref = np.array([exact(v, branch) for v in z])
        assert np.max(rel_err(scipy_w(z, branch).real, ref)) > scipy_floor
        assert np.max(rel_err(lambertw(z, branch), ref)) <= 4 * EPS


# -- the q form ------------------------------------------------------------------------------


@pytest.mark.parametrize("branch", [0, -1])
def test_negexp_matches_mpmath(branch):
    q = np.concatenate([[0.0], np.logspace(-300, 5, 600)])
    ours = lambertw_negexp(q, branch)
    ref = np.array([exact_negexp(v, branch) for v in q])
    normal = (np.abs(ref) >= np.finfo(float).tiny) | (ref == 0)
    assert np.max(rel_err(ours[normal], ref[normal])) <= 4 * EPS
    assert np.all(ours[~normal] <= 0) and np.all(np.abs(ours[~normal]) < 1e-300)


def test_negexp_principal_branch_keeps_its_digits_for_large_q():
    """Far from the branch point W_0 is about -exp(-1 - q): forming 1 + q, or the residual
    y - 1 - ln y - q, would cost a relative error of eps q (hundreds of eps at q ~ 500)."""
    q = np.random.default_rng(3).uniform(1.0, 700.0, 400)
    ref = np.array([exact_negexp(v, 0) for v in q])
    assert np.max(rel_err(lambertw_negexp(q, 0), ref)) <= 4 * EPS


def test_lower_kernel_returns_y_minus_1_to_the_precision_of_y():
    """pdlib.bvp takes ln y = log1p(e) from e = y - 1, as the W_{-1} kernel returns it."""
    q = np.concatenate([[0.0], np.logspace(-300, 5, 600), np.linspace(0.0, 30.0, 601)[1:]])
    e = lw.e_lower_unchecked(q)
    with mpmath.workdps(50):
        ref = np.array(
            [
                float(-mpmath.lambertw(-mpmath.exp(-1 - mpmath.mpf(float(v))), -1).real - 1)
                for v in q
            ]
        )
    assert np.all(e >= 0)
    assert np.all(np.abs(e - ref) <= 2 * EPS * (1 + ref))


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=1e-12, max_value=700.0), st.sampled_from([0, -1]))
def test_negexp_agrees_with_the_z_form(q, branch):
    z = -np.exp(-1.0 - q)
    w = lambertw_negexp(q, branch)
    # z is q rounded: the two differ by W's sensitivity to that rounding, |dW/dz| |dz| <= eps/|1+W|
    sens = EPS * (1 + q) / abs(1.0 + w) if w != -1 else np.inf
    assert abs(lambertw(z, branch) - w) <= 8 * EPS * abs(w) + 4 * sens * abs(w)


# -- properties -------------------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=-1 / np.e, max_value=1e300, allow_subnormal=False))
def test_principal_branch_solves_the_equation(z):
    w = lambertw(z)
    assert w >= -1
    if abs(z) > 1e-300 and abs(1 + w) > 1e-6:
        # residual of w e^w = z, relative, in mpmath; the derivative (1 + w) e^w bounds its size
        with mpmath.workdps(40):
            wm = mpmath.mpf(w)
            assert abs(wm * mpmath.exp(wm) / z - 1) <= 8 * EPS * (1 + abs(w))


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=-1 / np.e, max_value=-1e-300, allow_subnormal=False))
def test_lower_branch_solves_the_equation(z):
    w = lambertw(z, -1)
    assert w <= -1
    if abs(1 + w) > 1e-6:
        with mpmath.workdps(40):
            wm = mpmath.mpf(w)
            assert abs(wm * mpmath.exp(wm) / z - 1) <= 8 * EPS * (1 + abs(w))


def test_monotone_on_each_branch():
    z = np.linspace(-1 / np.e + 1e-15, -1e-12, 20001)
    assert np.all(np.diff(lambertw(z)) > 0)
    assert np.all(np.diff(lambertw(z, -1)) < 0)
    zp = np.logspace(-10, 10, 20001)
    assert np.all(np.diff(lambertw(zp)) > 0)


def test_special_values():
    assert lambertw(0.0) == 0.0
    assert lambertw(BRANCH_POINT) == -1.0 and lambertw(BRANCH_POINT, -1) == -1.0
    assert lambertw(np.e) == pytest.approx(1.0, rel=2 * EPS)
    assert lambertw(-np.log(2) / 2, -1) == pytest.approx(-np.log(4), rel=2 * EPS)  # (-2 ln2) 2^-2
    assert lambertw_negexp(0.0) == -1.0 and lambertw_negexp(0.0, 0) == -1.0


def test_scalars_and_arrays_agree_bitwise():
    rng = np.random.default_rng(5)
    z = np.concatenate([-rng.uniform(0, 1 / np.e, 50), rng.uniform(0, 100, 50)])
    batch = lambertw(z)
    assert all(lambertw(float(v)) == w for v, w in zip(z, batch))
    zn = z[z < 0]
    assert all(lambertw(float(v), -1) == w for v, w in zip(zn, lambertw(zn, -1)))
    assert isinstance(lambertw(0.5), float)
    assert lambertw(z.reshape(10, 10)).shape == (10, 10)


@pytest.mark.parametrize(
    "z, branch, message",
    [
        (-0.5, 0, "z must be >= -1/e"),
        (np.array([0.1, -0.4]), 0, "an array containing -0.4"),
        (0.0, -1, "z must be < 0 on branch -1"),
        (2.0, -1, "z must be < 0 on branch -1"),
        (np.nan, 0, "z must be finite"),
        (-0.1, 1, "branch must be 0 or -1"),
        (-0.1, True, "branch must be 0 or -1"),
    ],
)
def test_bad_input_raises_with_the_rule(z, branch, message):
    with pytest.raises(ValueError, match=message):
        lambertw(z, branch)


def test_negexp_rejects_negative_q():
    with pytest.raises(ValueError, match="q must be >= 0"):
        lambertw_negexp(-1e-3)
