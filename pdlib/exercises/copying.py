"""Find copying in a submitted notebook: an exercise's reference used instead of a solution.

A student can pass a check without solving anything by calling the pdlib function the check
compares with. :func:`find_copying` reads a notebook's code cells with :mod:`ast` in the
grader's own process (nothing of the submission runs) and returns a :class:`Flag` for each of

- a name an exercise forbids (its ``forbidden`` dotted names, see :mod:`pdlib.checks`) under
  any import path or alias. Every pdlib name met is resolved here, by importing and walking
  attributes, and compared as an object with the forbidden ones, so re-exports count
  (``pdlib.steady_state is pdlib.model.steady_state``); a name that does not resolve is
  compared as a string. Simple assignments, ``getattr`` and ``vars``, ``sys.modules``,
  ``importlib.import_module`` and ``__import__`` with literal names are followed; names built
  at run time and ``exec`` of strings are not (they are sent to review);
- a reference to the course's sources: a string naming an exercise notebook, ``__file__`` and
  the like of a pdlib module, ``inspect.getsource`` and its relatives on a pdlib object;
- a change to pdlib, to :mod:`pdlib.checks` in particular (assignment, deletion, ``setattr``,
  mutating method, ``mock.patch``), or a read of a check's ``reference``, ``mistakes`` or
  ``cases``. Calling a check (``pdlib.checks.steady_state(steady_state)``) is never flagged.

Cells are read as IPython runs them (:func:`pdlib.exercises.cells.read_cell`). The same walk
finds what sends a notebook to review (:mod:`pdlib.exercises.review`): :func:`examine` gives
both, :func:`find_copying` and :func:`find_review` one each. Every reason starts with the cell
as the student sees it, ``In [n] (first line)``, and the line.
"""

from __future__ import annotations

import ast
import contextlib
import importlib
import importlib.util
import re
from dataclasses import dataclass
from types import MappingProxyType, ModuleType, SimpleNamespace
from typing import Iterable, Sequence

from .. import checks
from . import review
from .cells import Cell, automagic_name, read_cell
from .names import MISSING, Key, code_cells, described, dotted_name, forbidden_names, literal_value
from .review import Concern

__all__ = ["Concern", "Flag", "code_cells", "examine", "find_copying", "find_review",
           "forbidden_names"]


@dataclass(frozen=True)
class Flag:
    """One sign of copying in a notebook.

    Attributes
    ----------
    exercise : str or None
        The exercise whose forbidden name is used, or None when the sign applies to every
        exercise of the notebook (the course's sources read, pdlib or its checks changed).
    reason : str
        One plain sentence that starts with the cell as the student sees it and the line, e.g.
        ``"In [4] (def steady_state(m, k, b, x_d, v_d):), line 3 calls pdlib.model.steady_state
        (as s), the reference of steady_state"``.
    cell : int
        Index of the cell in the notebook (see :func:`find_copying`).
    line : int
        Line in the cell, counted from 1.
    """

    exercise: str | None
    reason: str
    cell: int
    line: int


#: Attributes that locate the files of a module or function.
_FILE_ATTRS = {"__file__", "__path__", "__spec__", "__loader__", "__cached__", "co_filename"}
#: Attributes of an exercise that give its answers away.
_CHECK_DATA = ("reference", "mistakes", "cases")
#: Functions of :mod:`inspect` that read source files.
_INSPECT = {"getsource", "getsourcefile", "getsourcelines", "getfile", "findsource", "getcomments"}
_BUILTINS = {"getattr", "setattr", "delattr", "vars", "__import__", "object", *review.BUILTINS}
#: Names of the kernel's shell and of the namespace's internals, reviewed wherever they appear.
_SHELL_NAMES = {"get_ipython", "__builtins__", "__loader__", "__spec__"}
#: Methods and functions that change a container or an object in place.
_MUTATORS = {"update", "pop", "popitem", "clear", "setdefault", "__setitem__", "__delitem__",
             "append", "extend", "insert", "remove"}
