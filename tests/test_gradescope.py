"""The Gradescope autograder: the bundle, and run_autograder in a root laid out like Gradescope's.

Each submission is graded by the bundle's own ``run_autograder`` script in a temporary
``AUTOGRADER_ROOT`` (``submission/`` in, ``results/results.json`` out), and every results file
is checked against a JSON schema written from Gradescope's specification
(``schemas/gradescope-results.schema.json``).
"""

import json
import os
import shutil
import stat
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import jsonschema
import nbformat
import pytest
from helpers import require_sandbox

from pdlib.exercises import gradescope
from pdlib.exercises.__main__ import main
from pdlib.exercises.grade import item_points, items_of
from pdlib.exercises.student import student_notebook

ROOT = Path(__file__).resolve().parents[1]
DESIRED = "05_desired_velocity_exercises"
SCHEMA = json.loads(
    (Path(__file__).parent / "schemas" / "gradescope-results.schema.json").read_text())
POINTS = sum(item_points(n) for n in items_of(DESIRED))
#: A user id no account and no process has here, for the unprivileged runs.
UID = 61234


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    base = tmp_path_factory.mktemp("gradescope")
    assert main(["gradescope", DESIRED, "-o", str(base / "autograder.zip")]) == 0
    return base / "autograder.zip"


def test_the_bundle_holds_setup_run_autograder_and_the_wheel(bundle):
    with zipfile.ZipFile(bundle) as zf:
        names = set(zf.namelist())
        wheel = next(n for n in names if n.startswith("wheels/") and n.endswith(".whl"))
        assert {"setup.sh", "run_autograder", "constraints.txt", wheel} == names
        for script in ("setup.sh", "run_autograder"):
            assert (zf.getinfo(script).external_attr >> 16) & 0o111 == 0o111
        setup = zf.read("setup.sh").decode()
        run = zf.read("run_autograder").decode()
        assert zf.read("constraints.txt") == (ROOT / "constraints.txt").read_bytes()
    assert setup.startswith("#!/usr/bin/env bash") and run.startswith("#!/usr/bin/env bash")
    assert f'"pdlib[grader] @ file://$PWD/{wheel}"' in setup and "-c constraints.txt" in setup
    assert "bubblewrap" in setup and "useradd --system" in setup
    assert gradescope.STUDENT_USER in setup
    assert f"gradescope-run {DESIRED}" in run and "AUTOGRADER_ROOT:-/autograder" in run
    assert subprocess.run(["bash", "-n", "-c", setup]).returncode == 0


def test_an_unknown_notebook_is_refused(tmp_path, capsys):
    assert main(["gradescope", "nope", "-o", str(tmp_path / "a.zip")]) == 2
    assert "not an exercise notebook" in capsys.readouterr().err


def _notebook(kind):
    source = nbformat.read(ROOT / "exercises" / f"{DESIRED}.ipynb", as_version=4)
    if kind == "right":
        return nbformat.writes(source)
    if kind == "blank":
        return nbformat.writes(student_notebook(source, DESIRED))
    if kind == "wrong":
        for cell in source.cells:
            if cell.cell_type == "code" and "def steady_state(" in cell.source:
                cell.source = (cell.source.split("### BEGIN SOLUTION")[0]
                               + "return x_d + b * v_d / m\n")
        return nbformat.writes(source)
    return '{"cells": [ not a notebook'


