"""The results of a grading run, and what is made of them: table, JSON, JUnit, CSV, feedback.

:func:`pdlib.exercises.grade.grade` returns a :class:`Report`: one :class:`NotebookResult` per
submission found, each with one :class:`ExerciseResult` per exercise its exercise notebook holds
and one per checked question it asks (:mod:`pdlib.checks.questions`), scored alike: the items of
the notebook, its exercises in the catalogue's order and then its questions.
The writers here take that report:

- :func:`table`: the printed gradebook, one row per student, then the notebooks that did not
  run to the end, the flagged solutions, the constructs listed for review, the seed and how the
  sandbox held;
- :func:`write_json`: everything, for programs;
- :func:`write_junit`: one test suite per notebook, one test case per exercise;
- :func:`pdlib.exercises.gradebooks.write_csv`: the gradebook, one row per student, and the
  gradebooks of Canvas and Moodle;
- :func:`pdlib.exercises.feedback.write_feedback`: per submission, the executed notebook and an
  HTML page to hand back, which works offline.

When a student hands in several copies of one exercise notebook, the latest counts (the LMS
attempt number where the file name has one, then the file's modification time; see
:meth:`Report.counted`), or with ``copies="best"`` the one with the most points; the copies are
never merged item by item, and the report lists every copy and which counted.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from .. import checks
from ..checks import questions

#: Symbols of the exercise statuses in the printed table.
SYMBOLS = {"passed": "✔", "failed": "✘", "not attempted": "…", "error": "!", "flagged": "⚑",
           "overridden": "✎", "review": "⚠"}
#: How a student's copies of one exercise notebook are chosen from.
COPIES = ("latest", "best")

#: Which status shows for a student when two copies of a notebook score the same.
_RANK = {"passed": 5, "review": 4, "flagged": 3, "failed": 2, "not attempted": 1, "error": 0}
_EXERCISE_KEYS = ("status", "message", "points", "max_points", "flags")


@dataclass
class ExerciseResult:
    """The grade of one exercise (or one checked question) of one submission.

    Attributes
    ----------
    status : str
        One of :data:`SYMBOLS`' keys.
    message : str
        The check's message; for a flagged exercise the reasons, then the check's own verdict.
    points, max_points : int
        Points earned (the exercise's points when passed, else 0) and that could be.
    flags : list of str
        Why the solution is flagged as copied; empty when it is not.
    override : dict or None
        An instructor's override (:mod:`pdlib.exercises.overrides`): ``points``, ``comment``
        and the ``status`` and ``points`` the grader had given; ``None`` without one.
    review : list of str
        Why the notebook is listed for review (status ``review``: scored as judged, for an
        instructor to read); empty when it is not.
    """

    status: str
    message: str
    points: int = 0
    max_points: int = 1
    flags: list[str] = field(default_factory=list)
    override: dict | None = None
    review: list[str] = field(default_factory=list)

    def __getitem__(self, key: str):
        """``result["status"]`` and the like: the fields by their names in the JSON report."""
        if key not in (*_EXERCISE_KEYS, "override", "review"):
            raise KeyError(key)
        return getattr(self, key)

    def to_dict(self) -> dict:
        """The exercise as JSON-ready data."""
        out = {"status": self.status, "message": self.message, "points": self.points,
               "max_points": self.max_points, "flags": list(self.flags),
               "review": list(self.review)}
        if self.override is not None:
            out["override"] = dict(self.override)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "ExerciseResult":
        """The inverse of :meth:`to_dict`."""
        return cls(**{k: data[k] for k in _EXERCISE_KEYS}, override=data.get("override"),
                   review=list(data.get("review", [])))


@dataclass
class NotebookResult:
    """What became of one submitted notebook.

    Attributes
    ----------
    path : str
        The submission's path, as found under the submissions folder.
    student : str
        The student it belongs to (see :func:`pdlib.exercises.intake.identify`).
    notebook : str
        Stem of the exercise notebook it was made from (``""`` when none is recognised).
    matched_by : str
        ``"metadata"`` or ``"file name"``: how ``notebook`` was found (``""`` when it was not).
    status : str
        ``"completed"``, ``"timed out"``, ``"kernel died"``, ``"unreadable"``, ``"stopped"``
        (the sandbox stopped it at a limit, named in ``note``), ``"error"`` (it could not be
        run) or ``"unknown notebook"`` (not an exercise notebook of the course; not run).
    seconds : float
        Time spent on it.
    note : str
        Why the status is not ``"completed"``, or other remarks.
    exercises : dict
        Exercise name -> :class:`ExerciseResult`, for every exercise of its exercise notebook.
    executed : str
        The executed notebook (nbformat JSON text), for :func:`write_feedback`; ``""`` when
        there is none. Not part of the JSON report.
    questions : dict
        Question id -> :class:`ExerciseResult`, for every checked question of its exercise
        notebook; in the JSON report beside ``exercises``, in the same shape.
    name : str
        The student's display name, where the download gives one.
    late : bool
        Marked late by the LMS.
    attempt : int or None
        The LMS attempt number, where the file name has one.
    mtime : float
        The file's modification time.
    counted : bool
        Whether this copy is the one that counts for its student and exercise notebook
        (set by :meth:`Report.count`).
    review : list of str
        Why the notebook is listed for review: each construct with its cell and line (see
        :mod:`pdlib.exercises.review`); empty when nothing is.
    """

    path: str
    student: str
    notebook: str
    matched_by: str
    status: str
    seconds: float = 0.0
    note: str = ""
    exercises: dict[str, ExerciseResult] = field(default_factory=dict)
    executed: str = field(default="", repr=False)
    questions: dict[str, ExerciseResult] = field(default_factory=dict)
    name: str = ""
    late: bool = False
    attempt: int | None = None
    mtime: float = 0.0
    counted: bool = True
    review: list[str] = field(default_factory=list)

    def items(self) -> dict[str, ExerciseResult]:
        """Every graded item: the exercises, then the questions."""
        return {**self.exercises, **self.questions}

    @property
    def points(self) -> int:
        """Points of this submission (exercises and questions)."""
        return sum(e.points for e in self.items().values())

    @property
    def max_points(self) -> int:
        """Points it could have earned."""
        return sum(e.max_points for e in self.items().values())

    def to_dict(self) -> dict:
        """The notebook as JSON-ready data (without the executed notebook)."""
        return {"path": self.path, "student": self.student, "notebook": self.notebook,
                "matched_by": self.matched_by, "status": self.status,
                "seconds": round(self.seconds, 3), "note": self.note, "points": self.points,
                "max_points": self.max_points, "name": self.name, "late": self.late,
                "attempt": self.attempt, "mtime": self.mtime, "counted": self.counted,
                "exercises": {name: e.to_dict() for name, e in self.exercises.items()},
                "questions": {name: e.to_dict() for name, e in self.questions.items()},
                "review": list(self.review)}

    @classmethod
    def from_dict(cls, data: dict) -> "NotebookResult":
        """The inverse of :meth:`to_dict` (without the executed notebook)."""
        return cls(data["path"], data["student"], data["notebook"], data["matched_by"],
                   data["status"], data.get("seconds", 0.0), data.get("note", ""),
                   {k: ExerciseResult.from_dict(v) for k, v in data["exercises"].items()},
                   questions={k: ExerciseResult.from_dict(v)
                              for k, v in data.get("questions", {}).items()},
                   name=data.get("name", ""), late=bool(data.get("late", False)),
                   attempt=data.get("attempt"), mtime=float(data.get("mtime", 0.0)),
                   counted=bool(data.get("counted", True)),
                   review=list(data.get("review", [])))


@dataclass
class Report:
    """A grading run: its seed, its sandbox and every submission's result.

    Attributes
    ----------
    seed : int
        The seed of the random cases; ``grade(..., seed=seed)`` repeats the run exactly.
    sandbox : dict
        ``{"enabled": bool, "detail": str}``: whether the submissions ran in a sandbox and how
        its limits held (or why there was none).
    root : str
        The submissions folder.
    notebooks : list of NotebookResult
        In path order.
    copies : str
        Which copy of a student's exercise notebook counts: ``"latest"`` or ``"best"``.
    notes : list of str
        Remarks on the run: zip entries refused, files no layout placed.
    overrides : list of dict
        The instructor's overrides (``student``, ``item``, ``points``, ``comment``, and
        ``applied`` or the reason it was not).
    """

    seed: int
    sandbox: dict
    root: str
    notebooks: list[NotebookResult] = field(default_factory=list)
    copies: str = "latest"
    notes: list[str] = field(default_factory=list)
    overrides: list[dict] = field(default_factory=list)

    def __iter__(self):
        """The notebooks' results, in path order."""
        return iter(self.notebooks)

    def __len__(self) -> int:
        return len(self.notebooks)

    def count(self) -> None:
        """Mark, of each student's copies of each exercise notebook, the one that counts.

        ``copies == "latest"``: the highest attempt number (a copy without one counts as 0),
        then the latest modification time, then the last in path order. ``"best"``: the most
        points, the first in path order on a tie. Copies are never merged item by item.
        """
        if self.copies not in COPIES:
            raise ValueError(f"--copies must be one of {', '.join(COPIES)}, not {self.copies!r}")
        chosen: dict[tuple[str, str], NotebookResult] = {}
        for nb in sorted(self.notebooks, key=lambda n: n.path):
            key = (nb.student, nb.notebook)
            old = chosen.get(key)
            if old is None:
                chosen[key] = nb
            elif self.copies == "best":  # the grader's points, whatever an override says
                chosen[key] = nb if _graded_points(nb) > _graded_points(old) else old
            elif (nb.attempt or 0, nb.mtime) >= (old.attempt or 0, old.mtime):
                chosen[key] = nb
        for nb in self.notebooks:
            nb.counted = chosen[(nb.student, nb.notebook)] is nb

    def counted(self) -> dict[tuple[str, str], NotebookResult]:
        """(student, exercise notebook) -> the copy that counts, in that order."""
        self.count()
        return dict(sorted(((nb.student, nb.notebook), nb) for nb in self.notebooks
                           if nb.counted))

    def best(self) -> dict[str, dict[str, ExerciseResult]]:
        """Student -> item (exercise or question) -> its result in the copy that counts.

        Which copy counts is :meth:`count`'s rule (the latest, or with ``copies="best"`` the one
        with the most points).
        """
        out: dict[str, dict[str, ExerciseResult]] = {}
        for (student, _), nb in self.counted().items():
            out.setdefault(student, {}).update(nb.items())
        return dict(sorted(out.items()))

    def names(self) -> dict[str, str]:
        """Student -> display name (the first non-empty one of their submissions)."""
        out: dict[str, str] = {}
        for nb in sorted(self.notebooks, key=lambda n: n.path):
            if nb.name or nb.student not in out:
                out[nb.student] = out.get(nb.student) or nb.name
        return out

    def students(self) -> dict[str, dict[str, int]]:
        """Student -> ``{"points", "max_points"}`` over the items of their notebooks."""
        return {student: {"points": sum(e.points for e in exercises.values()),
                          "max_points": sum(e.max_points for e in exercises.values())}
                for student, exercises in self.best().items()}

    def flagged(self) -> list[dict[str, str]]:
        """Every flag of the run: ``{"path", "student", "exercise", "reason"}``."""
        return [{"path": nb.path, "student": nb.student, "exercise": name, "reason": reason}
                for nb in self.notebooks for name, ex in nb.items().items() for reason in ex.flags]

    def reviewed(self) -> list[dict[str, str]]:
        """Every reason for review of the run: ``{"path", "student", "reason"}``."""
        return [{"path": nb.path, "student": nb.student, "reason": reason}
                for nb in self.notebooks for reason in nb.review]

    def summary(self) -> dict[str, int]:
        """How many exercises and questions, over all submissions, have each status."""
        return {s: sum(e.status == s for nb in self.notebooks for e in nb.items().values())
                for s in SYMBOLS}

    def exercise_names(self) -> list[str]:
        """The exercises met in the run in the catalogue's order, then the questions in theirs."""
        seen = {name for nb in self.notebooks for name in nb.items()}
        return [name for name in (*checks.CATALOGUE, *questions.QUESTIONS) if name in seen]

    def to_dict(self) -> dict:
        """The whole report as JSON-ready data."""
        students = self.students()  # first: it marks the copies that count
        return {"seed": self.seed, "sandbox": dict(self.sandbox), "root": self.root,
                "copies": self.copies, "notes": list(self.notes),
                "overrides": [dict(o) for o in self.overrides],
                "notebooks": [nb.to_dict() for nb in self.notebooks],
                "students": students, "flagged": self.flagged(), "review": self.reviewed(),
                "summary": self.summary()}

    @classmethod
    def from_dict(cls, data: dict) -> "Report":
        """A report read back from :meth:`to_dict`'s data (a ``--json`` report)."""
        try:
            return cls(int(data["seed"]), dict(data["sandbox"]), str(data.get("root", "")),
                       [NotebookResult.from_dict(nb) for nb in data["notebooks"]],
                       copies=data.get("copies", "latest"), notes=list(data.get("notes", [])),
                       overrides=[dict(o) for o in data.get("overrides", [])])
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ValueError(f"not a report written by --json ({type(exc).__name__}: {exc})") \
                from None


