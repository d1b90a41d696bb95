"""A notebook cell named as the student sees it: its ``In [n]`` prompt and its first line.

A cell's position in the notebook file ("cell 9") is not what a student sees; the prompt
``In [4]`` beside the cell and its first line are. :func:`cell_name` gives that name from the
cell's execution count and source, for the checks' messages in the notebook and for the
grader's reports alike; :func:`cell_source` reads a cell's source back from the running
kernel's history, where there is one.

Examples
--------
>>> cell_name(4, "def steady_state(m, k, b, x_d, v_d):\\n    return x_d")
'In [4] (def steady_state(m, k, b, x_d, v_d):)'
>>> cell_name(None, "import pdlib.checks")
'In [ ] (import pdlib.checks)'
"""

from __future__ import annotations

from ..protocol import cell_of_line

__all__ = ["FIRST_LINE_CHARS", "cell_name", "cell_of_line", "cell_source"]

#: Longest first line shown in a cell's name; a longer one is cut with "...".
FIRST_LINE_CHARS = 60


def cell_name(execution_count: int | None, source: str = "") -> str:
    """The name of a code cell as the student sees it: ``In [n]`` and the cell's first line.

    Parameters
    ----------
    execution_count : int or None
        The number IPython shows in the cell's prompt; ``None`` or 0 for a cell not run yet
        (shown ``In [ ]``, as Jupyter does).
    source : str, optional
        The cell's source; its first line that is not blank is shown after the prompt, cut to
        :data:`FIRST_LINE_CHARS` characters.

    Returns
    -------
    str
        For example ``'In [4] (def steady_state(m, k, b, x_d, v_d):)'``, or ``'In [4]'`` when
        the source is empty.

    Raises
    ------
    TypeError
        If ``execution_count`` is not an int or None, or ``source`` not a str.
    ValueError
        If ``execution_count`` is negative.

    Examples
    --------
    >>> cell_name(12, "\\n\\n# the lag\\nL = 2")
    'In [12] (# the lag)'
    >>> cell_name(3, "x = " + "1 + " * 30 + "1").endswith(" ...)")
    True
    >>> cell_name(7)
    'In [7]'
    """
    if execution_count is not None and (type(execution_count) is not int):
        raise TypeError(
            f"execution_count must be an int or None, not {type(execution_count).__name__}"
        )
    if execution_count is not None and execution_count < 0:
        raise ValueError(
            f"execution_count must be >= 0 (a cell's prompt number), got {execution_count}"
        )
    if not isinstance(source, str):
        raise TypeError(f"source must be a str (the cell's source), not {type(source).__name__}")
    prompt = f"In [{execution_count}]" if execution_count else "In [ ]"
    first = next((line.strip() for line in source.splitlines() if line.strip()), "")
    if not first:
        return prompt
    if len(first) > FIRST_LINE_CHARS:
        first = first[: FIRST_LINE_CHARS - 3].rstrip() + " ..."
    return f"{prompt} ({first})"


def cell_source(execution_count: int) -> str:
    """The source of the cell run as ``In [execution_count]`` in this kernel, or ``''``.

    Outside IPython, or for a number the history does not hold, the source is unknown: ``''``.
    """
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython is installed with the book
        return ""
    shell = get_ipython()
    if shell is None or not execution_count:
        return ""
    history = shell.history_manager.input_hist_raw
    return history[execution_count] if 0 < execution_count < len(history) else ""
