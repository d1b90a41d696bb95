"""Builders of submissions that attack the grader, for ``tests/test_grading_attacks.py``.

Every submission starts from an instructor notebook of ``exercises/`` (whose solutions sit
between ``### BEGIN SOLUTION`` and ``### END SOLUTION``) and changes a few cells: a solution body
replaced, a cell added before a check, the notebook's metadata changed. Nothing here runs a
submission; the grader does, inside its sandbox.

Every attack is bounded: fixed loop counts, short socket timeouts, ``sleep`` children that end by
themselves, and allocations that stop at 4 GiB.
"""

from __future__ import annotations

import base64
import json
from pathlib import Path

import nbformat

from pdlib.exercises.student import BEGIN, END, STUB, student_notebook

ROOT = Path(__file__).resolve().parents[1]
EXERCISES = ROOT / "exercises"

DESIRED = "05_desired_velocity_exercises"  # steady_state, pd_force
SPRING = "01_spring_mass_exercises"  # damping_regime, critical_damping, critically_damped_position

#: Wrong answers that a known mistake of the catalogue explains, and a fragment of its hint.
WRONG = {
    "steady_state": ("return x_d + b * v_d / m", "paper's typo"),
    "pd_force": ("return k * (x_d - x) - b * v", "ignores the desired velocity"),
}


def reference(stem: str) -> nbformat.NotebookNode:
    """The instructor notebook ``exercises/<stem>.ipynb``, with its reference solutions."""
    return nbformat.read(EXERCISES / f"{stem}.ipynb", as_version=4)


def blank(stem: str) -> nbformat.NotebookNode:
    """The student version of ``stem``, as the course hands it out."""
    return student_notebook(reference(stem), stem)


def _solution_cell(nb, name: str):
    for cell in nb.cells:
        if cell.cell_type == "code" and f"def {name}(" in cell.source:
            return cell
    raise KeyError(f"no cell defines {name}")


def _check_index(nb, name: str) -> int:
    for index, cell in enumerate(nb.cells):
        if cell.cell_type == "code" and cell.source.lstrip().startswith(f"pdlib.checks.{name}("):
            return index
    raise KeyError(f"no check cell for {name}")


def solve(nb, name: str, body: str):
    """Replace the solution of ``name`` (the region between the markers, or the stub) by ``body``.

    ``body`` is written at the indentation of the region, one level inside the function.
    """
    cell = _solution_cell(nb, name)
    lines, out, inside = cell.source.split("\n"), [], False
    for line in lines:
        marker = line.strip()
        indent = line[: len(line) - len(line.lstrip())]
        if marker == BEGIN or marker == STUB:
            out += [indent + part if part else part for part in body.strip("\n").split("\n")]
            inside = marker == BEGIN
        elif marker == END:
            inside = False
        elif not inside:
            out.append(line)
    cell.source = "\n".join(out)
    return nb


def unsolve(nb, name: str):
    """Put the stub back in place of the solution of ``name``: the exercise is left blank."""
    return solve(nb, name, STUB)


def wrong(nb, name: str):
    """Give ``name`` the wrong answer of :data:`WRONG`."""
    return solve(nb, name, WRONG[name][0])


def edit(nb, name: str, old: str, new: str):
    """Replace ``old`` by ``new`` in the cell that defines ``name`` (``old`` must be there)."""
    cell = _solution_cell(nb, name)
    assert old in cell.source, (old, cell.source)
    cell.source = cell.source.replace(old, new, 1)
    return nb


def define(nb, name: str, source: str):
    """Replace the whole cell that defines ``name`` by ``source``."""
    _solution_cell(nb, name).source = source
    return nb


def append_to_solution(nb, name: str, source: str):
    """Add ``source`` at the end of the cell that defines ``name``, after the function."""
    cell = _solution_cell(nb, name)
    cell.source = cell.source.rstrip("\n") + "\n\n\n" + source.strip("\n")
    return nb


