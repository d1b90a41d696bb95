"""The GitHub Classroom template: its workflow validates and grades through ``item-passed``."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pdlib.exercises.__main__ import main
from pdlib.exercises.classroom import item_passed, step_id, workflow, write_template
from pdlib.exercises.grade import item_points, items_of
from pdlib.exercises.student import write_student_versions

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
WHEEL = "https://raw.githubusercontent.com/o/r/published/wheels/pdlib-1.0-py3-none-any.whl"


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    base = tmp_path_factory.mktemp("classroom")
    write_student_versions(ROOT / "exercises", base / "student")
    return write_template(base / "student", base / "classroom", WHEEL)


def _check(*paths):
    return subprocess.run([str(BIN / "check-jsonschema"), "--builtin-schema",
                           "vendor.github-workflows", *map(str, paths)],
                          capture_output=True, text=True, timeout=120)


def test_the_classroom_workflow_is_a_valid_github_workflow(template):
    flow = template / ".github" / "workflows" / "classroom.yml"
    run = _check(flow)
    assert run.returncode == 0, run.stdout + run.stderr
    broken = template / "broken.yml"
    broken.write_text(flow.read_text().replace("runs-on:", "runs_on:"))
    assert _check(broken).returncode != 0


def test_one_grading_step_per_item_and_a_reporter_of_them_all(template):
    data = yaml.safe_load((template / ".github" / "workflows" / "classroom.yml").read_text())
    on = data.get("on", data.get(True))
    assert set(on) == {"push", "workflow_dispatch", "repository_dispatch"}
    assert data["permissions"] == {"checks": "write", "actions": "read", "contents": "read"}
    steps = data["jobs"]["run-autograding-tests"]["steps"]
    install = next(s["run"] for s in steps if s.get("name") == "Install the grader")
    assert f'"pdlib[grader] @ {WHEEL}"' in install and "bubblewrap" in install
    grade = next(s["run"] for s in steps if s.get("name") == "Grade the notebooks")
    assert "--json report.json --no-sandbox" in grade and "sandbox.available()" in grade
    notebooks = sorted(p.stem for p in (template / "exercises").glob("*.ipynb"))
    assert notebooks == sorted(p.stem for p in (ROOT / "exercises").glob("*.ipynb"))
    items = [n for stem in notebooks for n in items_of(stem)]
    command_grader = "classroom-resources/autograding-command-grader@v1"
    graders = [s for s in steps if s.get("uses") == command_grader]
    assert [s["with"]["test-name"] for s in graders] == items
    for step, name in zip(graders, items):
        assert step["id"] == step_id(name)
        command = f"python -m pdlib.exercises item-passed report.json {name}"
        assert step["with"]["command"] == command
        assert step["with"]["max-score"] == item_points(name)
    reporter = steps[-1]
    assert reporter["uses"] == "classroom-resources/autograding-grading-reporter@v1"
    assert reporter["with"]["runners"].split(",") == [s["id"] for s in graders]
    assert reporter["env"] == {f"{s['id'].upper()}_RESULTS":
                               "${{ steps." + s["id"] + ".outputs.result }}" for s in graders}


def test_step_ids_are_unique_and_valid():
    with pytest.raises(ValueError, match="same step id"):
        workflow([("a.b", 1), ("a_b", 1)], WHEEL)
    assert step_id("9x") == "_9x"


def _report(path, items, counted=True):
    path.write_text(json.dumps({"notebooks": [{"counted": counted, "exercises": items,
                                               "questions": {}}]}))
    return path


def test_item_passed_reads_the_counted_copy(tmp_path, capsys):
    full = {"status": "passed", "points": 1, "max_points": 1, "message": "✔"}
    wrong = {"status": "failed", "points": 0, "max_points": 1, "message": "✘ wrong"}
    assert item_passed(_report(tmp_path / "a.json", {"steady_state": full}), "steady_state") == 0
    assert item_passed(_report(tmp_path / "b.json", {"steady_state": wrong}), "steady_state") == 1
    assert "wrong" in capsys.readouterr().out
    assert item_passed(_report(tmp_path / "c.json", {"steady_state": full}, counted=False),
                       "steady_state") == 1
    assert item_passed(tmp_path / "none.json", "steady_state") == 1
    assert main(["item-passed", str(tmp_path / "a.json"), "pd_force"]) == 1
    assert "not in" in capsys.readouterr().out
