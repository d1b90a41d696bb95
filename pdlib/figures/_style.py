"""Shared look of the course's figures.

The look lives in one matplotlib style sheet, :data:`STYLE_SHEET` (``pdlib.mplstyle``, shipped
with the package): opaque white backgrounds with dark ink, which read on both the light and the
dark theme of the book, a light grid, small left-aligned titles and small legends. Every figure
function runs under it (:func:`styled`), so the caller's rcParams are the same after the call as
before. Line colours are colour-blind safe (Okabe-Ito), and every axis is labelled with its unit
(:func:`label_axes` for the labels that several figures share).
"""

from __future__ import annotations

import contextlib
import functools
from importlib import resources

#: Line colours used across the course's figures.
COLORS = {
    "overdamped": "#0072B2",
    "critical": "#000000",
    "underdamped": "#D55E00",
    "reference": "#009E73",
    "accent": "#CC79A7",
    "muted": "#999999",
}

#: The style sheet of the course's figures, for ``matplotlib.pyplot.style.use``.
STYLE_SHEET = resources.files(__package__) / "pdlib.mplstyle"

#: Axis labels that several figures share, by the quantity on the axis (see :func:`label_axes`).
AXIS_LABELS = {
    "time": "time t (s)",
    "position": "position x (m)",
    "velocity": "velocity v (m/s)",
    "stiffness": "stiffness k (N/m)",
    "arrival time": "arrival time T (s)",
    "step": "step h·ω (rad)",
}


@contextlib.contextmanager
def style():
    """Context in which matplotlib draws with :data:`STYLE_SHEET`, restoring the rcParams after."""
    import matplotlib
    import matplotlib.pyplot as plt

    with resources.as_file(STYLE_SHEET) as path:
        with plt.style.context(path):
            try:
                yield
            finally:
                # The first figure of a session resolves the backend inside the context, and an
                # interactive backend (Jupyter's inline one) turns interactive mode on; restoring
                # the rcParams would turn it off again and no later figure would be shown.
                interactive = matplotlib.is_interactive()
        matplotlib.interactive(interactive)


def styled(draw):
    """Decorator: the figure function ``draw`` runs under :func:`style`.

    Titles, legends and labels read the style when they are made, so the whole function runs in
    the style, not only :func:`new_figure`.
    """

    @functools.wraps(draw)
    def drawn_in_style(*args, **kwargs):
        with style():
            return draw(*args, **kwargs)

    return drawn_in_style


def new_figure(nrows=1, ncols=1, **kw):
    """``plt.subplots`` in the course's style; returns ``(fig, axes)``.

    Backgrounds, layout and grid follow :data:`STYLE_SHEET` even when called outside
    :func:`style`; titles and legends added later follow the style in force when they are added.
    """
    import matplotlib.pyplot as plt

    with style():
        fig, axes = plt.subplots(nrows, ncols, **kw)
        for ax in fig.axes:
            for axis in (ax.xaxis, ax.yaxis):
                # ticks are made lazily, each new one a copy of the first: make the first now
                axis.get_major_ticks(1)
                axis.get_minor_ticks(1)
    return fig, axes


def label_axes(*axes, x=None, y=None):
    """Label the x and/or y axis of each of ``axes``.

    ``x`` and ``y`` are keys of :data:`AXIS_LABELS` or a label of their own, with its unit.

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> label_axes(ax, x="time", y="distance d (m)")
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('time t (s)', 'distance d (m)')
    """
    for ax in axes:
        if x is not None:
            ax.set_xlabel(AXIS_LABELS.get(x, x))
        if y is not None:
            ax.set_ylabel(AXIS_LABELS.get(y, y))


def regime_label(regime):
    """The name a figure gives a damping regime of :data:`pdlib.model.REGIMES`.

    Examples
    --------
    >>> regime_label("critical"), regime_label("underdamped")
    ('critically damped', 'underdamped')
    """
    return "critically damped" if regime == "critical" else regime
