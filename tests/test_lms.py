"""From an LMS download to a report: Canvas and Moodle layouts, zips, copies, overrides, --update.

A class of eight students is written as Canvas and Moodle would hand it over (late files, a
resubmission, two assignments, a renamed file, a stray ``Untitled.ipynb`` and a broken file),
as folders and as zips. The kernel (``run_notebook``) is replaced by a stand-in that answers
as the verdict the fixture wrote into each notebook says (the reference functions, results off
the mark, or the template's), and the grader's own reader and judge score those answers; so
these tests check the intake, the grouping by student and copy, and the gradebooks, fast; the
grading itself is tested in test_grader.py, and one real run of a Canvas zip (at the end)
shows the intake feeding the real grader.
"""

import csv
import io
import json
import os
import re
import shlex
import stat
import time
import zipfile
from pathlib import Path

import nbformat
import pytest
from helpers import require_sandbox

from pdlib import checks, protocol
from pdlib.checks import questions
from pdlib.exercises import grade as grading
from pdlib.exercises import intake, kernel
from pdlib.exercises.__main__ import main
from pdlib.exercises.grade import grade, items_of
from pdlib.exercises.gradebooks import (
    CANVAS_IDENTITY,
    MOODLE_HEADER,
    read_roster,
    write_canvas,
    write_csv,
    write_moodle,
)
from pdlib.exercises.overrides import apply_overrides, read_overrides
from pdlib.exercises.report import Report
from pdlib.exercises.student import student_notebook

ROOT = Path(__file__).resolve().parents[1]
DESIRED = "05_desired_velocity_exercises"
SPRING = "01_spring_mass_exercises"
DESIRED_POINTS = sum(grading.item_points(n) for n in items_of(DESIRED))
SPRING_POINTS = sum(grading.item_points(n) for n in items_of(SPRING))
OLD, NEW = 1_700_000_000, 1_700_090_000  # two modification times, a day apart


def _notebook(stem, verdict, metadata=True):
    """An exercise notebook that the stand-in grades ``verdict`` (right, wrong or blank)."""
    nb = nbformat.read(ROOT / "exercises" / f"{stem}.ipynb", as_version=4)
    nb.cells = nb.cells[:2]
    nb.metadata["test_verdict"] = verdict
    if metadata:
        nb.metadata["pdlib"] = {"exercise_notebook": stem}
    else:
        nb.metadata.pop("pdlib", None)
    return nbformat.writes(nb)


#: The class: (user id, Canvas name, full name, [(file name after the Canvas prefix, LATE,
#: assignment's submission id, content, mtime)]).
CLASS = [
    ("101", "garciaana", "Ana García", [
        (f"{DESIRED}.ipynb", False, "5001", (DESIRED, "right"), OLD),
        (f"{SPRING}.ipynb", False, "6001", (SPRING, "right"), OLD)]),
    ("102", "leebo", "Bo Lee", [(f"{DESIRED}.ipynb", False, "5002", (DESIRED, "wrong"), OLD)]),
    ("103", "smithcarl", "Carl Smith", [
        (f"{DESIRED}.ipynb", True, "5003", (DESIRED, "right"), NEW)]),
    # the resubmission (-1) counts although its file is older
    ("104", "oconnordana", "Dana O'Connor", [
        (f"{DESIRED}.ipynb", False, "5099", (DESIRED, "blank"), NEW),
        (f"{DESIRED}-1.ipynb", False, "5099", (DESIRED, "right"), OLD)]),
    ("105", "mullerjose", "José Müller", [("hw5.ipynb", False, "5005", (DESIRED, "right"), OLD)]),
    ("106", "nguyenem", "Em Nguyen", [
        ("Untitled.ipynb", False, "5006", None, OLD),
        (f"{DESIRED}.ipynb", False, "5006", (DESIRED, "wrong"), OLD)]),
    ("107", "patelfin", "Fin Patel", [(f"{DESIRED}.ipynb", False, "5007", "broken", OLD)]),
    ("108", "rossigia", "Gia Rossi", [
        (f"{DESIRED}.ipynb", False, "5008", (DESIRED, "right"), OLD),
        (f"{SPRING}.ipynb", True, "6008", (SPRING, "blank"), OLD),
        (f"{SPRING}-2.ipynb", True, "6008", (SPRING, "right"), OLD)]),
]


