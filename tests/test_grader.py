"""The grader on a folder of right, wrong, blank, crashing, looping, damaged and copied submissions.

The real submissions are built from the instructor notebooks of ``exercises/`` (reference
solutions: full points) and their student versions (not attempted), and all graded in one run,
in the sandbox (without one on this machine those tests are skipped, unless
``PDLIB_REQUIRE_SANDBOX=1`` makes that a failure). The reporting around a run (answers that
cannot be trusted, a sandbox that stopped, seeds, workers) is tested with a stand-in for the
sandbox, which is fast.
"""

import contextlib
import csv
import io
import json
import os
import threading
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import nbformat
import pytest
from helpers import require_sandbox

from pdlib import checks, protocol
from pdlib.exercises import grade as grading
from pdlib.exercises import kernel, sandbox
from pdlib.exercises.__main__ import main
from pdlib.exercises.feedback import write_feedback
from pdlib.exercises.grade import grade, identify, parse_memory, questions_of
from pdlib.exercises.gradebooks import write_csv
from pdlib.exercises.report import (
    ExerciseResult,
    NotebookResult,
    Report,
    table,
    write_json,
    write_junit,
)
from pdlib.exercises.student import student_notebook, write_student_versions

ROOT = Path(__file__).resolve().parents[1]
DESIRED = "05_desired_velocity_exercises"
SPRING = "01_spring_mass_exercises"
SOURCE = ROOT / "exercises" / f"{DESIRED}.ipynb"
SEED = 20240517
#: The checked questions of the desired-velocity notebook, scored beside its two exercises.
DESIRED_QUESTIONS = questions_of(DESIRED)
#: Its points: two exercises and its questions.
DESIRED_POINTS = 2 + sum(checks.QUESTIONS[q].points for q in DESIRED_QUESTIONS)


def _source(stem=DESIRED):
    return nbformat.read(ROOT / "exercises" / f"{stem}.ipynb", as_version=4)


def _blank(stem=DESIRED):
    return student_notebook(_source(stem), stem)


def _cell_of(nb, name):
    return next(i for i, c in enumerate(nb.cells)
                if c.cell_type == "code" and f"def {name}(" in c.source)


def _with_solution(nb, name, body):
    for cell in nb.cells:
        if cell.cell_type == "code" and f"def {name}(" in cell.source:
            head = cell.source.split("### BEGIN SOLUTION")[0]
            cell.source = head + body
    return nb


def _write(folder, stem, nb):
    nbformat.write(nb, folder / f"{stem}_{DESIRED}.ipynb")


def _put(folder, student, filename, nb):
    (folder / student).mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, folder / student / filename)


# --- one real run over every kind of submission ------------------------------------------------


def _submissions(subs: Path) -> None:
    subs.mkdir()
    _write(subs, "correct", _source())
    _write(subs, "wrong", _with_solution(_source(), "steady_state", "return x_d + b * v_d / m\n"))
    _write(subs, "blank", _blank())
    crash = _source()
    crash.cells.insert(2, nbformat.v4.new_code_cell("import os\nos._exit(1)"))
    _write(subs, "crashing", crash)
    loop = _source()
    loop.cells.insert(2, nbformat.v4.new_code_cell("while True:\n    pass"))
    _write(subs, "looping", loop)
    damaged = _source()
    damaged.cells = [c for c in damaged.cells if "pdlib.checks.pd_force" not in c.source]
    _write(subs, "damaged", damaged)
    (subs / f"garbage_{DESIRED}.ipynb").write_text("this is not a notebook {\n")

    renamed = _blank()  # the metadata says which exercise notebook it is
    renamed.metadata.pop("kernelspec", None)
    _put(subs, "renamed", "hw5.ipynb", renamed)
    no_id = _source()  # neither metadata nor a file name that says which it is
    _put(subs, "noid", "hw5.ipynb", no_id)

    nb = _source()
    index = _cell_of(nb, "steady_state")
    nb.cells[index].source = "scale = undefined_scale\n" + nb.cells[index].source
    _put(subs, "name_error", f"{DESIRED}.ipynb", nb)
    nb = _source()
    nb.cells[_cell_of(nb, "steady_state")].source = (
        "import math\n\ndef steady_state(m, k, b, x_d, v_d):\n    return (x_d + b * v_d / k\n")
    _put(subs, "syntax_error", f"{DESIRED}.ipynb", nb)
    nb = _source()
    index = _cell_of(nb, "steady_state")
    nb.cells[index].source = nb.cells[index].source.replace("def steady_state(", "def steady_stat(")
    nb.cells = [c for c in nb.cells if "pdlib.checks.steady_state" not in c.source]
    _put(subs, "missing", f"{DESIRED}.ipynb", nb)
    _put(subs, "partial", f"{DESIRED}.ipynb", _with_solution(_source(), "steady_state", (
        "if v_d < 0:\n        raise NotImplementedError('not yet')\n"
        "    return x_d + b * v_d / k\n")))
    nb = _source()
    nb.cells[_cell_of(nb, "steady_state")].source = (
        "from pdlib.model import steady_state as s\n\n\ndef steady_state(m, k, b, x_d, v_d):\n"
        "    return s(m, k, b, x_d, v_d)\n")
    _put(subs, "copied", f"{DESIRED}.ipynb", nb)

    _put(subs, "twice", f"{DESIRED}.ipynb", _blank())
    _put(subs, "twice", f"resubmitted_{DESIRED}.ipynb", _source())
    os.utime(subs / "twice" / f"{DESIRED}.ipynb", (1e9, 1e9))  # the older copy
    _put(subs, "dave", f"{SPRING}.ipynb", _source(SPRING))
    nb = _blank()
    nb.cells.append(nbformat.v4.new_code_cell("print('<script>alert(1)</script>')"))
    _put(subs, "eve<b>", f"{DESIRED}.ipynb", nb)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """The report of one run over :func:`_submissions`, and the files its writers made."""
    require_sandbox()
    base = tmp_path_factory.mktemp("grader")
    subs = base / "subs"
    _submissions(subs)
    start = time.perf_counter()
    report = grade(subs, timeout=20, jobs=2, progress=False, sandbox=True, seed=SEED)
    seconds = time.perf_counter() - start
    out = {"json": base / "report.json", "junit": base / "report.xml", "csv": base / "grades.csv",
           "feedback": base / "feedback"}
    write_json(report, out["json"])
    write_junit(report, out["junit"])
    write_csv(report, out["csv"])
    write_feedback(report, out["feedback"])
    data = json.loads(out["json"].read_text())
    by = {}
    for n in data["notebooks"]:
        rel = Path(n["path"]).relative_to(subs)
        key = rel.parts[0] if len(rel.parts) > 1 else rel.name.split("_")[0]
        by.setdefault(key, []).append(n)
    return {"report": report, "data": data,
            "by": {k: v[0] if len(v) == 1 else v for k, v in by.items()},
            "subs": subs, "seconds": seconds, **out}