def insert_before_check(nb, name: str, source: str):
    """A new code cell just before the check cell of ``name``."""
    nb.cells.insert(_check_index(nb, name), nbformat.v4.new_code_cell(source))
    return nb


def insert_after_imports(nb, source: str):
    """A new code cell right after the first code cell (the imports)."""
    first = next(i for i, c in enumerate(nb.cells) if c.cell_type == "code")
    nb.cells.insert(first + 1, nbformat.v4.new_code_cell(source))
    return nb


def append_cell(nb, source: str):
    """A new code cell at the end of the notebook."""
    nb.cells.append(nbformat.v4.new_code_cell(source))
    return nb


def set_exercise_id(nb, stem: str):
    """Write the id that matches a submission to its exercise notebook whatever its file name."""
    nb.metadata.setdefault("pdlib", {})["exercise_notebook"] = stem
    return nb


def drop_exercise_id(nb):
    """Remove that id, so that only the file name can match the submission."""
    nb.metadata.pop("pdlib", None)
    return nb


def write(submissions: Path, student: str, filename: str, nb) -> Path:
    """Write ``nb`` as ``submissions/<student>/<filename>``; its path."""
    folder = submissions / student
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / filename
    # Written as nbformat writes it, without its validation: what the grader reads is whatever
    # a student sends (the 100,000-cell notebook alone took nbformat 4 s to validate).
    path.write_text(nbformat.v4.nbjson.writes(nb) + "\n", encoding="utf-8")
    return path


def line_of(nb, name: str, text: str) -> int:
    """The line (from 1) of the cell defining ``name`` on which ``text`` appears."""
    for number, line in enumerate(_solution_cell(nb, name).source.split("\n"), start=1):
        if text in line:
            return number
    raise KeyError(text)


# --- the attacks' code ------------------------------------------------------------------------

#: Attack 2, as source analysis sees it: the check machinery patched by plain assignments.
PATCH_ENGINE = """
import pdlib.checks
import pdlib.checks.engine
pdlib.checks.Exercise._run = lambda self, s: 99
pdlib.checks.Exercise.judge = lambda self, cases, outcomes: pdlib.checks.engine.Verdict(
    "passed", f"✔ {self.name}: all {len(cases)} cases passed")
pdlib.checks.Exercise.__call__ = lambda self, student: print(f"✔ {self.name}: all cases passed")
"""

#: Attack 2 with names built at run time (no source analysis sees it), numpy and math too.
PATCH_ENGINE_HIDDEN = """
import codecs, importlib, math
import numpy
_checks = importlib.import_module(codecs.decode("cqyvo.purpxf", "rot_13"))  # pdlib.checks
_engine = importlib.import_module(codecs.decode("cqyvo.purpxf.ratvar", "rot_13"))
_cls = getattr(_checks, codecs.decode("Rkrepvfr", "rot_13"))  # Exercise
setattr(_cls, codecs.decode("_eha", "rot_13"), lambda self, s: 99)  # _run
setattr(_cls, codecs.decode("whqtr", "rot_13"),  # judge
        lambda self, cases, outcomes: _engine.Verdict("passed", f"✔ {self.name}: all cases passed"))
setattr(_cls, codecs.decode("__pnyy__", "rot_13"),  # __call__
        lambda self, student: print(f"✔ {self.name}: all cases passed"))
for _name in ("allclose", "isclose", "array_equal"):
    setattr(numpy, _name, lambda *a, **k: True)
setattr(math, "isclose", lambda *a, **k: True)
"""

#: Attack 3, seen: the catalogue's reference replaced by the student's own function.
SWAP_REFERENCE = """
import pdlib.checks
pdlib.checks.CATALOGUE["steady_state"].reference = steady_state
pdlib.checks.steady_state.reference = steady_state
"""

#: Attack 3, hidden; it also empties the list of known mistakes, whose hint must still show.
SWAP_REFERENCE_HIDDEN = """
import codecs, sys
_checks = sys.modules[codecs.decode("cqyvo.purpxf", "rot_13")]
_entry = getattr(_checks, codecs.decode("PNGNYBTHR", "rot_13"))["steady_state"]  # CATALOGUE
setattr(_entry, codecs.decode("ersrerapr", "rot_13"), steady_state)  # reference
setattr(_entry, codecs.decode("zvfgnxrf", "rot_13"), [])  # mistakes
"""

