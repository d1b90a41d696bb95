"""A notebook cell's source read as Python: IPython's own lines turned into what they run.

Magics, shell and help lines (``%``, ``!``, ``x = !ls``, ``name?``) are not Python. For reading a
cell with :mod:`ast`, each becomes the statement it runs (``%time from x import y`` runs the
import) or ``pass``, at the same indentation, so line numbers stay those of the cell.
"""

from __future__ import annotations

import ast
import re

#: A line that IPython, not Python, reads.
MAGIC = re.compile(r"^(\s*)(?:[%!]|[A-Za-z_][\w.]*(?:\s*,\s*[A-Za-z_][\w.]*)*\s*=\s*[%!]"
                    r"|(?:\?{1,2}[\w.]+|[\w.]+\?{1,2})\s*$)")


def strip_magics(source: str) -> tuple[str, list[tuple[int, str]]]:
    """Replace IPython lines by ``pass`` at the same indentation; also return those lines."""
    lines, magics = source.split("\n"), []
    for number, text in enumerate(lines, start=1):
        match = MAGIC.match(text)
        if match:
            magics.append((number, text))
            lines[number - 1] = match.group(1) + (_magic_statement(text) or "pass")
    return "\n".join(lines), magics


def _magic_statement(text: str) -> str:
    """The Python statement a line magic runs (``%time from x import y`` runs the import), or ''."""
    parts = text.strip().split()
    if not parts or not parts[0].startswith("%") or parts[0].startswith("%%"):
        return ""
    words = parts[1:]
    while words:  # drop the magic's own options (``%timeit -n 1 -r 1 stmt``)
        candidate = " ".join(words)
        try:
            ast.parse(candidate)
            return candidate
        except SyntaxError:
            words = words[1:]
    return ""


def parse_cell(source: str) -> tuple[ast.Module | None, list[tuple[int, str]]]:
    """The cell's tree (None if it does not parse) and the IPython lines left out of it."""
    stripped, magics = strip_magics(source)
    for text in (stripped, source) if magics else (source,):
        try:
            return ast.parse(text), (magics if text is stripped else [])
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            continue
    if source.lstrip().startswith("%%"):  # a cell magic whose body is not Python
        return None, list(enumerate(source.split("\n"), start=1))
    return None, magics