def _graded_points(nb: NotebookResult) -> float:
    return sum(e.override["graded_points"] if e.override else e.points
               for e in nb.items().values())


def table(report: Report) -> str:
    """The printed gradebook.

    Parameters
    ----------
    report : Report

    Returns
    -------
    str
        One row per student (points, then each exercise's status symbol and points), then the
        notebooks that did not run to the end, the flagged solutions, the constructs listed for
        review, the counts, the seed and the sandbox.
    """
    names, best, students = report.exercise_names(), report.best(), report.students()
    display, late = report.names(), {s for (s, _), nb in report.counted().items() if nb.late}
    labels = {s: s + (f" {display[s]}" if display.get(s) else "") + (" (late)" if s in late else "")
              for s in best}
    width = max([len("student")] + [len(s) for s in labels.values()])
    cols = [max(len(n), 5) for n in names]
    head = f"{'student':<{width}}  {'points':>9}" + "".join(
        f"  {n:<{c}}" for n, c in zip(names, cols))
    lines = [head, "-" * len(head)]
    for student, exercises in best.items():
        total = students[student]
        cells = ""
        for name, c in zip(names, cols):
            ex = exercises.get(name)
            text = f"{SYMBOLS.get(ex.status, '?')} {ex.points}" if ex else ""
            cells += f"  {text:<{c}}"
        points = str(total["points"]) + "/" + str(total["max_points"])
        lines.append(f"{labels[student]:<{width}}  {points:>9}{cells}")
    root = Path(report.root)
    trouble = [nb for nb in report.notebooks if nb.status != "completed"]
    if trouble:
        lines += ["", "Notebooks that did not run to the end:"]
        lines += [f"  {_relative(nb.path, root)}: {nb.status}"
                  + (f" ({nb.note})" if nb.note else "") for nb in trouble]
    flagged = report.flagged()
    if flagged:
        lines += ["", f"Flagged as copied ({len(flagged)}; "
                      "0 points until an instructor overrides them):"]
        lines += [f"  {_relative(f['path'], root)} [{f['student']}] {f['exercise']}: {f['reason']}"
                  for f in flagged]
    several = {}
    for nb in report.notebooks:
        if nb.notebook:
            several.setdefault((nb.student, nb.notebook), []).append(nb)
    several = {k: v for k, v in several.items() if len(v) > 1}
    if several:
        rule = "the latest" if report.copies == "latest" else "the one with the most points"
        lines += ["", f"Students with several copies of a notebook ({rule} counts):"]
        for (student, notebook), copies in sorted(several.items()):
            lines.append(f"  {student} {notebook}:")
            lines += [f"    {'counts ' if nb.counted else 'ignored'} {_relative(nb.path, root)}"
                      f" ({nb.points}/{nb.max_points}"
                      + (f", attempt {nb.attempt}" if nb.attempt is not None else "")
                      + (", late" if nb.late else "") + ")" for nb in copies]
    if report.overrides:
        lines += ["", f"Overrides ({len(report.overrides)}):"]
        lines += [f"  {o['student']} {o['item']}: {o['points']} points"
                  + (f" ({o['comment']})" if o.get("comment") else "")
                  + ("" if o.get("applied", True) else f"; NOT applied: {o.get('reason', '')}")
                  for o in report.overrides]
    if report.notes:
        lines += ["", "Notes on the submissions:"] + [f"  {n}" for n in report.notes]
    reviewed = report.reviewed()
    if reviewed:
        lines += ["", f"Listed for review ({len(reviewed)}; scored as judged, for you to read):"]
        lines += [f"  {_relative(r['path'], root)} [{r['student']}]: {r['reason']}"
                  for r in reviewed]
    lines += ["", ", ".join(f"{v} {k}" for k, v in report.summary().items())
              + f" ({len(report.notebooks)} notebooks, {len(best)} students)",
              f"seed: {report.seed} (repeat this run with --seed {report.seed})",
              "sandbox: " + ("on" if report.sandbox.get("enabled") else "OFF")
              + (f" ({report.sandbox.get('detail')})" if report.sandbox.get("detail") else "")]
    return "\n".join(lines)


