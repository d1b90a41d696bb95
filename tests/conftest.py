"""Shared test fixtures. Helpers that tests import (random particles in every damping regime,
the grader's sandbox rule) live in ``helpers.py``."""

import inspect
import os

import matplotlib
import numpy as np
import pytest
from notebook_cache import NotebookCache

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_configure(config):
    """Under nbval, each notebook run through is kept in the book's execution cache (see
    ``notebook_cache.py``): the builds that follow read it instead of executing it again."""
    if getattr(config.option, "nbval", False) or getattr(config.option, "nbval_lax", False):
        config.pluginmanager.register(NotebookCache(), "notebook-cache")


@pytest.fixture(autouse=True)
def _close_figures():
    """Figures drawn by a test are closed after it (pyplot keeps them otherwise)."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


#: Test modules that run the grader's sandbox or the grader itself.
GRADING_MODULES = {"test_sandbox.py", "test_grader.py", "test_grading_attacks.py"}
#: Test modules whose session fixtures are heavy (a wheel, a published folder): built once.
PUBLISHING_MODULES = {"test_publish.py"}


def _calls_grade(function) -> bool:
    try:
        return function is not None and "grade(" in inspect.getsource(function)
    except (OSError, TypeError):
        return False


def _grades(item) -> bool:
    """Whether a test runs the sandbox or the grader: its module, or a call of ``grade(`` in
    the test or in a fixture it uses."""
    if item.path.name in GRADING_MODULES:
        return True
    fixtures = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
    functions = [getattr(item, "function", None)]
    functions += [d.func for defs in fixtures.values() for d in defs]
    return any(_calls_grade(f) for f in functions)


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``-n 2 --dist loadgroup``), every sandbox and grading test runs on
    one worker, one after another, so that their limits per case and per notebook are measured
    on a core they do not share with each other; the publishing tests run on one worker too, so
    that their shared fixtures are built once; and each notebook that nbval runs (``make
    test-units``) runs on one worker, its cells in order on one kernel."""
    for item in items:
        if item.path.suffix == ".ipynb":  # nbval: a notebook's cells, in order, on one kernel
            item.add_marker(pytest.mark.xdist_group(f"notebook {item.path}"))
        elif item.path.name in PUBLISHING_MODULES:  # its one grading test uses their fixture
            item.add_marker(pytest.mark.xdist_group("publishing"))
        elif _grades(item):
            item.add_marker(pytest.mark.xdist_group("grading"))
