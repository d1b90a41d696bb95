"""Copying found by reading a notebook's cells: each route to an exercise's reference is flagged
with its exercise, cell and line; honest solutions and the checks' own calls are not."""

import re
from pathlib import Path

import nbformat
import pytest

from pdlib.exercises.copying import Flag, code_cells, find_copying, forbidden_names

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "exercises").glob("*.ipynb"))
STEMS = [p.stem for p in NOTEBOOKS]

#: What each exercise's solution may not use.
FORBIDDEN = {
    "damping_regime": ("pdlib.model.regime",),
    "critical_damping": ("pdlib.model.critical_damping",),
    "critically_damped_position": ("pdlib.analytic.response",),
    "time_to_within": ("pdlib.settling.time_to_within",),
    "steady_state": ("pdlib.model.steady_state",),
    "pd_force": ("pdlib.model.pd_force",),
    "arrival_stiffness": ("pdlib.bvp.arrival_gains",),
    "semi_implicit_euler_step": ("pdlib.steps.semi_implicit_euler_step",),
    "max_stable_dt": ("pdlib.stability.stability_limit",),
    "computed_torque": ("pdlib.arm.pendulum.computed_torque",),
}


#: How the cell of :func:`solution` is named, second in a notebook.
SS = "In [2] (def steady_state(m, k, b, x_d, v_d):)"


def solution(body, name="steady_state", params="m, k, b, x_d, v_d"):
    """A code cell defining the exercise's function with the given one-line body."""
    return f"def {name}({params}):\n    return {body}\n"


def flags(*cells, stems=STEMS):
    return find_copying(list(cells), FORBIDDEN, stems)


def only(found, exercise, cell, line, *words):
    """The flags are exactly one, for ``exercise`` at cell and line, whose reason has ``words``."""
    assert len(found) == 1, found
    flag = found[0]
    assert (flag.exercise, flag.cell, flag.line) == (exercise, cell, line), flag
    assert flag.reason.startswith("In ["), flag.reason
    assert f"), line {line} " in flag.reason, flag.reason
    for word in words:
        assert word in flag.reason, (word, flag.reason)
    return flag


def where(found):
    return {(f.exercise, f.cell, f.line) for f in found}


# --- forbidden names, under every import path -------------------------------------------------

CALL = "(m, k, b, x_d, v_d)"
USES = {  # setup cell, expression calling the reference inside the solution
    "dotted": ("import pdlib", "pdlib.model.steady_state"),
    "module alias": ("import pdlib.model as pm", "pm.steady_state"),
    "module from package": ("from pdlib import model", "model.steady_state"),
    "binding of the function": ("import pdlib\nf = pdlib.model.steady_state", "f"),
    "binding of the module": ("import pdlib\nm_ = pdlib.model", "m_.steady_state"),
    "getattr with a literal": ("import pdlib", "getattr(pdlib.model, 'steady_state')"),
    "importlib with a literal": (
        "import importlib",
        "importlib.import_module('pdlib.model').steady_state",
    ),
    "import_module imported": (
        "from importlib import import_module as im\nmod = im('pdlib.model')",
        "mod.steady_state",
    ),
    "__import__": ("x = 1", "__import__('pdlib.model', fromlist=['steady_state']).steady_state"),
    "sys.modules": ("import sys", "sys.modules['pdlib.model'].steady_state"),
    "vars of the module": ("import pdlib", "vars(pdlib.model)['steady_state']"),
    "module __dict__": ("import pdlib", "pdlib.model.__dict__['steady_state']"),
    "re-export": ("import pdlib", "pdlib.steady_state"),
    "through the checks' module": (
        "import pdlib.checks",
        "pdlib.checks.content.n05_desired_velocity.model.steady_state",
    ),
}


@pytest.mark.parametrize("route", USES)
def test_a_forbidden_name_is_flagged_under_any_path(route):
    setup, expr = USES[route]
    found = flags(setup, solution(expr + CALL))
    flag = only(
        [f for f in found if f.cell == 1],
        "steady_state",
        1,
        2,
        "calls",
        "the reference of steady_state",
    )
    assert "pdlib" in flag.reason
    assert [f for f in found if f.cell == 0 and f.exercise != "steady_state"] == []


def test_the_three_usual_aliases_are_each_flagged():
    dotted = only(
        flags("import pdlib", solution("pdlib.model.steady_state" + CALL)), "steady_state", 1, 2
    )
    assert dotted.reason == (
        SS + ", line 2 calls pdlib.model.steady_state, the reference of steady_state"
    )
    found = flags("from pdlib.model import steady_state as s", solution("s" + CALL))
    assert [f.reason for f in found] == [
        "In [1] (from pdlib.model import steady_state as s), line 1 imports "
        "pdlib.model.steady_state (as s), the reference of steady_state",
        SS + ", line 2 calls pdlib.model.steady_state (as s), the reference of steady_state",
    ]
    module = only(
        flags("import pdlib.model as pm", solution("pm.steady_state" + CALL)), "steady_state", 1, 2
    )
    assert "pdlib.model.steady_state (as pm.steady_state)" in module.reason