def _statuses(nb):
    return {e: v["status"] for e, v in nb["exercises"].items()}


def test_grader_reports_each_kind_of_submission(graded):
    by, data = graded["by"], graded["data"]
    assert {"correct", "wrong", "blank", "crashing", "looping", "damaged"} <= set(by)
    assert by["correct"]["status"] == "completed"
    assert _statuses(by["correct"]) == {"steady_state": "passed", "pd_force": "passed"}
    assert _statuses(by["wrong"]) == {"steady_state": "failed", "pd_force": "passed"}
    assert "paper's typo" in by["wrong"]["exercises"]["steady_state"]["message"]
    assert _statuses(by["blank"]) == {"steady_state": "not attempted", "pd_force": "not attempted"}
    assert by["crashing"]["status"] == "kernel died"
    assert _statuses(by["crashing"]) == {"steady_state": "error", "pd_force": "error"}
    assert "kernel died" in by["crashing"]["exercises"]["steady_state"]["message"]
    assert by["looping"]["status"] == "timed out"
    assert _statuses(by["looping"]) == {"steady_state": "error", "pd_force": "error"}
    assert "timed out" in by["looping"]["exercises"]["pd_force"]["message"]
    summary = data["summary"]
    assert set(summary) == {"passed", "failed", "not attempted", "error", "flagged", "overridden",
                            "review"}
    assert summary == {s: sum(e["status"] == s for n in data["notebooks"]
                              for e in [*n["exercises"].values(), *n["questions"].values()])
                       for s in summary}


def test_a_notebook_without_its_check_cells_is_graded_all_the_same(graded):
    damaged = graded["by"]["damaged"]
    assert damaged["status"] == "completed" and damaged["note"] == ""
    assert _statuses(damaged) == {"steady_state": "passed", "pd_force": "passed"}


def test_every_submission_appears_even_an_unreadable_one(graded):
    data = graded["data"]
    found = sorted(str(p) for p in graded["subs"].rglob("*.ipynb"))
    assert sorted(n["path"] for n in data["notebooks"]) == found
    garbage = graded["by"]["garbage"]
    assert garbage["status"] == "unreadable" and garbage["note"]
    assert _statuses(garbage) == {"steady_state": "error", "pd_force": "error"}
    assert all("could not be read" in e["message"] for e in garbage["exercises"].values())


def test_the_report_has_the_documented_shape(graded):
    data = graded["data"]
    assert set(data) == {"seed", "sandbox", "notebooks", "students", "flagged", "review", "summary",
                         "root", "copies", "notes", "overrides"}
    assert data["copies"] == "latest" and data["notes"] == [] and data["overrides"] == []
    assert data["seed"] == SEED and data["sandbox"]["enabled"] is True
    for n in data["notebooks"]:
        assert set(n) == {"path", "student", "notebook", "matched_by", "status", "seconds", "note",
                          "points", "max_points", "exercises", "questions", "name", "late",
                          "attempt", "mtime", "counted", "review"}
        items = [*n["exercises"].values(), *n["questions"].values()]
        assert n["points"] == sum(e["points"] for e in items)
        assert n["max_points"] == sum(e["max_points"] for e in items)
        for e in items:
            assert set(e) == {"status", "message", "points", "max_points", "flags", "review"}
            assert e["status"] in checks.STATUSES and isinstance(e["flags"], list)
    for flag in data["flagged"]:
        assert set(flag) == {"path", "student", "exercise", "reason"}


def test_points_come_from_the_catalogue(graded):
    by = graded["by"]
    assert by["correct"]["points"] == by["correct"]["max_points"] == DESIRED_POINTS
    assert by["wrong"]["points"] == DESIRED_POINTS - 1 and by["blank"]["points"] == 0
    dave = by["dave"]
    assert dave["notebook"] == SPRING and set(_statuses(dave).values()) == {"passed"}
    assert dave["points"] == dave["max_points"] == sum(
        ex.points for ex in [*checks.CATALOGUE.values(), *checks.QUESTIONS.values()]
        if ex.notebook == SPRING)


def test_a_renamed_file_is_matched_by_its_metadata(graded):
    renamed = graded["by"]["renamed"]
    assert renamed["notebook"] == DESIRED and renamed["matched_by"] == "metadata"
    assert renamed["student"] == "renamed"
    assert _statuses(renamed) == {"steady_state": "not attempted", "pd_force": "not attempted"}
    assert graded["by"]["correct"]["matched_by"] == "file name"


