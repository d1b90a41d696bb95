"""Figures of the two-link arm: tracking errors, poses, and an animation for the web page."""

from __future__ import annotations

import numpy as np

from ..arm.control import as_reference, tracking_error
from ..arm.dynamics import TwoLinkArm
from ..arm.simulation import ArmTrajectory
from ._style import COLORS, label_axes, new_figure, styled

#: Line colours of runs whose label is not in :data:`CONTROLLER_COLORS`, in order.
RUN_COLORS = (COLORS["underdamped"], COLORS["overdamped"], COLORS["critical"], COLORS["accent"])

#: One colour per controller, the same in every figure (Okabe-Ito vermillion, blue, reddish
#: purple, black).
CONTROLLER_COLORS = {
    "independent PD": COLORS["underdamped"],
    "PD + gravity": COLORS["overdamped"],
    "inertia-scaled PD": COLORS["accent"],
    "computed torque": COLORS["critical"],
}

JOINTS = ("shoulder", "elbow")


def _runs(runs):
    if not isinstance(runs, dict) or not runs:
        raise ValueError("runs must be a non-empty dict mapping a label to an ArmTrajectory")
    for label, run in runs.items():
        if not isinstance(run, ArmTrajectory):
            raise ValueError(f"runs[{label!r}] must be an ArmTrajectory, got {type(run).__name__}")
        if run.q.ndim != 2:
            raise ValueError(
                f"runs[{label!r}] must be a single arm (q of shape (T, 2)), "
                f"got q of shape {run.q.shape}"
            )
    if len(runs) > len(RUN_COLORS):
        raise ValueError(f"at most {len(RUN_COLORS)} runs fit in one figure, got {len(runs)}")
    return runs


def run_colors(labels):
    """A colour per run label: :data:`CONTROLLER_COLORS` for the controllers' usual names, then
    the unused colours of :data:`RUN_COLORS` in order.

    Examples
    --------
    >>> run_colors(["computed torque", "my controller"])
    ['#000000', '#D55E00']
    """
    spare = [c for c in RUN_COLORS if c not in {CONTROLLER_COLORS.get(label) for label in labels}]
    return [
        CONTROLLER_COLORS[label] if label in CONTROLLER_COLORS else spare.pop(0) for label in labels
    ]


@styled
def tracking_error_figure(runs, reference, predicted=None, predicted_label="1D critically damped"):
    """Tracking error :math:`q_d - q` of each joint over time, one line per controller.

    Parameters
    ----------
    runs : dict of str to ArmTrajectory
        Simulated runs (single arms) by label, drawn in order.
    reference : see :func:`pdlib.arm.as_reference`
        The reference all runs tracked.
    predicted : ndarray of shape (T, 2), optional
        An error curve (rad) at the first run's times, drawn dashed over the runs, e.g. the 1D
        solution of the error equation from :func:`pdlib.analytic.response`.
    predicted_label : str, optional
        Legend entry of ``predicted``.

    Returns
    -------
    matplotlib.figure.Figure
        Two stacked panels (shoulder, elbow), errors in degrees against time in seconds.

    Examples
    --------
    >>> from pdlib.arm import TwoLinkArm, computed_torque, simulate
    >>> arm, pose = TwoLinkArm(), [0.2, 0.3]
    >>> law = computed_torque(arm, pose, 100.0, 20.0)
    >>> run = simulate(arm, law, [0.0, 0.0], [0.0, 0.0], 0.01, 50)
    >>> fig = tracking_error_figure({"computed torque": run}, pose)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['shoulder error (deg)', 'elbow error (deg)']
    """
    runs = _runs(runs)
    fig, axes = new_figure(2, 1, figsize=(6.4, 4.8), sharex=True)
    for (label, run), color in zip(runs.items(), run_colors(list(runs))):
        err = np.rad2deg(tracking_error(reference, run.t, run.q))
        for j, ax in enumerate(axes):
            ax.plot(run.t, err[:, j], color=color, lw=2, label=label)
    if predicted is not None:
        t0 = next(iter(runs.values())).t
        predicted = np.asarray(predicted, dtype=float)
        if predicted.shape != (t0.size, 2):
            raise ValueError(f"predicted must have shape {(t0.size, 2)}, got {predicted.shape}")
        for j, ax in enumerate(axes):
            ax.plot(
                t0,
                np.rad2deg(predicted[:, j]),
                color=COLORS["reference"],
                lw=1.6,
                ls="--",
                label=predicted_label,
            )
    for j, ax in enumerate(axes):
        ax.axhline(0.0, color=COLORS["muted"], lw=0.8)
        label_axes(ax, y=f"{JOINTS[j]} error (deg)")
    axes[0].legend(loc="upper right")
    label_axes(axes[-1], x="time")
    return fig


