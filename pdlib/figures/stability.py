"""Figures and the table of the discrete-simulation chapters: stability of the one-step methods."""

from __future__ import annotations

import warnings

import numpy as np

from ..integrators import simulate
from ..stability import (
    effective_damping,
    is_stable,
    max_stiffness,
    stability_limit,
    stable_pd_max_stiffness,
    stable_region,
)
from ..steps import METHODS
from ._style import COLORS, label_axes, new_figure, styled

#: One colour per method (Okabe-Ito, colour-blind safe), used by every figure here.
METHOD_COLORS = {
    "explicit_euler": "#D55E00",
    "semi_implicit_euler": "#0072B2",
    "rk4": "#009E73",
    "stable_pd": "#CC79A7",
    "exact": "#000000",
}

#: Names of the methods as the figures print them.
METHOD_LABELS = {
    "explicit_euler": "explicit Euler",
    "semi_implicit_euler": "semi-implicit Euler",
    "rk4": "RK4",
    "stable_pd": "stable PD",
    "exact": "exact",
}

_STABLE_FILL = "#B9D7EA"  # light blue: the stable part of a stability map
_RUN_CAP = 1e12  # |x| (m) above which a run is drawn as gone


@styled
def stability_regions_figure(
    methods=METHODS, u_max: float = 4.0, zeta_max: float = 2.0, n_u: int = 321, n_zeta: int = 161
):
    """Stability region of each method in the (h*omega, damping ratio) plane.

    One panel per method: the region where the update matrix keeps the motion bounded (shaded,
    from :func:`pdlib.stability.stable_region` on an ``n_u`` x ``n_zeta`` grid) and, dashed, the
    closed form :func:`pdlib.stability.stability_limit`. A last panel overlays all the limits.

    Parameters
    ----------
    methods : sequence of str
        Methods to draw, one panel each.
    u_max, zeta_max : float
        Extent of the axes: dimensionless step h*omega (rad) and damping ratio.
    n_u, n_zeta : int
        Grid size of the shaded maps.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig.axes[i]`` is the panel of ``methods[i]``; its ``collections[0]`` is the shaded map
        (``get_array()`` holds 1 where stable) and ``lines[0]`` the closed-form boundary, if any.
    """
    from matplotlib.colors import ListedColormap

    methods = tuple(methods)
    u = np.linspace(0.0, u_max, n_u)
    z = np.linspace(0.0, zeta_max, n_zeta)
    z_line = np.linspace(0.0, zeta_max, 400)
    ncols = 3
    nrows = -(-(len(methods) + 1) // ncols)
    fig, axes = new_figure(nrows, ncols, figsize=(10.0, 3.2 * nrows), sharex=True, sharey=True)
    axes = np.atleast_1d(axes).ravel()
    cmap = ListedColormap(["white", _STABLE_FILL])
    for ax, method in zip(axes, methods):
        stable = stable_region(method, u[None, :], z[:, None])
        ax.pcolormesh(
            u,
            z,
            stable.astype(float),
            cmap=cmap,
            vmin=0.0,
            vmax=1.0,
            shading="nearest",
            rasterized=True,
        )
        limit = np.asarray(stability_limit(method, z_line))
        if np.isfinite(limit).any():
            ax.plot(
                np.minimum(limit, u_max),
                z_line,
                color="black",
                ls="--",
                lw=1.5,
                label="closed form",
            )
        ax.set_title(METHOD_LABELS[method] + (" (stable everywhere)" if stable.all() else ""))
        ax.set_xlim(0.0, u_max)
        ax.set_ylim(0.0, zeta_max)
    over = axes[len(methods)]
    for method in methods:
        limit = np.asarray(stability_limit(method, z_line))
        if np.isfinite(limit).any():
            over.plot(
                np.minimum(limit, u_max),
                z_line,
                color=METHOD_COLORS[method],
                lw=2,
                label=METHOD_LABELS[method],
            )
    over.set_title("stability limits (stable to the left)")
    over.legend(loc="upper right")
    for ax in axes[len(methods) + 1 :]:
        ax.set_visible(False)
    label_axes(*axes[: len(methods) + 1], x="step", y="damping ratio ζ (dimensionless)")
    for ax in axes[: len(methods) + 1]:
        ax.label_outer()
    return fig


@styled
def boundary_runs_figure(
    zeta: float = 0.3,
    margin: float = 0.03,
    steps: int = 3000,
    methods=None,
    m: float = 1.0,
    omega: float = 2.0 * np.pi,
):
    """Simulations just inside and just outside each method's stability limit.

    For each method with a finite, non-zero limit, the particle (mass ``m``, natural frequency
    ``omega``, damping ratio ``zeta``, released from ``x = 1 m`` at rest towards 0) is simulated
    with :func:`pdlib.simulate` for ``steps`` steps at ``dt * omega = (1 -+ margin) *
    stability_limit``. The panels show ``|x|`` on a log scale against the step number: inside the
    limit it decays (or, undamped, stays level), outside it grows geometrically. Each panel's
    axis ends a little after the outside run has passed 1e12 m.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per method; ``lines[0]`` is the run inside, ``lines[1]`` the run outside, both
        plotted against the step number (``|x|``, NaN once above 1e12 m).
    """
    if methods is None:
        methods = [mt for mt in METHODS if 0 < stability_limit(mt, zeta) < np.inf]
    k = m * omega**2
    b = 2.0 * zeta * np.sqrt(k * m)
    fig, axes = new_figure(1, len(methods), figsize=(2.6 * len(methods) + 0.6, 3.2), sharey=True)
    axes = np.atleast_1d(axes)
    n = np.arange(steps + 1)
    for ax, method in zip(axes, methods):
        limit = stability_limit(method, zeta)
        end = steps
        for factor, color, label in (
            (1.0 - margin, METHOD_COLORS[method], "inside"),
            (1.0 + margin, "0.35", "outside"),
        ):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # outside: meant to blow up
                _, x, _ = simulate(m, k, b, 1.0, 0.0, factor * limit / omega, steps, method=method)
            shown = np.where(np.abs(x) < _RUN_CAP, np.abs(x), np.nan)  # stop the line at the cap
            ax.semilogy(
                n, shown, color=color, lw=1.0, label=f"{label}: h·ω = {factor:g} × {limit:.3f}"
            )
            gone = ~np.isfinite(shown)
            if label == "outside" and gone.any():
                end = min(steps, int(1.25 * np.argmax(gone)) + 1)
        ax.set_xlim(0, end)
        ax.set_ylim(1e-8, _RUN_CAP)
        ax.set_title(METHOD_LABELS[method])
        ax.legend(fontsize=7, loc="lower left")
    label_axes(*axes, x="step n (steps)")
    label_axes(axes[0], y="|position x| (m)")
    fig.suptitle(f"damping ratio {zeta:g}, natural frequency {omega / (2 * np.pi):.3g} Hz")
    return fig


@styled
def effective_damping_figure(zetas=(0.0, 0.5), u_max: float = 3.0, methods=METHODS, n: int = 600):
    """The damping ratio and natural frequency each method actually simulates.

    Rows: one true damping ratio each. Left: the effective damping ratio of
    :func:`pdlib.stability.effective_damping` against the step h*omega (the true value dotted);
    right: the effective natural frequency over the true one. A negative effective damping ratio
    is growth: the method is unstable there. Curves break where no continuous spring reproduces
    the steps (an eigenvalue on the non-positive real axis, see ``effective_damping``).

    Returns
    -------
    matplotlib.figure.Figure
        ``fig.axes[2 * row]`` and ``fig.axes[2 * row + 1]``: the damping and frequency panels
        of ``zetas[row]``, one line per method in the order of ``methods``.
    """
    u = np.linspace(u_max / n, u_max, n)
    fig, axes = new_figure(
        len(zetas), 2, figsize=(9.0, 3.0 * len(zetas) + 0.4), sharex=True, squeeze=False
    )
    for row, zeta in zip(axes, zetas):
        for method in methods:
            ez, er = effective_damping(method, u, zeta)
            style = dict(
                color=METHOD_COLORS[method],
                lw=2 if method != "exact" else 1.2,
                ls="-" if method != "exact" else ":",
                label=METHOD_LABELS[method],
            )
            row[0].plot(u, ez, **style)
            row[1].plot(u, er, **style)
        label_axes(row[0], y="effective ζ (dimensionless)")
        label_axes(row[1], y="effective ω / true ω (dimensionless)")
        row[0].set_title(f"true damping ratio {zeta:g}")
        row[0].set_ylim(-0.5 if zeta < 0.5 else zeta - 1.0, zeta + 1.0)
        row[1].set_ylim(0.0, 2.0)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(methods))
    label_axes(*axes[-1], x="step")
    return fig


