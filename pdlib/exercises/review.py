"""What sends a submission to review: reflective and process-level constructs in its cells.

Some code can reach an exercise's reference, or the grader's machinery, by routes that reading
the source cannot follow: a name built at run time and handed to ``getattr`` or ``importlib``, a
frame walked up to its caller's globals, a magic that runs a file the notebook wrote. Such code
is not proof of copying, so it does not cost points: the exercises are scored as judged, given the
status ``review`` and listed for the instructor with the cell, the line and the construct.

This module holds the list of those constructs, and :class:`Concern`, one found in a cell;
:func:`pdlib.exercises.copying.examine` finds them while it reads a notebook for copying.
"""

from __future__ import annotations

import ast
import functools
import importlib.machinery
import os
import re
import sys
from dataclasses import dataclass

from .. import checks
from .cells import magic_call
from .install import INSTALL_LINE, install_cell
from .names import MISSING, described, dotted_name, literal_value

__all__ = ["ATTRIBUTES", "BUILTINS", "Concern", "MODULES", "PATHS", "ReviewWalk", "installed",
           "is_install_cell", "named_attribute", "watched_module", "watched_path"]


@dataclass(frozen=True)
class Concern:
    """One construct that sends a notebook to review.

    Attributes
    ----------
    reason : str
        One plain sentence that starts with the cell as the student sees it and the line, e.g.
        ``"In [3] (import sys), line 2 uses sys._getframe, which reads other frames"``.
    cell : int
        Index of the cell in the notebook.
    line : int
        Line in the cell, counted from 1.
    construct : str
        What was found, in a few words (``"sys._getframe"``, ``"%run"``, ``"could not be read"``).
    """

    reason: str
    cell: int
    line: int
    construct: str


#: Modules whose every use is reviewed: imports by name, frames, processes, object internals.
MODULES = {
    "importlib": "imports modules by names built at run time",
    "imp": "imports modules by names built at run time",
    "pkgutil": "finds and imports modules by name",
    "runpy": "runs modules and files by name",
    "zipimport": "imports modules from files",
    "inspect": "reads frames, sources and internals of objects",
    "gc": "reaches every object of the kernel",
    "ctypes": "reads and writes the kernel's memory",
    "builtins": "changes what every cell's names mean",
    "subprocess": "starts processes",
    "signal": "sends or catches signals",
    "multiprocessing": "starts processes",
    "pty": "starts processes",
    "pickle": "imports any object named in its data",
    "marshal": "builds code objects",
    "copyreg": "changes how objects are rebuilt",
    "code": "runs code given as strings",
    "codeop": "compiles code given as strings",
    "pdb": "runs a debugger over the kernel's frames",
    "bdb": "runs a debugger over the kernel's frames",
    "trace": "traces the kernel's frames",
    "unittest.mock": "patches objects named by strings",
    "mock": "patches objects named by strings",
    "IPython": "reaches the kernel's shell",
    "ipykernel": "reaches the kernel itself",
    "jupyter_client": "reaches the kernel's channels",
    "zmq": "reaches the kernel's channels",
    "traitlets": "reaches the kernel's configuration",
    "posix": "calls the operating system directly",
    "nt": "calls the operating system directly",
}

#: Modules that stay allowed although a module above holds them.
ALLOWED_MODULES = ("IPython.display",)

#: Names of modules and functions whose use is reviewed, by their dotted path.
PATHS = {
    ("sys", "modules"): "reaches every loaded module by name",
    ("sys", "_getframe"): "reads other frames",
    ("sys", "_current_frames"): "reads other frames",
    ("sys", "settrace"): "traces the kernel's frames",
    ("sys", "setprofile"): "traces the kernel's frames",
    ("sys", "addaudithook"): "watches the kernel's operations",
    ("sys", "meta_path"): "changes how modules are imported",
    ("sys", "path_hooks"): "changes how modules are imported",
    ("sys", "path_importer_cache"): "changes how modules are imported",
    ("sys", "exc_info"): "reads frames of tracebacks",
    ("sys", "exception"): "reads frames of tracebacks",
    ("os", "system"): "runs a shell command",
    ("os", "popen"): "runs a shell command",
    ("os", "kill"): "sends a signal to a process",
    ("os", "killpg"): "sends a signal to a process",
    ("os", "fork"): "starts a process",
    ("os", "forkpty"): "starts a process",
}
#: Prefixes of names in :mod:`os` that start programs (``os.execv``, ``os.spawnl``, ...).
_OS_STARTS = ("exec", "spawn", "posix_spawn")

#: Builtin functions whose every use is reviewed.
BUILTINS = {
    "exec": "runs code given as a string",
    "eval": "runs code given as a string",
    "compile": "builds code from a string",
    "__import__": "imports modules by name",
    "globals": "reaches the notebook's namespace",
    "locals": "reaches a namespace",
    "vars": "reaches a namespace",
    "breakpoint": "runs a debugger over the kernel's frames",
}