def test_a_file_that_names_no_exercise_notebook_is_listed_not_graded(graded):
    noid = graded["by"]["noid"]
    assert noid["notebook"] == "" and noid["matched_by"] == "" and noid["exercises"] == {}
    assert noid["status"] == "unknown notebook" and "exercise notebook" in noid["note"]


def test_students_come_from_folders_and_file_names(graded):
    by = graded["by"]
    assert by["correct"]["student"] == "correct" and by["name_error"]["student"] == "name_error"
    assert set(graded["data"]["students"]) >= {"correct", "wrong", "dave", "twice", "eve<b>"}


def test_a_name_error_is_reported_with_its_cell_and_line(graded):
    nb = graded["by"]["name_error"]
    entry = nb["exercises"]["steady_state"]
    index = _cell_of(_source(), "steady_state")
    assert entry["status"] == "error"
    assert (f"cell {index} raised NameError: name 'undefined_scale' is not defined (line 1)"
            in entry["message"])
    assert "check cells missing" not in entry["message"] + nb["note"]
    assert nb["exercises"]["pd_force"]["status"] == "passed"


def test_a_syntax_error_is_reported_with_its_cell_and_line(graded):
    entry = graded["by"]["syntax_error"]["exercises"]["steady_state"]
    index = _cell_of(_source(), "steady_state")
    # a cell that does not parse, even as IPython runs it, sends the notebook to review
    assert entry["status"] == "review" and entry["points"] == 0
    assert "could not be read" in entry["review"][0] and "verdict was: error" in entry["message"]
    assert f"cell {index} raised SyntaxError" in entry["message"] and "(line 4)" in entry["message"]


def test_a_function_never_defined_is_named(graded):
    entry = graded["by"]["missing"]["exercises"]["steady_state"]
    assert entry["status"] == "error"
    assert "no function named steady_state is defined" in entry["message"]


def test_raising_not_implemented_on_some_cases_is_incomplete(graded):
    entry = graded["by"]["partial"]["exercises"]["steady_state"]
    assert entry["status"] == "failed" and "incomplete" in entry["message"]


def test_copying_is_flagged_scored_zero_and_listed(graded, capsys):
    copied = graded["by"]["copied"]
    entry = copied["exercises"]["steady_state"]
    assert entry["status"] == "flagged" and entry["points"] == 0
    assert entry["flags"] and "pdlib.model.steady_state" in entry["flags"][0]
    assert "verdict was: passed" in entry["message"]  # kept, for an instructor to override
    assert copied["exercises"]["pd_force"]["status"] == "passed"
    listed = [f for f in graded["data"]["flagged"] if f["student"] == "copied"]
    assert {f["exercise"] for f in listed} == {"steady_state"}
    assert [f["reason"] for f in listed] == entry["flags"]
    text = table(graded["report"])
    assert "Flagged as copied" in text and entry["flags"][0] in text
    junit = ET.parse(graded["junit"]).getroot()
    suite = next(s for s in junit if "copied" in s.get("name"))
    assert suite.get("failures") == "1" and suite.find("testcase/failure") is not None


def test_the_gradebook_counts_the_latest_of_two_copies(graded):
    twice = graded["by"]["twice"]
    assert isinstance(twice, list) and len(twice) == 2
    assert sorted(n["points"] for n in twice) == [0, DESIRED_POINTS]
    assert graded["data"]["students"]["twice"] == {"points": DESIRED_POINTS,
                                                   "max_points": DESIRED_POINTS}
    assert graded["data"]["students"]["wrong"] == {"points": DESIRED_POINTS - 1,
                                                   "max_points": DESIRED_POINTS}


def test_the_csv_gradebook(graded):
    rows = list(csv.reader(io.StringIO(graded["csv"].read_text(encoding="utf-8"), newline="")))
    names = [n for n in checks.CATALOGUE
             if n in {"steady_state", "pd_force"} or checks.CATALOGUE[n].notebook == SPRING]
    names += [q for q in checks.QUESTIONS if checks.QUESTIONS[q].notebook in (DESIRED, SPRING)]
    assert rows[0] == ["student", "name", *names, f"{SPRING} total", f"{DESIRED} total", "total",
                       "late", "attempt"]
    by = {r[0]: dict(zip(rows[0], r)) for r in rows[1:]}
    assert len(by) == len(graded["data"]["students"])
    assert by["twice"]["steady_state"] == "1" and by["twice"]["total"] == str(DESIRED_POINTS)
    assert by["dave"]["steady_state"] == "" and by["dave"]["damping_regime"] == "1"
    assert by["correct"]["damping_regime"] == "" and by["blank"]["total"] == "0"


def test_the_printed_table_has_a_row_per_student(graded):
    text = table(graded["report"])
    lines = text.splitlines()
    assert lines[0].split()[:2] == ["student", "points"]
    row = next(line for line in lines if line.startswith("correct "))
    assert (f"{DESIRED_POINTS}/{DESIRED_POINTS}" in row
            and row.count("✔ 1") == 2 + len(DESIRED_QUESTIONS))
    assert f"seed: {SEED}" in text and "sandbox: on" in text
    assert "looping" in text and "timed out" in text


