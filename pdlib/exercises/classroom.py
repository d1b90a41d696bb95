"""GitHub Classroom: a template repository whose workflow grades each push with pdlib.

:func:`write_template` writes the template of a Classroom assignment: the student notebooks
under ``exercises/`` and ``.github/workflows/classroom.yml`` (:func:`workflow`). On every push
the workflow installs the published pdlib wheel with its ``grader`` extra, grades the notebooks
into ``report.json`` (in bubblewrap where the runner has it, ``--no-sandbox`` otherwise), then
runs one ``classroom-resources/autograding-command-grader@v1`` step per exercise and question,
each asking :func:`item_passed` (``python -m pdlib.exercises item-passed report.json NAME``)
whether that item earned its points, and hands the steps' results to
``classroom-resources/autograding-grading-reporter@v1``, which Classroom reads.

A student can edit the workflow in their own repository, so these scores are feedback: the
grade comes from the instructor's own run of the grader (or from Gradescope).
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import yaml

from .grade import item_points, items_of

__all__ = ["item_passed", "step_id", "workflow", "write_template"]

#: Where the template keeps the notebooks, and the report the workflow writes.
NOTEBOOKS = "exercises"
REPORT = "report.json"

_SANDBOX_TEST = ("python -c \"import sys; from pdlib.exercises import sandbox; "
                 "sys.exit(0 if sandbox.available()[0] else 1)\"")


def step_id(item: str) -> str:
    """A step id for ``item`` (letters, digits, ``_`` and ``-``, starting with a letter or ``_``).

    >>> step_id("steady_state"), step_id("1st-try")
    ('steady_state', '_1st-try')
    """
    text = re.sub(r"[^A-Za-z0-9_-]", "_", item)
    return text if re.match(r"^[A-Za-z_]", text) else "_" + text


def workflow(items, wheel_url: str, python: str = "3.11") -> dict:
    """The Classroom workflow, as data (``yaml.safe_dump`` writes it).

    Parameters
    ----------
    items : list of (str, int)
        Each exercise and question, with its points, in the order the steps run.
    wheel_url : str
        The published wheel of pdlib.
    python : str
        The runner's Python version.
    """
    ids = [step_id(name) for name, _ in items]
    if len(set(ids)) != len(ids):
        raise ValueError("two items give the same step id")
    steps = [
        {"name": "Check out the notebooks", "uses": "actions/checkout@v4"},
        {"uses": "actions/setup-python@v5", "with": {"python-version": python}},
        {"name": "Install the grader",
         "run": "(sudo apt-get update -q && sudo apt-get install -y -q bubblewrap) "
                "|| echo 'no bubblewrap: grading without a sandbox'\n"
                f'python -m pip install "pdlib[grader] @ {wheel_url}"\n'},
        {"name": "Grade the notebooks",
         "run": f"if {_SANDBOX_TEST}; then\n"
                f"  python -m pdlib.exercises grade {NOTEBOOKS} --json {REPORT}\n"
                f"else\n"
                f"  python -m pdlib.exercises grade {NOTEBOOKS} --json {REPORT} --no-sandbox\n"
                f"fi\n"},
    ]
    for (name, points), sid in zip(items, ids):
        steps.append({"name": name, "id": sid,
                      "uses": "classroom-resources/autograding-command-grader@v1",
                      "with": {"test-name": name,
                               "command": f"python -m pdlib.exercises item-passed {REPORT} {name}",
                               "timeout": 1, "max-score": int(points)}})
    steps.append({"name": "Autograding Reporter",
                  "uses": "classroom-resources/autograding-grading-reporter@v1",
                  "env": {f"{sid.upper().replace('-', '_')}_RESULTS":
                          "${{ steps." + sid + ".outputs.result }}" for sid in ids},
                  "with": {"runners": ",".join(ids)}})
    return {"name": "Autograding",
            "on": {"push": None, "workflow_dispatch": None, "repository_dispatch": None},
            "permissions": {"checks": "write", "actions": "read", "contents": "read"},
            "jobs": {"run-autograding-tests": {
                "runs-on": "ubuntu-latest",
                "if": "github.actor != 'github-classroom[bot]'",
                "steps": steps}}}


def _yaml(data: dict) -> str:
    text = yaml.safe_dump(data, sort_keys=False, width=100, allow_unicode=True)
    return text.replace("push: null", "push:").replace("workflow_dispatch: null",
                                                       "workflow_dispatch:").replace(
        "repository_dispatch: null", "repository_dispatch:")


def write_template(notebooks, destination, wheel_url: str) -> Path:
    """Write the Classroom template into ``destination`` (see the module docstring).

    Parameters
    ----------
    notebooks : path
        The student versions of the exercise notebooks (a folder of ``.ipynb``).
    destination : path
        The template's folder; written anew.
    wheel_url : str
        The published wheel of pdlib, which the workflow installs.
    """
    notebooks, destination = Path(notebooks), Path(destination)
    paths = sorted(notebooks.glob("*.ipynb"))
    if not paths:
        raise ValueError(f"no student notebooks in {notebooks}")
    shutil.rmtree(destination, ignore_errors=True)
    (destination / NOTEBOOKS).mkdir(parents=True)
    items = []
    for path in paths:
        shutil.copy2(path, destination / NOTEBOOKS / path.name)
        items += [(name, item_points(name)) for name in items_of(path.stem)]
    flow = destination / ".github" / "workflows" / "classroom.yml"
    flow.parent.mkdir(parents=True)
    flow.write_text("# Written by `make publish`: grades every push with pdlib. The scores are "
                    "feedback;\n# the grade comes from the instructor's own run of the grader.\n"
                    + _yaml(workflow(items, wheel_url)), encoding="utf-8")
    (destination / ".gitignore").write_text(f"{REPORT}\n.ipynb_checkpoints/\n")
    (destination / "README.md").write_text(
        "# Exercises\n\nWork in the notebooks of `exercises/` and push: the Autograding check "
        "of every push grades them and shows, per exercise and question, whether it earned its "
        "points. That score is feedback; your grade comes from your instructor.\n")
    return destination


def item_passed(report, item: str) -> int:
    """0 if ``item`` earned its full points in a ``--json`` report's counted copies, else 1.

    Prints the item's status and message, for the Classroom step's log.
    """
    try:
        data = json.loads(Path(report).read_text(encoding="utf-8"))
        notebooks = data["notebooks"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        print(f"{item}: no readable report {report} ({exc})")
        return 1
    for nb in notebooks:
        if not nb.get("counted", True):
            continue
        result = {**nb.get("exercises", {}), **nb.get("questions", {})}.get(item)
        if result is not None:
            passed = result["points"] >= result["max_points"] > 0
            print(f"{item}: {result['status']} {result['points']}/{result['max_points']}\n"
                  f"{result['message']}")
            return 0 if passed else 1
    print(f"{item}: not in {report} (is its notebook in {NOTEBOOKS}/?)")
    return 1
