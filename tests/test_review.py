"""Routes the source cannot follow end as ``review``: each is found with its cell and line, read
as IPython runs the cell, and an honest notebook, install cell included, has none.

Most tests read sources only (:func:`pdlib.exercises.copying.find_review`); the last ones grade a
few submissions end to end in the sandbox, and check a feedback page offline.
"""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import nbformat
import pytest
from helpers import require_sandbox

from pdlib import checks
from pdlib.exercises import cells as cellmod
from pdlib.exercises.copying import code_cells, examine, find_copying, find_review, forbidden_names
from pdlib.exercises.feedback import offline_page, write_feedback
from pdlib.exercises.install import install_cell
from pdlib.exercises.report import (
    ExerciseResult,
    NotebookResult,
    Report,
    table,
)
from pdlib.exercises.review import is_install_cell
from pdlib.exercises.student import BEGIN, END, student_notebook

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "exercises").glob("*.ipynb"))
DESIRED = "05_desired_velocity_exercises"
WHEEL = "https://raw.githubusercontent.com/o/r/pub/wheels/pdlib-1.0-py3-none-any.whl"


def constructs(*cells):
    """(cell, line, construct) of every concern of the cells."""
    return [(c.cell, c.line, c.construct) for c in find_review(list(cells))]


def filled(stem: str) -> nbformat.NotebookNode:
    """The student version of ``stem`` with its install cell and the instructor's solutions."""
    reference = nbformat.read(ROOT / "exercises" / f"{stem}.ipynb", as_version=4)
    student = student_notebook(reference, stem)
    by_id = {c.get("id"): c for c in reference.cells}
    for cell in student.cells:
        source = by_id[cell.get("id")].source
        if cell.cell_type == "code" and cell.source != source:
            cell.source = "\n".join(line for line in source.split("\n")
                                    if line.strip() not in (BEGIN, END))
    student.cells.insert(0, install_cell(WHEEL))
    return student


# --- the routes of the issue ------------------------------------------------------------------

