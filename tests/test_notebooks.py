"""Hygiene checks for the book's notebooks and pages.

* notebooks are committed clean: no outputs, no execution counts;
* every page under chapters/ and exercises/ is in _toc.yml, and every
  _toc.yml entry exists on disk;
* every chapter notebook checks something: at least one code cell holds an
  ``assert`` statement or a call to a ``numpy.testing.assert_*`` function.

Tests are parametrized per file, so a failure names the offending notebook.
"""

from __future__ import annotations

import ast
import fnmatch
from pathlib import Path

import nbformat
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
CONTENT_DIRS = ("chapters", "lab", "appendix", "exercises")
PAGE_SUFFIXES = (".ipynb", ".md")
TOC_SUFFIXES = (".ipynb", ".md", ".rst")


def _files(dirs, suffixes):
    found = []
    for d in dirs:
        base = ROOT / d
        if not base.is_dir():
            continue
        for p in sorted(base.rglob("*")):
            if p.is_file() and p.suffix in suffixes and ".ipynb_checkpoints" not in p.parts:
                found.append(p)
    return found


def _rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


NOTEBOOKS = _files(CONTENT_DIRS, (".ipynb",))
CHAPTER_NOTEBOOKS = _files(("chapters",), (".ipynb",))
PAGES = _files(CONTENT_DIRS, PAGE_SUFFIXES)


def _params(paths):
    return [pytest.param(p, id=_rel(p)) for p in paths]


# --------------------------------------------------------------------------
# _toc.yml
# --------------------------------------------------------------------------


def _toc_entries():
    """Return (file entries, glob patterns) of _toc.yml, paths relative to ROOT."""
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text(encoding="utf-8"))
    files, globs = [], []

    def walk(node):
        if isinstance(node, dict):
            for key in ("root", "file"):
                if isinstance(node.get(key), str):
                    files.append(node[key])
            if isinstance(node.get("glob"), str):
                globs.append(node["glob"])
            for value in node.values():
                if isinstance(value, (dict, list)):
                    walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(toc)
    return files, globs


def _resolve(entry: str) -> Path | None:
    """Map a toc entry (extension optional) to the file it names, if any."""
    path = ROOT / entry
    if path.suffix in TOC_SUFFIXES and path.is_file():
        return path
    for suffix in TOC_SUFFIXES:
        candidate = path.with_name(path.name + suffix)
        if candidate.is_file():
            return candidate
    return None


def _docname(p: Path) -> str:
    return _rel(p.with_suffix(""))


TOC_FILES, TOC_GLOBS = _toc_entries()


@pytest.mark.parametrize("entry", TOC_FILES)
def test_toc_entry_exists(entry):
    assert _resolve(entry) is not None, (
        f"_toc.yml lists {entry!r}, but no {entry}{{{','.join(TOC_SUFFIXES)}}} exists"
    )


def test_toc_entries_unique():
    docnames = [e.rsplit(".", 1)[0] if e.endswith(TOC_SUFFIXES) else e for e in TOC_FILES]
    dupes = sorted({d for d in docnames if docnames.count(d) > 1})
    assert not dupes, f"_toc.yml lists these more than once: {dupes}"


@pytest.mark.parametrize("page", _params(PAGES))
def test_page_listed_in_toc(page):
    docname = _docname(page)
    listed = {_docname(p) for p in map(_resolve, TOC_FILES) if p is not None}
    in_glob = any(fnmatch.fnmatch(docname, g) for g in TOC_GLOBS)
    assert docname in listed or in_glob, (
        f"{_rel(page)} is not listed in _toc.yml (only_build_toc_files would silently drop it)"
    )


# --------------------------------------------------------------------------
# Clean notebooks
# --------------------------------------------------------------------------


def _read(nb_path: Path):
    return nbformat.read(nb_path, as_version=4)


@pytest.mark.parametrize("nb_path", _params(NOTEBOOKS))
def test_notebook_has_no_outputs(nb_path):
    nb = _read(nb_path)
    dirty = [
        i
        for i, cell in enumerate(nb.cells)
        if cell.cell_type == "code"
        and (cell.get("outputs") or cell.get("execution_count") is not None)
    ]
    assert not dirty, (
        f"{_rel(nb_path)}: code cells {dirty} have outputs or execution counts; "
        "clear them before committing (e.g. jupyter nbconvert --clear-output --inplace)"
    )


