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

import re
from dataclasses import dataclass

__all__ = ["ATTRIBUTES", "BUILTINS", "Concern", "MODULES", "PATHS", "is_install_cell",
           "named_attribute", "watched_module", "watched_path"]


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
    from .publish import INSTALL_LINE, install_cell  # publish reads yaml; only needed here

    if not source.startswith(INSTALL_LINE):
        return False
    found = re.search(r"^    _wheel = ('[^'\n]*'|\"[^\"\n]*\")$", source, re.M)
    if not found:
        return False
    try:
        return install_cell(found[1][1:-1]).source == source
    except ValueError:
        return False