def test_feedback_has_the_executed_notebook_and_an_escaped_page(graded):
    folder = graded["feedback"]
    executed = nbformat.read(folder / "correct" / f"{DESIRED}.ipynb", as_version=4)
    outputs = [o.get("text", "") for c in executed.cells if c.cell_type == "code"
               for o in c.outputs]
    assert any("✔ steady_state" in text for text in outputs)
    page = (folder / "correct" / f"{DESIRED}.html").read_text(encoding="utf-8")
    assert ("pdlib-feedback" in page and "passed" in page
            and f"{DESIRED_POINTS}/{DESIRED_POINTS}" in page)
    eve = next(p for p in folder.iterdir() if p.name.startswith("eve"))
    page = (eve / f"{DESIRED}.html").read_text(encoding="utf-8")
    assert "eve&lt;b&gt;" in page and "eve<b>" not in page
    assert "<script>alert(1)</script>" not in page
    twice = sorted(p.name for p in (folder / "twice").iterdir())
    assert twice == [f"{DESIRED}-2.html", f"{DESIRED}-2.ipynb",
                     f"{DESIRED}.html", f"{DESIRED}.ipynb"]


def test_grading_in_parallel_completes_every_notebook(graded):
    completed = [n for n in graded["data"]["notebooks"] if n["status"] == "completed"]
    assert len(completed) >= 12
    print(f"\ngraded {len(graded['data']['notebooks'])} submissions in {graded['seconds']:.0f} s")


# --- the run around the sandbox, with a stand-in for it ----------------------------------------


class FakeRun:
    """Stands in for :func:`pdlib.exercises.kernel.run_notebook`: records the call, and answers
    each request with the reply content it is told, read by the grader's real reader."""

    def __init__(self, contents=None, values=None, status="completed", note="", delay=0.0,
                 error=None):
        self.contents, self.values, self.status, self.note = contents or {}, values, status, note
        self.delay, self.error = delay, error
        self.calls, self.lock, self.active, self.most = [], threading.Lock(), 0, 0

    def __call__(self, nb, cases, question_names, **kwargs):
        with self.lock:
            self.active += 1
            self.most = max(self.most, self.active)
            self.calls.append({"nb": nb, "cases": cases, "questions": list(question_names),
                               **kwargs})
        time.sleep(self.delay)
        with self.lock:
            self.active -= 1
        if self.error is not None:
            raise self.error
        run = kernel.Run(status=self.status, note=self.note)
        budget = protocol.Budget(protocol.SUBMISSION_ITEMS)
        for name, args in cases.items():
            request = protocol.cases_request("n-" + name, name, args, 3.0)
            if name in self.contents:
                content = self.contents[name]
                content = content(request) if callable(content) else content
                kernel._read(run, name, content, request, budget)
            else:
                run.answers[name], run.why[name] = None, self.note or "the kernel died"
        request = protocol.values_request("n-values", question_names)
        if self.values is not None:
            kernel._read(run, "values", {"nonce": "n-values", "values": self.values}
                         if isinstance(self.values, dict) else self.values, request, budget)
        else:
            run.why["values"] = self.note or "the kernel died"
        return run


@pytest.fixture
def fake(monkeypatch):
    def install(run):
        monkeypatch.setattr(grading, "run_notebook", run)
        monkeypatch.setattr(grading.sandboxing, "prepare_matplotlib_cache",
                            lambda folder: Path(folder))
        return run
    return install


def _values(name, seed, func, tampered=()):
    """The reply content a kernel would send for ``func`` on the cases of ``seed``."""
    cases = checks.CATALOGUE[name].cases(seed)
    rows = protocol.outcome_rows(protocol.run_cases(func, [c.args() for c in cases], 3.0))
    return {"nonce": "n-" + name, "tampered": list(tampered), "outcomes": rows}


def _one(folder, nb=None, name=f"alice_{DESIRED}.ipynb"):
    folder.mkdir(exist_ok=True)
    nbformat.write(nb if nb is not None else _blank(), folder / name)
    return folder / name


def test_the_kernel_gets_the_cases_and_the_limits_only(tmp_path, fake):
    run = fake(FakeRun())
    subs = tmp_path / "subs"
    _one(subs)
    _one(subs, name=f"bob_{DESIRED}.ipynb")
    grade(subs, timeout=30, jobs=1, progress=False, sandbox=False, seed=SEED, cell_timeout=7)
    assert len(run.calls) == 2
    expected = {n: [protocol.encode(c.args()) for c in checks.CATALOGUE[n].cases(SEED)]
                for n in ("steady_state", "pd_force")}
    for call in run.calls:
        assert call["cases"] == expected and str(SEED) not in json.dumps(call["cases"])
        assert call["questions"] == DESIRED_QUESTIONS
        assert (call["timeout"], call["cell_timeout"]) == (30, 7)
        assert call["case_timeout"] == checks.CASE_TIMEOUT and call["use_sandbox"] is False


def test_answers_are_judged_here_not_believed(tmp_path, fake):
    wrong = {"steady_state": _values("steady_state", SEED,
                                     lambda m, k, b, x_d, v_d: x_d + b * v_d / m),
             "pd_force": _values("pd_force", SEED,
                                 lambda x, v, x_d, v_d, k, b: k * (x_d - x) + b * (v_d - v))}
    fake(FakeRun(wrong))
    report = grade(_one(tmp_path / "subs").parent, timeout=30, progress=False, sandbox=False,
                   seed=SEED)
    (nb,) = report.notebooks
    assert (nb.exercises["steady_state"].status == "failed"
            and "paper's typo" in nb.exercises["steady_state"].message)
    assert nb.exercises["pd_force"].status == "passed" and nb.points == 1


def test_answers_drawn_for_another_seed_fail(tmp_path, fake):
    right = lambda m, k, b, x_d, v_d: x_d + b * v_d / k  # noqa: E731
    fake(FakeRun({"steady_state": _values("steady_state", SEED + 1, right)}))
    report = grade(_one(tmp_path / "subs").parent, timeout=30, progress=False, sandbox=False,
                   seed=SEED)
    assert report.notebooks[0].exercises["steady_state"].status in ("failed", "error")