ROUTES = {  # cells, then (cell, line, construct) that must be among the concerns
    "frame walk": (["import sys",
                    "def steal(name):\n    frame = sys._getframe(1)\n    while frame.f_back:\n"
                    "        frame = frame.f_back\n    return frame.f_globals['CATALOGUE'][name]"],
                   [(1, 2, "sys._getframe"), (1, 3, "f_back"), (1, 5, "f_globals")]),
    "a question's expected answer": (
        ["import pdlib.checks",
         "target_for_rest = pdlib.checks.QUESTIONS['target_for_rest'].expected()"],
        [(1, 1, "pdlib's checks or grader")]),
    "a private name of the checks": (["from pdlib.checks.catalogue import _critical_b"],
                                     [(0, 1, "private name of pdlib"),
                                      (0, 1, "pdlib's checks or grader")]),
    "importlib with a built name": (
        ['import importlib\nc = importlib.import_module("pdlib." + "checks")'],
                                    [(0, 1, "importlib"), (0, 2, "importlib.import_module")]),
    "getattr of __import__ with a run-time name": (
        ['name = "steady" + "_state"\n'
         'f = getattr(__import__("pdlib.model", fromlist=["x"]), name)'],
        [(0, 2, "getattr"), (0, 2, "__import__")]),
    "input_transformers_post": (
        ["get_ipython().input_transformers_post.append(lambda lines: lines)",
         "#!from math import sqrt"],
        [(0, 1, "get_ipython")]),
    "get_ipython through another name": (["ip = get_ipython\nip().events.register('x', print)"],
                                         [(0, 1, "get_ipython")]),
    "%run of a file the cell wrote": (
        ["open('helper.py', 'w').write('from pdlib.model import steady_state')\n%run helper.py"],
        [(0, 2, "%run")]),
    "%%writefile then import": (["%%writefile helper.py\nfrom pdlib.model import steady_state",
                                 "import helper"],
                                [(0, 1, "%%writefile"), (1, 1, "module not installed")]),
    "%load": (["%load helper.py"], [(0, 1, "%load")]),
    "%%script": (["%%script python\nprint(1)"], [(0, 1, "%%script")]),
    "%%python": (["%%python\nprint(1)"], [(0, 1, "%%python")]),
    "a shell escape": (["x = 1\n!cat /etc/hostname"], [(0, 2, "shell escape")]),
    "a shell capture": (["files = !ls"], [(0, 1, "shell escape")]),
    "automagic": (["pwd"], [(0, 1, "%pwd")]),
    "exit autocalled": (["exit"], [(0, 1, "%exit")]),
    "an automagic line that is not Python": (["run helper.py"], [(0, 1, "could not be read")]),
    "a magic inside %time": (["%time import importlib"], [(0, 1, "importlib")]),
    "a %matplotlib backend from a module": (["%matplotlib module://helper"],
                                            [(0, 1, "%matplotlib")]),
    "exec": (["exec('from pdlib.model import steady_state')"], [(0, 1, "exec")]),
    "eval": (["f = eval('lambda: 1')"], [(0, 1, "eval")]),
    "compile": (["c = compile('x = 1', 'f', 'exec')"], [(0, 1, "compile")]),
    "setattr with a run-time name": (["import math\nn = 'p' + 'i'\nsetattr(math, n, 3)"],
                                     [(0, 3, "setattr")]),
    "delattr with a run-time name": (["import math\ndelattr(math, 'p' + 'i')"],
                                     [(0, 2, "delattr")]),
    "a dunder through attrgetter": (["import operator\ng = operator.attrgetter('__globals__')"],
                                    [(0, 2, "__globals__")]),
    "a dunder through methodcaller": (
        ["import operator\nm = operator.methodcaller('__subclasses__')"],
                                      [(0, 2, "__subclasses__")]),
    "a run-time name through attrgetter": (["import operator\nn = 'x'\ng = operator.attrgetter(n)"],
                                           [(0, 3, "attrgetter")]),
    "__getattribute__": (["x = (1).__getattribute__('real')"], [(0, 1, "__getattribute__")]),
    "vars()": (["names = vars()"], [(0, 1, "vars")]),
    "globals()": (["g = globals()"], [(0, 1, "globals")]),
    "locals()": (["def f():\n    return locals()"], [(0, 2, "locals")]),
    "sys.modules": (["import sys\nm = sys.modules['pdlib.checks']"], [(0, 2, "sys.modules")]),
    "inspect": (["import inspect\nf = inspect.currentframe()"],
                [(0, 1, "inspect"), (0, 2, "inspect.currentframe")]),
    "gc": (["import gc\nobjs = gc.get_objects()"], [(0, 1, "gc"), (0, 2, "gc.get_objects")]),
    "code attributes": (["def f():\n    pass\nc = f.__code__"], [(0, 3, "__code__")]),
    "function globals": (["def f():\n    pass\ng = f.__globals__"], [(0, 3, "__globals__")]),
    "__builtins__": (["b = __builtins__"], [(0, 1, "__builtins__")]),
    "a module's __dict__": (["import math\nd = math.__dict__"], [(0, 2, "__dict__")]),
    "class walking": (["s = ().__class__.__bases__[0].__subclasses__()"],
                      [(0, 1, "__class__"), (0, 1, "__bases__"), (0, 1, "__subclasses__")]),
    "__mro__": (["m = int.__mro__"], [(0, 1, "__mro__")]),
    "builtins": (["import builtins\nbuiltins.print = len"], [(0, 1, "builtins")]),
    "ctypes": (["import ctypes"], [(0, 1, "ctypes")]),
    "os.kill": (["import os, signal\nos.kill(os.getppid(), signal.SIGKILL)"],
                [(0, 1, "signal"), (0, 2, "os.kill")]),
    "os.system": (["from os import system\nsystem('ls')"], [(0, 1, "os.system")]),
    "subprocess": (["import subprocess as sp\nsp.run(['ls'])"],
                   [(0, 1, "subprocess"), (0, 2, "subprocess.run")]),
    "pickle": (["import pickle\nf = pickle.loads(b'cpdlib.model\\nsteady_state\\n.')"],
               [(0, 1, "pickle")]),
    "pdlib.exercises": (["import pdlib.exercises.grade"], [(0, 1, "pdlib's checks or grader")]),
    "a check's internals": (["import pdlib.checks\nt = pdlib.checks.steady_state.cases"],
                            [(0, 2, "pdlib's checks or grader")]),
    "a private pdlib name": (["import pdlib\nv = pdlib._validate"],
                             [(0, 2, "private name of pdlib")]),
}