def _draw_arm(ax, pts, color, alpha=1.0, ls="-", lw=2.5, label=None):
    (line,) = ax.plot(
        pts[:, 0],
        pts[:, 1],
        ls,
        color=color,
        lw=lw,
        alpha=alpha,
        marker="o",
        ms=4,
        label=label,
        solid_capstyle="round",
    )
    return line


def _frame_axes(ax, lo, hi):
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.plot([0.0], [0.0], "s", color=COLORS["muted"], ms=6, zorder=6)
    label_axes(ax, x="x (m)", y="y (m)")


@styled
def arm_poses_figure(arm, runs, reference, times):
    """The arm's poses at a few instants, one panel per controller, over the reference poses.

    Later instants are drawn darker; the reference pose at each instant is drawn thin and
    dashed over the arm, so that a pose on target shows as a dashed line inside a thick one.

    Parameters
    ----------
    arm : TwoLinkArm
        The simulated arm (for its kinematics).
    runs : dict of str to ArmTrajectory
        Simulated runs (single arms) by label, one panel each.
    reference : see :func:`pdlib.arm.as_reference`
    times : sequence of float
        Instants (s) to draw; each is rounded to the nearest sample of the runs.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from pdlib.arm import TwoLinkArm, independent_pd, simulate
    >>> arm, pose = TwoLinkArm(), [0.2, 0.3]
    >>> run = simulate(arm, independent_pd(pose, 40.0, 5.0), pose, [0.0, 0.0], 0.005, 100)
    >>> len(arm_poses_figure(arm, {"independent PD": run}, pose, times=[0.0, 0.5]).axes)
    1
    """
    from matplotlib.lines import Line2D

    if not isinstance(arm, TwoLinkArm):
        raise ValueError(f"arm must be a TwoLinkArm, got {type(arm).__name__}")
    runs = _runs(runs)
    ref = as_reference(reference)
    times = np.atleast_1d(np.asarray(times, dtype=float))
    poses = {}
    for label, run in runs.items():
        idx = np.clip(
            np.rint((times - run.t[0]) / (run.t[1] - run.t[0])).astype(int), 0, run.t.size - 1
        )
        poses[label] = (
            arm.joint_positions(run.q[idx]),
            arm.joint_positions(np.asarray(ref(run.t[idx])[0])),
        )
    every = np.concatenate([np.concatenate(p).reshape(-1, 2) for p in poses.values()])
    margin = 0.08 * (arm.l1 + arm.l2)
    lo, hi = every.min(0) - margin, every.max(0) + margin
    aspect = (hi[0] - lo[0]) / (hi[1] - lo[1])
    box = min(2.5, 9.0 / len(runs) - 0.6)  # width of one panel's plotting area (in)
    height = float(np.clip(box / aspect, 1.2, 3.2)) + 1.2
    fig, axes = new_figure(
        1, len(runs), figsize=(len(runs) * (box + 0.6), height), squeeze=False, sharey=True
    )
    alphas = np.linspace(0.3, 1.0, times.size)
    colors = run_colors(list(runs))
    for ax, (label, (arm_pts, ref_pts)), color in zip(axes[0], poses.items(), colors):
        for pts, rpts, a in zip(arm_pts, ref_pts, alphas):
            _draw_arm(ax, pts, color, alpha=a, lw=3.5)
            _draw_arm(ax, rpts, COLORS["reference"], ls="--", lw=1.4).set_zorder(5)
        _frame_axes(ax, lo, hi)
        ax.set_title(label, color=color)
    key = [
        Line2D(
            [],
            [],
            color=COLORS["reference"],
            ls="--",
            lw=1.4,
            marker="o",
            ms=4,
            label="reference pose at the same instant",
        )
    ]
    fig.legend(handles=key, loc="outside lower center", frameon=False)
    return fig


