"""Gradebooks: the report as a CSV, as a Canvas gradebook import, as Moodle grading worksheets.

Every writer takes a :class:`pdlib.exercises.report.Report` and uses, per student and exercise
notebook, the copy that counts (:meth:`~pdlib.exercises.report.Report.counted`), with the
instructor's overrides already applied (:mod:`pdlib.exercises.overrides`).

- :func:`write_csv`: ``student, name, <items...>, <notebook> total..., total, late, attempt``;
- :func:`write_canvas`: Canvas's gradebook import (``Student, ID, SIS User ID, SIS Login ID,
  Section``, then one column per exercise notebook titled ``Assignment Name (assignment id)``),
  optionally on top of a gradebook export (:func:`read_roster`);
- :func:`write_moodle`: Moodle's offline grading worksheet, one per exercise notebook.
"""

from __future__ import annotations

import csv
import datetime as dt
import re
from dataclasses import dataclass, field
from pathlib import Path

from .report import Report

__all__ = ["CANVAS_IDENTITY", "MOODLE_HEADER", "Roster", "canvas_rows", "match_assignments",
           "moodle_files", "moodle_rows", "parse_assignment", "read_roster", "write_canvas",
           "write_csv", "write_moodle"]

#: The identity columns of a Canvas gradebook, in its order.
CANVAS_IDENTITY = ("Student", "ID", "SIS User ID", "SIS Login ID", "Section")
#: The header of Moodle's offline grading worksheet.
MOODLE_HEADER = ("Identifier", "Full name", "Email address", "Status", "Grade", "Maximum Grade",
                 "Grade can be changed", "Last modified (submission)", "Last modified (grade)",
                 "Feedback comments")
#: A Canvas assignment column: ``Name (id)``.
_ASSIGNMENT = re.compile(r"^(?P<name>.*\S)\s*\((?P<id>\d+)\)$")
_POINTS_POSSIBLE = "Points Possible"


def _cell(value) -> str:
    """A CSV cell a spreadsheet will not run as a formula."""
    text = str(value)
    return "'" + text if text[:1] in ("=", "+", "-", "@", "\t", "\r") else text


def _per_student(report: Report) -> dict[str, dict[str, object]]:
    """Student -> exercise notebook -> its counted copy (unknown notebooks left out)."""
    out: dict[str, dict[str, object]] = {}
    for (student, notebook), nb in report.counted().items():
        out.setdefault(student, {})
        if notebook:
            out[student][notebook] = nb
    return out


def _notebooks(report: Report) -> list[str]:
    return sorted({nb.notebook for nb in report.notebooks if nb.notebook})


def write_csv(report: Report, path) -> None:
    """Write the gradebook, one row per student.

    Columns: ``student``, ``name``, each exercise and question (the student's points, blank
    where none of the student's notebooks has it), ``<notebook> total`` per exercise notebook
    (blank where the student handed none in), ``total``, ``late`` (``yes`` when a copy that
    counts was marked late) and ``attempt`` (the highest attempt number of the copies that
    count, blank where the download gives none). UTF-8, comma-separated, quoted as needed.
    """
    names, best, display = report.exercise_names(), report.best(), report.names()
    per, notebooks = _per_student(report), _notebooks(report)
    counted = report.counted()
    with open(path, "w", encoding="utf-8", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["student", "name", *names, *(f"{n} total" for n in notebooks),
                         "total", "late", "attempt"])
        for student, items in best.items():
            copies = [nb for (s, _), nb in counted.items() if s == student]
            attempts = [nb.attempt for nb in copies if nb.attempt is not None]
            row = [items[n].points if n in items else "" for n in names]
            totals = [per[student][n].points if n in per[student] else "" for n in notebooks]
            writer.writerow([_cell(student), _cell(display.get(student, "")), *row, *totals,
                             sum(e.points for e in items.values()),
                             "yes" if any(nb.late for nb in copies) else "",
                             max(attempts) if attempts else ""])


@dataclass
class Roster:
    """A Canvas gradebook export: its identity columns, its assignments and its students.

    Attributes
    ----------
    identity : list of str
        The columns before the assignments (``Student``, ``ID``, ..., ``Section``).
    assignments : list of str
        The assignment columns, ``Name (id)``.
    points : dict
        Assignment column -> its ``Points Possible`` (as written).
    rows : list of dict
        One per student: identity column -> value.
    """

    identity: list[str]
    assignments: list[str]
    points: dict[str, str] = field(default_factory=dict)
    rows: list[dict[str, str]] = field(default_factory=list)


