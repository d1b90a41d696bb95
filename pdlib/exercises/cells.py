"""A notebook cell's source read as IPython runs it, for :mod:`ast`.

IPython does not hand a cell to Python as it is written: its input transformer
(:class:`IPython.core.inputtransformer2.TransformerManager`) first turns magics, shell escapes,
help requests and autocall escapes (``%run x``, ``!ls``, ``x?``, ``/len "x"``) into the Python they
run, most of them a call of ``get_ipython()``. :func:`read_cell` applies that same transformer,
parses the result and gives every node the line of the cell as the student wrote it. The code that
``%time``, ``%timeit`` and their cell forms run is given to IPython as a string: it is parsed too
(:attr:`Cell.embedded`), so that it is read like the rest of the cell.

What the transformer cannot know is left to the reader of the tree: a one-line cell that IPython's
prefilter runs as a magic without its ``%`` (automagic, :data:`AUTOMAGIC`), and everything a cell
does to IPython itself at run time.
"""

from __future__ import annotations

import ast
import builtins
import difflib
import keyword
import re
import threading
from dataclasses import dataclass, field

from IPython.core.inputtransformer2 import TransformerManager
from IPython.core.splitinput import LineInfo

__all__ = ["AUTOMAGIC", "Cell", "automagic_name", "magic_call", "read_cell"]

#: Names IPython runs as a magic or an alias when a one-line cell starts with one (automagic).
AUTOMAGIC = frozenset("""
alias alias_magic autoawait autocall automagic autosave bookmark capture cd clear code_wrap colors
conda config connect_info debug dhist dirs doctest_mode edit env gui history html javascript js
killbgscripts latex less load load_ext loadpy logoff logon logstart logstate logstop lsmagic macro
magic mamba man markdown matplotlib micromamba more notebook page pastebin pdb pdef pdoc pfile
pinfo pinfo2 pip popd pprint precision prun psearch psource pushd pwd pycat pylab qtconsole
quickref recall rehashx reload_ext rep rerun reset reset_selective run save sc script set_env
subshell svg sx system tb time timeit unalias unload_ext uv who who_ls whos writefile xdel xmode
mkdir rmdir mv rm cp cat ls ll lf lk ldir lx bash sh perl python python2 python3 ruby pypy
exit quit
""".split())

#: Magics whose code is read here rather than sent to review: they time the code they run.
TIMING = ("time", "timeit")
#: Lines of one cell given to IPython's transformer at most (it takes about 0.1 ms a line);
#: valid Python without prompts needs no transformer, whatever its length.
TRANSFORM_LINES = 5_000
#: Starts of lines that IPython's prompt strippers remove although the rest may parse.
_PROMPT = re.compile(r"^[ \t]*(?:In \[\d*\]: |\.\.\.: |>>>(?: |$))", re.M)

_TRANSFORMER = TransformerManager()
#: One cell read at a time: CPython 3.11 counts the depth of the syntax trees it turns into Python
#: objects in state that threads share, so two graders' threads parsing at once could fail
#: ("SystemError: AST constructor recursion depth mismatch").
_PARSING = threading.RLock()
_BUILTIN_NAMES = frozenset(dir(builtins))


@dataclass
class Cell:
    """One code cell as IPython runs it.

    Attributes
    ----------
    source : str
        The cell as written.
    python : str
        The cell after IPython's input transformer: what the kernel compiles.
    tree : ast.Module or None
        ``python`` parsed, every node's line that of ``source``; None when it does not parse.
    error : str
        Why the cell could not be read (``""`` when it could).
    embedded : dict
        ``id`` of a ``get_ipython().run_line_magic`` / ``run_cell_magic`` call of ``%time`` or
        ``%timeit`` in ``tree`` -> the trees of the code it times (lines those of ``source``),
        or the reason it could not be read, as a string; of ``%matplotlib`` with a backend
        named by one plain word -> ``[]``. Only calls the transformer wrote (their line starts
        with ``%``) are there.
    error_line : int
        The line ``error`` is about.
    """

    source: str
    python: str = ""
    tree: ast.Module | None = None
    error: str = ""
    embedded: dict = field(default_factory=dict)
    error_line: int = 1

    @property
    def single_line(self) -> bool:
        """Whether IPython's prefilter (automagic, autocall of ``exit``) applies to the cell."""
        return len(self.python.splitlines()) == 1


