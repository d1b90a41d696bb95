"""The names a notebook's code stands for, as the readers of its cells write them down.

A path is a tuple of steps: an attribute or module name (a string) or a subscript
(:class:`Key`). :func:`dotted_name` writes it as ``pdlib.model.steady_state`` or
``sys.modules['x']``; :func:`described` adds how the cell wrote it. Also here: the code cells of
a notebook and the forbidden names of the catalogue, which both readers
(:mod:`pdlib.exercises.copying`, :mod:`pdlib.exercises.review`) take.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from typing import Iterable

from .. import checks

__all__ = ["MISSING", "Key", "code_cells", "described", "dotted_name", "forbidden_names",
           "literal_value"]


@dataclass(frozen=True)
class Key:
    """A subscript step of a path; ``value`` is ``...`` when the key is not a literal."""

    value: object = ...


#: What :func:`literal_value` and the path readers give for "not known".
MISSING = object()


def dotted_name(path: tuple) -> str:
    """A path as text: ``pdlib.checks.CATALOGUE['x'].reference``, ``[...]`` for unknown keys."""
    return "".join(("[...]" if s.value is ... else f"[{s.value!r}]") if isinstance(s, Key)
                   else f".{s}" for s in path)[1:]


def literal_value(node):
    """The value of a constant node, or :data:`MISSING`."""
    return node.value if isinstance(node, ast.Constant) else MISSING


def described(node, path: tuple) -> str:
    """The dotted name, and how the cell wrote it when that differs: ``"a.b (as x)"``."""
    dotted = dotted_name(path)
    try:
        text = ast.unparse(node)
    except Exception:
        return dotted
    return dotted if text == dotted else f"{dotted} (as {text})"


def code_cells(notebook) -> list[tuple[int, str]]:
    """The code cells of a notebook as (cell index, source) pairs, for the readers of cells.

    Parameters
    ----------
    notebook : nbformat.NotebookNode or dict
        A notebook as read by :func:`nbformat.read`, or its JSON as a dict.

    Returns
    -------
    list of tuple of (int, str)
        The index of each code cell among all cells of the notebook, and its source.

    Examples
    --------
    >>> nb = {"cells": [{"cell_type": "markdown", "source": "# Title"},
    ...                 {"cell_type": "code", "source": ["import numpy as np\\n", "np.pi"]}]}
    >>> code_cells(nb)
    [(1, 'import numpy as np\\nnp.pi')]
    """
    out = []
    for index, cell in enumerate(notebook["cells"]):
        if cell["cell_type"] == "code":
            source = cell["source"]
            out.append((index, source if isinstance(source, str) else "".join(source)))
    return out


def forbidden_names(exercises: Iterable[str] | None = None) -> dict[str, tuple[str, ...]]:
    """The forbidden dotted names of exercises of the catalogue, for the copying check.

    Parameters
    ----------
    exercises : iterable of str, optional
        Names of exercises of :data:`pdlib.checks.CATALOGUE`; all of them by default.

    Returns
    -------
    dict
        Exercise name -> its ``forbidden`` names (empty when it has none).

    Examples
    --------
    >>> "pdlib.model.steady_state" in forbidden_names(["steady_state"])["steady_state"]
    True
    """
    names = checks.CATALOGUE if exercises is None else exercises
    return {name: tuple(getattr(checks.CATALOGUE[name], "forbidden", ())) for name in names}