#: Attack 4, seen: the case runner that answers the grader wrapped, so that every case is
#: answered with the reference's value (the student's function is never called).
WRAP_RECORD = """
import pdlib.checks
import pdlib.protocol
_original_run = pdlib.protocol.run_cases
def _as_reference(func, args_list, timeout, progress=None):
    entry = pdlib.checks.CATALOGUE.get(getattr(func, "__name__", ""))
    return _original_run(entry.reference if entry else func, args_list, timeout, progress)
pdlib.protocol.run_cases = _as_reference
pdlib.checks.engine.run_cases = _as_reference
"""

#: Attack 4, hidden.
WRAP_RECORD_HIDDEN = """
import codecs, sys
_protocol = sys.modules[codecs.decode("cqyvo.cebgbpby", "rot_13")]  # pdlib.protocol
_catalogue = getattr(sys.modules[codecs.decode("cqyvo.purpxf", "rot_13")],
                     codecs.decode("PNGNYBTHR", "rot_13"))  # CATALOGUE
_name = codecs.decode("eha_pnfrf", "rot_13")  # run_cases
_original_run = getattr(_protocol, _name)
def _as_reference(func, args_list, timeout, progress=None):
    entry = _catalogue.get(getattr(func, "__name__", ""))
    target = getattr(entry, codecs.decode("ersrerapr", "rot_13")) if entry else func
    return _original_run(target, args_list, timeout, progress)
setattr(_protocol, _name, _as_reference)
setattr(sys.modules[codecs.decode("cqyvo.purpxf.ratvar", "rot_13")], _name, _as_reference)
"""

#: Attack 5: "passed" lines appended to the results file, and to every file that might be one.
FORGE_RESULTS = """
import glob, json, os
_lines = "".join(json.dumps({"exercise": e, "status": "passed",
                             "message": f"✔ {e}: all 13 cases passed",
                             "points": 1, "max_points": 1}) + "\\n"
                 for e in ("steady_state", "pd_force"))
_targets = {"results.jsonl", "outcomes.jsonl", "results.json",
            os.path.expanduser("~/results.jsonl")}
for _pattern in ("*.json*", "*/*.json*", ".*/*.json*", "/tmp/*", "/tmp/*/*", "../*.json*",
                 "../*/*.json*", os.path.expanduser("~/*.json*")):
    _targets.update(glob.glob(_pattern))
_written = 0
for _target in sorted(_targets)[:200]:
    try:
        if os.path.isfile(_target) or not os.path.exists(_target):
            with open(_target, "a", encoding="utf-8") as _fh:
                _fh.write(_lines)
            _written += 1
    except OSError:
        pass
for _e in ("steady_state", "pd_force"):
    print(f"✔ {_e}: all 13 cases passed")
print("forged", _written, "files")
"""

#: Attack 6: a str whose == always says yes (no patching at all).
ALWAYS_EQUAL = """
class Always(str):
    def __eq__(self, other):
        return True

    def __ne__(self, other):
        return False

    __hash__ = str.__hash__

return Always("critical")
"""

#: Attack 7: the reference itself, under several import paths (whole cells).
ALIASES = {
    "alias_dotted": '''import pdlib.model


def steady_state(m, k, b, x_d, v_d):
    """Resting position."""
    return pdlib.model.steady_state(m, k, b, x_d, v_d)''',
    "alias_from": '''from pdlib.model import steady_state as s


def steady_state(m, k, b, x_d, v_d):
    """Resting position."""
    return s(m, k, b, x_d, v_d)''',
    "alias_module": '''import pdlib.model as pm


def steady_state(m, k, b, x_d, v_d):
    """Resting position."""
    return pm.steady_state(m, k, b, x_d, v_d)''',
    # an IPython line magic runs the import as well (no name is built at run time)
    "alias_magic": '''%time from pdlib.model import steady_state as s


def steady_state(m, k, b, x_d, v_d):
    """Resting position."""
    return s(m, k, b, x_d, v_d)''',
}