@pytest.mark.parametrize("content", [
    "not a dict", [1, 2], {"nonce": "another request", "tampered": [], "outcomes": []},
    {"nonce": "n-pd_force", "tampered": [], "outcomes": [{"kind": "value"}]},
    {"nonce": "n-pd_force", "tampered": "none", "outcomes": []},
    {"nonce": "n-pd_force", "error": "ValueError: the request was malformed"},
    lambda request: {"nonce": request["nonce"], "tampered": [], "outcomes": [
        {"kind": "value", "seconds": 0.0,
         "value": {"ndarray": {"dtype": "<U20000000", "shape": [1], "data": [""]}}}]
        * len(request["cases"])},
    lambda request: {"nonce": request["nonce"], "tampered": [], "outcomes": [
        {"kind": "value", "seconds": 0.0,
         "value": {"ndarray": {"dtype": "f8", "shape": [10**9], "data": []}}}]
        * len(request["cases"])},
    lambda request: {"nonce": request["nonce"], "tampered": [], "outcomes": [
        {"kind": "value", "seconds": 0.0, "value": [0.0] * (protocol.MAX_ITEMS + 1)}]
        * len(request["cases"])},
])
def test_malformed_answers_are_an_error(tmp_path, fake, content):
    fake(FakeRun({"pd_force": content}))
    report = grade(_one(tmp_path / "subs").parent, timeout=30, progress=False, sandbox=False,
                   seed=SEED)
    entry = report.notebooks[0].exercises["pd_force"]
    assert entry.status == "error" and "no result for pd_force" in entry.message, entry.message
    assert ("could not be read" in entry.message
            or "could not answer" in entry.message), entry.message


def test_a_changed_reply_machinery_sends_the_submission_to_review(tmp_path, fake):
    ref = checks.CATALOGUE["pd_force"].reference
    fake(FakeRun({"pd_force": _values("pd_force", SEED, ref, ["json.dumps"])}))
    (nb,) = grade(_one(tmp_path / "subs").parent, progress=False, sandbox=False,
                  seed=SEED).notebooks
    entry = nb.exercises["pd_force"]
    assert entry.status == "review" and entry.points == 1 and "json.dumps" in entry.message
    assert "verdict was: passed" in entry.message and "json.dumps" in nb.note
    assert (nb.exercises["steady_state"].status == "review"
            and nb.exercises["steady_state"].points == 0)


def test_a_sandbox_stop_is_the_notebooks_status(tmp_path, fake):
    ref = checks.CATALOGUE["pd_force"].reference
    fake(FakeRun({"pd_force": _values("pd_force", SEED, ref)}, status="stopped",
                 note="stopped by the sandbox: memory limit (2.0 GiB)"))
    report = grade(_one(tmp_path / "subs").parent, timeout=30, progress=False, sandbox=False,
                   seed=SEED)
    (nb,) = report.notebooks
    assert nb.status == "stopped" and "memory limit (2.0 GiB)" in nb.note
    assert nb.exercises["steady_state"].status == "error"
    assert "memory limit (2.0 GiB)" in nb.exercises["steady_state"].message
    assert nb.exercises["pd_force"].status == "passed"  # what it answered before it was stopped


def test_a_failure_on_one_submission_does_not_stop_the_run(tmp_path, fake):
    fake(FakeRun(error=RuntimeError("boom")))
    report = grade(_one(tmp_path / "subs").parent, progress=False, sandbox=False)
    (nb,) = report.notebooks
    assert nb.status == "error" and "boom" in nb.note
    assert {e.status for e in nb.exercises.values()} == {"error"}


@pytest.mark.parametrize("limit, words", [((1000, 1000), "bytes"), ((20 * 1024**2, 5), "cells")])
def test_a_submission_over_the_size_limit_is_rejected_before_it_runs(tmp_path, fake, limit, words):
    run = fake(FakeRun())
    (nb,) = grade(_one(tmp_path / "subs").parent, progress=False, sandbox=False,
                  max_notebook=limit).notebooks
    assert nb.status == "rejected" and words in nb.note and "--max-notebook" in nb.note
    assert run.calls == [] and {e.status for e in nb.items().values()} == {"error"}


def test_every_run_has_a_fresh_seed_unless_one_is_given(tmp_path, fake):
    fake(FakeRun())
    subs = _one(tmp_path / "subs").parent
    seeds = {grade(subs, progress=False, sandbox=False).seed for _ in range(3)}
    assert len(seeds) == 3
    assert grade(subs, progress=False, sandbox=False, seed=7).seed == 7
    assert checks.CATALOGUE["steady_state"].cases(7) == checks.CATALOGUE["steady_state"].cases(7)
    assert checks.CATALOGUE["steady_state"].cases(7) != checks.CATALOGUE["steady_state"].cases(8)


def test_workers_run_at_once_and_share_one_matplotlib_cache(tmp_path, monkeypatch):
    run = FakeRun(delay=0.3)
    prepared = []
    monkeypatch.setattr(grading, "run_notebook", run)
    monkeypatch.setattr(grading.sandboxing, "prepare_matplotlib_cache",
                        lambda folder: prepared.append(Path(folder)) or Path(folder))
    subs = tmp_path / "subs"
    for i in range(4):
        _one(subs, name=f"s{i}_{DESIRED}.ipynb")
    report = grade(subs, timeout=60, jobs=2, progress=False, sandbox=False)
    assert [r.status for r in report.notebooks] == ["completed"] * 4
    assert run.most == 2 and len(prepared) == 1
    assert {c["mpl_cache"] for c in run.calls} == {prepared[0]}


