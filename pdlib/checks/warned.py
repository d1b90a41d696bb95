"""Warnings raised by a student's code during a check, summed up in one line.

A function that overflows on every case would otherwise flood the notebook with as many
RuntimeWarnings as cases; :func:`warnings_line` turns them into one line that names their
kinds and messages and where the first one was raised, the notebook cell named as the student
sees it (:func:`pdlib.checks.cells.cell_name`).
"""

from __future__ import annotations

import linecache
import os
import sys
import warnings
from pathlib import Path

from .cells import cell_name, cell_of_line, cell_source

_PDLIB = str(Path(__file__).resolve().parents[1])
_LIBRARY = tuple({os.path.realpath(p) for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)})


def warnings_line(caught: list[warnings.WarningMessage]) -> str:
    """The warnings raised during a check as one line, or ``''`` when there were none.

    Grouped by category, with their distinct messages and where the first one was raised
    (the cell as the student sees it, when the line is in a notebook cell).

    Examples
    --------
    >>> import warnings
    >>> import numpy as np
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     for _ in range(3):
    ...         _ = np.exp(np.array([1000.0]))
    >>> warnings_line(caught).split(", first at")[0]
    '3 RuntimeWarnings: overflow encountered in exp'
    """
    if not caught:
        return ""
    counts: dict[str, int] = {}
    texts: dict[str, list[str]] = {}
    for w in caught:
        kind = w.category.__name__
        counts[kind] = counts.get(kind, 0) + 1
        text = str(w.message).splitlines()[0][:80] if str(w.message) else ""
        if text and text not in texts.setdefault(kind, []):
            texts[kind].append(text)
    parts = []
    for kind, n in counts.items():
        shown = texts.get(kind, [])
        more = f" (and {len(shown) - 2} more)" if len(shown) > 2 else ""
        parts.append(
            f"{n} {kind}{'s' if n > 1 else ''}"
            + (f": {' / '.join(shown[:2])}{more}" if shown else "")
        )
    where = _located(caught[0])
    return "; ".join(parts) + (f", first at {where}" if where else "")


def _located(w: warnings.WarningMessage) -> str:
    """Where a warning was raised, ``'In [4] (...), line 5'``, or '' inside a library."""
    filename, lineno = str(w.filename), int(w.lineno or 0)
    path = os.path.realpath(filename)
    if not lineno or path.startswith(_PDLIB) or path.startswith(_LIBRARY):
        return ""
    code = linecache.getline(filename, lineno)
    count = cell_of_line(lineno, code)
    if count:
        return f"{cell_name(count, cell_source(count))}, line {lineno}: {code.strip()}"
    return f"{filename}, line {lineno}: {code.strip()}"
