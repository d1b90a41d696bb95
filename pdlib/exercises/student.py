"""Student versions of the exercise notebooks, generated from the instructor sources.

A solution region is every line from one ``### BEGIN SOLUTION`` line to the next
``### END SOLUTION`` line (nbgrader's markers, so the sources also work with nbgrader). In the
student version the region, markers included, becomes ``raise NotImplementedError("write your
solution here")`` at the indentation of the ``BEGIN`` marker, and outputs and execution counts
are cleared. A region that holds nothing but assignments of literals to names (the answer of a
checked question, ``answer = "b"``) becomes ``answer = None`` for each name instead, so that its
check says "not attempted".

The student version is a notebook that leaves the site, so its Markdown is made to read on its
own (:func:`plain_markdown`): the sentences of :data:`NO_SOLUTIONS` and :data:`WEBSITE_ONLY` are
removed or rewritten, and the MyST roles ``{doc}``, ``{download}`` and ``{cite}`` become plain
Markdown: a link to the published site when its address is configured (:func:`site_address`);
otherwise a chapter's title (its first heading, in italics), a download's link text, and a
citation's author-year text from the book's bibliography (the key in brackets if it is not there).
The copy staged for the public site itself (``site=True``) keeps its roles, which the site renders,
and loses only the sentences of :data:`NO_SOLUTIONS`.
"""

from __future__ import annotations

import ast
import copy
import functools
import re
import textwrap
from pathlib import Path

import nbformat
import yaml

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
STUB = 'raise NotImplementedError("write your solution here")'

#: Sentences about the reference solutions, which no student version has: (pattern, replacement).
NO_SOLUTIONS = (
    (
        re.compile(
            r"[ \t]*On this page the reference solutions are folded away: click a cell's "
            r"toggle to see one\.[ \t]*\n?"
        ),
        "",
    ),
)

#: Sentences that only make sense on the website: (pattern, replacement) in the notebook itself.
WEBSITE_ONLY = (
    (
        re.compile(
            r"Work in the \{download\}`student version of this notebook(?: <[^>`]*>)?`\s*"
            r"\(or generate it yourself with `[^`]*`\)\."
        ),
        "This is the student version of the notebook: work in it.",
    ),
)

_ROLE = re.compile(r"\{(doc|download|cite(?::[a-z]+)?)\}`([^`]*)`")
_TARGET = re.compile(r"^(.*?)\s*<([^<>]+)>$", re.S)


class MarkerError(ValueError):
    """Unmatched or nested solution markers; the message names the notebook, cell and line."""


def _answer_stub(region: list[str], stub: str) -> list[str]:
    """``name = None`` per line of a region of only ``name = <literal>`` lines, else ``[stub]``.

    Comments and blank lines in the region are dropped; the ``None`` lines take the indentation
    of ``stub`` (that of the ``BEGIN`` marker).
    """
    indent = stub[: len(stub) - len(stub.lstrip())]
    try:
        tree = ast.parse(textwrap.dedent("\n".join(region)))
    except (SyntaxError, ValueError, MemoryError, RecursionError):
        return [stub]
    names = []
    for node in tree.body:
        if not (
            isinstance(node, ast.Assign)
            and len(node.targets) == 1
            and isinstance(node.targets[0], ast.Name)
        ):
            return [stub]
        try:
            ast.literal_eval(node.value)
        except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
            return [stub]
        names.append(node.targets[0].id)
    return [f"{indent}{name} = None" for name in names] or [stub]


def strip_solutions(source: str, where: str = "<source>") -> str:
    """Replace each solution region of one cell's source by the stub (or its answers by None).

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
    >>> src = "def f(x):\\n    ### BEGIN SOLUTION\\n    return 2 * x\\n    ### END SOLUTION"
    >>> print(strip_solutions(src))
    def f(x):
        raise NotImplementedError("write your solution here")
    >>> src = '### BEGIN SOLUTION\\nanswer = "b"\\n### END SOLUTION\\n'
    >>> print(strip_solutions(src + 'pdlib.checks.choice("answer", answer)'))
    answer = None
    pdlib.checks.choice("answer", answer)
    """
    out, open_line, region = [], None, []
    for number, line in enumerate(source.split("\n"), start=1):
        marker = line.strip()
        if marker == BEGIN:
            if open_line is not None:
                raise MarkerError(
                    f"{where}: nested '{BEGIN}' on line {number} (the region opened "
                    f"on line {open_line} is not closed)"
                )
            open_line, region = number, []
            out.append(line[: len(line) - len(line.lstrip())] + STUB)
        elif marker == END:
            if open_line is None:
                raise MarkerError(f"{where}: '{END}' on line {number} without a matching '{BEGIN}'")
            open_line = None
            out[-1:] = _answer_stub(region, out[-1])
        elif open_line is None:
            out.append(line)
        else:
            region.append(line)
    if open_line is not None:
        raise MarkerError(f"{where}: '{BEGIN}' on line {open_line} is never closed by '{END}'")
    return "\n".join(out)