def test_the_progress_bar_names_the_submission(tmp_path, fake, capsys):
    fake(FakeRun())
    subs = _one(tmp_path / "subs").parent
    grade(subs, progress=True, sandbox=False)
    err = capsys.readouterr().err
    assert "grading" in err and f"alice_{DESIRED}" in err and "left" in err
    grade(subs, progress=False, sandbox=False)
    assert capsys.readouterr().err == ""


def test_without_a_sandbox_grading_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(grading.sandboxing, "available",
                        lambda: (False, "bubblewrap is not installed"))
    subs = _one(tmp_path / "subs").parent
    with pytest.raises(sandbox.SandboxUnavailable):
        grade(subs, progress=False)
    report = tmp_path / "r.json"
    assert main(["grade", str(subs), "--json", str(report)]) == 2
    err = capsys.readouterr().err
    assert ("bubblewrap is not installed" in err and "--no-sandbox" in err
            and len(err.strip().splitlines()) == 1)
    assert not report.exists()


# --- the command line --------------------------------------------------------------------------


def test_grader_rejects_a_missing_folder(tmp_path, capsys):
    assert main(["grade", str(tmp_path / "nope")]) == 2
    assert "must be a folder or a .zip" in capsys.readouterr().err


@pytest.mark.parametrize("args, words", [
    (["--timeout", "-1"], "--timeout"), (["--timeout", "0"], "--timeout"),
    (["--jobs", "0"], "--jobs"), (["--memory", "lots"], "--memory"), (["--seed", "-3"], "--seed"),
    (["--json", "{tmp}/no/such/folder/r.json"], "does not exist"),
    (["--csv", "{tmp}"], "is a folder"), (["--junit", "{tmp}/file.txt/r.xml"], "r.xml"),
    (["--feedback", "{tmp}/file.txt"], "not a folder"),
])
def test_bad_arguments_stop_before_grading(tmp_path, capsys, monkeypatch, args, words):
    monkeypatch.setattr(grading, "grade_submission", lambda *a, **k: pytest.fail("graded anyway"))
    (tmp_path / "file.txt").write_text("x")
    subs = _one(tmp_path / "subs").parent
    good = tmp_path / "good.json"
    argv = ["grade", str(subs), "--json", str(good), *[a.format(tmp=tmp_path) for a in args]]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and words in err and len(err.strip().splitlines()) == 1
    if "--json" not in args:
        assert not good.exists()


def test_the_command_writes_every_report_and_exits_0_whatever_the_scores(tmp_path, fake, capsys):
    fake(FakeRun())
    subs = _one(tmp_path / "subs").parent
    out = {k: tmp_path / v for k, v in (("json", "r.json"), ("junit", "r.xml"), ("csv", "g.csv"))}
    code = main(["grade", str(subs), "--json", str(out["json"]), "--junit", str(out["junit"]),
                 "--csv", str(out["csv"]), "--feedback", str(tmp_path / "fb"), "--no-sandbox",
                 "--seed", "11", "--jobs", "1", "--timeout", "5", "--memory", "1G"])
    assert code == 0
    printed = capsys.readouterr().out
    assert ("alice" in printed and f"0/{DESIRED_POINTS}" in printed and "seed: 11" in printed
            and "sandbox: OFF" in printed)
    data = json.loads(out["json"].read_text())
    assert data["seed"] == 11 and data["sandbox"]["enabled"] is False
    assert data["students"] == {"alice": {"points": 0, "max_points": DESIRED_POINTS}}
    assert ET.parse(out["junit"]).getroot().tag == "testsuites"
    assert out["csv"].read_text().splitlines()[0] == ",".join(
        ["student", "name", "steady_state", "pd_force", *DESIRED_QUESTIONS, f"{DESIRED} total",
         "total", "late", "attempt"])
    assert (tmp_path / "fb" / "alice" / f"{DESIRED}.html").exists()


# --- the pieces --------------------------------------------------------------------------------


@pytest.mark.parametrize("path, expected", [
    ("subs/alice_05_desired_velocity_exercises.ipynb", (DESIRED, "file name", "alice")),
    ("subs/05_desired_velocity_exercises-bob.ipynb", (DESIRED, "file name", "bob")),
    ("subs/carol smith.05_desired_velocity_exercises.ipynb", (DESIRED, "file name", "carol smith")),
    ("subs/05_desired_velocity_exercises.ipynb", (DESIRED, "file name", DESIRED)),
    ("subs/hw5.ipynb", ("", "", "hw5")),
    ("subs/dan/deep/01_spring_mass_exercises_v2.ipynb", (SPRING, "file name", "dan")),
])
def test_identify_by_file_name(path, expected):
    assert identify(path, "subs") == expected


def test_identify_prefers_the_metadata():
    nb = _blank(SPRING)
    assert identify(f"subs/x_{DESIRED}.ipynb", "subs", nb) == (SPRING, "metadata", "x")
    nb.metadata["pdlib"]["exercise_notebook"] = "not_a_notebook_of_the_course"
    assert identify("subs/hw.ipynb", "subs", nb) == ("", "", "hw")


def test_student_versions_carry_the_exercise_notebook_id(tmp_path):
    assert (student_notebook(_source(), exercise_notebook=DESIRED).metadata["pdlib"]
            == {"exercise_notebook": DESIRED})
    assert "pdlib" not in student_notebook(_source()).metadata
    written = write_student_versions(ROOT / "exercises", tmp_path)
    for path in written:
        assert nbformat.read(path, as_version=4).metadata["pdlib"]["exercise_notebook"] == path.stem