_SETTERS = {"setattr", "delattr", "__setattr__", "__delattr__"}
#: Functions that find the files of a module by its name.
_FINDERS = {("importlib", "util", "find_spec"), ("pkgutil", "get_data"), ("pkgutil", "get_loader")}

_NOTEBOOK = re.compile(r"exercises[/\\].*\.ipynb", re.S)
#: Characters of code read in one notebook at most (the course's own notebooks have about
#: 30,000); the cells beyond are not read, and the notebook is sent to review for them.
READ_CHARS = 1_000_000


def _of(obj, package: str) -> bool:
    """Whether ``obj`` is, or belongs to, the module ``package`` or one of its submodules."""
    try:
        name = obj.__name__ if isinstance(obj, ModuleType) else getattr(obj, "__module__", None)
    except Exception:
        return False
    return isinstance(name, str) and (name == package or name.startswith(package + "."))


def _params(sig: ast.arguments) -> list[ast.arg]:
    return [a for a in (*sig.posonlyargs, *sig.args, *sig.kwonlyargs, sig.vararg, sig.kwarg) if a]


def _step(obj, step):
    """One attribute, item or submodule further along a path, or MISSING."""
    if obj is MISSING:
        return MISSING
    try:
        if isinstance(step, Key):
            if step.value is not ... and isinstance(obj, (dict, list, tuple, MappingProxyType)):
                return obj[step.value]
        elif hasattr(obj, step):
            return getattr(obj, step)
        elif isinstance(obj, ModuleType) and hasattr(obj, "__path__") and step != "__main__":
            return importlib.import_module(f"{obj.__name__}.{step}")
    except Exception:
        pass
    return MISSING