@styled
def stable_pd_gains_figure(
    m: float = 1.0,
    dt: float = 1.0 / 60.0,
    k_max: float | None = None,
    b_max: float | None = None,
    n: int = 301,
    tlt_line: bool = False,
    cases=(),
):
    """Where stable PD and semi-implicit Euler are stable in the plane of the two gains.

    Left: stable PD; right: semi-implicit Euler, both at step ``dt`` for mass ``m``; shaded where
    :func:`pdlib.stability.is_stable`. Dashed on the left: the boundary
    ``k = stable_pd_max_stiffness(m, b, dt)``, i.e. ``b = 1.5 k dt - 2 m / dt``. Dotted on both:
    critical damping ``b = 2 sqrt(k m)``.

    Parameters
    ----------
    m, dt : float
        Mass (kg) and time step (s).
    k_max, b_max : float, optional
        Extent of the axes (N/m, N·s/m); by default four times the undamped stable-PD bound and
        ``1.5 k_max dt``.
    n : int
        Grid size of the shaded maps, per axis.
    tlt_line : bool
        Also draw, dash-dotted on the stable-PD panel, the line ``b = k dt`` of the condition
        ``k_d >= k_p dt`` that Tan, Liu and Turk give for stable PD.
    cases : sequence of (str, float, float)
        ``(label, k, b)`` gain pairs to mark on the stable-PD panel.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig.axes[0]`` (stable PD) and ``fig.axes[1]`` (semi-implicit Euler); each has the
        shaded map as ``collections[0]``, the critical-damping curve as ``lines[-1]``, and the
        stable-PD panel its boundary as ``lines[0]``, the line ``b = k dt`` as ``lines[1]`` when
        ``tlt_line`` is set and the marked cases as ``collections[1]``.
    """
    from matplotlib.colors import ListedColormap

    if k_max is None:
        k_max = 4.0 * stable_pd_max_stiffness(m, 0.0, dt)
    if b_max is None:
        b_max = 1.5 * k_max * dt
    k = np.linspace(k_max / n, k_max, n)
    b = np.linspace(0.0, b_max, n)
    fig, axes = new_figure(1, 2, figsize=(9.0, 3.6), sharey=True)
    cmap = ListedColormap(["white", _STABLE_FILL])
    for ax, method in zip(axes, ("stable_pd", "semi_implicit_euler")):
        stable = is_stable(method, m, k[None, :], b[:, None], dt)
        ax.pcolormesh(
            k,
            b,
            stable.astype(float),
            cmap=cmap,
            vmin=0.0,
            vmax=1.0,
            shading="nearest",
            rasterized=True,
        )
        if method == "stable_pd":
            b_line = np.linspace(0.0, b_max, 200)
            ax.plot(
                stable_pd_max_stiffness(m, b_line, dt),
                b_line,
                color="black",
                ls="--",
                lw=1.5,
                label="k = (4m + 2b·h) / (3h²)",
            )
            if tlt_line:
                ax.plot(
                    k,
                    k * dt,
                    color=METHOD_COLORS["stable_pd"],
                    ls="-.",
                    lw=2,
                    label="b = k·h (Tan, Liu & Turk)",
                )
            if len(cases):
                _, k_case, b_case = zip(*cases)
                ax.scatter(k_case, b_case, color="black", marker="o", s=25, zorder=3)
                for label, kk, bb in cases:
                    ax.annotate(label, (kk, bb), xytext=(5, -12), textcoords="offset points")
        ax.plot(
            k,
            2.0 * np.sqrt(k * m),
            color=COLORS["underdamped"],
            ls=":",
            lw=2,
            label="critical damping b = 2√(km)",
        )
        ax.set_xlim(0.0, k_max)
        ax.set_ylim(0.0, b_max)
        ax.set_title(f"{METHOD_LABELS[method]}, h = {_step_text(dt)} (shaded: stable)")
        ax.legend(loc="upper left")
    label_axes(*axes, x="stiffness")
    label_axes(axes[0], y="damping b (N·s/m)")
    return fig


