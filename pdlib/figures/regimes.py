"""The paper's Figure 1: the three damping regimes."""

from __future__ import annotations

import numpy as np

from ..analytic import response
from ..model import REGIMES, critical_damping
from ._style import COLORS, label_axes, new_figure, regime_label, styled


@styled
def regimes_figure(m=1.0, k=4.0, x0=1.0, v0=0.0, zetas=(2.0, 1.0, 0.2), t_end=8.0):
    """The paper's Figure 1: overdamped, critically damped and underdamped responses.

    Three stacked panels, one regime each, of the position of a particle released from
    ``(x0, v0)`` towards the target 0, drawn from :func:`pdlib.analytic.response`.

    Parameters
    ----------
    m, k : float
        Mass (kg) and stiffness (N/m).
    x0, v0 : float
        Initial position (m) and velocity (m/s).
    zetas : tuple of three floats
        Damping ratios of the overdamped, critical and underdamped panels.
    t_end : float
        Length of the time axis (s).

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = np.linspace(0.0, t_end, 600)
    fig, axes = new_figure(3, 1, figsize=(6.4, 6.4), sharex=True)
    for ax, name, zeta in zip(axes, REGIMES, zetas):
        b = zeta * critical_damping(m, k)
        x, _ = response(t, x0, v0, m, k, b)
        ax.plot(t, x, color=COLORS[name], lw=2)
        ax.axhline(0.0, color="0.5", lw=0.8, ls="--")
        ax.set_title(f"{regime_label(name)}: damping ratio {zeta:g}")
    label_axes(*axes, y="position")
    label_axes(axes[-1], x="time")
    return fig