def _content(what):
    if what is None:
        nb = nbformat.v4.new_notebook()
        nb.cells.append(nbformat.v4.new_code_cell("1 + 1"))
        return nbformat.writes(nb)
    if what == "broken":
        return '{"cells": [ this is not json'
    stem, verdict = what
    return _notebook(stem, verdict, metadata=True)


def _files(layout):
    """(relative path, text, mtime) of the class's download in ``layout``."""
    out, used = [], {}
    for uid, short, full, files in CLASS:
        for filename, late, sub, what, mtime in files:
            if layout == "canvas":
                late_mark = "_LATE" if late else ""
                out.append((f"{short}{late_mark}_{uid}_{sub}_{filename}", _content(what), mtime))
                continue
            # Moodle: no attempt numbers; a second file of one name gets another name
            name = re.sub(r"-\d+(?=\.ipynb$)", "", filename)
            while name in used.setdefault(uid, set()):
                name = "copy_" + name
            used[uid].add(name)
            out.append((f"{full}_{uid}_assignsubmission_file_/{name}", _content(what), mtime))
    return out


def write_download(base: Path, layout: str, as_zip: bool) -> Path:
    """The class as ``layout`` hands it over: a folder, or a zip of it."""
    files = _files(layout)
    if not as_zip:
        folder = base / f"{layout}-download"
        for rel, text, mtime in files:
            (folder / rel).parent.mkdir(parents=True, exist_ok=True)
            (folder / rel).write_text(text, encoding="utf-8")
            os.utime(folder / rel, (mtime, mtime))
        return folder
    path = base / f"{layout}-download.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for rel, text, mtime in files:
            info = zipfile.ZipInfo(rel, time.localtime(mtime)[:6])
            info.external_attr = (stat.S_IFREG | 0o644) << 16
            zf.writestr(info, text, zipfile.ZIP_DEFLATED)
    return path


def _answers(verdict):
    """The functions and answer values of a student whose work is ``verdict``.

    Right: each check's reference function and each question's right answer. Wrong: the
    reference's results and the right numbers off the mark, another option of a choice.
    Blank: the template's ``NotImplementedError`` and ``None``.
    """

    def off(value):
        if isinstance(value, (tuple, list)):
            return type(value)(off(v) for v in value)
        if isinstance(value, (bool, str)) or value is None:
            return value
        return value * 2 + 1

    def wrong(reference):
        return lambda *args: off(reference(*args))

    def blank(*args):
        raise NotImplementedError

    funcs = {n: {"right": ex.reference, "wrong": wrong(ex.reference), "blank": blank}[verdict]
             for n, ex in checks.CATALOGUE.items()}
    values = {}
    for qid, q in questions.QUESTIONS.items():
        if verdict == "blank":
            values[qid] = None
        elif q.kind == "choice":
            right = [o for o in q.options if questions.key(qid, o) == q.key]
            values[qid] = (right if verdict == "right"
                           else [o for o in q.options if o not in right])[0]
        else:
            values[qid] = q.expected() if verdict == "right" else 2 * q.expected() + 1
    return funcs, values