def read_roster(path) -> Roster:
    """Read a Canvas gradebook export (``--roster``).

    Raises
    ------
    ValueError
        If the file has no ``Student`` and ``ID`` columns.
    """
    with open(path, encoding="utf-8-sig", newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows or "Student" not in rows[0] or "ID" not in rows[0]:
        raise ValueError(f"--roster {path}: not a Canvas gradebook export (its first row must "
                         f"name the columns Student and ID)")
    header = rows[0]
    last = max(header.index(c) for c in CANVAS_IDENTITY if c in header)
    identity = header[:last + 1]
    assignments = [(i, h) for i, h in enumerate(header) if i > last and _ASSIGNMENT.match(h)]
    roster = Roster(identity, [h for _, h in assignments])
    for row in rows[1:]:
        row = row + [""] * (len(header) - len(row))
        first = row[0].strip()
        if first == _POINTS_POSSIBLE or (not first and row[header.index("ID")] == ""):
            if first == _POINTS_POSSIBLE:
                roster.points = {h: row[i] for i, h in assignments}
            continue
        if first == "Student, Test":  # Canvas's test student
            continue
        roster.rows.append({h: row[i] for i, h in enumerate(identity)})
    return roster


def parse_assignment(text: str) -> tuple[str, str]:
    """``NOTEBOOK="Name (id)"`` of ``--assignment``: (notebook, column title)."""
    notebook, sep, title = text.partition("=")
    title = title.strip().strip('"').strip("'")
    if not sep or not notebook.strip() or not _ASSIGNMENT.match(title):
        raise ValueError(f'--assignment takes NOTEBOOK="Assignment Name (assignment id)", '
                         f"got {text!r}")
    return notebook.strip(), title


#: Words a course's assignment names add that say nothing of which one it is.
_FILLER = {"hw", "homework", "exercise", "exercises", "assignment", "notebook", "lab", "ex"}


def _words(text: str) -> set[str]:
    """The words of a name: lower case, letters and numbers apart, no leading zeros, no filler.

    >>> sorted(_words("HW5 Desired velocity")) == sorted(_words("05_desired_velocity_exercises"))
    True
    """
    found = re.findall(r"[a-z]+|[0-9]+", text.lower())
    return {w.lstrip("0") or "0" if w.isdigit() else w for w in found} - _FILLER


def match_assignments(notebooks, roster: Roster | None, chosen: dict[str, str]) -> dict[str, str]:
    """Exercise notebook -> its Canvas column title.

    ``chosen`` (from ``--assignment``) wins; otherwise the roster's one assignment whose name
    has only words the notebook's name has (:func:`_words`: case, separators, leading zeros and
    words such as "HW" ignored);
    without a roster, the notebook's own name.

    Raises
    ------
    ValueError
        For a notebook no or several roster columns match, or a ``chosen`` column the roster
        does not have.
    """
    out = {}
    unknown = set(chosen) - set(notebooks)
    if unknown:
        raise ValueError(f"--assignment names {', '.join(sorted(unknown))}, which no graded "
                         f"submission is; graded: {', '.join(notebooks) or 'none'}")
    for notebook in notebooks:
        if notebook in chosen:
            title = chosen[notebook]
            if roster is not None and title not in roster.assignments:
                raise ValueError(f"--assignment {notebook}: the roster has no column {title!r}")
            out[notebook] = title
            continue
        if roster is None:
            out[notebook] = notebook
            continue
        mine = _words(notebook)
        found = [a for a in roster.assignments
                 if (w := _words(_ASSIGNMENT.match(a)["name"])) and w <= mine]
        if len(found) != 1:
            which = f" ({', '.join(found)})" if found else ""
            raise ValueError(f"{notebook}: {'no' if not found else 'several'} assignment columns "
                             f"of the roster match it{which}; name its column with "
                             f'--assignment {notebook}="Name (id)"')
        out[notebook] = found[0]
    return out


def canvas_rows(report: Report, roster: Roster | None = None, assignments=None,
                missing: str | None = None) -> tuple[list[list[str]], list[str], list[str]]:
    """The rows of a Canvas import, the roster students with no submission, and the students
    graded that the roster does not have.

    Without a roster, a row per graded student: ``Student`` its display name (else its key),
    ``ID`` its key (Canvas's user id in a Canvas download). With one, a row per roster student,
    matched by ``ID`` (or ``SIS Login ID``, then ``SIS User ID``); a roster student with no
    submission has empty cells, or ``missing`` (``"0"``) when given, because an empty cell
    leaves Canvas's grade as it is.
    """
    notebooks = _notebooks(report)
    titles = match_assignments(notebooks, roster, dict(assignments or {}))
    per, display = _per_student(report), report.names()
    identity = list(roster.identity) if roster is not None else list(CANVAS_IDENTITY)
    header = [*identity, *(titles[n] for n in notebooks)]
    points = [str(max((nb.max_points for nb in report.notebooks if nb.notebook == n), default=0))
              for n in notebooks]
    if roster is not None:
        points = [roster.points.get(titles[n]) or p for n, p in zip(notebooks, points)]
    pad = ["" for _ in identity]
    pad[0] = "    " + _POINTS_POSSIBLE
    rows = [header, [*pad, *points]]

    def cells(student):
        return [str(per[student][n].points) if n in per.get(student, {}) else (missing or "")
                for n in notebooks]

    if roster is None:
        for student in sorted(per):
            rows.append([_cell(display.get(student) or student), _cell(student), "", "", "",
                         *cells(student)])
        return rows, [], []
    keys, missing_students, seen = {}, [], set()
    for key in ("SIS User ID", "SIS Login ID", "ID"):  # the later keys win
        for i, row in enumerate(roster.rows):
            if row.get(key):
                keys[row[key]] = i
    by_row = {}
    for student in per:
        if student in keys:
            by_row[keys[student]] = student
    for i, row in enumerate(roster.rows):
        student = by_row.get(i)
        if student is None:
            missing_students.append(row.get("Student", "") or row.get("ID", ""))
            values = [missing or "" for _ in notebooks]
        else:
            seen.add(student)
            values = cells(student)
        rows.append([_cell(row.get(h, "")) for h in identity] + values)
    return rows, missing_students, sorted(set(per) - seen)


def write_canvas(report: Report, path, roster=None, assignments=None,
                 missing: str | None = None) -> tuple[list[str], list[str]]:
    """Write Canvas's gradebook import to ``path`` (see :func:`canvas_rows`).

    ``roster`` is a path to a gradebook export or a :class:`Roster`. Returns the roster
    students with no submission and the graded students missing from the roster.
    """
    if roster is not None and not isinstance(roster, Roster):
        roster = read_roster(roster)
    rows, absent, unknown = canvas_rows(report, roster, assignments, missing)
    with open(path, "w", encoding="utf-8", newline="") as fh:
        csv.writer(fh).writerows(rows)
    return absent, unknown


def _moodle_time(stamp: float) -> str:
    if not stamp:
        return "-"
    when = dt.datetime.fromtimestamp(stamp)
    return when.strftime("%A, %d %B %Y, %I:%M %p").replace(" 0", " ")


def moodle_rows(report: Report, notebook: str) -> list[list[str]]:
    """Moodle's grading worksheet of one exercise notebook: header, then a row per student."""
    per, display = _per_student(report), report.names()
    rows = [list(MOODLE_HEADER)]
    for student in sorted(per):
        nb = per[student].get(notebook)
        if nb is None:
            continue
        feedback = "; ".join(f"{name}: {e.status} {e.points}/{e.max_points}"
                             + (f" ({e.override['comment']})" if e.override
                                and e.override.get("comment") else "")
                             for name, e in nb.items().items())
        rows.append([f"Participant {student}", _cell(display.get(student) or student), "",
                     "Submitted for grading" + (" (late)" if nb.late else ""),
                     f"{nb.points:.2f}", f"{nb.max_points:.2f}", "Yes",
                     _moodle_time(nb.mtime), "-", _cell(feedback)])
    return rows


def moodle_files(report: Report, path) -> dict[str, Path]:
    """Exercise notebook -> its worksheet's path: ``path`` itself for one notebook, else
    ``<stem>-<notebook><suffix>`` beside it."""
    path, notebooks = Path(path), _notebooks(report)
    if len(notebooks) == 1:
        return {notebooks[0]: path}
    return {n: path.with_name(f"{path.stem}-{n}{path.suffix or '.csv'}") for n in notebooks}


def write_moodle(report: Report, path) -> list[Path]:
    """Write a Moodle worksheet per exercise notebook (:func:`moodle_files`); their paths."""
    written = []
    for notebook, target in moodle_files(report, path).items():
        with open(target, "w", encoding="utf-8", newline="") as fh:
            csv.writer(fh).writerows(moodle_rows(report, notebook))
        written.append(target)
    return written