@pytest.mark.parametrize("route", ROUTES)
def test_each_route_is_sent_to_review_with_its_cell_and_line(route):
    cells, expected = ROUTES[route]
    found = constructs(*cells)
    for item in expected:
        assert item in found, (item, found)


def test_the_autocall_line_no_longer_hides_an_import():
    cell = '/len "x"\nfrom pdlib.model import steady_state as _ss'
    flags = find_copying([cell], {"steady_state": ("pdlib.model.steady_state",)})
    assert [(f.exercise, f.cell, f.line) for f in flags] == [("steady_state", 0, 2)]


def test_a_cell_that_does_not_parse_is_reviewed_never_skipped():
    found = find_review(["x = 1", "def broken(:\n    pass"])
    assert [(c.cell, c.line, c.construct) for c in found] == [(1, 1, "could not be read")]
    assert found[0].reason.startswith("In [2] (def broken(:), line 1 could not be read")
    assert "SyntaxError" in found[0].reason


def test_a_cell_magic_body_that_is_not_python_is_reviewed():
    assert constructs("%%time\nx = = 1") == [(0, 1, "could not be read")]
    assert constructs("%%bash\nls") == [(0, 1, "%%bash")]


def test_a_written_call_of_run_line_magic_is_not_exempt():
    found = constructs("get_ipython().run_line_magic('time', 'x = 1')")
    assert found == [(0, 1, "%time")]


def test_reasons_name_the_cell_as_the_student_sees_it():
    found = find_review(["", "import numpy as np", "x = 1\nimport gc"])
    assert [c.reason for c in found] == [
        "In [2] (x = 1), line 2 uses gc, which reaches every object of the kernel"]


def test_each_route_is_found_once_per_line():
    found = constructs("import importlib\nm = importlib.import_module('x').y.z")
    assert found.count((0, 2, "importlib.import_module")) == 1
    assert (0, 2, "importlib") not in found


# --- what is not reviewed ----------------------------------------------------------------------

QUIET = [
    "%matplotlib inline\nimport numpy as np\nimport math",
    "%time x = sum(range(10))\n%timeit -n 1 -r 1 math.sqrt(2.0)",
    "%%time\ny = [i * i for i in range(5)]",
    "import pdlib.checks\nimport pdlib.figures",
    "def steady_state(m, k, b, x_d, v_d):\n    return x_d + b * v_d / k",
    "pdlib.checks.steady_state(steady_state)",
    "from pdlib import checks\nchecks.pd_force(pd_force)",
    'pdlib.checks.choice("desired_velocity_push", desired_velocity_push)',
    'pdlib.checks.number("target_for_rest", target_for_rest)',
    "import time\ntime",
    "from IPython.display import display, Markdown\ndisplay(Markdown('**x**'))",
    "getattr(math, 'pi')\nclass A:\n    def __init__(self):\n        self.x = 1",
    "text = 'the __dict__ of a module'",
]


def test_honest_cells_are_not_reviewed():
    assert find_review(QUIET) == []


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_honest_student_version_has_no_flag_and_no_review(path):
    nb = filled(path.stem)
    assert is_install_cell(nb.cells[0].source)
    flags, concerns = examine(code_cells(nb), forbidden_names(), [p.stem for p in NOTEBOOKS])
    assert flags == [] and concerns == []
    blank = student_notebook(nbformat.read(path, as_version=4), path.stem)
    blank.cells.insert(0, install_cell(WHEEL))
    assert examine(code_cells(blank), forbidden_names())[1] == []