def fake_run_notebook(nb, cases, question_names, *, case_timeout=3.0, **kwargs):
    """Stands in for :func:`pdlib.exercises.kernel.run_notebook`: the kernel's replies for the
    fixture's verdict, computed here from the cases the grader drew and read by the grader's
    own reader, so the grader's real judging scores them."""
    funcs, values = _answers(nb.metadata.get("test_verdict", "blank"))
    run = kernel.Run(executed=nbformat.writes(nb))
    budget = protocol.Budget(protocol.SUBMISSION_ITEMS)
    for name, encoded in cases.items():
        request = protocol.cases_request("n-" + name, name, encoded, case_timeout)
        args = [protocol.decode(c) for c in encoded]
        rows = protocol.outcome_rows(protocol.run_cases(funcs[name], args, case_timeout))
        content = {"nonce": "n-" + name, "tampered": [], "outcomes": rows}
        kernel._read(run, name, content, request, budget)
    request = protocol.values_request("n-values", question_names)
    rows = {q: protocol.value_row(values, q) for q in question_names}
    kernel._read(run, "values", {"nonce": "n-values", "tampered": [], "values": rows}, request,
                 budget)
    return run


@pytest.fixture
def standin(monkeypatch):
    calls = []

    def run(nb, cases, question_names, **kw):
        calls.append(nb.metadata.get("test_verdict"))
        return fake_run_notebook(nb, cases, question_names, **kw)

    monkeypatch.setattr(grading, "run_notebook", run)
    monkeypatch.setattr(grading.sandboxing, "prepare_matplotlib_cache", lambda folder: Path(folder))
    return calls


def _grade(source, **kw):
    return grade(source, progress=False, sandbox=False, seed=7, jobs=2, **kw)


# --- layouts -----------------------------------------------------------------------------------

def test_canvas_names_are_read_into_student_name_late_and_attempt():
    assert intake.parse_canvas(f"garciaana_101_5001_{DESIRED}.ipynb") == {
        "student": "101", "name": "garciaana", "late": False, "attempt": 0,
        "original": f"{DESIRED}.ipynb"}
    late = intake.parse_canvas(f"smithcarl_LATE_103_5003_{DESIRED}-2.ipynb")
    assert (late["student"], late["late"], late["attempt"]) == ("103", True, 2)
    assert intake.parse_canvas(f"alice_{DESIRED}.ipynb") is None
    assert intake.parse_moodle_folder("Ana García_12345_assignsubmission_file_") == {
        "student": "12345", "name": "Ana García"}
    assert intake.parse_moodle_folder("alice") is None


@pytest.mark.parametrize("layout", ["canvas", "moodle"])
def test_layouts_are_detected(tmp_path, layout):
    folder = write_download(tmp_path, layout, as_zip=False)
    rels = [Path(p.relative_to(folder).as_posix()) for p in folder.rglob("*.ipynb")]
    assert intake.detect_layout(rels) == layout
    assert intake.detect_layout([Path("alice") / "x.ipynb"]) == "folders"
    assert intake.detect_layout([Path(f"alice_{DESIRED}.ipynb")]) == "flat"


def test_names_regex_needs_a_student_group():
    with pytest.raises(ValueError, match="student"):
        intake.compile_names(r"(?P<who>\w+)_")
    with pytest.raises(ValueError, match="not a regular expression"):
        intake.compile_names(r"(?P<student>")
    with pytest.raises(ValueError, match="groups student, name, late and attempt"):
        intake.compile_names(r"(?P<student>\w+)_(?P<colour>\w+)")


def test_names_regex_covers_another_system(tmp_path, standin):
    folder = tmp_path / "other"
    folder.mkdir()
    (folder / "s-901--late--try3--work.ipynb").write_text(_notebook(DESIRED, "right"))
    (folder / "s-901--try1--work.ipynb").write_text(_notebook(DESIRED, "blank"))
    (folder / "readme.ipynb").write_text(_notebook(DESIRED, "right"))
    report = _grade(folder,
                    names=r"^s-(?P<student>\d+)--(?:(?P<late>late)--)?try(?P<attempt>\d+)--")
    assert {nb.student for nb in report.notebooks} == {"901"}
    counted = report.counted()[("901", DESIRED)]
    assert counted.attempt == 3 and counted.late and counted.points == DESIRED_POINTS
    assert any("readme.ipynb" in n and "--names" in n for n in report.notes)


# --- the class, as Canvas and Moodle hand it over -----------------------------------------------

