"""The checks' content: one module per exercise notebook, each registering its items.

A module ``nNN_<name>.py`` holds the exercises and checked questions of
``exercises/NN_<name>_exercises.ipynb``, in the notebook's order, and registers each with
:func:`pdlib.checks.registry.register` when imported. Adding a notebook's checks is one new
module here and one import line below (the order of the lines is the order of the gradebook).
"""

from . import (
    n01_spring_mass,  # noqa: F401
    n02_nonzero_target,  # noqa: F401
    n03_end_condition,  # noqa: F401
    n04_arrival_time,  # noqa: F401
    n05_desired_velocity,  # noqa: F401
    n06_discrete_simulation,  # noqa: F401
    n07_tracking,  # noqa: F401
    n08_boundary_value,  # noqa: F401
    n09_articulated,  # noqa: F401
    n10_engine_springs,  # noqa: F401
)

#: The content modules, in the order of the notebooks.
MODULES = (
    n01_spring_mass,
    n02_nonzero_target,
    n03_end_condition,
    n04_arrival_time,
    n05_desired_velocity,
    n06_discrete_simulation,
    n07_tracking,
    n08_boundary_value,
    n09_articulated,
    n10_engine_springs,
)