# --------------------------------------------------------------------------
# Chapters must assert something
# --------------------------------------------------------------------------


def _python_source(cell_source: str) -> str:
    """Turn IPython cell source (magics, shell escapes) into plain Python."""
    try:
        from IPython.core.inputtransformer2 import TransformerManager
    except ImportError:  # pragma: no cover - IPython ships with ipykernel
        return "\n".join(
            "" if line.lstrip().startswith(("%", "!")) else line
            for line in cell_source.splitlines()
        )
    return TransformerManager().transform_cell(cell_source)


def _dotted(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return f"{base}.{node.attr}" if base else None
    return None


class _AssertFinder(ast.NodeVisitor):
    """Finds ``assert`` statements and calls to numpy.testing.assert_* functions."""

    def __init__(self):
        self.found = False
        self.testing_modules = {"numpy.testing", "np.testing"}  # names bound to numpy.testing
        self.testing_funcs = set()  # names bound to numpy.testing.assert_*

    def visit_Assert(self, node):
        self.found = True

    def visit_Import(self, node):
        for alias in node.names:
            if alias.name == "numpy.testing" and alias.asname:
                self.testing_modules.add(alias.asname)

    def visit_ImportFrom(self, node):
        for alias in node.names:
            bound = alias.asname or alias.name
            if node.module == "numpy" and alias.name == "testing":
                self.testing_modules.add(bound)
            elif node.module == "numpy.testing" and alias.name.startswith("assert_"):
                self.testing_funcs.add(bound)

    def visit_Call(self, node):
        func = node.func
        if isinstance(func, ast.Name) and func.id in self.testing_funcs:
            self.found = True
        elif isinstance(func, ast.Attribute) and func.attr.startswith("assert_"):
            if _dotted(func.value) in self.testing_modules:
                self.found = True
        self.generic_visit(node)


@pytest.mark.parametrize("nb_path", _params(CHAPTER_NOTEBOOKS))
def test_chapter_notebook_asserts_something(nb_path):
    nb = _read(nb_path)
    finder = _AssertFinder()
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        try:
            tree = ast.parse(_python_source(cell.source))
        except SyntaxError as exc:
            pytest.fail(f"{_rel(nb_path)}: code cell {i} is not valid Python: {exc}")
        finder.visit(tree)  # imports are tracked across cells, in order
    assert finder.found, (
        f"{_rel(nb_path)}: no code cell contains an assert statement or a "
        "numpy.testing.assert_* call; chapters must check their claims"
    )


# --------------------------------------------------------------------------
# the reader's level
# --------------------------------------------------------------------------

# Where a chapter first needs mathematics beyond a first calculus course, a folded box explains it.
BACKGROUND = {
    "06_discrete_simulation": "eigenvalue",
    "07_tracking": "phase",
    "09_articulated": "Lagrange",
}


@pytest.mark.parametrize("nb_path", _params(CHAPTER_NOTEBOOKS))
def test_chapter_states_its_prerequisites_at_its_top(nb_path):
    top = nbformat.read(nb_path, as_version=4).cells[0]
    assert top.cell_type == "markdown" and ":::{admonition} Prerequisites" in top.source, (
        f"{_rel(nb_path)}: no Prerequisites box in the first cell"
    )


@pytest.mark.parametrize("stem, topic", BACKGROUND.items())
def test_background_box_folds_where_the_mathematics_is_first_needed(stem, topic):
    cells = nbformat.read(ROOT / "chapters" / f"{stem}.ipynb", as_version=4).cells
    boxes = [
        i
        for i, c in enumerate(cells)
        if c.cell_type == "markdown" and ":::{admonition} Background" in c.source
    ]
    assert boxes, f"{stem}: no Background box"
    box = cells[boxes[0]].source.split(":::{admonition} Background", 1)[1].split("\n:::", 1)[0]
    assert ":class: dropdown" in box, f"{stem}: the Background box does not fold"
    assert topic.lower() in box.lower(), f"{stem}: the Background box does not explain {topic!r}"
    later = [c for c in cells[boxes[0] + 1 :] if c.cell_type == "code"]
    assert later and "assert" in later[0].source, f"{stem}: no check follows the Background box"