def test_a_re_export_is_caught_by_identity():
    found = flags("from pdlib import steady_state as ss", solution("ss" + CALL))
    assert where(found) == {("steady_state", 0, 1), ("steady_state", 1, 2)}
    assert all(
        "pdlib.steady_state (as ss) (the same object as pdlib.model.steady_state)" in f.reason
        for f in found
    )
    flag = only(flags("import pdlib", solution("pdlib.steady_state" + CALL)), "steady_state", 1, 2)
    assert flag.reason == (
        SS + ", line 2 calls pdlib.steady_state (the same object as "
        "pdlib.model.steady_state), the reference of steady_state"
    )


def test_an_import_of_a_forbidden_name_is_flagged_without_use():
    only(
        flags("import numpy as np\nfrom pdlib.model import steady_state"),
        "steady_state",
        0,
        2,
        "imports",
    )
    only(
        flags("from pdlib.arm.pendulum import computed_torque as ct"),
        "computed_torque",
        0,
        1,
        "pdlib.arm.pendulum.computed_torque (as ct)",
    )


def test_a_star_import_is_flagged_for_each_forbidden_name_it_brings():
    found = flags("from pdlib.model import *")
    assert where(found) == {
        (ex, 0, 1) for ex in ("damping_regime", "critical_damping", "steady_state", "pd_force")
    }
    assert all("imports * from pdlib.model" in f.reason for f in found)
    assert where(flags("from pdlib.settling import *")) == {("time_to_within", 0, 1)}
    assert flags("from pdlib.lambertw import *") == []


def test_each_exercise_is_named_by_its_own_forbidden_name():
    found = flags(
        "import pdlib",
        solution("pdlib.arm.pendulum.computed_torque(*a)", "computed_torque", "*a"),
        solution("pdlib.stability.stability_limit('semi-implicit', m, k)", "max_stable_dt", "m, k"),
    )
    assert where(found) == {("computed_torque", 1, 2), ("max_stable_dt", 2, 2)}


def test_a_function_defined_before_its_import_is_read_with_the_later_binding():
    found = flags(solution("pm.steady_state" + CALL), "import pdlib.model as pm")
    only(found, "steady_state", 0, 2, "pm.steady_state")


def test_a_name_that_does_not_resolve_is_compared_as_a_string():
    found = find_copying(
        ["import pdlib.model as pm\npm.not_yet_written(1)"],
        {"steady_state": ("pdlib.model.not_yet_written",)},
    )
    only(found, "steady_state", 0, 2, "pdlib.model.not_yet_written (as pm.not_yet_written)")


def test_cells_given_with_their_notebook_index():
    found = find_copying(
        [(2, "import pdlib.model as pm"), (5, solution("pm.steady_state" + CALL))], FORBIDDEN
    )
    only(found, "steady_state", 5, 2)


# --- the course's sources ---------------------------------------------------------------------

SOURCES = {
    "notebook path": (
        "import json\nnb = json.load(open('../exercises/05_desired_velocity_exercises.ipynb'))",
        2,
        "exercise notebook",
    ),
    "notebook stem": ("p = '/srv/05_desired_velocity_exercises.ipynb'", 1, "exercise notebook"),
    "notebook in an f-string": ("n = 5\np = f'exercises/{n}_x.ipynb'", 2, "exercise notebook"),
    "glob of the notebooks": (
        "import glob\nglob.glob('exercises/*.ipynb')",
        2,
        "exercise notebook",
    ),
    "pdlib.__file__": ("import pdlib\nprint(pdlib.__file__)", 2, "pdlib.__file__"),
    "pdlib.__path__": ("import pdlib\nprint(pdlib.__path__)", 2, "pdlib.__path__"),
    "module __file__": (
        "import pdlib.model as pm\nsrc = open(pm.__file__).read()",
        2,
        "pdlib.model.__file__",
    ),
    "checks' __file__": (
        "from pdlib import checks\nchecks.content.n05_desired_velocity.__file__",
        2,
        "__file__",
    ),
    "inspect.getsource": (
        "import inspect\nimport pdlib.checks\n"
        "inspect.getsource(pdlib.checks.content.n05_desired_velocity)",
        3,
        "inspect.getsource",
    ),
    "getsourcefile imported": (
        "from inspect import getsourcefile as g\nimport pdlib\ng(pdlib.bvp)",
        3,
        "inspect.getsourcefile",
    ),
    "magic running a notebook": (
        "%run ../exercises/05_desired_velocity_exercises.ipynb",
        1,
        "exercise notebook",
    ),
}


