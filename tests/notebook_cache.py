"""nbval's runs of the book's notebooks, kept in the book's execution cache.

``make test-units`` runs every notebook under nbval; the book's builds (the PDF edition, the
public and the full site) then execute the same notebooks again unless Jupyter Book's cache
already holds them. This plugin keeps each notebook that nbval ran through without a failed or
skipped cell in that cache (``_build/.jupyter_cache``, the one every edition reads), so each
notebook is executed once per change of its code: the builds find it by the hash of its code
cells, as they find a notebook they executed themselves.

nbval's kernels start as Jupyter's do, with matplotlib's inline backend (the test process's
``MPLBACKEND=Agg`` is not passed on), so the outputs kept are the ones a reader's run shows.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import time
from pathlib import Path

import pytest

from pdlib.exercises.public import EXECUTION_CACHE

ROOT = Path(__file__).resolve().parents[1]
#: The execution cache every edition of the book reads.
CACHE = ROOT / EXECUTION_CACHE


def _is_cell(item) -> bool:
    return type(item).__name__ == "IPyNbCell" and item.path.suffix == ".ipynb"


def executed_notebook(nb, runs: dict):
    """``nb`` with each code cell's outputs and execution count from ``runs`` (cell number to
    outputs), or None unless every code cell ran."""
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    if sorted(runs) != list(range(len(code))):
        return None
    count = 0
    for number, cell in enumerate(code):
        if cell.source.strip():  # as a notebook client numbers them: empty cells are not run
            count += 1
            cell.execution_count = count
        else:
            cell.execution_count = None
        cell.outputs = runs[number]
        for output in cell.outputs:
            if output.output_type == "execute_result":
                output.execution_count = cell.execution_count
    return nb


@contextlib.contextmanager
def _locked(path: Path):
    """One writer at a time (pytest-xdist's workers share the cache's database)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def keep(nb, path: Path, seconds: float, cache_dir: Path = CACHE):
    """Store the executed notebook ``nb`` (read from ``path``) in the execution cache."""
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    with _locked(cache_dir.with_name(cache_dir.name + ".lock")):
        cache = get_cache(str(cache_dir))
        bundle = CacheBundleIn(nb, str(path), data={"execution_seconds": seconds})
        return cache.cache_notebook_bundle(bundle, check_validity=False, overwrite=True)


class NotebookCache:
    """Collects each notebook's cell outputs as nbval runs them; keeps the whole notebook when
    its file's collector is torn down after every cell passed."""

    def __init__(self, cache_dir: Path = CACHE):
        self.cache_dir = cache_dir
        self.runs: dict = {}  # notebook node id -> {cell number: outputs}
        self.seconds: dict = {}

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_setup(self, item):
        if not _is_cell(item) or item.parent.kernel is not None:
            yield
            return
        # The notebook's kernel starts in this setup: as a Jupyter kernel, not with Agg.
        saved = os.environ.pop("MPLBACKEND", None)
        try:
            yield
        finally:
            if saved is not None:
                os.environ["MPLBACKEND"] = saved
        notebook = item.parent
        self.runs[notebook.nodeid], self.seconds[notebook.nodeid] = {}, 0.0
        notebook.addfinalizer(lambda: self._finish(notebook))

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_call(self, item):
        start = time.monotonic()
        yield
        if _is_cell(item) and item.parent.nodeid in self.runs:
            self.seconds[item.parent.nodeid] += time.monotonic() - start

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_makereport(self, item, call):
        outcome = yield
        report = outcome.get_result()
        if not _is_cell(item) or item.parent.nodeid not in self.runs:
            return
        if report.when == "call" and report.passed and item.test_outputs is not None:
            self.runs[item.parent.nodeid][item.cell_num] = item.test_outputs
        elif report.failed or report.skipped:
            self.runs[item.parent.nodeid][-1] = None  # this run is not kept

    def _finish(self, notebook):
        runs = self.runs.pop(notebook.nodeid, {})
        seconds = self.seconds.pop(notebook.nodeid, 0.0)
        nb = executed_notebook(notebook.nb, runs)
        if nb is not None:
            keep(nb, notebook.path, seconds, self.cache_dir)