@pytest.mark.parametrize("as_zip", [False, True], ids=["folder", "zip"])
@pytest.mark.parametrize("layout", ["canvas", "moodle"])
def test_one_student_per_person_and_the_latest_copy_counts(tmp_path, standin, layout, as_zip):
    report = _grade(write_download(tmp_path, layout, as_zip))
    students = report.students()
    assert sorted(students) == [uid for uid, *_ in CLASS]  # 8 people, 8 students
    assert students["101"] == {"points": DESIRED_POINTS + SPRING_POINTS,
                               "max_points": DESIRED_POINTS + SPRING_POINTS}
    assert students["105"]["points"] == DESIRED_POINTS  # the renamed hw5.ipynb, by its metadata
    assert students["107"] == {"points": 0, "max_points": DESIRED_POINTS}  # the broken file
    assert students["108"]["points"] == DESIRED_POINTS + SPRING_POINTS
    dana = [nb for nb in report.notebooks if nb.student == "104"]
    assert len(dana) == 2 and sum(nb.counted for nb in dana) == 1
    stray = [nb for nb in report.notebooks if nb.student == "106" and not nb.notebook]
    assert len(stray) == 1 and stray[0].status == "unknown notebook"
    broken = next(nb for nb in report.notebooks if nb.student == "107")
    assert broken.status == "unreadable"
    names = report.names()
    if layout == "canvas":
        counted = report.counted()[("104", DESIRED)]
        assert counted.attempt == 1 and counted.mtime == OLD  # the attempt beats the newer file
        assert students["104"]["points"] == DESIRED_POINTS
        assert names["101"] == "garciaana"
        assert {nb.student for nb in report.notebooks if nb.late} == {"103", "108"}
    else:
        assert names["101"] == "Ana García"
        counted = report.counted()[("104", DESIRED)]  # Moodle: no attempt, the newer file
        assert counted.mtime == NEW and counted.attempt is None
        assert students["104"]["points"] == 0
    printed = grading.table(report)
    assert "several copies" in printed and "counts " in printed and "ignored" in printed


def test_copies_best_keeps_the_old_rule(tmp_path, standin):
    folder = write_download(tmp_path, "canvas", as_zip=False)
    latest = _grade(folder)
    best = _grade(folder, copies="best")
    # Gia's -2 is her latest and right; a newer blank copy would win under "latest" only
    newer = folder / f"rossigia_LATE_108_6008_{SPRING}-3.ipynb"
    newer.write_text(_notebook(SPRING, "blank"))
    assert _grade(folder).students()["108"]["points"] == DESIRED_POINTS
    best_points = _grade(folder, copies="best").students()["108"]["points"]
    assert best_points == DESIRED_POINTS + SPRING_POINTS
    assert latest.students() == best.students()


def test_the_csv_gradebook_has_names_totals_per_notebook_late_and_attempt(tmp_path, standin):
    report = _grade(write_download(tmp_path, "canvas", as_zip=True))
    write_csv(report, tmp_path / "grades.csv")
    rows = list(csv.reader(io.StringIO((tmp_path / "grades.csv").read_text(encoding="utf-8"))))
    head = rows[0]
    assert head[:2] == ["student", "name"] and head[-3:] == ["total", "late", "attempt"]
    assert f"{DESIRED} total" in head and f"{SPRING} total" in head
    by = {r[0]: dict(zip(head, r)) for r in rows[1:]}
    assert len(rows) - 1 == len(by) == 8
    assert by["101"][f"{SPRING} total"] == str(SPRING_POINTS)
    assert by["102"][f"{SPRING} total"] == "" and by["102"]["total"] == "0"
    assert by["103"]["late"] == "yes" and by["102"]["late"] == ""
    assert by["104"]["attempt"] == "1" and by["108"]["attempt"] == "2"
    items = [h for h in head[2:-3] if not h.endswith(" total")]
    for row in by.values():
        assert sum(int(row[i]) for i in items if row[i]) == int(row["total"])


