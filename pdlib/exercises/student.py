"""Student versions of the exercise notebooks, generated from the instructor sources.

A solution region is every line from one ``### BEGIN SOLUTION`` line to the next
``### END SOLUTION`` line (nbgrader's markers, so the sources also work with nbgrader). In the
student version the region, markers included, becomes ``raise NotImplementedError("write your
solution here")`` at the indentation of the ``BEGIN`` marker; everything else in the notebook
stays as it is, except that outputs and execution counts are cleared.
"""

from __future__ import annotations

import copy
from pathlib import Path

import nbformat

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
STUB = 'raise NotImplementedError("write your solution here")'


class MarkerError(ValueError):
    """Unmatched or nested solution markers; the message names the notebook, cell and line."""


def strip_solutions(source: str, where: str = "<source>") -> str:
    """Replace each solution region of one cell's source by the stub.

    Parameters
    ----------
    source : str
        The cell's source.
    where : str
        Notebook and cell, for error messages.

    Raises
    ------
    MarkerError
        A ``BEGIN`` inside a region, an ``END`` outside one, or a region left open.

    Examples
    --------
    >>> print(strip_solutions("def f(x):\\n    ### BEGIN SOLUTION\\n    return 2 * x\\n    ### END SOLUTION"))
    def f(x):
        raise NotImplementedError("write your solution here")
    """
    out, open_line = [], None
    for number, line in enumerate(source.split("\n"), start=1):
        marker = line.strip()
        if marker == BEGIN:
            if open_line is not None:
                raise MarkerError(f"{where}: nested '{BEGIN}' on line {number} (the region opened "
                                  f"on line {open_line} is not closed)")
            open_line = number
            out.append(line[: len(line) - len(line.lstrip())] + STUB)
        elif marker == END:
            if open_line is None:
                raise MarkerError(f"{where}: '{END}' on line {number} without a matching '{BEGIN}'")
            open_line = None
        elif open_line is None:
            out.append(line)
    if open_line is not None:
        raise MarkerError(f"{where}: '{BEGIN}' on line {open_line} is never closed by '{END}'")
    return "\n".join(out)


def student_notebook(nb: nbformat.NotebookNode, name: str = "<notebook>",
                     exercise_notebook: str | None = None) -> nbformat.NotebookNode:
    """The student version of an instructor notebook (a new notebook; the input is not changed).

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The instructor notebook.
    name : str
        Its name, for error messages.
    exercise_notebook : str, optional
        The stem of the instructor notebook's file (``"05_desired_velocity_exercises"``),
        written into the metadata as ``metadata.pdlib.exercise_notebook``: the grader finds a
        submission's exercises by it, whatever the file is renamed to. By default the stem of
        ``name`` (a notebook's path or stem), when a name is given.
    """
    if exercise_notebook is None and name != "<notebook>":
        exercise_notebook = Path(name).stem
    student = copy.deepcopy(nb)
    if exercise_notebook:
        student.metadata.setdefault("pdlib", {})["exercise_notebook"] = exercise_notebook
    for index, cell in enumerate(student.cells):
        where = f"{name}, cell {index}"
        if cell.cell_type == "code":
            cell.source = strip_solutions(cell.source, where)
            cell.outputs = []
            cell.execution_count = None
        elif BEGIN in cell.source or END in cell.source:
            raise MarkerError(f"{where}: solution markers are only allowed in code cells")
    return student


def write_student_versions(source_dir, out_dir) -> list[Path]:
    """Write the student version of every ``.ipynb`` in ``source_dir`` into ``out_dir``.

    All notebooks are converted before any file is written, so a marker error leaves nothing
    half-done. Returns the paths written.
    """
    source_dir, out_dir = Path(source_dir), Path(out_dir)
    if not source_dir.is_dir():
        raise ValueError(f"source directory {source_dir} does not exist")
    converted = []
    for path in sorted(source_dir.glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        converted.append((out_dir / path.name, student_notebook(nb, str(path), path.stem)))
    out_dir.mkdir(parents=True, exist_ok=True)
    for target, nb in converted:
        nbformat.write(nb, target)
    return [target for target, _ in converted]