def _relative(path: str, root: Path) -> str:
    try:
        return str(Path(path).relative_to(root))
    except ValueError:
        return path


def write_json(report: Report, path) -> None:
    """Write the JSON report to ``path`` (see :meth:`Report.to_dict`)."""
    Path(path).write_text(json.dumps(report.to_dict(), indent=2, ensure_ascii=False),
                          encoding="utf-8")


def write_junit(report: Report, path) -> None:
    """Write a JUnit XML report: a test suite per notebook, a test case per exercise and question.

    ``failed`` and ``flagged`` are failures, ``error`` errors and ``not attempted`` skipped;
    ``review`` is a failure when it earned less than its points (its reasons are in the message).
    """
    suites = ET.Element("testsuites", name="pdlib exercises")
    for nb in report.notebooks:
        ex = nb.items()
        suite = ET.SubElement(suites, "testsuite", name=nb.path, tests=str(len(ex)),
                              failures=str(sum(e.status in ("failed", "flagged") or (
                                  e.status == "review" and e.points < e.max_points)
                                  for e in ex.values())),
                              errors=str(sum(e.status == "error" for e in ex.values())),
                              skipped=str(sum(e.status == "not attempted" for e in ex.values())),
                              time=f"{nb.seconds:.3f}")
        props = ET.SubElement(suite, "properties")
        for key in ("student", "notebook", "points", "max_points"):
            ET.SubElement(props, "property", name=key, value=str(getattr(nb, key)))
        for name, e in ex.items():
            case = ET.SubElement(suite, "testcase", classname=Path(nb.path).stem, name=name)
            tag = {"failed": "failure", "flagged": "failure", "error": "error",
                   "not attempted": "skipped"}.get(e.status)
            if e.status == "review" and e.points < e.max_points:
                tag = "failure"
            if tag:
                first = e.message.splitlines()[0] if e.message else ""
                ET.SubElement(case, tag, message=_xml_text(first)).text = _xml_text(e.message)
        if nb.note or nb.status != "completed":
            ET.SubElement(suite, "system-out").text = _xml_text(f"{nb.status}: {nb.note}".strip())
    ET.ElementTree(suites).write(path, encoding="utf-8", xml_declaration=True)