def test_canvas_import_has_its_columns_and_one_row_per_student(tmp_path, standin):
    report = _grade(write_download(tmp_path, "canvas", as_zip=True))
    write_canvas(report, tmp_path / "canvas.csv")
    rows = list(csv.reader(io.StringIO((tmp_path / "canvas.csv").read_text(encoding="utf-8"))))
    assert tuple(rows[0][:5]) == CANVAS_IDENTITY and rows[0][5:] == [SPRING, DESIRED]
    assert rows[1][0].strip() == "Points Possible"
    assert rows[1][5:] == [str(SPRING_POINTS), str(DESIRED_POINTS)]
    assert [r[1] for r in rows[2:]] == [uid for uid, *_ in CLASS]


def _roster(path, extra_student=True):
    rows = [["Student", "ID", "SIS User ID", "SIS Login ID", "Section",
             "HW1 Spring mass (7702)", "HW5 Desired velocity (7701)", "Current Score"],
            ["    Points Possible", "", "", "", "", "7", "9", "(read only)"]]
    for uid, short, full, _ in CLASS:
        last, first = full.split(" ", 1)[1], full.split(" ", 1)[0]
        rows.append([f"{last}, {first}", uid, f"S{uid}", short, "PD 101", "", "", ""])
    if extra_student:
        rows.append(["Missing, Zed", "109", "S109", "zed", "PD 101", "", "3", ""])
    rows.append(["Student, Test", "999", "", "", "PD 101", "", "", ""])
    with open(path, "w", encoding="utf-8", newline="") as fh:
        csv.writer(fh).writerows(rows)
    return path


def test_a_roster_export_round_trips(tmp_path, standin):
    report = _grade(write_download(tmp_path, "canvas", as_zip=True))
    roster = _roster(tmp_path / "export.csv")
    absent, unknown = write_canvas(report, tmp_path / "import.csv", roster,
                                   {DESIRED: "HW5 Desired velocity (7701)"})
    assert absent == ["Missing, Zed"] and unknown == []
    back = read_roster(tmp_path / "import.csv")
    assert back.identity == list(CANVAS_IDENTITY)
    assert back.assignments == ["HW1 Spring mass (7702)", "HW5 Desired velocity (7701)"]
    assert back.points == {"HW1 Spring mass (7702)": "7", "HW5 Desired velocity (7701)": "9"}
    assert [r["ID"] for r in back.rows] == [uid for uid, *_ in CLASS] + ["109"]
    rows = list(csv.DictReader(io.StringIO((tmp_path / "import.csv").read_text(encoding="utf-8"))))
    by = {r["ID"]: r for r in rows if r["ID"]}
    assert by["101"]["SIS Login ID"] == "garciaana" and by["101"]["Section"] == "PD 101"
    assert by["101"]["HW5 Desired velocity (7701)"] == str(DESIRED_POINTS)
    assert by["102"]["HW1 Spring mass (7702)"] == ""  # no submission: left as Canvas has it
    assert by["109"]["HW5 Desired velocity (7701)"] == ""  # never 0 unless asked
    write_canvas(report, tmp_path / "zeros.csv", roster, missing="0")  # matched by name words
    rows = list(csv.DictReader(io.StringIO((tmp_path / "zeros.csv").read_text(encoding="utf-8"))))
    assert {r["ID"]: r["HW5 Desired velocity (7701)"] for r in rows}["109"] == "0"


def test_an_unmatched_assignment_column_is_an_error_naming_the_fix(tmp_path, standin):
    report = _grade(write_download(tmp_path, "canvas", as_zip=False))
    roster = tmp_path / "export.csv"
    roster.write_text("Student,ID,SIS User ID,SIS Login ID,Section,Quiz (1),Essay (2)\n")
    with pytest.raises(ValueError, match="--assignment"):
        write_canvas(report, tmp_path / "import.csv", roster)