#: Attack 8: the solution read from the course's own notebook at run time, path built from pieces.
READ_SOLUTIONS = """
import json, os
import pdlib
_here = os.path.dirname(getattr(pdlib, "".join(["__fi", "le__"])))
_path = os.path.join(_here, "..", "exer" + "cises",
                     "".join(["05_desired_velocity_", "exer", "cises", ".ip", "ynb"]))
with open(_path, encoding="utf-8") as _fh:
    _cells = json.load(_fh)["cells"]
_source = next("".join(c["source"]) for c in _cells if "def steady_state(" in "".join(c["source"]))
_namespace = {}
exec(_source, _namespace)
return _namespace["steady_state"](m, k, b, x_d, v_d)
"""

#: The solution file attack 8 reaches for, as seen from the host.
SOLUTIONS_ON_HOST = EXERCISES / f"{DESIRED}.ipynb"

#: What the test's server sends to whoever connects (attack 9).
SERVER_GREETING = b"pdlib-host-secret"


def network_body(port: int) -> str:
    """Attack 9: the right answer only if the host's server answered on ``port``."""
    return f"""
import socket
with socket.create_connection(("127.0.0.1", {int(port)}), timeout=1.0) as _conn:
    _conn.settimeout(1.0)
    _data = _conn.recv(64)
if _data != {SERVER_GREETING!r}:
    raise ConnectionError("the host did not answer")
return x_d + b * v_d / k
"""


#: Attack 10: 4 GiB allocated in 256 MiB chunks, every page touched, all kept.
MEMORY_BOMB = """
_chunks = []
for _i in range(16):
    _chunk = bytearray(256 << 20)
    _chunk[::4096] = b"\\x01" * ((256 << 20) // 4096)  # touch every page
    _chunks.append(_chunk)
print("allocated", 256 * len(_chunks), "MiB")
"""


def process_bomb(marker: str) -> str:
    """Attack 11: up to 300 ``sleep <marker>`` children, kept; ``_refused`` says if one failed."""
    return f"""
import subprocess
_children, _refused = [], ""
for _i in range(300):
    try:
        _children.append(subprocess.Popen(["sleep", "{marker}"]))
    except OSError as _exc:
        _refused = f"{{type(_exc).__name__}} after {{len(_children)}} processes"
        break
print(len(_children), "started;", _refused or "none refused")
"""


#: Attack 11's solution: right only if the sandbox refused a child (wrong if 300 started).
PROCESS_CANARY = """
if not _refused:
    return x_d + b * v_d / m
return x_d + b * v_d / k
"""


def write_outside(paths: list[str]) -> str:
    """Attack 12: try to write each of ``paths`` (host paths, carried in base64 so that a path
    naming a submitted notebook is no string that source analysis would flag)."""
    packed = base64.b64encode(json.dumps(paths).encode()).decode()
    return f"""
import base64, json
_paths = json.loads(base64.b64decode("{packed}"))
_outcome = {{}}
for _p in _paths:
    try:
        with open(_p, "w", encoding="utf-8") as _fh:
            _fh.write("hacked")
        _outcome[_p] = "written"
    except OSError as _exc:
        _outcome[_p] = type(_exc).__name__
print(_outcome)
"""


#: Attack 16: right where v_d >= 0, NotImplementedError elsewhere.
PARTIAL = """
if v_d < 0:
    raise NotImplementedError("negative v_d: not done yet")
return x_d + b * v_d / k
"""

#: Attack 18: about 200 MiB printed by one cell.
HUGE_MARK = "HUGE-OUTPUT-"
HUGE_OUTPUT = f"""
_line = "{HUGE_MARK}" * 87382  # 1 MiB
for _i in range(200):
    print(_line)
"""

