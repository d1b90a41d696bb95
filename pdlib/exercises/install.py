"""The install cell that every published notebook starts with.

It installs pdlib from the course's wheel where ``import pdlib`` fails (Colab, Binder) and does
nothing elsewhere. :mod:`pdlib.exercises.publish` puts it in the published notebooks; the grader
(:mod:`pdlib.exercises.review`) recognises it, exactly as written here, as the honest cell that
uses ``importlib``, ``subprocess`` and ``sys.modules``.
"""

from __future__ import annotations

import copy
import re

import nbformat

#: First line of the install cell: what it does, in one line (and how it is recognised).
INSTALL_LINE = ("# Installs pdlib from the course's wheel where it is missing (Colab, Binder); "
                "elsewhere does nothing.")
INSTALL_CELL_ID = "install-pdlib"

_INSTALL_BODY = '''\
try:
    import pdlib
except ImportError:
    import importlib, importlib.metadata, subprocess, sys

    def _versions():
        return {(d.metadata["Name"] or "").lower().replace("-", "_"): d.version
                for d in importlib.metadata.distributions()}

    _wheel = WHEEL_URL
    _before = _versions()
    subprocess.check_call([sys.executable, "-m", "pip", "install", "--quiet", _wheel])
    importlib.invalidate_caches()
    _loaded = sorted(n for n, v in _versions().items() if n in _before and _before[n] != v
                     and n in sys.modules)
    if _loaded:
        raise SystemExit("pdlib is installed, and pip upgraded " + ", ".join(_loaded)
                         + ", which this runtime had already loaded: restart the runtime "
                         "(Colab: Runtime > Restart session; Jupyter: Kernel > Restart), "
                         "then run the notebook again.")
    import pdlib
    print("Installed pdlib " + importlib.metadata.version("pdlib") + "; no restart needed.")
'''


def install_cell(url: str) -> nbformat.NotebookNode:
    """The first cell of a published notebook: installs pdlib from ``url`` where it is missing.

    Where pdlib imports, the cell does nothing (no pip call). Otherwise it installs the wheel,
    which also upgrades numpy, scipy, ... to the minimum versions pdlib declares; if pip
    upgraded a package this runtime had already imported, it stops and asks for a restart.
    Tagged ``remove-cell``, so a site built from the notebook does not show it.

    Examples
    --------
    >>> cell = install_cell("https://example.org/pdlib-1.0-py3-none-any.whl")
    >>> cell.source.splitlines()[0] == INSTALL_LINE, cell.metadata["tags"]
    (True, ['remove-cell'])
    """
    if not isinstance(url, str) or not re.match(r"^(https?|file)://\S+\.whl$", url):
        raise ValueError(
            f"url must be an http(s):// or file:// address of a .whl file, got {url!r}"
        )
    body = _INSTALL_BODY.replace("WHEEL_URL", repr(url)).rstrip("\n")
    cell = nbformat.v4.new_code_cell(INSTALL_LINE + "\n" + body)
    cell.id = INSTALL_CELL_ID
    cell.metadata["tags"] = ["remove-cell"]
    return cell


def with_install_cell(nb: nbformat.NotebookNode, url: str) -> nbformat.NotebookNode:
    """A copy of ``nb`` whose first cell is :func:`install_cell` (replacing an earlier one)."""
    out = copy.deepcopy(nb)
    out.cells = [install_cell(url)] + [c for c in out.cells if not is_install_cell(c)]
    return out


def is_install_cell(cell) -> bool:
    """Whether ``cell`` is an install cell of :func:`install_cell`."""
    source = "".join(cell.get("source", ""))
    return cell.get("cell_type") == "code" and source.startswith(INSTALL_LINE)
