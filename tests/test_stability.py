"""pdlib.stability: spectral radii against numpy, limits against their definition and simulation."""

import warnings

import numpy as np
import pytest
from scipy.linalg import expm

import pdlib
from pdlib import stability

ZETAS = np.array([0.0, 0.05, 0.3, 0.7, 1.0, 1.3, 2.0, 5.0])


def explicit_matrix(method, m, k, b, h):
    """Each method's update matrix written out by hand."""
    w2, c = k / m, b / m
    if method == "explicit_euler":
        return np.array([[1, h], [-h * w2, 1 - h * c]])
    if method == "semi_implicit_euler":
        return np.array([[1 - h * h * w2, h * (1 - h * c)], [-h * w2, 1 - h * c]])
    if method == "stable_pd":
        d = m + b * h
        av = np.array([-k / d, (-k * h - b) / d])  # acceleration = av . (x, v)
        vrow = np.array([0.0, 1.0]) + h * av
        return np.array([np.array([1.0, 0.0]) + h * vrow, vrow])
    if method == "exact":
        return expm(np.array([[0, 1], [-w2, -c]]) * h)
    if method == "rk4":
        a = np.array([[0, 1], [-w2, -c]]) * h
        return np.eye(2) + a + a @ a / 2 + a @ a @ a / 6 + a @ a @ a @ a / 24
    raise AssertionError(method)


@pytest.mark.parametrize("method", pdlib.METHODS)
def test_update_matrix_and_radius_against_numpy(method):
    rng = np.random.default_rng(5)
    for _ in range(20):
        m, k, h = rng.uniform(0.2, 3), rng.uniform(0.1, 100), rng.uniform(0.001, 0.5)
        b = rng.uniform(0, 3) * 2 * np.sqrt(k * m)
        ref = explicit_matrix(method, m, k, b, h)
        np.testing.assert_allclose(
            stability.update_matrix(method, m, k, b, h), ref, rtol=1e-11, atol=1e-13
        )
        rho = np.max(np.abs(np.linalg.eigvals(ref)))
        assert stability.spectral_radius(method, m, k, b, h) == pytest.approx(rho, rel=1e-9)


@pytest.mark.parametrize("method", ["semi_implicit_euler", "stable_pd", "explicit_euler"])
def test_closed_form_limits_match_the_spectral_radius(method):
    z = ZETAS[1:] if method == "explicit_euler" else ZETAS
    np.testing.assert_allclose(
        stability.stability_limit(method, z), stability.numeric_limit(method, z), rtol=1e-9
    )


def test_known_values():
    assert stability.stability_limit("semi_implicit_euler", 0.0) == 2.0
    assert stability.stability_limit("explicit_euler", 0.0) == 0.0
    assert stability.stability_limit("exact", 0.3) == np.inf
    assert stability.stability_limit("rk4", 0.0) == pytest.approx(2 * np.sqrt(2), rel=1e-10)
    assert stability.stability_limit("semi_implicit_euler", 1.0) == pytest.approx(
        2 * (np.sqrt(2) - 1)
    )


CASES = [
    (m, z)
    for m in ("explicit_euler", "semi_implicit_euler", "stable_pd", "rk4")
    for z in (0.0, 0.3, 1.0, 2.0)
    if (m, z) != ("explicit_euler", 0.0)
]


def test_undamped_explicit_euler_grows_at_any_step():
    """Its spectral radius is sqrt(1 + (h omega)^2) > 1: the amplitude grows for every step."""
    with pytest.warns(RuntimeWarning, match="stability limit 0 "):
        _, x, v = pdlib.simulate(1.0, 1.0, 0.0, 1.0, 0.0, 0.01, 200_000, method="explicit_euler")
    energy = x**2 + v**2
    assert energy[-1] > 1.5 * energy[0]
    assert np.all(np.diff(energy) > 0)