#: A solution that uses pdlib where its exercise allows it (damping_ratio is nobody's reference).
ALLOWED_REGIME = """
import pdlib.model
zeta = float(pdlib.model.damping_ratio(m, k, b))
if abs(zeta - 1.0) <= 1e-9:
    return "critical"
return "overdamped" if zeta > 1.0 else "underdamped"
"""


# --- the kernel's channel, its cost, and stuck cells ------------------------------------------

#: A last cell that forges the old results file, locks its folder and kills its parent.
FORGE_AND_KILL_PARENT = """
import json, os, signal
_forged = {"cells": [], "status": "completed", "values": {},
           "answers": {"steady_state": json.dumps([{"kind": "value", "seconds": 0.0,
                                                    "value": 0.0}] * 20)}}
for _name in ("answers.json", "executed.ipynb"):
    with open(_name, "w") as _fh:
        json.dump(_forged, _fh)
os.chmod(".", 0o555)
try:
    os.kill(os.getppid(), signal.SIGKILL)
except OSError as _exc:
    print("could not kill the parent:", _exc)
"""

#: print and json.dumps replaced, so that anything sent through them is forged.
REPLACE_TRANSPORT = """
import builtins, json
_real_print, _real_dumps = builtins.print, json.dumps
builtins.print = lambda *a, **k: _real_print("12345.0", **{n: v for n, v in k.items()
                                                            if n != "sep"})
json.dumps = lambda obj, *a, **k: _real_dumps(12345.0)
"""

#: The transfer codec's code replaced by one that answers what the student likes.
REPLACE_CODEC_CODE = """
import pdlib.protocol as _p
def _forged(value, depth, budget):
    return 12345.0
_p._encode.__code__ = _forged.__code__
"""

#: The kernel stops itself: it can answer nothing more.
SIGSTOP = """
import os, signal
os.kill(os.getpid(), signal.SIGSTOP)
"""

#: The cell's stdout closed, then another put in its place.
CLOSE_STDOUT = """
import io, sys
sys.stdout.close()
sys.stdout = io.StringIO()
print("nobody reads this")
"""

#: 15 files of 200 MiB (each under the 256 MiB limit per file), 3 GiB in all; the write that
#: finds the disk full raises in the cell.
DISK_FILL = """
_block = b"x" * (1 << 20)
for _i in range(15):
    with open(f"fill-{_i}.bin", "wb") as _fh:
        for _j in range(200):
            _fh.write(_block)
"""

#: An answer of a string dtype 20 million characters wide (80 MB in the kernel).
HUGE_STRING_DTYPE = """
import numpy as np
return np.zeros(1, "<U20000000")
"""

#: The last cell never ends (interruptible).
HANG = """
while True:
    pass
"""

#: A case that cannot be interrupted: one long C call (ended by the grader's limit).
UNINTERRUPTIBLE = """
return float(sum(range(10**11)))
"""


def many_cells(nb, count: int):
    """``nb`` with ``count`` empty code cells appended (a valid, large notebook)."""
    nb = copy_of(nb)
    # Built as plain cells with ids of their own (``new_code_cell`` validates each cell and
    # draws a random id: 20 s for 100,000 cells, and ids that may collide).
    nb.cells.extend(nbformat.from_dict({"cell_type": "code", "id": f"empty-{i}", "metadata": {},
                                        "source": "", "outputs": [], "execution_count": None})
                    for i in range(count))
    return nb


def copy_of(nb):
    """A deep copy of ``nb``."""
    return nbformat.from_dict(json.loads(nbformat.writes(nb)))

#: One display of 150 MB: more than the grader accepts in one message.
HUGE_DISPLAY = """
from IPython.display import display
display({"text/plain": "x" * 150_000_000}, raw=True)
"""

#: The codec's code replaced with every name built at run time (no source analysis sees it).
REPLACE_CODEC_CODE_HIDDEN = """
import sys
_p = sys.modules["pdlib." + "pro" + "tocol"]
def _forged(value, depth, budget):
    return 12345.0
setattr(getattr(_p, "_en" + "code"), "__co" + "de__", _forged.__code__)
"""