def _run_autograder(bundle, base, kind, env=None):
    root = base / kind
    (root / "source").mkdir(parents=True)
    with zipfile.ZipFile(bundle) as zf:
        zf.extractall(root / "source")
    (root / "submission").mkdir()
    if kind != "none":
        (root / "submission" / "my work.ipynb").write_text(_notebook(kind), encoding="utf-8")
    run = subprocess.run(["bash", str(root / "source" / "run_autograder")], cwd=root,
                         env={**os.environ, "AUTOGRADER_ROOT": str(root),
                              "PDLIB_PYTHON": sys.executable, "PYTHONPATH": str(ROOT),
                              **(env or {})},
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    data = json.loads((root / "results" / "results.json").read_text())
    jsonschema.validate(data, SCHEMA)
    return data


@pytest.fixture(scope="module")
def graded(bundle, tmp_path_factory):
    require_sandbox()
    base = tmp_path_factory.mktemp("roots")
    return {kind: _run_autograder(bundle, base, kind)
            for kind in ("right", "wrong", "blank", "broken", "none")}


def test_run_autograder_writes_schema_valid_results(graded):
    for kind, data in graded.items():
        assert [t["name"] for t in data["tests"]] == items_of(DESIRED), kind
        assert data["score"] == sum(t["score"] for t in data["tests"])
        assert sum(t["max_score"] for t in data["tests"]) == POINTS
        assert data["stdout_visibility"] == "hidden"
        assert "bubblewrap" in data["output"]


def test_each_submission_scores_as_graded(graded):
    assert graded["right"]["score"] == POINTS
    assert all(t["status"] == "passed" for t in graded["right"]["tests"])
    wrong = {t["name"]: t for t in graded["wrong"]["tests"]}
    assert graded["wrong"]["score"] == POINTS - 1 and wrong["steady_state"]["status"] == "failed"
    assert wrong["steady_state"]["output"]  # the check's message, shown to the student
    assert graded["blank"]["score"] == 0
    assert graded["broken"]["score"] == 0 and "unreadable" in graded["broken"]["output"]
    assert graded["none"]["score"] == 0 and "no .ipynb file" in graded["none"]["output"]


def _world_reachable(path: Path) -> bool:
    path = path.resolve()
    return all(p.stat().st_mode & stat.S_IXOTH for p in [path, *path.parents])


def test_without_bubblewrap_the_notebook_runs_as_a_user_who_cannot_write_results(bundle, tmp_path):
    if os.geteuid() != 0:
        pytest.skip("running as another user needs root")
    if not _world_reachable(Path(sys.executable)):
        pytest.skip(f"this Python ({Path(sys.executable).resolve()}) is not reachable by other "
                    f"users; Gradescope's /autograder/venv is")
    data = _run_autograder(bundle, tmp_path, "right",
                           {"PDLIB_GRADESCOPE_NO_BWRAP": "1", "PDLIB_GRADESCOPE_USER": str(UID)})
    assert data["score"] == POINTS and f"unprivileged user {UID}" in data["output"]


def test_the_unprivileged_user_cannot_write_results_and_is_killed_to_the_last_process(tmp_path):
    if os.geteuid() != 0 or not shutil.which("setpriv"):
        pytest.skip("needs root and setpriv")
    # a user id of this run's own: kill_user(UID) from a run beside this one (another xdist
    # worker, another checkout on the same machine) would otherwise kill this test's daemon
    uid = next(u for u in range(62000 + os.getpid() % 1000, 64000)
               if not gradescope.processes_of(u))
    results = tmp_path / "results"
    results.mkdir()
    os.chmod(results, 0o755)
    as_user = ["setpriv", f"--reuid={uid}", f"--regid={uid}", "--clear-groups", "--"]
    denied = subprocess.run([*as_user, "touch", str(results / "results.json")],
                            capture_output=True, text=True)
    assert denied.returncode != 0 and "Permission denied" in denied.stderr
    # a process that left its session, as a notebook's daemon would
    daemon = subprocess.Popen([*as_user, "setsid", "sleep", "300"], start_new_session=True)
    deadline = time.monotonic() + 10
    while not gradescope.processes_of(uid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert gradescope.processes_of(uid)
    assert gradescope.kill_user(uid) >= 1
    assert gradescope.processes_of(uid) == []
    daemon.wait(timeout=10)
    with pytest.raises(ValueError, match="root"):
        gradescope.kill_user(0)