class _Reader(review.ReviewWalk, ast.NodeVisitor):
    """Walk the cells of one notebook in order, keeping the notebook's bindings of names."""

    def __init__(self, forbidden: dict[str, tuple[str, ...]], stems: Sequence[str]):
        self.cache: dict[tuple, object] = {}
        self.forbidden = []
        for exercise, name in [(e, n) for e, names in forbidden.items() for n in names]:
            obj = self.resolve(tuple(name.split(".")))
            scalar = obj is MISSING or obj is None \
                or isinstance(obj, (bool, int, float, complex, str, bytes))
            self.forbidden.append((exercise, name, None if scalar else obj))  # None: by name only
        self.references = [ex.reference for ex in checks.CATALOGUE.values()]
        self.stems = [re.compile(re.escape(stem) + r"\.ipynb") for stem in stems if stem]
        self.scopes: list[dict] = [{}]
        self.flags: list[Flag] = []
        self.deferred: list[tuple[int, ast.AST]] = []
        self.called: set[int] = set()
        self.cell = 0
        self.label = checks.cell_name(None)
        self.concerns: list[Concern] = []
        self.said: set[tuple] = set()
        self.allowed: set[int] = set()  # nodes of the check calls the notebook makes
        self.covered: set[int] = set()  # nodes inside a name already sent to review
        self.parsed = Cell("")
        self.embedded: dict[int, object] = {}  # of every cell read (their trees are kept)
        self.read: list[Cell] = []
        self.quiet = False

    def resolve(self, path: tuple):
        """The object a pdlib path stands for, importing submodules as needed, or MISSING."""
        if not path or path[0] != "pdlib":
            return MISSING
        if path not in self.cache:
            self.cache[path] = importlib.import_module("pdlib") if len(path) == 1 else \
                _step(self.resolve(path[:-1]), path[-1])
        return self.cache[path]

    def flag(self, exercise, node, text: str) -> None:
        if self.quiet:
            return
        line = getattr(node, "lineno", 1)
        self.flags.append(Flag(exercise, f"{self.label}, line {line} {text}", self.cell, line))

    def notebook_string(self, value: str) -> bool:
        return bool(_NOTEBOOK.search(value)) or any(p.search(value) for p in self.stems)

    def lookup(self, name: str):
        for scope in reversed(self.scopes):
            if name in scope:
                return scope[name]
        return ("builtins", name) if name in _BUILTINS else None

    def bind(self, name: str, path) -> None:
        self.scopes[-1][name] = path

    def path(self, node):
        """The dotted path (tuple of steps) an expression stands for, or None."""
        if isinstance(node, ast.Name):
            return self.lookup(node.id)
        if isinstance(node, (ast.Attribute, ast.Subscript)):
            base = self.path(node.value)
            if isinstance(node, ast.Attribute):
                return base + (node.attr,) if base else None
            key = literal_value(node.slice)
            if base == ("sys", "modules") and isinstance(key, str):
                return tuple(key.split("."))
            return base + (Key(... if key is MISSING else key),) if base else None
        if isinstance(node, ast.NamedExpr):
            return self.path(node.value)
        return self.call_path(node) if isinstance(node, ast.Call) else None

    def call_path(self, node: ast.Call):
        """The path of ``getattr``, ``vars``, ``importlib.import_module`` etc., with literals."""
        func, args = self.path(node.func), node.args
        lits = [literal_value(a) for a in args]
        kw = {k.arg: k.value for k in node.keywords if k.arg}
        first = lits[0] if lits else literal_value(kw["name"]) if "name" in kw else MISSING
        if func == ("importlib", "import_module") and isinstance(first, str):
            package = lits[1] if len(lits) > 1 else literal_value(kw.get("package"))
            anchor = package if isinstance(package, str) else None
            try:
                return tuple(importlib.util.resolve_name(first, anchor).split("."))
            except (ImportError, ValueError):
                return None
        if func == ("builtins", "__import__") and isinstance(first, str):
            names = args[3] if len(args) > 3 else kw.get("fromlist")
            empty = names is None or (isinstance(names, (ast.Tuple, ast.List)) and not names.elts) \
                or (isinstance(names, ast.Constant) and not names.value)
            return tuple(first.split("."))[:1 if empty else None]
        if func == ("sys", "modules", "get") and isinstance(first, str):
            return tuple(first.split("."))
        base = self.path(args[0]) if args else None
        if func == ("builtins", "getattr") and len(args) >= 2 and isinstance(lits[1], str) and base:
            return base + (lits[1],)
        if func == ("builtins", "vars") and len(args) == 1 and base:
            return base + ("__dict__",)
        return None

    def in_checks(self, path) -> bool:
        """Whether the path stands for pdlib.checks or something that belongs to it."""
        dotted = dotted_name(path)
        if dotted == "pdlib.checks" or dotted.startswith(("pdlib.checks.", "pdlib.checks[")):
            return True
        for end in range(len(path), 0, -1):
            obj = self.resolve(path[:end])
            if obj is not MISSING:
                return obj is checks.CATALOGUE or _of(obj, "pdlib.checks")
        return False

    def forbidden_as(self, path: tuple):
        """(exercise, note) for each exercise that forbids what ``path`` stands for."""
        dotted, obj = dotted_name(path), self.resolve(path)
        for exercise, name, fobj in self.forbidden:
            if dotted == name or (fobj is not None and obj is fobj):
                yield exercise, "" if dotted == name else f" (the same object as {name})"

    def is_reference(self, path: tuple) -> bool:
        obj = self.resolve(path)
        return obj is not MISSING and any(obj is ref for ref in self.references)

    def check(self, node, path) -> None:
        """Flag a forbidden name, a source location or a check's data read at ``node``."""
        if not path:
            return
        self.watch(node, path)
        verb = "calls" if id(node) in self.called else "uses"
        shown = described(node, path)
        for exercise, same in self.forbidden_as(path):
            self.flag(exercise, node, f"{verb} {shown}{same}, the reference of {exercise}")
        if path[0] != "pdlib":
            return
        last = path[-1].value if isinstance(path[-1], Key) else path[-1]
        if last in _FILE_ATTRS:
            self.flag(None, node, f"reads {shown}, which locates pdlib's source files")
        elif last in _CHECK_DATA and self.in_checks(path[:-1]):
            self.flag(None, node, f"reads the check's {last} ({shown})")
        elif self.is_reference(path):
            self.flag(None, node, f"reads the check's reference ({shown})")

    def changes(self, node, path, verb: str) -> None:
        """Flag a change to pdlib (to its checks in particular) through ``path``."""
        if path and path[0] == "pdlib":
            what = "the checks" if self.in_checks(path[:-1]) or self.in_checks(path) else "pdlib"
            self.flag(None, node, f"{verb} {described(node, path)}, which changes {what}")

    def special_call(self, node: ast.Call) -> None:
        """Flag calls that read pdlib's sources or change pdlib."""
        func, callee = self.path(node.func), node.func
        name = callee.attr if isinstance(callee, ast.Attribute) else getattr(callee, "id", "")
        chain = ast.unparse(callee) if isinstance(callee, ast.Attribute) else name
        owner = self.path(callee.value) if isinstance(callee, ast.Attribute) else None
        target = node.args[0] if node.args else None
        text = literal_value(target)
        where = tuple(text.split(".")) if isinstance(text, str) else self.path(target)
        into_pdlib = bool(where) and where[0] == "pdlib"
        if func and len(func) == 2 and func[0] == "inspect" and func[1] in _INSPECT and into_pdlib:
            self.flag(None, node, f"calls inspect.{func[1]} on {described(target, where)}, "
                                  f"which reads pdlib's source")
        elif func and (func[:2] == ("importlib", "resources") or func in _FINDERS) and into_pdlib:
            self.flag(None, node, f"calls {dotted_name(func)} on {dotted_name(where)}, "
                                  "which reads pdlib's files")
        elif name in _SETTERS and name.startswith("__") and owner and owner[0] == "pdlib":
            self.changes(callee.value, owner, f"calls {name} of")
        elif (name in _SETTERS or "patch" in chain.split(".")) and into_pdlib:
            self.changes(target, where, f"calls {chain} on")
        elif name in _MUTATORS and owner:
            self.changes(callee.value, owner, f"calls {name} on")

    def visit_Name(self, node: ast.Name) -> None:
        if node.id in _SHELL_NAMES:
            self.concern(node, node.id, f"uses {node.id}, which reaches the kernel's internals")
        if isinstance(node.ctx, ast.Load):
            self.check(node, self.lookup(node.id))
        else:
            self.bind(node.id, None)

    def visit_Attribute(self, node) -> None:
        if isinstance(node, ast.Attribute) and node.attr in review.ATTRIBUTES:
            self.concern(node, node.attr, f"uses the attribute {node.attr}, which leads to the "
                                          "internals of frames, functions or classes")
        verb = "deletes" if isinstance(node.ctx, ast.Del) else "assigns to"
        if isinstance(node.ctx, ast.Load):
            self.check(node, self.path(node))
        else:
            self.changes(node, self.path(node), verb)
        self.generic_visit(node)

    visit_Subscript = visit_Attribute

    def visit_Call(self, node: ast.Call) -> None:
        if self.magic(node):
            return
        self.allow_check_call(node)
        self.by_name(node)
        self.special_call(node)
        self.called.add(id(node.func))
        self.check(node, self.call_path(node))
        self.generic_visit(node)

    def visit_Constant(self, node) -> None:
        """Strings, f-strings too (their holes as ``*``), that name an exercise notebook or an
        internal attribute."""
        text = "".join(v.value if isinstance(getattr(v, "value", None), str) else "*"
                       for v in getattr(node, "values", [node]))
        attribute = review.named_attribute(node.value) if isinstance(node, ast.Constant) \
            and isinstance(node.value, str) else ""
        if attribute:
            self.concern(node, attribute, f"names the attribute {attribute} in a string")
        if self.notebook_string(text):
            self.flag(None, node, f"names an exercise notebook of the course ({text[:80]!r})")
        elif isinstance(node, ast.JoinedStr):
            self.generic_visit(node)

    visit_JoinedStr = visit_Constant

    def visit_NamedExpr(self, node: ast.NamedExpr) -> None:
        self.visit(node.value)
        self.bind(node.target.id, self.path(node.value))

    def visit_Lambda(self, node: ast.Lambda) -> None:
        self.visit(node.args)
        self.scoped(lambda: self.visit(node.body), node.args)

    def visit_ListComp(self, node) -> None:
        def body():
            for gen in node.generators:
                self.visit(gen.iter)
                self.loop_target(gen.target, gen.iter)
                for cond in gen.ifs:
                    self.visit(cond)
            for part in (node.key, node.value) if isinstance(node, ast.DictComp) else (node.elt,):
                self.visit(part)
        self.scoped(body)

    visit_SetComp = visit_GeneratorExp = visit_DictComp = visit_ListComp

    def scoped(self, body, args: ast.arguments | None = None) -> None:
        """Run ``body`` in a new scope of names, with the parameters ``args`` bound in it."""
        self.scopes.append({} if args is None else {a.arg: None for a in _params(args)})
        try:
            body()
        finally:
            self.scopes.pop()

    def visit_arguments(self, node: ast.arguments) -> None:
        for part in [*node.defaults, *node.kw_defaults, *(a.annotation for a in _params(node))]:
            if part is not None:
                self.visit(part)

    def body_of(self, node) -> None:
        self.scoped(lambda: [self.visit(stmt) for stmt in node.body],
                    None if isinstance(node, ast.ClassDef) else node.args)

    def visit_FunctionDef(self, node) -> None:
        heads = [*node.decorator_list, *getattr(node, "bases", ()),
                 *(k.value for k in getattr(node, "keywords", ()))]
        for part in heads + [getattr(node, "args", None), getattr(node, "returns", None)]:
            if part is not None:
                self.visit(part)
        self.bind(node.name, None)
        if node.name in _SHELL_NAMES:
            self.concern(node, node.name, f"defines {node.name}, a name of the kernel's shell")
        self.body_of(node)
        if len(self.scopes) == 1:
            self.deferred.append((self.cell, self.label, self.quiet, node))

    visit_AsyncFunctionDef = visit_ClassDef = visit_FunctionDef

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            parts = tuple(alias.name.split("."))
            self.bind(alias.asname or parts[0], parts if alias.asname else parts[:1])
            self.imported(node, parts, alias.asname)
            self.import_path(node, parts)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        module = tuple(node.module.split(".")) if node.module and not node.level else None
        for alias in node.names:
            if alias.name == "*":
                self.star(node, module)
                if module:
                    self.import_path(node, module)
            elif module is None:
                self.bind(alias.asname or alias.name, None)
            else:
                self.bind(alias.asname or alias.name, module + (alias.name,))
                self.imported(node, module + (alias.name,), alias.asname)
                self.import_path(node, module + (alias.name,))
            if alias.name in _SHELL_NAMES or alias.asname in _SHELL_NAMES:
                self.concern(node, "get_ipython", "binds a name of the kernel's shell")

    def imported(self, node, parts: tuple, asname: str | None) -> None:
        shown = dotted_name(parts) + (f" (as {asname})" if asname else "")
        for exercise, same in self.forbidden_as(parts):
            self.flag(exercise, node, f"imports {shown}{same}, the reference of {exercise}")
        if self.is_reference(parts):
            self.flag(None, node, f"imports the check's reference ({shown})")

    def star(self, node, module: tuple | None) -> None:
        obj = self.resolve(module or ())
        if not isinstance(obj, ModuleType):
            return
        for name in getattr(obj, "__all__", ()) or [n for n in vars(obj) if not n.startswith("_")]:
            self.bind(name, module + (name,))
            for exercise, _ in self.forbidden_as(module + (name,)):
                self.flag(exercise, node, f"imports * from {dotted_name(module)}, which brings in "
                                          f"{dotted_name(module + (name,))}, "
                                          f"the reference of {exercise}")

    def target(self, node, path=None, each=None) -> None:
        """Bind the names of an assignment target to ``path`` (``each`` inside a tuple)."""
        if isinstance(node, ast.Name):
            self.bind(node.id, path)
        elif isinstance(node, (ast.Tuple, ast.List)):
            for elt in node.elts:
                self.target(elt, each, each)
        else:
            self.visit(node)

    def loop_target(self, target, iterable) -> None:
        """Bind a loop's names to an element of what it runs over (``.values()`` and such too)."""
        if isinstance(iterable, ast.Call) and isinstance(iterable.func, ast.Attribute) \
                and iterable.func.attr in ("values", "items", "keys") and not iterable.args:
            iterable = iterable.func.value
        base = self.path(iterable)
        element = base + (Key(),) if base else None
        self.target(target, element, element)

    def visit_Assign(self, node) -> None:
        self.visit(node.value)
        if getattr(node, "annotation", None) is not None:
            self.visit(node.annotation)
        for tgt in node.targets if isinstance(node, ast.Assign) else [node.target]:
            value = node.value
            if isinstance(tgt, (ast.Tuple, ast.List)) and isinstance(value, (ast.Tuple, ast.List)) \
                    and len(tgt.elts) == len(value.elts):
                for elt, val in zip(tgt.elts, value.elts):
                    self.target(elt, self.path(val))
            else:
                self.target(tgt, self.path(value) if value is not None else None)

    visit_AnnAssign = visit_Assign

    def visit_For(self, node) -> None:
        self.visit(node.iter)
        self.loop_target(node.target, node.iter)
        for stmt in [*node.body, *node.orelse]:
            self.visit(stmt)

    visit_AsyncFor = visit_For

    def read_cell(self, cell: int, source: str, count: int | None) -> None:
        """Read one cell (index ``cell``, execution count ``count``) as IPython runs it."""
        self.cell, self.called = cell, set()
        self.label = checks.cell_name(count, source)
        self.quiet = review.is_install_cell(source)  # its bindings count, nothing else of it
        try:
            self.read_tree(source)
        finally:
            self.quiet = False

    def read_tree(self, source: str) -> None:
        self.parsed = parsed = read_cell(source)
        self.read.append(parsed)  # every tree kept: the ids in allowed/embedded stay its nodes'
        self.embedded.update(parsed.embedded)
        if parsed.tree is None:
            self.concern(SimpleNamespace(lineno=parsed.error_line), "could not be read",
                         f"could not be read as Python, even as IPython runs it ({parsed.error})")
            return
        magic = automagic_name(parsed, set(self.scopes[0]))
        if magic:
            self.concern(parsed.tree, f"%{magic}", f"runs %{magic} as a magic (a one-line cell "
                                                    f"that starts with its name)")
        tree = parsed.tree
        try:
            self.visit(tree)
        except RecursionError:  # nested too deeply to walk recursively: every node, flatly
            del self.scopes[1:]
            for node in ast.walk(tree):
                with contextlib.suppress(RecursionError):
                    if isinstance(node, (ast.Import, ast.ImportFrom, ast.Constant)):
                        self.visit(node)
                    elif isinstance(node, (ast.Name, ast.Attribute, ast.Subscript, ast.Call)):
                        self.check(node, self.path(node))

    def finish(self) -> tuple[list[Flag], list[Concern]]:
        """Read the notebook's functions and classes again with its final bindings; the flags
        and the concerns."""
        for cell, label, quiet, node in self.deferred:
            self.cell, self.label, self.quiet, self.called = cell, label, quiet, set()
            with contextlib.suppress(RecursionError):
                self.body_of(node)
        self.quiet = False
        return (sorted(dict.fromkeys(self.flags), key=lambda f: (f.cell, f.line)),
                sorted(self.concerns, key=lambda c: (c.cell, c.line)))