def _line_map(source: str, python: str) -> list[int]:
    """For each line of ``python`` (from 1), the line of ``source`` it came from."""
    raw, new = source.split("\n"), python.split("\n")
    offset = next((i for i, line in enumerate(raw) if line.strip()), 0)  # leading blank lines
    a, b = [s.strip() for s in raw[offset:]], [s.strip() for s in new]
    while a and not a[-1]:
        a.pop()
    while b and not b[-1]:
        b.pop()
    # the transformer changes a few lines in place: match the same start and end first
    n, start, end = min(len(a), len(b)), 0, 0
    while start < n and a[start] == b[start]:
        start += 1
    while end < n - start and a[-1 - end] == b[-1 - end]:
        end += 1
    lines = [offset + 1] * (len(new) + 1)
    for j in range(len(b)):
        if j < start:
            lines[j + 1] = offset + 1 + j
        elif j >= len(b) - end:
            lines[j + 1] = offset + 1 + len(a) - (len(b) - j)
    middle_a, middle_b = a[start:len(a) - end], b[start:len(b) - end]
    if len(middle_a) == len(middle_b):
        pairs = [(start + k, start + k) for k in range(len(middle_b))]
    else:
        matcher = difflib.SequenceMatcher(None, middle_a, middle_b)
        pairs = [(start + min(i1 + (j - j1), max(i1, i2 - 1)), start + j)
                 for _, i1, i2, j1, j2 in matcher.get_opcodes() for j in range(j1, j2)]
    for i, j in pairs:
        lines[j + 1] = offset + 1 + i
    return lines


def _renumber(tree: ast.AST, lines) -> None:
    """Set every node's line to ``lines(line)``."""
    for node in ast.walk(tree):
        for attr in ("lineno", "end_lineno"):
            value = getattr(node, attr, None)
            if isinstance(value, int):
                setattr(node, attr, lines(value))


def magic_call(node) -> tuple[str, str, list[str]] | None:
    """``(kind, magic, arguments)`` of a call the input transformer writes for a magic, or None.

    ``kind`` is ``"line"`` for ``get_ipython().run_line_magic("name", "args")`` and ``"cell"`` for
    ``get_ipython().run_cell_magic("name", "args", "body")``; only calls whose arguments are all
    literal strings count.
    """
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
            and node.func.attr in ("run_line_magic", "run_cell_magic") and not node.keywords):
        return None
    owner = node.func.value
    if not (isinstance(owner, ast.Call) and isinstance(owner.func, ast.Name)
            and owner.func.id == "get_ipython" and not owner.args and not owner.keywords):
        return None
    args = [a.value if isinstance(a, ast.Constant) and isinstance(a.value, str) else None
            for a in node.args]
    kind = "line" if node.func.attr == "run_line_magic" else "cell"
    if None in args or len(args) != (2 if kind == "line" else 3):
        return None
    return kind, args[0], args[1:]


def _statement(text: str) -> ast.Module | None:
    """``text`` parsed after its leading options (``-n 1 -r 1 -q``); None if it is not Python."""
    words = text.strip().split(" ")
    while words and words[0].startswith("-"):
        option = words.pop(0)
        if option in ("-n", "-r", "-p") and words:
            words.pop(0)
    try:
        return ast.parse(" ".join(words))
    except (SyntaxError, ValueError):
        return None