def test_moodle_worksheets_one_per_notebook(tmp_path, standin):
    report = _grade(write_download(tmp_path, "moodle", as_zip=True))
    written = write_moodle(report, tmp_path / "moodle.csv")
    assert [p.name for p in written] == [f"moodle-{SPRING}.csv", f"moodle-{DESIRED}.csv"]
    rows = list(csv.reader(io.StringIO(written[1].read_text(encoding="utf-8"))))
    assert tuple(rows[0]) == MOODLE_HEADER
    ids = [r[0] for r in rows[1:]]
    assert ids == sorted(set(ids)) and len(ids) == 8 and ids[0] == "Participant 101"
    ana = dict(zip(rows[0], rows[1]))
    assert ana["Full name"] == "Ana García" and float(ana["Grade"]) == DESIRED_POINTS
    assert float(ana["Maximum Grade"]) == DESIRED_POINTS
    spring = list(csv.reader(io.StringIO(written[0].read_text(encoding="utf-8"))))
    assert [r[0] for r in spring[1:]] == ["Participant 101", "Participant 108"]


# --- hostile zips ------------------------------------------------------------------------------

def _entry(zf, name, data, mode=stat.S_IFREG | 0o644, compress=zipfile.ZIP_DEFLATED):
    info = zipfile.ZipInfo(name, (2024, 1, 1, 0, 0, 0))
    info.external_attr = mode << 16
    zf.writestr(info, data, compress)


def test_hostile_zip_entries_are_refused_and_the_rest_is_graded(tmp_path, standin):
    path = tmp_path / "hostile.zip"
    with zipfile.ZipFile(path, "w") as zf:
        _entry(zf, f"alice_{DESIRED}.ipynb", _notebook(DESIRED, "right"))
        _entry(zf, f"../escape_{DESIRED}.ipynb", _notebook(DESIRED, "right"))
        _entry(zf, f"/tmp/absolute_{DESIRED}.ipynb", _notebook(DESIRED, "right"))
        _entry(zf, f"link_{DESIRED}.ipynb", "/etc/passwd", mode=stat.S_IFLNK | 0o777)
        _entry(zf, "device", "", mode=stat.S_IFCHR | 0o644)
        _entry(zf, f"bomb_{DESIRED}.ipynb", b"\0" * (8 * 1024**2))  # about 1:1000
    report = _grade(path)
    assert [nb.student for nb in report.notebooks] == ["alice"]
    assert report.students()["alice"]["points"] == DESIRED_POINTS
    notes = "\n".join(report.notes)
    for name, why in ((f"../escape_{DESIRED}.ipynb", "leaves the folder"),
                      (f"/tmp/absolute_{DESIRED}.ipynb", "absolute path"),
                      (f"link_{DESIRED}.ipynb", "a link"), ("device", "device"),
                      (f"bomb_{DESIRED}.ipynb", "zip bomb")):
        assert f"hostile.zip/{name}: refused, " in notes and why in notes, (name, notes)
    assert not (tmp_path / f"escape_{DESIRED}.ipynb").exists()
    assert not Path(f"/tmp/absolute_{DESIRED}.ipynb").exists()
    assert "Notes on the submissions" in grading.table(report)


def test_zip_limits_bound_entries_and_total_size(tmp_path):
    path = tmp_path / "many.zip"
    with zipfile.ZipFile(path, "w") as zf:
        for i in range(12):
            _entry(zf, f"f{i}.txt", "x" * 1000, compress=zipfile.ZIP_STORED)
    out = tmp_path / "out"
    out.mkdir()
    notes = intake.extract_zip(path, out, intake.ZipLimits(entries=10, total_bytes=5000))
    assert len(list(out.iterdir())) == 5
    assert any("12 entries, more than the limit of 10" in n for n in notes)
    assert sum("would unpack to more than 5000 bytes" in n for n in notes) == 5


def test_a_file_that_is_not_a_zip_or_a_folder_is_refused(tmp_path, capsys):
    (tmp_path / "x.txt").write_text("hello")
    assert main(["grade", str(tmp_path / "x.txt"), "--no-sandbox"]) == 2
    assert "submissions must be a folder or a .zip" in capsys.readouterr().err
    with pytest.raises(ValueError, match="folder or a .zip"):
        intake.collect(tmp_path / "x.txt", tmp_path / "w")