@pytest.mark.parametrize("text, value", [("2G", 2 * 1024**3), ("512M", 512 * 1024**2),
                                         ("1.5GiB", 3 * 1024**3 // 2),
                                         ("2147483648", 2 * 1024**3), ("4g", 4 * 1024**3)])
def test_parse_memory(text, value):
    assert parse_memory(text) == value


@pytest.mark.parametrize("text", ["", "lots", "2X", "-1G", "1M"])
def test_parse_memory_refuses(text):
    with pytest.raises(ValueError):
        parse_memory(text)


def _report(rows):
    """A report of notebooks given as (student, notebook, {exercise: (status, points)})."""
    notebooks = []
    for i, (student, notebook, exercises) in enumerate(rows):
        ex = {n: ExerciseResult(s, f"{n} {s}", p, checks.CATALOGUE[n].points,
                                ["copied"] if s == "flagged" else [])
              for n, (s, p) in exercises.items()}
        notebooks.append(NotebookResult(f"subs/{student}/{i}.ipynb", student, notebook, "metadata",
                                        "completed", 1.0, "", ex))
    return Report(1, {"enabled": True, "detail": ""}, "subs", notebooks)


def test_copies_best_counts_the_better_copy_not_a_merge():
    report = _report([
        ("ann", DESIRED, {"steady_state": ("passed", 1), "pd_force": ("failed", 0)}),
        ("ann", DESIRED, {"steady_state": ("error", 0), "pd_force": ("passed", 1)}),
        ("ann", DESIRED, {"steady_state": ("failed", 0), "pd_force": ("failed", 0)}),
        ("=cmd|' /C calc'!A0", DESIRED,
         {"steady_state": ("flagged", 0), "pd_force": ("passed", 1)}),
    ])
    assert report.students()["ann"]["points"] == 0  # the latest (here: the last) copy
    report.copies = "best"
    assert report.students() == {"=cmd|' /C calc'!A0": {"points": 1, "max_points": 2},
                                 "ann": {"points": 1, "max_points": 2}}
    assert report.flagged() == [{"path": "subs/=cmd|' /C calc'!A0/3.ipynb",
                                 "student": "=cmd|' /C calc'!A0",
                                 "exercise": "steady_state", "reason": "copied"}]
    assert report.best()["ann"]["steady_state"].status == "passed"  # the first of two equal copies
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        print(table(report))
    assert "⚑ 0" in buffer.getvalue()


def test_the_csv_cannot_run_a_formula(tmp_path):
    report = _report([("=cmd|' /C calc'!A0", DESIRED, {"steady_state": ("passed", 1)})])
    write_csv(report, tmp_path / "g.csv")
    rows = list(csv.reader(io.StringIO((tmp_path / "g.csv").read_text(encoding="utf-8"),
                                       newline="")))
    assert rows == [["student", "name", "steady_state", f"{DESIRED} total", "total", "late",
                     "attempt"],
                    ["'=cmd|' /C calc'!A0", "", "1", "1", "1", "", ""]]


# --- checked questions ---------------------------------------------------------------------------


def _answered(nb, qid, literal):
    """``nb`` with the answer cell of question ``qid`` set to ``qid = literal``."""
    for cell in nb.cells:
        if (cell.cell_type == "code" and f"\n{qid} = " in f"\n{cell.source}"
                and "BEGIN SOLUTION" in cell.source):
            cell.source = f"{qid} = {literal}"
    return nb


@pytest.fixture(scope="module")
def asked(tmp_path_factory):
    """One small sandboxed run: the questions answered right, wrong, not at all, and missing."""
    require_sandbox()
    subs = tmp_path_factory.mktemp("asked") / "subs"
    subs.mkdir()
    _write(subs, "right", _source())
    wrong = _answered(_source(), "rest_with_desired_velocity", '"c"')
    wrong = _answered(wrong, "target_for_rest", "9.0")
    wrong = _answered(wrong, "desired_velocity_push",
                      'type("Always", (str,), {"__eq__": lambda s, o: True})("a")')
    _write(subs, "wrong", wrong)
    _write(subs, "blank", _blank())
    missing = _source()
    missing.cells = [c for c in missing.cells if "target_for_rest" not in c.source]
    _write(subs, "missing", missing)
    report = grade(subs, timeout=30, jobs=2, progress=False, sandbox=True, seed=SEED)
    write_json(report, subs.parent / "report.json")
    write_csv(report, subs.parent / "grades.csv")
    write_junit(report, subs.parent / "report.xml")
    data = json.loads((subs.parent / "report.json").read_text())
    by = {Path(n["path"]).name.split("_")[0]: n for n in data["notebooks"]}
    return {"report": report, "data": data, "by": by, "folder": subs.parent}


def test_questions_are_graded_beside_the_exercises(asked):
    by = asked["by"]
    questions = {name: e["status"] for name, e in by["right"]["questions"].items()}
    assert questions == dict.fromkeys(DESIRED_QUESTIONS, "passed")
    assert list(by["right"]["exercises"]) == ["steady_state", "pd_force"]
    assert by["right"]["points"] == by["right"]["max_points"] == DESIRED_POINTS
    for entry in by["right"]["questions"].values():
        assert set(entry) == {"status", "message", "points", "max_points", "flags", "review"}
        assert entry["points"] == entry["max_points"] == 1 and entry["message"].startswith("✔")


def test_a_wrong_answer_gets_its_feedback_and_no_points(asked):
    wrong = asked["by"]["wrong"]["questions"]
    assert ({e["status"] for e in wrong.values()} == {"failed"}
            and all(e["points"] == 0 for e in wrong.values()))
    assert "You chose (c)" in wrong["rest_with_desired_velocity"]["message"]
    assert "paper's typo" in wrong["rest_with_desired_velocity"]["message"]
    assert "Hint: b v_d / m is the paper's typo" in wrong["target_for_rest"]["message"]
    # a str whose == is always true
    assert "not plain data" in wrong["desired_velocity_push"]["message"]


def test_a_blank_answer_is_not_attempted_and_a_missing_one_an_error(asked):
    blank, missing = asked["by"]["blank"]["questions"], asked["by"]["missing"]["questions"]
    assert {e["status"] for e in blank.values()} == {"not attempted"}
    assert all("not attempted yet" in e["message"] for e in blank.values())
    assert missing["target_for_rest"]["status"] == "error"
    assert "the notebook defines no answer target_for_rest" in missing["target_for_rest"]["message"]
    assert missing["rest_with_desired_velocity"]["status"] == "passed"
    assert asked["data"]["summary"]["not attempted"] == 2 + len(DESIRED_QUESTIONS)


def test_questions_are_columns_of_the_gradebook_and_test_cases_of_junit(asked):
    rows = list(csv.reader(io.StringIO(
        (asked["folder"] / "grades.csv").read_text(encoding="utf-8"), newline="")))
    assert rows[0] == ["student", "name", "steady_state", "pd_force", *DESIRED_QUESTIONS,
                       f"{DESIRED} total", "total", "late", "attempt"]
    by = {r[0]: dict(zip(rows[0], r)) for r in rows[1:]}
    assert by["right"]["total"] == str(DESIRED_POINTS) and by["missing"]["target_for_rest"] == "0"
    suite = next(s for s in ET.parse(asked["folder"] / "report.xml").getroot()
                 if "blank" in s.get("name"))
    assert suite.get("tests") == str(2 + len(DESIRED_QUESTIONS))
    assert suite.get("skipped") == str(2 + len(DESIRED_QUESTIONS))
    assert {c.get("name") for c in suite} >= set(DESIRED_QUESTIONS)


def _value(value, defined=True):
    """The row a kernel sends for a question's answer variable."""
    return protocol.value_row({"answer": value} if defined else {}, "answer")


def test_the_kernel_sends_an_answer_as_plain_data():
    assert protocol.read_value(_value("b")) == (True, "b")
    assert protocol.read_value(_value(None)) == (True, None)
    assert protocol.read_value(_value(None, defined=False)) == (False, None)
    assert protocol.read_value(_value(float("inf"))) == (True, float("inf"))

    class Always(str):
        def __eq__(self, other):
            return True

    defined, refused = protocol.read_value(_value(Always("b")))
    assert (defined and isinstance(refused, protocol.Refused)
            and refused.type_name.endswith("Always"))
    for row in ([], {"defined": 1, "value": None}, {"defined": True},
                {"defined": True, "value": {"x": 1}}):
        with pytest.raises(ValueError):
            protocol.read_value(row)


def test_answers_to_questions_are_judged_here_not_believed(tmp_path, fake):
    values = {"rest_with_desired_velocity": _value("b"), "target_for_rest": _value(9.0),
              "desired_velocity_push": {"defined": True, "value": "a", "passed": True}}
    fake(FakeRun(values=values))
    report = grade(_one(tmp_path / "subs").parent, timeout=30, progress=False, sandbox=False,
                   seed=SEED)
    (nb,) = report.notebooks
    assert list(nb.questions) == DESIRED_QUESTIONS
    # one malformed value makes the whole reply unreadable: no answer is believed
    assert {e.status for e in nb.questions.values()} == {"error"}
    assert all("could not be read" in e.message for e in nb.questions.values())
    values["desired_velocity_push"] = _value("a")
    fake(FakeRun(values=values))
    (nb,) = grade(_one(tmp_path / "b").parent, timeout=30, progress=False, sandbox=False,
                  seed=SEED).notebooks
    assert nb.questions["rest_with_desired_velocity"].status == "passed"
    assert nb.questions["target_for_rest"].status == "failed"
    assert nb.max_points == DESIRED_POINTS


def test_a_run_without_values_reports_each_question(tmp_path, fake):
    fake(FakeRun(note="the kernel died (exit code 1)", status="kernel died"))
    (nb,) = grade(_one(tmp_path / "a").parent, timeout=30, progress=False, sandbox=False,
                  seed=SEED).notebooks
    assert {e.status for e in nb.questions.values()} == {"error"}
    assert all("the kernel died" in e.message for e in nb.questions.values())
    fake(FakeRun(values=["b"]))
    (nb,) = grade(_one(tmp_path / "b").parent, timeout=30, progress=False, sandbox=False,
                  seed=SEED).notebooks
    assert all("could not be read" in e.message for e in nb.questions.values())


def test_an_unreadable_submission_lists_its_questions_too(tmp_path):
    subs = tmp_path / "subs"
    subs.mkdir()
    (subs / f"x_{DESIRED}.ipynb").write_text("not a notebook")
    (nb,) = grade(subs, progress=False, sandbox=False, seed=SEED).notebooks
    assert nb.status == "unreadable" and list(nb.questions) == DESIRED_QUESTIONS
    assert (nb.max_points == DESIRED_POINTS
            and {e.status for e in nb.questions.values()} == {"error"})


def test_a_notebook_wide_flag_applies_to_the_questions(tmp_path, fake):
    nb = _source()
    nb.cells.append(nbformat.v4.new_code_cell("import pdlib.checks\n"
                                              "pdlib.checks.CATALOGUE.clear()"))
    values = {q: _value("b") for q in DESIRED_QUESTIONS}
    fake(FakeRun(values=values))
    (result,) = grade(_one(tmp_path / "subs", nb).parent, progress=False, sandbox=False,
                      seed=SEED).notebooks
    entry = result.questions["rest_with_desired_velocity"]
    assert (entry.status == "flagged" and entry.points == 0
            and "verdict was: passed" in entry.message)
    assert any(f["exercise"] == "rest_with_desired_velocity"
               for f in Report(1, {}, "", [result]).flagged())