def _xml_text(text: str) -> str:
    """``text`` without the characters XML 1.0 cannot hold."""
    return re.sub("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]", "\ufffd", text)


def check_output_paths(files=(), folders=()) -> None:
    """Make sure every report can be written, before anything is graded.

    Parameters
    ----------
    files : iterable of path
        Report files to write (``None`` entries are skipped).
    folders : iterable of path
        Folders to write into, made if missing.

    Raises
    ------
    ValueError
        Naming the first path that cannot be written, and why.
    """
    for path in files:
        if path is None:
            continue
        path = Path(path)
        if path.is_dir():
            raise ValueError(f"cannot write the report {path}: it is a folder")
        if not path.parent.is_dir():
            raise ValueError(
                f"cannot write the report {path}: the folder {path.parent} does not exist")
        _try_write(path.parent, path)
        if path.exists():
            try:
                with open(path, "a", encoding="utf-8"):
                    pass
            except OSError as exc:
                raise ValueError(f"cannot write the report {path}: {exc.strerror or exc}") from None
    for path in folders:
        if path is None:
            continue
        path = Path(path)
        if path.exists() and not path.is_dir():
            raise ValueError(f"cannot write feedback into {path}: it is not a folder")
        existing = next(p for p in [path, *path.parents] if p.exists())
        if not existing.is_dir():
            raise ValueError(f"cannot write feedback into {path}: {existing} is not a folder")
        _try_write(existing, path)


def _try_write(folder: Path, path: Path) -> None:
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".pdlib-write-test-")
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise ValueError(f"cannot write {path}: {exc.strerror or exc} in {folder}") from None