def _book_root(folder: Path | None) -> Path | None:
    """The nearest folder at or above ``folder`` that holds the book's ``_config.yml``."""
    if folder is None:
        return None
    folder = folder.resolve()
    return next((p for p in (folder, *folder.parents) if (p / "_config.yml").is_file()), None)


@functools.lru_cache(maxsize=8)
def _config(root: Path) -> dict:
    try:
        config = yaml.safe_load((root / "_config.yml").read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return {}
    return config if isinstance(config, dict) else {}


def site_address(root) -> str:
    """The published site's address configured for the book at ``root``, or ``''``.

    Read from ``_config.yml``: ``publish.site_url`` or ``pdlib.site_url`` if either is set,
    else ``html.baseurl``. Without a trailing slash.
    """
    config = _config(Path(root).resolve()) if root is not None else {}
    for section, key in (("publish", "site_url"), ("pdlib", "site_url"), ("html", "baseurl")):
        value = (
            (config.get(section) or {}).get(key) if isinstance(config.get(section), dict) else None
        )
        if isinstance(value, str) and value.strip():
            return value.strip().rstrip("/")
    return ""


@functools.lru_cache(maxsize=64)
def _title(path: Path) -> str:
    """The first Markdown heading of a notebook or Markdown file, or ``''``."""
    try:
        if path.suffix == ".ipynb":
            texts = [
                c.source
                for c in nbformat.read(path, as_version=4).cells
                if c.cell_type == "markdown"
            ]
        else:
            texts = [path.read_text(encoding="utf-8")]
    except (OSError, ValueError):
        return ""
    for text in texts:
        for line in text.split("\n"):
            if re.match(r"#{1,6}\s", line):
                return line.lstrip("#").strip()
    return ""


def _document(target: str, folder: Path | None, root: Path | None) -> Path | None:
    """The source file of a ``{doc}`` target, relative to ``folder`` (or the root for ``/x``)."""
    base = root if target.startswith("/") else folder
    if base is None:
        return None
    stem = (base / target.lstrip("/")).resolve()
    return next(
        (
            stem.with_name(stem.name + s)
            for s in ("", ".ipynb", ".md")
            if stem.with_name(stem.name + s).is_file()
        ),
        None,
    )


def _address(path: Path, root: Path, base: str, page: bool) -> str:
    try:
        rel = path.relative_to(root.resolve()).as_posix()
    except ValueError:
        return ""
    return f"{base}/{rel.rsplit('.', 1)[0] + '.html' if page else rel}"


def _authors(field: str) -> str:
    names = [
        n.strip()
        for n in re.split(r"\s+and\s+", field.replace("{", "").replace("}", ""))
        if n.strip()
    ]
    last = [n.split(",")[0].strip() if "," in n else n.split()[-1] for n in names]
    if len(last) > 2:
        return f"{last[0]} et al."
    return " and ".join(last)


def _field(body: str, name: str) -> str:
    """The value of ``name = {...}`` (braces may nest), ``name = "..."`` or ``name = 1999``."""
    match = re.search(rf"\b{name}\s*=\s*([{{\"])", body, re.I)
    if not match:
        bare = re.search(rf"\b{name}\s*=\s*([^,}}\s]+)", body, re.I)
        return bare.group(1) if bare else ""
    start, depth = match.end(), 1
    if match.group(1) == '"':
        end = body.find('"', start)
        return body[start:end] if end >= 0 else ""
    for i in range(start, len(body)):
        depth += {"{": 1, "}": -1}.get(body[i], 0)
        if depth == 0:
            return body[start:i]
    return ""


@functools.lru_cache(maxsize=8)
def _bibliography(root: Path) -> dict:
    """Author-year text by citation key, from the book's BibTeX files (read minimally)."""
    files = _config(root).get("bibtex_bibfiles") or ["references.bib"]
    out = {}
    for name in files if isinstance(files, list) else [files]:
        try:
            text = (root / str(name)).read_text(encoding="utf-8")
        except OSError:
            continue
        for entry in re.split(r"(?m)^\s*@", text)[1:]:
            key = re.match(r"\w+\s*[{(]\s*([^,\s]+)\s*,", entry)
            if key:
                year = re.sub(r"\D", "", _field(entry, "year"))
                out[key.group(1)] = (_authors(_field(entry, "author")), year)
    return out


def _citation(role: str, keys: str, root: Path | None) -> str:
    bib = _bibliography(root) if root is not None else {}
    found = [bib.get(k.strip()) for k in keys.split(",") if k.strip()]
    if not found or not all(found):
        return "[" + ", ".join(k.strip() for k in keys.split(",")) + "]"
    if role == "cite:t":
        return "; ".join(f"{a} ({y})" for a, y in found)
    return "(" + "; ".join(f"{a}, {y}" for a, y in found) + ")"


def plain_markdown(text: str, folder=None, site_url: str | None = None) -> str:
    """``text`` as plain Markdown for a notebook read away from the site.

    Parameters
    ----------
    text : str
        A Markdown cell's source.
    folder : path-like, optional
        The folder of the notebook the cell is in: ``{doc}`` targets are relative to it, and the
        book (its ``_config.yml``, bibliography and chapters) is found above it.
    site_url : str, optional
        The published site's address for the links; by default :func:`site_address`.

    Examples
    --------
    >>> plain_markdown("See {doc}`the chapter <../chapters/none>` and {cite}`nokey`.")
    'See the chapter and [nokey].'
    """
    folder = Path(folder).resolve() if folder is not None else None
    root = _book_root(folder)
    base = (
        site_url.strip().rstrip("/")
        if site_url is not None
        else (site_address(root) if root is not None else "")
    )
    for pattern, replacement in NO_SOLUTIONS + WEBSITE_ONLY:
        text = pattern.sub(replacement, text)

    def role(match: re.Match) -> str:
        name, content = match.group(1), match.group(2).strip()
        if name.startswith("cite"):
            return _citation(name, content, root)
        parts = _TARGET.match(content)
        label, target = (parts.group(1).strip(), parts.group(2).strip()) if parts else ("", content)
        path = _document(target, folder, root)
        url = _address(path, root, base, name == "doc") if path and root and base else ""
        if name == "doc":
            title = _title(path) if path else ""
            label = label or title or Path(target).name
            return f"[{label}]({url})" if url else (f"*{title}*" if title else label)
        label = label or Path(target).name
        return f"[{label}]({url})" if url else label

    return _ROLE.sub(role, text)


def _source_folder(name: str, source_dir) -> Path | None:
    """The folder of the instructor notebook: given, or from its name, or the book's exercises."""
    if source_dir is not None:
        return Path(source_dir)
    path = Path(name)
    if path.is_file() or (path.parent != Path(".") and path.parent.is_dir()):
        return path.parent
    exercises = Path(__file__).resolve().parents[2] / "exercises"
    return exercises if (exercises / f"{path.stem}.ipynb").is_file() else None


def student_notebook(
    nb: nbformat.NotebookNode,
    name: str = "<notebook>",
    exercise_notebook: str | None = None,
    *,
    source_dir=None,
    site: bool = False,
    site_url: str | None = None,
) -> nbformat.NotebookNode:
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
    source_dir : path-like, optional
        The folder of the instructor notebook, against which its ``{doc}`` links resolve. By
        default the folder of ``name`` when it is a path, else the book's ``exercises/`` when
        it holds a notebook of that stem.
    site : bool, optional
        For the public site's own pages: keep the MyST roles and the site's sentences (only
        the sentences about reference solutions go).
    site_url : str, optional
        The published site's address, for the links the Markdown's roles become (by default
        the one the book's ``_config.yml`` gives, see :func:`site_address`).
    """
    if exercise_notebook is None and name != "<notebook>":
        exercise_notebook = Path(name).stem
    student = copy.deepcopy(nb)
    if exercise_notebook:
        student.metadata.setdefault("pdlib", {})["exercise_notebook"] = exercise_notebook
    folder = None if site else _source_folder(name, source_dir)
    for index, cell in enumerate(student.cells):
        where = f"{name}, cell {index}"
        if cell.cell_type == "code":
            cell.source = strip_solutions(cell.source, where)
            cell.outputs = []
            cell.execution_count = None
        elif BEGIN in cell.source or END in cell.source:
            raise MarkerError(f"{where}: solution markers are only allowed in code cells")
        elif cell.cell_type == "markdown":
            text = cell.source
            if site:
                for pattern, replacement in NO_SOLUTIONS:
                    text = pattern.sub(replacement, text)
            else:
                text = plain_markdown(text, folder, site_url)
            cell.source = text.rstrip() if text != cell.source else text
    return student


def write_student_versions(
    source_dir, out_dir, *, site: bool = False, first_cell=None, site_url: str | None = None
) -> list[Path]:
    """Write the student version of every ``.ipynb`` in ``source_dir`` into ``out_dir``.

    All notebooks are converted before any file is written, so a marker error leaves nothing
    half-done. Returns the paths written. ``site=True`` writes the public site's pages and
    ``site_url`` sets the site's address (see :func:`student_notebook`). ``first_cell``, a code
    cell, is put first into every notebook (the published course's install cell,
    :func:`pdlib.exercises.publish.install_cell`).
    """
    source_dir, out_dir = Path(source_dir), Path(out_dir)
    if not source_dir.is_dir():
        raise ValueError(f"source directory {source_dir} does not exist")
    converted = []
    for path in sorted(source_dir.glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        student = student_notebook(
            nb, str(path), path.stem, source_dir=source_dir, site=site, site_url=site_url
        )
        if first_cell is not None:
            student.cells.insert(0, copy.deepcopy(first_cell))
        converted.append((out_dir / path.name, student))
    out_dir.mkdir(parents=True, exist_ok=True)
    for target, nb in converted:
        nbformat.write(nb, target)
    return [target for target, _ in converted]