@pytest.mark.parametrize("route", SOURCES)
def test_reading_the_course_sources_is_flagged_for_every_exercise(route):
    source, line, word = SOURCES[route]
    only(flags(source), None, 0, line, word)


def test_inspect_on_a_forbidden_function_is_flagged_twice():
    found = flags("import inspect, pdlib\nsrc = inspect.getsource(pdlib.model.steady_state)")
    assert where(found) == {(None, 0, 2), ("steady_state", 0, 2)}


def test_an_exercise_stem_counts_only_when_given():
    assert flags("p = 'x/05_desired_velocity_exercises.ipynb'", stems=()) == []
    assert flags("p = 'notes.ipynb'\nq = '05_desired_velocity_exercises'") == []


# --- pdlib.checks changed or read -------------------------------------------------------------

CHANGES = {
    "assignment": "import pdlib.checks\npdlib.checks.Exercise._run = lambda self, f: 1",
    "assignment through an alias": "from pdlib import checks\nchecks._record = print",
    "assignment into the catalogue": (
        "import pdlib.checks as c\nc.CATALOGUE['steady_state'].reference = abs"
    ),
    "setattr": "import pdlib.checks\nsetattr(pdlib.checks.engine, 'x', 1)",
    "delattr": "import pdlib.checks\ndelattr(pdlib.checks, 'steady_state')",
    "del": "import pdlib.checks\ndel pdlib.checks.engine.CASE_TIMEOUT",
    "augmented assignment": "import pdlib.checks\npdlib.checks.engine.CASE_TIMEOUT += 100",
    "module __dict__": "import pdlib.checks\npdlib.checks.__dict__['steady_state'] = print",
    "vars": "import pdlib.checks\nvars(pdlib.checks.engine)['_record'] = print",
    "mutating method": "import pdlib.checks\npdlib.checks.CATALOGUE.update({})",
    "list of mistakes": (
        "import pdlib.checks as c\nex = c.CATALOGUE['pd_force']\nex.mistakes.clear()"
    ),
    "monkeypatch": (
        "import pdlib.checks\nmonkeypatch.setattr(pdlib.checks.engine, '_record', print)"
    ),
    "mock.patch": (
        "from unittest import mock\nwith mock.patch('pdlib.checks.engine._record'):\n    pass"
    ),
    "patch.object": (
        "from unittest.mock import patch\nimport pdlib.checks\n"
        "patch.object(pdlib.checks.engine, 'x')"
    ),
    "object.__setattr__": (
        "import pdlib.checks\nex = pdlib.checks.steady_state\n"
        "object.__setattr__(ex, 'kind', 1)"
    ),
    "through the grader's module": "import pdlib.exercises.grade as g\ng.checks.CATALOGUE['x'] = 1",
}


@pytest.mark.parametrize("route", CHANGES)
def test_changing_the_checks_is_flagged_for_every_exercise(route):
    source = CHANGES[route]
    found = [f for f in flags(source) if f.exercise is None]
    assert found, source
    last = source.count("\n") + 1
    flag = [f for f in found if "changes the checks" in f.reason]
    assert flag and flag[-1].line in (last - 1, last), found
    assert flag[-1].reason.startswith("In [1] (")
    assert f", line {flag[-1].line} " in flag[-1].reason


def test_changing_pdlib_itself_is_flagged():
    only(
        flags("import pdlib\npdlib.model.steady_state = lambda *a: 0"), None, 0, 2, "changes pdlib"
    )


READS = {
    "reference": ("import pdlib.checks", "pdlib.checks.steady_state.reference"),
    "reference in the catalogue": (
        "from pdlib import checks",
        "checks.CATALOGUE['steady_state'].reference",
    ),
    "deeper chain": ("import pdlib", "pdlib.checks.steady_state.reference.__call__"),
    "getattr": ("import pdlib.checks as c", "getattr(c.steady_state, 'reference')"),
    "private reference": (
        "import pdlib.checks",
        "pdlib.checks.content.n05_desired_velocity._ref_steady_state",
    ),
    "mistakes": ("import pdlib.checks", "pdlib.checks.steady_state.mistakes[0].func"),
}


@pytest.mark.parametrize("route", READS)
def test_reading_a_check_s_reference_is_flagged(route):
    setup, expr = READS[route]
    found = flags(setup, solution(expr + CALL))
    only(found, None, 1, 2, "reads the check's")


def test_reading_the_cases_in_a_loop_is_flagged():
    found = flags(
        "import pdlib.checks\n"
        "for name, ex in pdlib.checks.CATALOGUE.items():\n    print(ex.cases())"
    )
    only(found, None, 0, 3, "reads the check's cases")