def _step_text(dt):
    """``1/60 s`` for a step that is the reciprocal of a whole rate, ``0.013 s`` otherwise."""
    rate = 1.0 / dt
    return f"1/{rate:.0f} s" if abs(rate - round(rate)) < 1e-9 * rate else f"{dt:.4g} s"


def _format_stiffness(value):
    if value == 0:
        return "none"
    if np.isinf(value):
        return "any"
    return f"{value:,.0f}"


class Table:
    """A small table that notebooks show as HTML and ``str`` gives as Markdown."""

    def __init__(self, header, rows):
        self.header = list(header)
        self.rows = [list(r) for r in rows]

    def __str__(self):
        lines = [
            "| " + " | ".join(self.header) + " |",
            "|" + "---|" * 2 + "---:|" * (len(self.header) - 2),
        ]
        lines += ["| " + " | ".join(r) + " |" for r in self.rows]
        return "\n".join(lines)

    def _repr_markdown_(self):
        return str(self)

    def _repr_html_(self):
        from html import escape

        head = "".join(f"<th>{escape(h)}</th>" for h in self.header)

        def cell(i, text):
            align = "left" if i < 2 else "right"
            return f'<td style="text-align:{align}">{escape(text)}</td>'

        body = "".join(
            "<tr>" + "".join(cell(i, c) for i, c in enumerate(r)) + "</tr>" for r in self.rows
        )
        return f'<table class="table"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def stiffness_table(rates_hz=(60, 120), zetas=(0.0, 0.1, 0.5, 1.0, 2.0), methods=METHODS) -> Table:
    """Table of the largest stable stiffness per unit mass, k/m in 1/s^2.

    One row per (step rate, method), one column per damping ratio, from
    :func:`pdlib.stability.max_stiffness` with ``m = 1``; "none" where no spring is stable,
    "any" where every spring is. A notebook shows the result as an HTML table; ``str()`` of it
    is the same table in Markdown.
    """
    header = ["step", "method"] + [f"ζ = {z:g}" for z in zetas]
    rows = []
    for rate in rates_hz:
        for method in methods:
            ks = np.atleast_1d(max_stiffness(method, np.asarray(zetas, float), 1.0 / rate))
            cells = [_format_stiffness(v) for v in ks]
            rows.append([f"{rate:g} Hz", METHOD_LABELS[method]] + cells)
    return Table(header, rows)


__all__ = [
    "METHOD_COLORS",
    "METHOD_LABELS",
    "stability_regions_figure",
    "boundary_runs_figure",
    "effective_damping_figure",
    "stable_pd_gains_figure",
    "Table",
    "stiffness_table",
]