#: Builtins that reach an attribute by a name given as an argument.
BY_NAME = {"getattr", "setattr", "delattr"}

#: Attributes of frames, code, functions and classes that lead to other objects' internals.
ATTRIBUTES = frozenset("""
f_globals f_locals f_back f_builtins f_code tb_frame tb_next gi_frame gi_code cr_frame cr_code
ag_frame ag_code __code__ __globals__ __builtins__ __dict__ __class__ __subclasses__ __mro__
__bases__ __base__ __closure__ __func__ __self__ __wrapped__ __getattribute__ __import__
__loader__ __spec__ __reduce__ __reduce_ex__ __setattr__ __delattr__ __defaults__ __kwdefaults__
""".split())

_DOTTED = re.compile(r"[A-Za-z_][\w.]*")


def watched_module(dotted: str) -> str:
    """Why using the module ``dotted`` is reviewed, or ``""``.

    A module named above, a submodule of one, or a private module (``_thread``,
    ``_posixsubprocess``).

    Examples
    --------
    >>> watched_module("importlib.util")
    'imports modules by names built at run time'
    >>> watched_module("IPython.display"), watched_module("numpy")
    ('', '')
    """
    if any(dotted == m or dotted.startswith(m + ".") for m in ALLOWED_MODULES):
        return ""
    parts = dotted.split(".")
    for end in range(len(parts), 0, -1):
        why = MODULES.get(".".join(parts[:end]))
        if why:
            return why
    if parts[0].startswith("_") and not parts[0].startswith("__"):
        return "is a private module of Python"
    return ""


def watched_path(path: tuple) -> str:
    """Why the dotted ``path`` (a tuple of names) is reviewed, or ``""``."""
    names = [p for p in path if isinstance(p, str)]
    if not names or len(names) != len(path):
        names = names[:next((i for i, p in enumerate(path) if not isinstance(p, str)), len(path))]
    if not names:
        return ""
    if names[0] == "builtins":
        return BUILTINS.get(names[1], "") if len(names) > 1 else MODULES["builtins"]
    why = watched_module(".".join(names))
    if why:
        return why
    for end in range(len(names), 0, -1):
        why = PATHS.get(tuple(names[:end]))
        if why:
            return why
    if names[0] in ("os", "posix") and len(names) > 1 and names[1].startswith(_OS_STARTS):
        return "starts a program"
    return ""


def named_attribute(text: str) -> str:
    """The attribute of :data:`ATTRIBUTES` a string names (``"f_back"``, ``"a.__globals__"``)."""
    if not _DOTTED.fullmatch(text):
        return ""
    return next((part for part in text.split(".") if part in ATTRIBUTES), "")


def is_install_cell(source: str) -> bool:
    """Whether ``source`` is exactly the install cell the published notebooks start with.

    That cell (:func:`pdlib.exercises.publish.install_cell`) uses ``importlib``, ``subprocess``
    and ``sys.modules`` to install pdlib where it is missing; only a copy equal to what
    :func:`~pdlib.exercises.publish.install_cell` writes for its wheel's address is exempt.
    """
    if not source.startswith(INSTALL_LINE):
        return False
    found = re.search(r"^    _wheel = ('[^'\n]*'|\"[^\"\n]*\")$", source, re.M)
    if not found:
        return False
    try:
        return install_cell(found[1][1:-1]).source == source
    except ValueError:
        return False