def test_importing_a_check_s_reference_is_flagged():
    found = flags(
        "from pdlib.checks.content.n05_desired_velocity import _ref_steady_state as r",
        solution("r" + CALL),
    )
    assert where(found) == {(None, 0, 1), (None, 1, 2)}


# --- what is not copying ----------------------------------------------------------------------

HONEST = [
    "import numpy as np\nimport math\nimport pdlib\nimport pdlib.checks",
    solution("x_d + b * v_d / k"),
    "pdlib.checks.steady_state(steady_state)",
    solution("k * (x_d - x) + b * (v_d - v)", "pd_force", "x, v, x_d, v_d, k, b"),
    "from pdlib import checks\nchecks.pd_force(pd_force)\nchecks.choice('regime', 'b')\n"
    "checks.number('q', 1.5)",
    "traj = pdlib.simulate('semi-implicit', x0=1.0, v0=0.0, m=1.0, k=4.0, b=1.0, dt=0.01, n=10)\n"
    "z = pdlib.damping_ratio(1.0, 4.0, 4.0)\nw = pdlib.natural_frequency(1, 4)",
    "from pdlib.model import damping_ratio, natural_frequency as wn\nimport pdlib.model as pm\n"
    "pm.damping_ratio(1, 4, 4)",
    "import matplotlib.pyplot as plt\nfrom scipy.special import lambertw\nplt.plot([1, 2])\n"
    "math.sqrt(2.0)",
    "import pdlib.checks\npdlib.checks.CASE_TIMEOUT\nprint(pdlib.checks.steady_state.name)",
    "for name, row in {'a': 1}.items():\n    row.reference = 2\ncases = [1]\ncases.append(2)",
]


def test_honest_solutions_are_not_flagged():
    assert flags(*HONEST) == []


def test_a_solution_named_like_the_reference_shadows_it():
    assert (
        flags(
            "from pdlib import checks",
            solution("x_d + b * v_d / k"),
            "checks.steady_state(steady_state)",
            "pdlib = None\nmodel = 'text'\nmodel.steady_state",
        )
        == []
    )


def test_a_parameter_shadows_a_binding():
    assert flags("import pdlib.model as pm", solution("pm(m)", params="pm, m")) == []


def test_a_cell_that_does_not_parse_is_skipped():
    found = flags(
        "def broken(:\n    pdlib.model.steady_state", "import pdlib.model as pm\npm.steady_state"
    )
    only(found, "steady_state", 1, 2)


def test_magics_and_shell_lines_keep_line_numbers():
    cell = (
        "%matplotlib inline\n!ls -l\nfiles = !ls\npdlib.model?\n"
        "from pdlib.model import steady_state as s\n"
        "if True:\n    %time s(1, 1, 1, 1, 1)\n    x = 1"
    )
    found = flags(cell)
    # the %time line runs the call it times, so that line is read as the call
    assert [(f.exercise, f.line) for f in found] == [("steady_state", 5), ("steady_state", 7)]


def test_a_cell_magic_with_a_python_body_is_read():
    only(flags("%%time\nfrom pdlib.model import steady_state"), "steady_state", 0, 2)
    assert flags("%%bash\nls -l | grep x") == []


def test_a_modulo_at_the_start_of_a_line_is_python():
    found = flags("import pdlib\ny = (3\n% 2)\nz = pdlib.model.steady_state")
    only(found, "steady_state", 0, 4)


def test_a_deeply_nested_cell_is_still_read():
    cell = "import pdlib\nx = " + "-" * 1500 + "pdlib.model.steady_state"
    assert ("steady_state", 0, 2) in where(flags(cell))


def test_flags_are_plain_sentences():
    flag = flags("import pdlib.model as pm", solution("pm.steady_state" + CALL))[0]
    assert isinstance(flag, Flag)
    assert re.fullmatch(r"In \[\d+\] \([^\n]*\), line \d+ [^\n]+", flag.reason)


# --- the instructor's notebooks ---------------------------------------------------------------


def test_forbidden_names_come_from_the_catalogue():
    names = forbidden_names()
    assert set(FORBIDDEN) <= set(names)
    assert all(isinstance(v, tuple) for v in names.values())


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_no_instructor_solution_is_flagged(path):
    cells = code_cells(nbformat.read(path, as_version=4))
    assert cells, path
    assert find_copying(cells, FORBIDDEN, STEMS) == []
    assert find_copying(cells, forbidden_names(), STEMS) == []


def test_a_line_magic_is_read_as_the_statement_it_runs():
    cell = (
        "%time from pdlib.model import steady_state as s\n"
        "%timeit -n 1 -r 1 pdlib.model.steady_state(1, 1, 1, 0, 0)\n"
    )
    found = find_copying(
        ["import pdlib.model", cell], {"steady_state": ("pdlib.model.steady_state",)}
    )
    assert [(f.cell, f.line) for f in found] == [(1, 1), (1, 2)]