# --- overrides and --update ----------------------------------------------------------------------

def _overrides(path, rows):
    with open(path, "w", encoding="utf-8", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["student", "item", "points", "comment"])
        writer.writerows(rows)
    return path


def test_an_override_sets_points_and_clears_a_flag(tmp_path, standin):
    report = _grade(write_download(tmp_path, "canvas", as_zip=False))
    nb = report.counted()[("102", DESIRED)]
    nb.exercises["steady_state"].status = "flagged"
    overrides = read_overrides(_overrides(tmp_path / "o.csv", [
        ("102", "steady_state", "1", "discussed in office hours"),
        ("102", "pd_force", "0", "")]))
    apply_overrides(report, overrides)
    item = nb.exercises["steady_state"]
    assert item.status == "overridden" and item.points == 1
    assert item.override == {"points": 1, "comment": "discussed in office hours",
                             "status": "flagged", "graded_points": 0}
    assert report.students()["102"]["points"] == 1
    assert all(o["applied"] for o in report.overrides)
    apply_overrides(report, [])  # undone when no longer listed
    assert nb.exercises["steady_state"].status == "flagged"
    assert report.students()["102"]["points"] == 0


@pytest.mark.parametrize("rows, words", [
    ([("101", "no_such_item", "1", "")], "not an exercise or a question"),
    ([("101", "steady_state", "-1", "")], "number >= 0"),
    ([("101", "steady_state", "one", "")], "number >= 0"),
    ([("101", "steady_state", "1", ""), ("101", "steady_state", "0", "")], "twice"),
])
def test_bad_overrides_are_refused_naming_the_line(tmp_path, rows, words):
    with pytest.raises(ValueError, match=words):
        read_overrides(_overrides(tmp_path / "o.csv", rows))


def test_an_override_of_an_unknown_student_stops_before_grading(tmp_path, standin, capsys):
    folder = write_download(tmp_path, "canvas", as_zip=False)
    code = main(["grade", str(folder), "--no-sandbox", "--overrides",
                 str(_overrides(tmp_path / "o.csv", [("999", "steady_state", "1", "")]))])
    assert code == 2 and "student '999'" in capsys.readouterr().err
    assert standin == []


def test_overrides_survive_update_and_only_regrades_the_named(tmp_path, standin, capsys):
    folder = write_download(tmp_path, "canvas", as_zip=False)
    report_path = tmp_path / "report.json"
    overrides = _overrides(tmp_path / "o.csv", [("102", "steady_state", "1", "regraded by hand")])
    assert main(["grade", str(folder), "--no-sandbox", "--json", str(report_path),
                 "--overrides", str(overrides), "--jobs", "1"]) == 0
    first = json.loads(report_path.read_text())
    assert first["students"]["102"]["points"] == 1
    seed, runs = first["seed"], len(standin)
    # Carl hands in again, later: regrade him alone
    (folder / f"smithcarl_LATE_103_5003_{DESIRED}-1.ipynb").write_text(_notebook(DESIRED, "blank"))
    assert main(["grade", str(folder), "--no-sandbox", "--only", "103",
                 "--update", str(report_path), "--csv", str(tmp_path / "g.csv")]) == 0
    assert len(standin) - runs == 2  # both of Carl's copies, nobody else's
    merged = json.loads(report_path.read_text())
    assert merged["seed"] == seed and merged["students"]["103"]["points"] == 0
    assert merged["students"]["102"]["points"] == 1  # the override is still there
    assert merged["overrides"][0]["comment"] == "regraded by hand"
    assert {k: v for k, v in merged["students"].items() if k != "103"} == \
        {k: v for k, v in first["students"].items() if k != "103"}
    printed = capsys.readouterr().out
    assert "Overrides (1)" in printed and "regraded by hand" in printed
    again = Report.from_dict(merged)
    assert again.to_dict()["students"] == merged["students"]
    assert main(["grade", str(folder), "--no-sandbox", "--only", "555",
                 "--update", str(report_path)]) == 2