class ReviewWalk:
    """The part of a notebook's reader that finds what sends it to review.

    Mixed into :mod:`pdlib.exercises.copying`'s reader, which gives it ``path`` (the dotted path
    an expression stands for), ``in_checks``, the cell being read (``cell``, ``label``) and the
    sets ``allowed`` and ``covered`` of nodes, and collects :attr:`concerns`.
    """

    def concern(self, node, construct: str, text: str) -> None:
        """Send the notebook to review for ``construct`` at ``node``: ``text`` says why."""
        if self.quiet or id(node) in self.allowed:
            return
        line = getattr(node, "lineno", 1)
        key = (self.cell, line, construct)
        if key in self.said:
            return
        self.said.add(key)
        text = text if len(text) <= 300 else text[:299] + "…"
        self.concerns.append(Concern(f"{self.label}, line {line} {text}", *key))

    def watch(self, node, path) -> None:
        """Send to review a use of a reflective or process-level name, or of pdlib's internals."""
        if not path or id(node) in self.allowed:
            return
        why = "" if id(node) in self.covered else watched_path(path)
        imported = isinstance(node, (ast.Import, ast.ImportFrom))
        shown = dotted_name(path) if imported else described(node, path)
        if why:
            head = next((".".join(path[:end]) for end in range(len(path), 0, -1)
                         if all(isinstance(p, str) for p in path[:end])
                         and watched_path(path[:end]) == why), dotted_name(path))
            if path[0] == "builtins" and len(path) > 1:
                head = shown = str(path[1])
            self.concern(node, head, f"uses {shown}, which {why}")
            part = node
            while isinstance(part, (ast.Attribute, ast.Subscript, ast.Call)):  # said once
                part = part.func if isinstance(part, ast.Call) else part.value
                self.covered.add(id(part))
        if path[0] != "pdlib":
            return
        private = next((p for p in path if isinstance(p, str) and p.startswith("_")
                        and not (p.startswith("__") and p.endswith("__"))), None)
        if private:
            self.concern(node, "private name of pdlib", f"uses {shown}, a private name of pdlib")
        if path[:2] == ("pdlib", "exercises") or (len(path) > 2 and self.in_checks(path)):
            self.concern(node, "pdlib's checks or grader",
                         f"uses {shown} beyond the notebook's check calls")

    def allow_check_call(self, node: ast.Call) -> None:
        """Mark ``pdlib.checks.<exercise>(f)`` or ``pdlib.checks.choice("id", x)`` as the
        notebook's own check call, which is not reviewed."""
        path = self.path(node.func)
        if not path or len(path) != 3 or path[:2] != ("pdlib", "checks"):
            return
        name = path[2]
        question = literal_value(node.args[0]) if node.args else MISSING
        own = name in checks.CATALOGUE or (name in ("choice", "number")
                                           and question in checks.QUESTIONS)
        if own and not node.keywords:
            part = node.func
            while isinstance(part, (ast.Attribute, ast.Name)):
                self.allowed.add(id(part))
                part = part.value if isinstance(part, ast.Attribute) else None

    def magic(self, node: ast.Call) -> bool:
        """Read a call the input transformer wrote for a magic or a shell escape; True if done.

        ``%time``/``%timeit`` are read as the code they run and ``%matplotlib <backend>`` as
        nothing; every other magic and every shell escape is reviewed.
        """
        found = magic_call(node)
        func = node.func
        if found is None:
            shell = isinstance(func, ast.Attribute) and func.attr in ("system", "getoutput") \
                and isinstance(func.value, ast.Call) \
                and getattr(func.value.func, "id", "") == "get_ipython"
            if not shell:
                return False
            command = literal_value(node.args[0]) if node.args else MISSING
            shown = f" ({command.strip()[:60]!r})" if isinstance(command, str) else ""
            self.concern(node, "shell escape", f"runs a shell command{shown}, which the grader "
                                               "cannot read")
            for arg in node.args:
                self.visit(arg)
            return True
        kind, name, args = found
        embedded = self.embedded.get(id(node))
        if isinstance(embedded, str):
            self.concern(node, "could not be read", f"could not be read: {embedded}")
        elif embedded is not None:
            for tree in embedded:
                self.visit(tree)
        else:
            magic = ("%%" if kind == "cell" else "%") + name
            self.concern(node, magic,
                         f"runs the magic {magic}, whose effect the grader cannot read")
            for arg in node.args:
                self.visit(arg)
        return True

    def by_name(self, node: ast.Call) -> None:
        """Review ``getattr``/``setattr``/``delattr``, ``attrgetter``/``methodcaller`` with a
        name that is not a literal string."""
        func = self.path(node.func)
        if not func:
            return
        if func[0] == "builtins" and len(func) == 2 and func[1] in BY_NAME:
            names = node.args[1:2]
        elif func in (("operator", "attrgetter"), ("operator", "methodcaller")):
            names = node.args if func[1] == "attrgetter" else node.args[:1]
        else:
            return
        if not names or any(not isinstance(literal_value(a), str) for a in names):
            self.concern(node, func[1], f"calls {func[1]} with a name built at run time")

    def import_path(self, node, parts: tuple) -> None:
        """Review an import of a watched module or name, or of a module not installed here."""
        self.watch(node, parts)
        if parts and not installed(parts[0]):
            self.concern(node, "module not installed", f"imports {parts[0]}, which is not "
                         "installed (a file the notebook wrote?)")


@functools.lru_cache(maxsize=None)
def installed(name: str) -> bool:
    """Whether a top-level module ``name`` can be imported here without the current folder."""
    if name in sys.modules or name in sys.builtin_module_names or name in sys.stdlib_module_names:
        return True
    here = os.path.abspath(os.getcwd())
    paths = [p for p in sys.path if p and os.path.abspath(p) != here]
    try:
        return importlib.machinery.PathFinder.find_spec(name, paths) is not None
    except (ImportError, ValueError):
        return False
