"""nbval's runs kept in the book's execution cache (notebook_cache.py): a notebook that ran
through is found there by the book's own lookup, with its outputs as a Jupyter kernel gives
them; a notebook with a failing cell is not kept."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from jupyter_cache import get_cache

TESTS = Path(__file__).resolve().parent

CELLS = [
    "import matplotlib\nprint(matplotlib.get_backend())",
    "",
    "6 * 7",
    "import matplotlib.pyplot as plt\nplt.plot([0, 1], [1, 0]);",
]


def notebook(path, cells):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nb.cells = [nbformat.v4.new_markdown_cell("# A page")]
    nb.cells += [nbformat.v4.new_code_cell(source) for source in cells]
    nbformat.write(nb, path)
    return nb


FAILING = ["x = 1", "raise ValueError('no')", "x + 1"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """nbval on two notebooks, one of :data:`CELLS` and one with a failing cell, in a pytest of
    its own, the plugin keeping what it may in a cache; ``(cache, passing, failing)``. (Not
    pytester: it drops the modules a test imported, and SQLAlchemy's compiled parts do not
    survive being imported again.)"""
    base = tmp_path_factory.mktemp("nbval-cache")
    cache_dir, folder = base / "cache", base / "run"
    folder.mkdir()
    (folder / "conftest.py").write_text(f"""
import sys
from pathlib import Path
sys.path.insert(0, {str(TESTS)!r})
from notebook_cache import NotebookCache

def pytest_configure(config):
    config.pluginmanager.register(NotebookCache(Path({str(cache_dir)!r})), "notebook-cache")
""")
    passing = notebook(folder / "page.ipynb", CELLS)
    failing = notebook(folder / "failing.ipynb", FAILING)
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "--nbval-lax", "-p",
                          "no:cacheprovider", "page.ipynb", "failing.ipynb"], cwd=folder,
                         capture_output=True, text=True, timeout=300)
    assert "1 failed" in out.stdout, out.stdout + out.stderr  # the failing cell, and only it
    return get_cache(str(cache_dir)), passing, failing


def test_a_notebook_run_through_is_found_by_the_books_lookup_with_its_outputs(runs):
    cache, nb, _ = runs
    record = cache.match_cache_notebook(nb)  # what myst-nb's cache mode calls
    _, merged = cache.merge_match_into_notebook(nb)
    code = [cell for cell in merged.cells if cell.cell_type == "code"]
    assert [cell.execution_count for cell in code] == [1, None, 2, 3]
    assert code[0].outputs[0].text.strip() == "module://matplotlib_inline.backend_inline"
    assert code[1].outputs == []
    result = code[2].outputs[0]
    assert result.output_type == "execute_result" and result.data["text/plain"] == "42"
    assert result.execution_count == 2
    assert any("image/png" in out.get("data", {}) for out in code[3].outputs)  # drawn inline
    assert record.data["execution_seconds"] > 0
    nbformat.validate(merged)


def test_a_notebook_with_a_failing_cell_is_not_kept(runs):
    cache, _, failing = runs
    assert [Path(r.uri).name for r in cache.list_cache_records()] == ["page.ipynb"]
    with pytest.raises(KeyError):
        cache.match_cache_notebook(failing)