@styled
def arm_animation(arm, runs, reference, frames=36, height=3.6, dpi=80):
    """An animation of the runs' arms overlaid on the reference, for the web page.

    Each frame is embedded in the page as an image, so the frames hold little besides what
    moves: the arms, the shoulder, the arc of full reach, a clock and a legend, but no axes
    (:func:`arm_poses_figure` is the still version, with axes in metres).

    Parameters
    ----------
    arm : TwoLinkArm
    runs : dict of str to ArmTrajectory
        Simulated runs (single arms, same times) by label.
    reference : see :func:`pdlib.arm.as_reference`
    frames : int, optional
        Number of frames, evenly spread over the runs' duration (>= 2), played in real time.
    height, dpi : float, optional
        Height of each frame (in; the width follows from the region the arms sweep) and its
        resolution; small by default, to keep the page light.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Its figure is already closed (nothing is drawn twice in a notebook); render it with
        :func:`animation_html`.

    Examples
    --------
    >>> from pdlib.arm import TwoLinkArm, no_torque, simulate
    >>> arm = TwoLinkArm()
    >>> run = simulate(arm, no_torque, [0.0, 0.0], [0.0, 0.0], 0.01, 20)
    >>> html = animation_html(arm_animation(arm, {"free arm": run}, [0.0, 0.0], frames=3))
    >>> html.count("data:image/png;base64"), "http" in html
    (3, False)
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    if not isinstance(arm, TwoLinkArm):
        raise ValueError(f"arm must be a TwoLinkArm, got {type(arm).__name__}")
    runs = _runs(runs)
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 2:
        raise ValueError(f"frames must be an integer >= 2, got {frames!r}")
    t = next(iter(runs.values())).t
    for label, run in runs.items():
        if run.t.shape != t.shape or not np.allclose(run.t, t):
            raise ValueError(f"runs[{label!r}] has different sample times from the first run")
    idx = np.rint(np.linspace(0, t.size - 1, int(frames))).astype(int)
    ref_pts = arm.joint_positions(np.asarray(as_reference(reference)(t[idx])[0]))
    run_pts = [arm.joint_positions(run.q[idx]) for run in runs.values()]

    every = np.concatenate([ref_pts.reshape(-1, 2)] + [p.reshape(-1, 2) for p in run_pts])
    margin = 0.06 * (arm.l1 + arm.l2)
    lo, hi = every.min(0) - margin, every.max(0) + margin
    width = float(np.clip(height * (hi[0] - lo[0]) / (hi[1] - lo[1]), 0.5 * height, 1.4 * height))
    fig, ax = new_figure(figsize=(width + 1.4, height), dpi=dpi)  # 1.4 in for the legend
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.add_patch(
        plt.Circle((0.0, 0.0), arm.l1 + arm.l2, fill=False, color=COLORS["muted"], lw=0.6, ls=":")
    )
    ax.plot([0.0], [0.0], "s", color=COLORS["muted"], ms=6)
    ref_line = _draw_arm(ax, ref_pts[0], COLORS["reference"], ls="--", lw=1.6, label="reference")
    ref_line.set_zorder(5)  # the reference dashes stay visible over an arm that tracks it
    lines = [
        _draw_arm(ax, pts[0], color, label=label)
        for pts, color, label in zip(run_pts, run_colors(list(runs)), runs)
    ]
    clock = ax.text(0.0, 1.0, "", transform=ax.transAxes, va="top", fontsize=9)
    fig.legend(fontsize=7, loc="outside right center", frameon=False, handlelength=1.6)

    def draw(n):
        ref_line.set_data(ref_pts[n, :, 0], ref_pts[n, :, 1])
        for line, pts in zip(lines, run_pts):
            line.set_data(pts[n, :, 0], pts[n, :, 1])
        clock.set_text(f"t = {t[idx[n]]:.2f} s")
        return [ref_line, *lines, clock]

    interval = 1000.0 * (t[idx[-1]] - t[idx[0]]) / (frames - 1)  # real time
    anim = FuncAnimation(fig, draw, frames=int(frames), interval=interval, blit=False)
    plt.close(fig)
    return anim


@styled
def animation_html(anim, alt="An animated figure; its controls are below it.", colors=None):
    """The animation as self-contained HTML: frames embedded, player inline, nothing remote.

    Renders with ``anim.to_jshtml(embed_frames=True)``, then makes the result light and
    offline: each embedded PNG frame is re-encoded with a small fixed palette (line drawings
    lose nothing visible and shrink about threefold), and matplotlib's player, which would
    fetch its button icons from a font CDN, gets plain text symbols instead. The page then
    plays the animation with no kernel and no network.

    Parameters
    ----------
    anim : matplotlib.animation.Animation
    alt : str, optional
        Alternative text of the animation's image, for readers who cannot see it.
    colors : sequence of colours, optional
        The line colours the frames use; the palette holds each of them blended with white at
        three strengths (for the anti-aliased edges) and a ramp of eight greys. Default: the
        course's :data:`~pdlib.figures.COLORS`.

    Returns
    -------
    str

    Examples
    --------
    See :func:`arm_animation`.
    """
    import base64
    import io
    import re

    from PIL import Image

    palette = _palette(COLORS.values() if colors is None else colors)
    html = anim.to_jshtml(embed_frames=True, default_mode="loop")

    def shrink(match):
        data = base64.b64decode(match.group(1).replace("\\\n", ""))
        image = (
            Image.open(io.BytesIO(data))
            .convert("RGB")
            .quantize(palette=palette, dither=Image.Dither.NONE)
        )
        out = io.BytesIO()
        image.save(out, format="png", optimize=True)
        return "data:image/png;base64," + base64.b64encode(out.getvalue()).decode("ascii")

    html = re.sub(r"data:image/png;base64,([A-Za-z0-9+/=\\\n]+)", shrink, html)
    html = re.sub(r"<link\b[^>]*\bhref=[\"']?https?://[^>]*>", "", html)
    if not isinstance(alt, str) or not alt.strip():
        raise ValueError("alt must be a non-empty description of the animation")
    from html import escape

    html = re.sub(r"<img\b(?![^>]*\balt=)", f'<img alt="{escape(alt)}"', html, count=1)
    # the frame slider has no label of its own in matplotlib's player
    html = re.sub(
        r'<input\b(?=[^>]*class="anim-slider")(?![^>]*aria-label)',
        '<input aria-label="Animation frame"',
        html,
        count=1,
    )
    for icon, text in _PLAYER_ICONS.items():
        html = html.replace(f'<i class="fa {icon}"></i>', text)
    if re.search(r"https?://", html) or 'class="fa ' in html:
        raise RuntimeError(
            "matplotlib's animation player changed: it still refers to the network "
            "or to icon fonts; update pdlib.figures.arm.animation_html"
        )
    return html


def _palette(colors):
    """A PIL palette image: each colour blended with white at three strengths, and 8 greys."""
    from matplotlib.colors import to_rgb
    from PIL import Image

    try:
        rgbs = [np.array(to_rgb(c)) for c in colors]
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"colors must be a sequence of matplotlib colours, got {colors!r}"
        ) from exc
    if not 1 <= len(rgbs) <= 50:
        raise ValueError(f"colors must hold 1 to 50 colours, got {len(rgbs)}")
    entries = [w * rgb + (1 - w) for rgb in rgbs for w in (0.3, 0.65, 1.0)]
    entries += [np.full(3, v) for v in np.linspace(0.0, 1.0, 8)]
    flat = np.rint(255 * np.clip(np.array(entries), 0, 1)).astype(int).ravel().tolist()
    image = Image.new("P", (1, 1))
    image.putpalette(flat + flat[-3:] * (256 - len(entries)))
    return image


#: Text stand-ins for the Font Awesome icons of matplotlib's player buttons.
_PLAYER_ICONS = {
    "fa-minus": "&minus;",
    "fa-fast-backward": "|&#9664;&#9664;",
    "fa-step-backward": "|&#9664;",
    "fa-play fa-flip-horizontal": "&#9664;",
    "fa-pause": "&#10074;&#10074;",
    "fa-play": "&#9654;",
    "fa-step-forward": "&#9654;|",
    "fa-fast-forward": "&#9654;&#9654;|",
    "fa-plus": "+",
}