@pytest.mark.parametrize("method, zeta", CASES)
def test_limits_hold_in_simulation(method, zeta):
    """Just inside the limit the particle stays bounded; just outside it blows up."""
    limit = stability.stability_limit(method, zeta)
    m, k = 1.0, 1.0
    b = 2 * zeta * np.sqrt(k * m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        _, inside, _ = pdlib.simulate(m, k, b, 1.0, 0.0, 0.97 * limit, 3000, method=method)
        _, outside, _ = pdlib.simulate(m, k, b, 1.0, 0.0, 1.03 * limit, 3000, method=method)
    assert np.max(np.abs(inside)) < 20
    assert not np.all(np.isfinite(outside)) or np.max(np.abs(outside)) > 1e6


@pytest.mark.parametrize("method", ["explicit_euler", "semi_implicit_euler", "stable_pd", "rk4"])
def test_simulate_warns_exactly_beyond_the_limit(method):
    zeta = 0.4
    limit = stability.stability_limit(method, zeta)
    m, k = 2.0, 8.0
    omega = np.sqrt(k / m)
    b = 2 * zeta * np.sqrt(k * m)
    with pytest.warns(RuntimeWarning, match=f"stability limit {limit:.6g}"):
        pdlib.simulate(m, k, b, 1.0, 0.0, limit * (1 + 1e-7) / omega, 3, method=method)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pdlib.simulate(m, k, b, 1.0, 0.0, limit * (1 - 1e-7) / omega, 3, method=method)


def test_exact_never_warns():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pdlib.simulate(1.0, 1e8, 0.0, 1.0, 0.0, 1.0, 3, method="exact")


def test_bad_input():
    with pytest.raises(ValueError, match="method must be one of"):
        stability.stability_limit("leapfrog", 0.5)
    with pytest.raises(ValueError, match="zeta must be >= 0"):
        stability.stability_limit("rk4", -1.0)
    with pytest.raises(ValueError, match="dt must be > 0"):
        stability.spectral_radius("rk4", 1.0, 1.0, 1.0, 0.0)


# --------------------------------------------------------------------------
# Dimensionless form, RK4's limit, single stable interval
# --------------------------------------------------------------------------


def hand_bounded(method, u, z):
    """Bounded powers, from numpy's eigenvalues: radius below 1, or on the circle and distinct."""
    out = np.zeros((len(z), len(u)), bool)
    for i, zi in enumerate(z):
        for j, uj in enumerate(u):
            ev = np.linalg.eigvals(explicit_matrix(method, 1.0, 1.0, 2 * zi, uj))
            rho = np.max(np.abs(ev))
            mat = explicit_matrix(method, 1.0, 1.0, 2 * zi, uj)
            scalar = np.allclose(mat, mat[0, 0] * np.eye(2), rtol=0, atol=1e-12)
            distinct = abs(ev[0] - ev[1]) > 1e-6
            out[i, j] = rho < 1 - 1e-9 or (rho <= 1 + 1e-9 and (distinct or scalar))
    return out


def test_stable_region_agrees_with_the_limit_and_with_numpy():
    u = np.linspace(0.0, 4.0, 81)[1:]
    z = np.linspace(0.0, 2.0, 41)
    for method in pdlib.METHODS:
        region = stability.stable_region(method, u[None, :], z[:, None])
        np.testing.assert_array_equal(region, hand_bounded(method, u, z), err_msg=method)
        limit = np.asarray(stability.stability_limit(method, z))[:, None]
        # on the boundary itself most methods are neutrally stable (|mu| = 1, distinct): skip it
        off = np.abs(u[None, :] - limit) > 1e-9
        np.testing.assert_array_equal(region[off], (u[None, :] < limit)[off], err_msg=method)


def hand_radius(method, u, zeta):
    """Spectral radius from numpy's eigenvalues of the hand-built matrix (m = 1, omega = 1)."""
    return np.max(np.abs(np.linalg.eigvals(explicit_matrix(method, 1.0, 1.0, 2 * zeta, u))))


@pytest.mark.parametrize("method", pdlib.METHODS)
def test_dimensionless_matrix_is_similar_to_the_physical_one(method):
    """M(m, k, b, h) = S M(h omega, zeta) S^-1 with S = diag(1, omega)."""
    rng = np.random.default_rng(8)
    for _ in range(10):
        m, k, h = rng.uniform(0.2, 3), rng.uniform(0.5, 80), rng.uniform(0.005, 0.3)
        zeta = rng.uniform(0, 2.5)
        omega = np.sqrt(k / m)
        s = np.diag([1.0, omega])
        phys = stability.update_matrix(method, m, k, 2 * zeta * np.sqrt(k * m), h)
        dimless = stability.dimensionless_matrix(method, h * omega, zeta)
        np.testing.assert_allclose(phys, s @ dimless @ np.linalg.inv(s), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("method", pdlib.METHODS)
def test_dimensionless_radius_against_numpy_on_a_grid(method):
    u = np.linspace(0.0, 4.0, 41)
    z = np.linspace(0.0, 2.0, 21)
    got = stability.dimensionless_radius(method, u[None, :], z[:, None])
    assert got.shape == (21, 41)
    ref = np.array([[hand_radius(method, ui, zi) for ui in u] for zi in z])
    # at zeta = 1 the eigenvalue is double: both computations are good to sqrt(eps) only
    np.testing.assert_allclose(got, ref, rtol=1e-6, atol=1e-12)


def test_rk4_limit_against_brentq_on_numpy_eigenvalues():
    """Root of rho(u) = 1 for the Taylor-polynomial matrix, found with scipy's brentq."""
    from scipy.optimize import brentq

    for zeta in (0.0, 0.05, 0.2, 0.35, 0.5, 0.8, 0.99, 1.0, 1.01, 1.5, 3.0, 10.0):
        if zeta == 0.0:  # rho = 1 - u^6/72 + ... touches 1 at u = 0: bracket away from it
            lo = 1.0
        else:
            lo = 1e-3
        ref = brentq(lambda u: hand_radius("rk4", u, zeta) - 1.0, lo, 3.0, xtol=1e-14)
        assert stability.stability_limit("rk4", zeta) == pytest.approx(ref, rel=1e-9), zeta


def test_rk4_limit_is_continuous_at_critical_damping():
    below = stability.stability_limit("rk4", 1.0 - 1e-12)
    at = stability.stability_limit("rk4", 1.0)
    assert below == pytest.approx(at, rel=1e-5)


def test_rk4_limit_matches_the_scan_for_many_damping_ratios():
    z = np.linspace(0.0, 4.0, 97)
    np.testing.assert_allclose(
        stability.stability_limit("rk4", z), stability.numeric_limit("rk4", z), rtol=1e-7
    )


def test_rk4_limit_is_cheap_for_large_batches():
    """The warning of simulate computes it for every particle: no grid per particle."""
    z = np.random.default_rng(2).uniform(0, 3, 200_000)
    lim = stability.stability_limit("rk4", z)
    assert lim.shape == z.shape and np.all((lim > 0) & (lim < 3))
    pick = z[:50]
    np.testing.assert_allclose(lim[:50], stability.numeric_limit("rk4", pick), rtol=1e-7)


@pytest.mark.parametrize("method", ["explicit_euler", "semi_implicit_euler", "rk4", "stable_pd"])
def test_stable_steps_form_one_interval(method):
    """rho <= 1 for every step below the limit and rho > 1 for every step above it (up to 6x)."""
    for zeta in (0.0, 0.1, 0.3, 0.7, 1.0, 1.3, 2.0, 4.0):
        limit = stability.stability_limit(method, zeta)
        if limit == 0:
            u = np.linspace(1e-3, 6.0, 600)
        else:
            u = limit * np.concatenate(
                [np.linspace(1e-3, 0.999, 300), np.linspace(1.001, 6.0, 600)]
            )
        rho = np.array([hand_radius(method, ui, zeta) for ui in u])
        assert np.all(rho[u < limit] <= 1 + 1e-12), (method, zeta)
        assert np.all(rho[u > limit] > 1), (method, zeta)


def test_exact_map_never_grows():
    u = np.linspace(0.01, 50.0, 500)
    for zeta in (0.0, 0.4, 1.0, 3.0):
        rho = stability.dimensionless_radius("exact", u, zeta)
        if zeta <= 1:  # |exp(lambda h)| = exp(-zeta u); a double eigenvalue at zeta = 1
            np.testing.assert_allclose(rho, np.exp(-zeta * u), rtol=1e-6, atol=1e-8)
        assert np.all(rho <= 1 + 1e-12)


# --------------------------------------------------------------------------
# Stiffness limits in physical units
# --------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["explicit_euler", "semi_implicit_euler", "rk4", "stable_pd"])
@pytest.mark.parametrize("rate", [60.0, 120.0])
def test_max_stiffness_holds_in_simulation(method, rate):
    dt, m = 1.0 / rate, 2.5
    zeta = np.array([0.1, 0.5, 1.0, 2.0])
    kmax = stability.max_stiffness(method, zeta, dt, m)
    for factor, stable in ((0.95, True), (1.05, False)):
        k = factor * kmax
        b = 2 * zeta * np.sqrt(k * m)
        np.testing.assert_array_equal(stability.is_stable(method, m, k, b, dt), stable)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            _, x, _ = pdlib.simulate(m, k, b, 1.0, 0.0, dt, 20_000, method=method)
        peak = np.max(np.abs(np.nan_to_num(x, nan=np.inf)), axis=0)
        if stable:  # a transient can overshoot (double eigenvalue at zeta = 1), then it decays
            assert np.all(peak < 100) and np.all(np.abs(x[-1]) < 1), (factor, peak, x[-1])
        else:
            assert np.all(peak > 1e3), (factor, peak)


def test_max_stiffness_edge_values():
    assert stability.max_stiffness("explicit_euler", 0.0, 0.01) == 0.0
    assert stability.max_stiffness("exact", 0.5, 0.01) == np.inf
    assert stability.max_stiffness("semi_implicit_euler", 0.0, 0.5, m=3.0) == pytest.approx(48.0)


def test_stable_pd_max_stiffness_is_where_the_radius_crosses_one():
    """At fixed damping gain, brentq on numpy's eigenvalues of the hand-built stable-PD matrix."""
    from scipy.optimize import brentq

    for m, b, h in [(1.0, 0.0, 1 / 60), (1.0, 5.0, 1 / 60), (2.0, 40.0, 1 / 120), (0.5, 1.0, 0.1)]:

        def excess(k):
            return np.max(np.abs(np.linalg.eigvals(explicit_matrix("stable_pd", m, k, b, h)))) - 1

        kmax = stability.stable_pd_max_stiffness(m, b, h)
        ref = brentq(excess, 0.5 * kmax, 2.0 * kmax, xtol=1e-12 * kmax)
        assert kmax == pytest.approx(ref, rel=1e-8)
        assert stability.is_stable("stable_pd", m, 0.999 * kmax, b, h)
        assert not stability.is_stable("stable_pd", m, 1.001 * kmax, b, h)


def test_stable_pd_with_fixed_damping_gain_fails_at_high_stiffness():
    m, b, h = 1.0, 10.0, 1 / 60
    kmax = stability.stable_pd_max_stiffness(m, b, h)
    k = np.array([0.5, 0.9, 1.1, 10.0, 1000.0]) * kmax
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        _, x, _ = pdlib.simulate(m, k, b, 1.0, 0.0, h, 3000, method="stable_pd")
    peak = np.max(np.abs(np.nan_to_num(x, nan=np.inf)), axis=0)
    np.testing.assert_array_equal(peak < 10, [True, True, False, False, False])


def test_stable_pd_with_damping_growing_like_stiffness_is_stable_at_any_stiffness():
    """b >= 1.5 k h keeps every stiffness stable; slightly less does not, once k is large."""
    m, h = 1.0, 1 / 60
    k = np.logspace(1, 9, 33)
    assert np.all(stability.is_stable("stable_pd", m, k, 1.5 * k * h, h))
    rho = [
        np.max(np.abs(np.linalg.eigvals(explicit_matrix("stable_pd", m, kk, 1.5 * kk * h, h))))
        for kk in k
    ]
    assert np.all(np.array(rho) <= 1 + 1e-9)
    assert not np.all(stability.is_stable("stable_pd", m, k, 1.4 * k * h, h))


# --------------------------------------------------------------------------
# Effective (numerical) damping
# --------------------------------------------------------------------------


def logm_reference(method, u, zeta):
    """Damping ratio and frequency of logm(M) / u (scipy), NaN if the log is not real."""
    from scipy.linalg import logm

    mat = explicit_matrix(method, 1.0, 1.0, 2 * zeta, u)
    ev = np.linalg.eigvals(mat)
    if np.any((np.abs(ev.imag) < 1e-12) & (ev.real <= 0)):
        return np.nan, np.nan
    a = logm(mat) / u
    tr, det = np.trace(a).real, np.linalg.det(a).real
    if det <= 0:
        return np.nan, np.nan
    return -tr / (2 * np.sqrt(det)), np.sqrt(det)


@pytest.mark.parametrize("method", pdlib.METHODS)
def test_effective_damping_against_scipy_logm(method):
    for zeta in (0.0, 0.2, 0.7, 1.5):
        for u in (0.05, 0.3, 0.8, 1.3, 2.1):
            got = stability.effective_damping(method, u, zeta)
            ref = logm_reference(method, u, zeta)
            if np.isnan(ref[0]):
                assert np.isnan(got.zeta) and np.isnan(got.omega_ratio), (method, zeta, u)
            else:
                assert got.zeta == pytest.approx(ref[0], rel=1e-6, abs=1e-9), (method, zeta, u)
                assert got.omega_ratio == pytest.approx(ref[1], rel=1e-6), (method, zeta, u)


def test_exact_map_has_no_numerical_damping():
    zeta = np.array([0.0, 0.3, 0.9, 1.0, 1.4, 3.0])
    u = 0.9 * np.pi  # under half a turn per step for every zeta here
    eff = stability.effective_damping("exact", u, zeta)
    np.testing.assert_allclose(eff.zeta, zeta, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(eff.omega_ratio, 1.0, rtol=1e-6)


def test_effective_damping_small_steps_recover_the_true_spring():
    zeta = np.array([0.0, 0.2, 0.7, 1.5])
    for method in ("explicit_euler", "semi_implicit_euler", "rk4", "stable_pd"):
        eff = stability.effective_damping(method, 1e-4, zeta)
        np.testing.assert_allclose(eff.zeta, zeta, atol=1e-3)
        np.testing.assert_allclose(eff.omega_ratio, 1.0, atol=1e-3)


@pytest.mark.parametrize("method", ["explicit_euler", "rk4", "stable_pd"])
def test_effective_damping_changes_sign_at_the_limit(method):
    """Negative effective damping is growth: it starts exactly at the stability limit."""
    for zeta in (0.2, 0.5):
        limit = stability.stability_limit(method, zeta)
        inside = stability.effective_damping(method, limit * (1 - 1e-6), zeta).zeta
        outside = stability.effective_damping(method, limit * (1 + 1e-6), zeta).zeta
        if np.isnan(inside):  # stable PD leaves through -1: no continuous twin near the limit
            assert method == "stable_pd"
            continue
        assert inside > 0 > outside, (method, zeta, inside, outside)


def test_undamped_euler_variants_energy():
    """Explicit Euler gains (negative damping), semi-implicit Euler neither gains nor loses."""
    u = np.linspace(0.05, 1.9, 20)
    assert np.all(stability.effective_damping("explicit_euler", u, 0.0).zeta < 0)
    np.testing.assert_allclose(
        stability.effective_damping("semi_implicit_euler", u, 0.0).zeta, 0.0, atol=1e-12
    )


def test_new_functions_reject_bad_input():
    with pytest.raises(ValueError, match="h_omega must be >= 0"):
        stability.dimensionless_matrix("rk4", -0.1, 0.5)
    with pytest.raises(ValueError, match="zeta must be >= 0"):
        stability.dimensionless_radius("rk4", 0.1, -0.5)
    with pytest.raises(ValueError, match="h_omega must be > 0"):
        stability.effective_damping("rk4", 0.0, 0.5)
    with pytest.raises(ValueError, match="dt must be > 0"):
        stability.max_stiffness("rk4", 0.5, 0.0)
    with pytest.raises(ValueError, match="m must be > 0"):
        stability.max_stiffness("rk4", 0.5, 0.01, m=-1.0)
    with pytest.raises(ValueError, match="b must be >= 0"):
        stability.stable_pd_max_stiffness(1.0, -1.0, 0.01)
    with pytest.raises(ValueError, match="method must be one of"):
        stability.effective_damping("verlet", 0.1, 0.5)


# --------------------------------------------------------------------------
# The chapter's figures and table draw what pdlib computes
# --------------------------------------------------------------------------


def test_regions_figure_shows_the_eigenvalue_map_and_the_closed_form():
    from pdlib.figures.stability import stability_regions_figure

    fig = stability_regions_figure(n_u=41, n_zeta=21)
    u, z = np.linspace(0, 4, 41), np.linspace(0, 2, 21)
    for ax, method in zip(fig.axes, pdlib.METHODS):
        shaded = np.asarray(ax.collections[0].get_array()).reshape(21, 41)
        np.testing.assert_array_equal(shaded.astype(bool), hand_bounded(method, u, z))
        if method != "exact":
            xs, ys = ax.lines[0].get_data()
            np.testing.assert_allclose(xs, np.minimum(stability.stability_limit(method, ys), 4.0))
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert all("(rad)" in ax.get_xlabel() for ax in visible[-3:])  # bottom row carries them
    assert all("(dimensionless)" in ax.get_ylabel() for ax in visible[::3])


def test_boundary_runs_figure_inside_stays_outside_grows():
    from pdlib.figures.stability import boundary_runs_figure

    fig = boundary_runs_figure(zeta=0.3, steps=3000)
    assert len(fig.axes) == 4
    for ax in fig.axes:
        _, inside = ax.lines[0].get_data()
        _, outside = ax.lines[1].get_data()
        assert np.nanmax(inside) < 2 and inside[-1] < 1e-3
        assert np.isnan(outside).any() or np.nanmax(outside) > 1e6
        assert "(steps)" in ax.get_xlabel()
    assert "(m)" in fig.axes[0].get_ylabel()


def test_effective_damping_figure_draws_effective_damping():
    from pdlib.figures.stability import effective_damping_figure

    fig = effective_damping_figure(zetas=(0.0, 0.5), n=50)
    for row, zeta in enumerate((0.0, 0.5)):
        left, right = fig.axes[2 * row], fig.axes[2 * row + 1]
        for line_z, line_w, method in zip(left.lines, right.lines, pdlib.METHODS):
            u, ez = line_z.get_data()
            eff = stability.effective_damping(method, u, zeta)
            np.testing.assert_allclose(ez, eff.zeta, equal_nan=True)
            np.testing.assert_allclose(line_w.get_data()[1], eff.omega_ratio, equal_nan=True)


def test_stable_pd_gains_figure():
    from pdlib.figures.stability import stable_pd_gains_figure

    fig = stable_pd_gains_figure(m=1.0, dt=1 / 60, n=31)
    spd, sie = fig.axes[:2]
    k_line, b_line = spd.lines[0].get_data()
    np.testing.assert_allclose(k_line, stability.stable_pd_max_stiffness(1.0, b_line, 1 / 60))
    k_max = 4 * stability.stable_pd_max_stiffness(1.0, 0.0, 1 / 60)
    k, b = np.linspace(k_max / 31, k_max, 31), np.linspace(0, 1.5 * k_max / 60, 31)
    for ax, method in ((spd, "stable_pd"), (sie, "semi_implicit_euler")):
        shaded = np.asarray(ax.collections[0].get_array()).reshape(31, 31).astype(bool)
        # bounded: spectral radius at most one (the b = 0 row of semi-implicit Euler is on it)
        ref = np.array(
            [
                [
                    hand_radius(method, np.sqrt(kk) / 60, bb / (2 * np.sqrt(kk))) <= 1 + 1e-12
                    for kk in k
                ]
                for bb in b
            ]
        )
        np.testing.assert_array_equal(shaded, ref)
        assert "(N/m)" in ax.get_xlabel()
    assert "(N·s/m)" in spd.get_ylabel()


def test_stiffness_table_lists_every_method_and_rate():
    from pdlib.figures.stability import stiffness_table

    table = stiffness_table(rates_hz=(60, 120), zetas=(0.0, 1.0))
    html = table._repr_html_()
    assert html.count("<tr>") == 1 + 2 * len(pdlib.METHODS) and "<th>ζ = 1</th>" in html
    lines = str(table).splitlines()
    assert len(lines) == 2 + 2 * len(pdlib.METHODS)
    sie60 = next(line for line in lines if line.startswith("| 60 Hz | semi-implicit Euler"))
    # (2 / h)^2 undamped and (2 (sqrt(2) - 1) / h)^2 critically damped, h = 1/60
    assert sie60.split("|")[3].strip() == f"{(2 * 60) ** 2:,.0f}"
    assert sie60.split("|")[4].strip() == f"{(2 * (np.sqrt(2) - 1) * 60) ** 2:,.0f}"
    ee = next(line for line in lines if line.startswith("| 120 Hz | explicit Euler"))
    assert ee.split("|")[3].strip() == "none"
    ex = next(line for line in lines if line.startswith("| 60 Hz | exact"))
    assert ex.split("|")[3].strip() == "any"


@pytest.mark.parametrize("method", [m for m in pdlib.METHODS if m != "exact"])
def test_max_time_step_is_where_the_hand_written_matrix_leaves_the_unit_circle(method):
    rng = np.random.default_rng(50)
    for _ in range(12):
        m, k = rng.uniform(0.2, 5), rng.uniform(0.5, 200)
        b = rng.choice([0.2, 0.7, 1.0, 1.6, 4.0]) * 2 * np.sqrt(k * m)
        h = stability.max_time_step(method, m, k, b)
        below = np.abs(np.linalg.eigvals(explicit_matrix(method, m, k, b, h * (1 - 1e-6)))).max()
        above = np.abs(np.linalg.eigvals(explicit_matrix(method, m, k, b, h * (1 + 1e-6)))).max()
        assert below <= 1 + 1e-9 and above > 1, (m, k, b)


def test_max_time_step_of_semi_implicit_euler_shrinks_with_damping():
    m, k = 2.0, 50.0
    omega = np.sqrt(k / m)
    zeta = np.array([0.0, 0.3, 1.0, 3.0])
    h = stability.max_time_step("semi_implicit_euler", m, k, zeta * 2 * np.sqrt(k * m))
    np.testing.assert_allclose(h, 2 * (np.sqrt(zeta**2 + 1) - zeta) / omega, rtol=1e-14)
    assert h[0] == 2 / omega and np.all(np.diff(h) < 0)
    np.testing.assert_allclose(
        h, stability.numeric_limit("semi_implicit_euler", zeta) / omega, rtol=1e-9
    )
    assert stability.max_time_step("exact", m, k, 1.0) == np.inf
    with pytest.raises(ValueError, match="k must be > 0"):
        stability.max_time_step("semi_implicit_euler", m, 0.0, 1.0)


def test_stable_pd_max_stiffness_against_the_spectral_radius_of_its_step():
    """The step's coefficients (pdlib.steps), numpy's eigenvalues: stable just below, not above."""
    from pdlib.steps import update_coefficients

    rng = np.random.default_rng(61)
    for m, b, h in zip(
        rng.uniform(0.1, 10, 25), rng.uniform(0, 100, 25), 1 / rng.uniform(20, 480, 25)
    ):
        kmax = stability.stable_pd_max_stiffness(m, b, h)
        for factor, stable in ((1 - 1e-6, True), (1 + 1e-6, False)):
            c = update_coefficients("stable_pd", m, factor * kmax, b, h)
            radius = np.abs(
                np.linalg.eigvals(np.array([[c.xx, c.xv], [c.vx, c.vv]], dtype=float))
            ).max()
            assert (radius < 1) == stable, (m, b, h, factor, radius)


def test_stable_pd_gains_figure_draws_the_tlt_line_and_the_cases():
    """b = k dt is the line of Tan, Liu and Turk's condition; the cases sit where they are asked."""
    from pdlib.figures.stability import stable_pd_gains_figure

    cases = [("A", 40_000.0, 800.0), ("B", 1_000.0, 5.0)]
    fig = stable_pd_gains_figure(m=1.0, dt=1 / 60, k_max=48_000.0, n=21, tlt_line=True, cases=cases)
    spd = fig.axes[0]
    k_line, b_line = spd.lines[1].get_data()
    np.testing.assert_allclose(b_line, k_line / 60)
    assert k_line.max() == 48_000.0
    np.testing.assert_allclose(
        spd.collections[1].get_offsets(), [[40_000.0, 800.0], [1_000.0, 5.0]]
    )
    assert [t.get_text() for t in spd.texts] == ["A", "B"]
    # the critical-damping curve stays last, the stable-PD boundary first
    k_crit, b_crit = spd.lines[-1].get_data()
    np.testing.assert_allclose(b_crit, 2 * np.sqrt(k_crit))
    assert len(stable_pd_gains_figure(n=11).axes[0].lines) == 2  # without the line: as before