def _timed_code(kind: str, magic: str, args: list[str], line: int) -> list[ast.Module] | str:
    """The trees of the code ``%time``/``%timeit`` run, at the cell's ``line``, or why not."""
    head = args[0]
    trees = []
    if kind == "line" or head.strip():
        tree = _statement(head)
        if tree is None:
            return f"the code %{magic} runs ({head.strip()[:60]!r}) is not Python"
        _renumber(tree, lambda _, at=line: at)
        trees.append(tree)
    if kind == "cell":
        try:
            body = ast.parse(args[1])
        except (SyntaxError, ValueError) as exc:
            return f"the body of %%{magic} is not Python ({type(exc).__name__})"
        _renumber(body, lambda n, at=line: at + n)
        trees.append(body)
    return trees


def _plain_python(source: str) -> ast.Module | None:
    """The tree of a cell that IPython runs as it is written, or None.

    Every construct IPython's transformer rewrites (``%``, ``!``, ``?`` and autocall lines,
    ``%%`` cells, an indented first line) is a syntax error in Python, except the prompts it
    strips (``In [1]: x`` is an annotated assignment): a cell that parses and shows no prompt is
    left as it is (blank lines before it aside, which change no line of the tree).
    """
    if _PROMPT.search(source):
        return None
    try:
        return ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None


def read_cell(source: str) -> Cell:
    """The cell as IPython runs it (see :class:`Cell`).

    Examples
    --------
    >>> cell = read_cell('/len "x"\\nfrom pdlib.model import steady_state as s')
    >>> cell.python.splitlines()[0], cell.tree.body[1].lineno
    ('len("x")', 2)
    >>> read_cell("def broken(:\\n    pass").error
    'SyntaxError: invalid syntax (line 1)'
    """
    with _PARSING:
        return _read_cell(source)


def _read_cell(source: str) -> Cell:
    cell = Cell(source)
    try:
        tree = _plain_python(source)
        if tree is not None:
            cell.python = source
            cell.tree = tree
            return cell
        if source.count("\n") >= TRANSFORM_LINES:
            cell.error = (f"a cell of {source.count(chr(10)) + 1} lines that is not plain Python "
                          f"(more than {TRANSFORM_LINES} lines are not transformed)")
            return cell
        cell.python = _TRANSFORMER.transform_cell(source)
        tree = ast.parse(cell.python)
    except SyntaxError as exc:
        if cell.python and exc.lineno and exc.lineno <= len(cell.python.split("\n")):
            cell.error_line = _line_map(source, cell.python)[exc.lineno]
        cell.error = f"SyntaxError: {exc.msg} (line {cell.error_line})"
        return cell
    except (ValueError, RecursionError, MemoryError, IndexError, TypeError) as exc:
        cell.error = f"{type(exc).__name__}: {str(exc)[:200]}"
        return cell
    lines = _line_map(source, cell.python)
    _renumber(tree, lambda n: lines[min(n, len(lines) - 1)])
    raw = source.split("\n")
    for node in ast.walk(tree):
        found = magic_call(node)
        if not found:
            continue
        line = getattr(node, "lineno", 1)
        if not (raw[line - 1].lstrip() if line <= len(raw) else "").startswith("%"):
            continue  # written as a call of get_ipython(), not by the transformer
        if found[1] in TIMING:
            cell.embedded[id(node)] = _timed_code(found[0], found[1], found[2], line)
        elif found[:2] == ("line", "matplotlib") and re.fullmatch(r"[\w-]*", found[2][0].strip()):
            cell.embedded[id(node)] = []
    cell.tree = tree
    return cell


def automagic_name(cell: Cell, bound) -> str:
    """The magic (or ``exit``/``quit``) a one-line cell runs without its ``%``, or ``""``.

    IPython's prefilter runs a one-line cell that starts with a magic's name as that magic,
    unless the name is a keyword, a builtin, or bound in the notebook's namespace (``bound``),
    or the line assigns to it.
    """
    if not cell.single_line:
        return ""
    info = LineInfo(cell.python.rstrip("\n"))
    head = info.ifun.split(".", 1)[0]
    if head not in AUTOMAGIC or info.the_rest[:1] in ("=", ","):
        return ""
    if keyword.iskeyword(head) or (head in _BUILTIN_NAMES and head not in ("exit", "quit")):
        return ""
    return "" if head in bound else head
