"""One function per figure of the paper (and of the course), so a chapter cell that draws it is
one line and the tests can call the same function. Each topic has its own module; the functions
are re-exported here. All of them draw in the course's style, :data:`STYLE_SHEET`.
"""

from . import misconceptions
from ._style import COLORS, STYLE_SHEET, new_figure, style
from .arm import animation_html, arm_animation, arm_poses_figure, tracking_error_figure
from .bvp import (
    arrival_figure,
    end_velocity_figure,
    feasible_region_figure,
    keyframe_chain_figure,
    two_solutions_figure,
    velocity_arrival_figure,
)
from .misconceptions import (
    desired_velocity_figure,
    log_distance_figure,
    ramp_target_figure,
    settling_gains_map,
    settling_states_map,
    simulated_settling_figure,
    stiff_spring_figure,
    target_offset_figure,
)
from .regimes import regimes_figure
from .stability import (
    boundary_runs_figure,
    effective_damping_figure,
    stability_regions_figure,
    stable_pd_gains_figure,
    stiffness_table,
)
from .tracking import feedforward_figure, tracking_zoom_figure

__all__ = [
    "desired_velocity_figure",
    "log_distance_figure",
    "ramp_target_figure",
    "settling_gains_map",
    "settling_states_map",
    "simulated_settling_figure",
    "stiff_spring_figure",
    "target_offset_figure",
    "COLORS",
    "STYLE_SHEET",
    "new_figure",
    "style",
    "regimes_figure",
    *misconceptions.__all__,
    "stability_regions_figure",
    "boundary_runs_figure",
    "effective_damping_figure",
    "stable_pd_gains_figure",
    "stiffness_table",
    "tracking_zoom_figure",
    "feedforward_figure",
    "tracking_error_figure",
    "arm_poses_figure",
    "arm_animation",
    "animation_html",
    "arrival_figure",
    "two_solutions_figure",
    "feasible_region_figure",
    "end_velocity_figure",
    "keyframe_chain_figure",
    "velocity_arrival_figure",
]