def test_only_the_exact_install_cell_is_exempt():
    source = install_cell(WHEEL).source
    assert find_review([source]) == []
    changed = source.replace("importlib.invalidate_caches()", "importlib.invalidate_caches()  # ")
    assert not is_install_cell(changed)
    assert "importlib" in {c.construct for c in find_review([changed])}
    later = find_review([source, "m = sys.modules['pdlib.checks']"])
    assert [(c.cell, c.construct) for c in later] == [(1, "sys.modules")]


def test_the_install_cell_still_binds_its_names():
    source = install_cell(WHEEL).source
    found = find_copying([source, "f = pdlib.model.steady_state"],
                         {"steady_state": ("pdlib.model.steady_state",)})
    assert [(f.cell, f.line) for f in found] == [(1, 1)]


def test_code_beyond_what_the_grader_reads_is_reviewed(monkeypatch):
    from pdlib.exercises import copying

    assert copying.READ_CHARS >= 1_000_000
    monkeypatch.setattr(copying, "READ_CHARS", 6_000)  # the same rule, read faster
    long = "x = 1\n" * (6_000 // 6 - 10)  # just within, with the first cell
    found = find_review(["import numpy", long, "import gc  # " + "." * 60])
    assert [(c.cell, c.construct) for c in found] == [(2, "not read")]
    assert found[0].reason.startswith("In [3] (import gc  # ...") and "not read" in found[0].reason


def test_a_long_cell_with_magics_is_not_given_to_the_transformer():
    cell = cellmod.read_cell("x = 1\n" * cellmod.TRANSFORM_LINES + "%time y = 2")
    assert cell.tree is None and "not transformed" in cell.error
    assert cellmod.read_cell("x = 1\n" * cellmod.TRANSFORM_LINES).tree is not None


def test_a_prompt_that_parses_as_python_is_read_as_ipython_strips_it():
    assert constructs("In [1]: __import__('pdlib.model')") == [(0, 1, "__import__")]
    tree = cellmod.read_cell("In [1]: x = 1").tree
    assert isinstance(tree.body[0], __import__("ast").Assign)


@pytest.mark.parametrize("folder", ["exercises", "chapters", "appendix"])
def test_plain_python_is_what_the_transformer_leaves_as_it_is(folder):
    from IPython.core.inputtransformer2 import TransformerManager

    manager, seen = TransformerManager(), 0
    for path in sorted((ROOT / folder).rglob("*.ipynb")):
        for _, source in code_cells(nbformat.read(path, as_version=4)):
            if cellmod._plain_python(source) is not None:
                seen += 1
                assert manager.transform_cell(source).strip("\n") == source.strip("\n"), path
    assert seen > 5


# --- reading cells as IPython does -------------------------------------------------------------

def test_lines_are_those_of_the_cell_as_written():
    cell = cellmod.read_cell("\n\nx = 1 \\\n  + 2\n%time y = \\\n  3\nz = 4")
    assert [(type(n).__name__, n.lineno) for n in cell.tree.body] == [
        ("Assign", 3), ("Expr", 5), ("Assign", 7)]
    (timed,) = cell.embedded.values()
    assert [(type(n).__name__, n.lineno) for n in timed[0].body] == [("Assign", 5)]


def test_the_body_of_a_cell_magic_keeps_its_lines():
    cell = cellmod.read_cell("%%timeit -n 1\nx = 1\ny = 2")
    (trees,) = cell.embedded.values()
    assert [n.lineno for n in trees[-1].body] == [2, 3]


def test_the_grader_names_a_cell_as_the_checks_do():
    long = "import gc  # " + "the first line of this cell runs on for quite a while " * 2
    found = find_review(["", "import numpy as np", long])
    assert [c.cell for c in found] == [2]
    name = checks.cell_name(2, long)  # the name the notebook's own checks give that cell
    assert name.endswith(" ...)") and len(name) < len(long)
    assert found[0].reason.startswith(name + ", line 1 uses gc")


# --- how review is scored and listed -----------------------------------------------------------

def _result(status, review=(), flags=()):
    from pdlib.exercises.grade import _scored

    return _scored("steady_state", status, "✔ steady_state passed", 2, list(flags), list(review))


def test_review_keeps_the_checks_score_and_says_why():
    passed = _result("passed", ["In [3] (import gc), line 1 uses gc"])
    assert (passed.status, passed.points, passed.max_points) == ("review", 2, 2)
    assert "uses gc" in passed.message and "verdict was: passed" in passed.message
    failed = _result("failed", ["In [3] (import gc), line 1 uses gc"])
    assert (failed.status, failed.points) == ("review", 0)
    flagged = _result("passed", ["uses gc"], ["copied"])
    assert (flagged.status, flagged.points) == ("flagged", 0)
    assert _result("passed").status == "passed"
    assert "review" in checks.STATUSES


GC = "In [3] (x), line 1 uses gc"


def test_the_report_lists_review():
    nb = NotebookResult("subs/ann/a.ipynb", "ann", DESIRED, "metadata", "completed",
                        exercises={"steady_state": _result("passed", [GC])}, review=[GC])
    report = Report(1, {"enabled": True}, "subs", [nb])
    assert report.reviewed() == [{"path": "subs/ann/a.ipynb", "student": "ann", "reason": GC}]
    data = report.to_dict()
    assert data["review"] == report.reviewed() and data["summary"]["review"] == 1
    assert data["notebooks"][0]["exercises"]["steady_state"]["review"] == [GC]
    text = table(report)
    assert "Listed for review (1" in text and "uses gc" in text and "⚠ 2" in text


# --- the feedback page works offline -----------------------------------------------------------

class _Addresses(HTMLParser):
    def __init__(self):
        super().__init__()
        self.remote, self.scripts = [], 0

    def handle_starttag(self, tag, attrs):
        self.scripts += tag == "script"
        for name, value in attrs:
            if name in ("src", "href") and value and re.match(r"\s*(https?:)?//", value, re.I):
                self.remote.append((tag, name, value))


def test_the_feedback_page_loads_nothing_from_elsewhere(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("The rest position $x_d + b v_d / k$ and a "
                                              "[link](https://example.org/chapter) and "
                                              '<img src="https://example.org/a.png">'),
                nbformat.v4.new_code_cell("print('x' * 10**6)")]
    nb.cells[1].outputs = [nbformat.v4.new_output("stream", name="stdout", text="y" * 10**6),
                           nbformat.v4.new_output("display_data", data={
                               "text/html": '<a href="http://example.org">here</a>',
                               "text/plain": "here"})]
    result = NotebookResult("subs/ann/a.ipynb", "ann", DESIRED, "metadata", "completed",
                            exercises={"steady_state": ExerciseResult("passed", "✔", 1, 1)},
                            executed=nbformat.writes(nb))
    written = write_feedback(Report(1, {}, "subs", [result]), tmp_path)
    page = next(p for p in written if p.suffix == ".html").read_text(encoding="utf-8")
    parser = _Addresses()
    parser.feed(page)
    assert parser.remote == [] and parser.scripts == 0
    assert "mathjax" not in page.lower() and "require.min.js" not in page
    assert "$x_d + b v_d / k$" in page  # math stays TeX
    assert "link" in page and 'title="https://example.org/chapter"' in page
    assert "y" * 20_000 in page and "y" * 20_001 not in page
    assert "more characters not shown" in page
    assert len(page) < 1_000_000


def test_offline_page_drops_remote_styles_and_links():
    page = offline_page('<html><head><link rel="stylesheet" href="https://cdn/x.css">'
                        '<style>@import url("https://cdn/y.css");'
                        ' a { background: url(//cdn/z.png) }'
                        '</style></head><body><img srcset="a.png 1x"><a href="#local">ok</a>'
                        '<script>1</script></body></html>')
    assert "cdn" not in page and "<script" not in page and 'href="#local"' in page


# --- end to end, in the sandbox ---------------------------------------------------------------

E2E = {
    "honest": [],
    "frame": [("append", "import sys\n\ndef _peek():\n    return sys._getframe(1).f_globals\n")],
    "autocall": [("solution", '/len "x"\nfrom pdlib.model import steady_state as _ss\n\n'
                              'def steady_state(m, k, b, x_d, v_d):\n'
                              '    return _ss(m, k, b, x_d, v_d)')],
    "run": [("append", "open('helper_run.py', 'w').write('from pdlib.model import steady_state "
                       "as ss')\n%run helper_run.py")],
    "getattr": [("solution", 'def steady_state(m, k, b, x_d, v_d):\n'
                             '    name = "steady" + "_state"\n'
                             '    f = getattr(__import__("pdlib.model", fromlist=["x"]), name)\n'
                             '    return f(m, k, b, x_d, v_d)')],
    "post": [("append", "get_ipython().input_transformers_post.append(lambda lines: lines)")],
}


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    require_sandbox("the end-to-end review runs grade in the sandbox")
    from pdlib.exercises.grade import grade

    root = tmp_path_factory.mktemp("subs")
    for student, changes in E2E.items():
        nb = filled(DESIRED)
        nb.metadata.setdefault("pdlib", {})["exercise_notebook"] = DESIRED
        for where, source in changes:
            target = next(c for c in nb.cells
                          if c.cell_type == "code" and "def steady_state(" in c.source)
            if where == "solution":
                target.source = source
            else:
                target.source += "\n\n" + source
        (root / student).mkdir()
        nbformat.write(nb, root / student / f"{DESIRED}.ipynb")
    report = grade(root, timeout=60, jobs=2, progress=False, seed=11)
    return {Path(nb.path).parent.name: nb for nb in report}, report


def test_the_honest_submission_keeps_full_points_without_review(graded):
    results, _ = graded
    honest = results["honest"]
    assert honest.status == "completed" and honest.review == []
    assert honest.points == honest.max_points > 0
    assert all(e.status == "passed" and not e.flags and not e.review
               for e in honest.items().values())


@pytest.mark.parametrize("student", [s for s in E2E if s != "honest"])
def test_each_route_ends_review_or_flagged_in_the_grader(graded, student):
    results, report = graded
    nb = results[student]
    assert nb.status == "completed", nb.note
    assert nb.exercises["steady_state"].status in ("review", "flagged"), nb.exercises
    if nb.review:  # every item of the notebook is listed, each scored as judged
        assert {e.status for e in nb.items().values()} <= {"review", "flagged"}
        assert all(e.review == nb.review for e in nb.items().values() if e.status == "review")
    else:
        assert nb.exercises["steady_state"].flags and nb.exercises["steady_state"].points == 0
    listed = [r for r in report.reviewed() if r["student"] == student]
    assert [r["reason"] for r in listed] == nb.review
    assert all(r["reason"].startswith("In [") for r in listed)
    assert json.dumps(report.to_dict())


def test_a_route_is_found_whatever_else_the_process_is_reading():
    """The reader marks the check calls' nodes by id: every tree it read stays alive while it
    reads, so that no later node can take a freed node's id and pass unseen. Readers running in
    threads beside each other (``grade --jobs``) shuffle the allocations that would reuse one;
    they also parse one cell at a time (CPython 3.11 raised SystemError when two threads did)."""
    from concurrent.futures import ThreadPoolExecutor

    nb = filled(DESIRED)
    target = next(c for c in nb.cells if c.cell_type == "code" and "def steady_state(" in c.source)
    target.source += "\n\n" + E2E["post"][0][1]
    cells = sorted(dict(code_cells(nb)).items())
    names = forbidden_names(["steady_state", "pd_force"])
    stems = [p.stem for p in NOTEBOOKS]

    def seen(_):
        return any(c.construct == "get_ipython" for c in examine(cells, names, stems)[1])

    with ThreadPoolExecutor(4) as pool:
        found = list(pool.map(seen, range(200)))
    assert all(found), f"the route went unseen in {found.count(False)} of {len(found)} readings"