def find_copying(cells: Sequence[str | tuple[int, str]], forbidden: dict[str, tuple[str, ...]],
                 exercise_stems: Iterable[str] = ()) -> list[Flag]:
    """Signs that a notebook uses the exercises' references instead of solving them.

    The cells are read in order as one namespace, as a kernel would run them; nothing runs.

    Parameters
    ----------
    cells : sequence of str, or of (int, str) pairs
        The source of each code cell. Plain strings are numbered by their position; pass
        (cell index, source) pairs, e.g. from :func:`code_cells`, to number them by their place
        among all cells of the notebook.
    forbidden : dict
        Exercise name -> dotted pdlib names its solution may not use (see
        :func:`forbidden_names`). Give only the exercises of this notebook: a name forbidden
        for an exercise is flagged for it wherever it is used.
    exercise_stems : iterable of str, optional
        Stems of the course's exercise notebooks (``"05_desired_velocity_exercises"``); a
        string naming one of them followed by ``.ipynb`` is flagged, as is any string with
        ``exercises/`` followed by ``.ipynb``.

    Returns
    -------
    list of Flag
        In the order of cells and lines; each different sign once.

    Examples
    --------
    >>> cells = ["import pdlib.model as pm", "def steady_state(m, k, b, x_d, v_d):\\n"
    ...          "    return pm.steady_state(m, k, b, x_d, v_d)",
    ...          "pdlib.checks.steady_state(steady_state)"]
    >>> for flag in find_copying(cells, {"steady_state": ("pdlib.model.steady_state",)}):
    ...     print(flag.exercise, "|", flag.reason)
    steady_state | In [2] (def steady_state(m, k, b, x_d, v_d):), line 2 calls \
pdlib.model.steady_state (as pm.steady_state), the reference of steady_state
    >>> find_copying(["2 * sqrt(k * m)"], {"critical_damping": ("pdlib.model.critical_damping",)})
    []
    """
    return examine(cells, forbidden, exercise_stems)[0]