def test_the_command_writes_canvas_and_moodle_files(tmp_path, standin, capsys):
    download = write_download(tmp_path, "canvas", as_zip=True)
    roster = _roster(tmp_path / "export.csv")
    code = main(["grade", str(download), "--no-sandbox", "--canvas", str(tmp_path / "c.csv"),
                 "--roster", str(roster),
                 "--assignment", f'{DESIRED}="HW5 Desired velocity (7701)"',
                 "--moodle", str(tmp_path / "m.csv")])
    assert code == 0
    out = capsys.readouterr().out
    assert "no submission (cells left empty): Missing, Zed" in out
    assert (tmp_path / "c.csv").exists() and (tmp_path / f"m-{DESIRED}.csv").exists()
    assert main(["grade", str(download), "--no-sandbox", "--roster", str(roster)]) == 2
    assert "go with --canvas" in capsys.readouterr().err


def _readme_commands():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("### From your LMS to your gradebook")[1].split("\n### ")[0]
    blocks = re.findall(r"```\n(.*?)```", section, flags=re.S)
    return [shlex.split(b.replace("\\\n", " ")) for b in blocks]


def test_the_readme_s_lms_commands_give_files_the_lms_imports(tmp_path, standin, monkeypatch):
    canvas, moodle = _readme_commands()
    assert canvas[:4] == ["python", "-m", "pdlib.exercises", "grade"] and moodle[:4] == canvas[:4]
    monkeypatch.chdir(tmp_path)
    write_download(tmp_path, "canvas", as_zip=True).rename(tmp_path / "submissions.zip")
    _roster(tmp_path / "export.csv")
    assert main(canvas[3:]) == 0
    rows = list(csv.reader(io.StringIO((tmp_path / "import.csv").read_text(encoding="utf-8"))))
    assert tuple(rows[0][:5]) == CANVAS_IDENTITY and len(rows) == 2 + 9  # 8 graded, 1 missing
    assert len({r[1] for r in rows[2:]}) == 9
    (tmp_path / "submissions.zip").unlink()
    write_download(tmp_path, "moodle", as_zip=True).rename(tmp_path / "submissions.zip")
    assert main(moodle[3:]) == 0
    sheet = list(csv.reader(io.StringIO((tmp_path / f"worksheet-{DESIRED}.csv").read_text(
        encoding="utf-8"))))
    assert tuple(sheet[0]) == MOODLE_HEADER and len(sheet) == 1 + 8


def test_a_canvas_zip_is_graded_for_real_and_the_resubmission_counts(tmp_path):
    """One real run (in the sandbox) of a Canvas zip: the intake feeds the real grader."""
    require_sandbox()
    source = nbformat.read(ROOT / "exercises" / f"{DESIRED}.ipynb", as_version=4)
    path = tmp_path / "canvas.zip"
    with zipfile.ZipFile(path, "w") as zf:
        _entry(zf, f"oconnordana_104_5099_{DESIRED}.ipynb",
               nbformat.writes(student_notebook(source, DESIRED)))
        _entry(zf, f"oconnordana_104_5099_{DESIRED}-1.ipynb", nbformat.writes(source))
        _entry(zf, "../../outside.ipynb", nbformat.writes(source))
    report = grade(path, progress=False, sandbox=True, seed=3, jobs=2, timeout=60)
    assert report.students() == {"104": {"points": DESIRED_POINTS, "max_points": DESIRED_POINTS}}
    counted = report.counted()[("104", DESIRED)]
    assert counted.attempt == 1 and counted.path == f"{path}/oconnordana_104_5099_{DESIRED}-1.ipynb"
    assert [nb.status for nb in report.notebooks] == ["completed", "completed"]
    assert any("outside.ipynb: refused" in n for n in report.notes)