def find_review(cells: Sequence[str | tuple[int, str]],
                exercise_stems: Iterable[str] = ()) -> list[Concern]:
    """The constructs of a notebook that send it to review (see :mod:`pdlib.exercises.review`),
    in the order of cells and lines, one per construct and line; arguments as for
    :func:`find_copying`.

    Examples
    --------
    >>> for c in find_review(["import sys", "def f():\\n    return sys._getframe(1).f_globals"]):
    ...     print(c.reason)
    In [2] (def f():), line 2 uses the attribute f_globals, which leads to the internals of \
frames, functions or classes
    In [2] (def f():), line 2 uses sys._getframe, which reads other frames
    """
    return examine(cells, {}, exercise_stems)[1]


def examine(cells: Sequence[str | tuple[int, str]], forbidden: dict[str, tuple[str, ...]],
            exercise_stems: Iterable[str] = ()) -> tuple[list[Flag], list[Concern]]:
    """Both readings of a notebook at once: :func:`find_copying` and :func:`find_review`.

    Returns ``(flags, concerns)``. Each cell is named by the execution count it gets when the
    notebook runs from the top (the code cells that are not blank, counted from 1).
    """
    reader = _Reader(forbidden, tuple(exercise_stems))
    count = read = 0
    for position, cell in enumerate(cells):
        index, source = cell if isinstance(cell, tuple) else (position, cell)
        count += bool(source.strip())
        read += len(source)
        if read > READ_CHARS:
            reader.cell, reader.label = index, checks.cell_name(count, source)
            reader.concern(SimpleNamespace(lineno=1), "not read",
                           f"was not read, nor any cell after it: the notebook's code is longer "
                           f"than the {READ_CHARS:,} characters the grader reads")
            break
        reader.read_cell(index, source, count if source.strip() else None)
    return reader.finish()
