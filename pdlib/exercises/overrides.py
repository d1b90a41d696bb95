"""An instructor's overrides: points set by hand for one item of one student, kept across runs.

``--overrides FILE.csv`` has the columns ``student``, ``item`` (an exercise or a question) and
``points``, and optionally ``comment``. :func:`read_overrides` reads and checks the file before
anything is graded (:func:`check_overrides` then refuses a student or item the run cannot
have), and :func:`apply_overrides` sets the points of the student's counted copy: the item's
status becomes ``overridden`` (which clears ``flagged`` or ``review``), and what the grader had
given is kept beside the override, so applying again (after ``--update``) starts from it.
"""

from __future__ import annotations

import csv
from pathlib import Path

from .. import checks
from ..checks import questions

__all__ = ["apply_overrides", "check_overrides", "merge_overrides", "read_overrides"]

_COLUMNS = ("student", "item", "points", "comment")


def read_overrides(path) -> list[dict]:
    """The overrides of a CSV file, checked for their shape.

    Raises
    ------
    ValueError
        For missing columns, an unknown item, points that are not a number >= 0, or one
        student and item given twice; the message names the file and the line.
    """
    path = Path(path)
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            reader = csv.DictReader(fh)
            header = [h.strip() for h in (reader.fieldnames or [])]
            rows = list(reader)
    except OSError as exc:
        raise ValueError(f"--overrides {path}: {exc.strerror or exc}") from None
    missing = [c for c in _COLUMNS[:3] if c not in header]
    if missing:
        raise ValueError(f"--overrides {path}: needs the columns student, item, points "
                         f"(and optionally comment); missing {', '.join(missing)}")
    known = {*checks.CATALOGUE, *questions.QUESTIONS}
    out, seen = [], set()
    for line, row in enumerate(rows, start=2):
        row = {(k or "").strip(): (v or "").strip() for k, v in row.items()}
        student, item, text = row.get("student", ""), row.get("item", ""), row.get("points", "")
        if not student:
            raise ValueError(f"--overrides {path}, line {line}: no student")
        if item not in known:
            raise ValueError(f"--overrides {path}, line {line}: {item!r} is not an exercise or "
                             f"a question of the course")
        try:
            points = float(text)
        except ValueError:
            points = float("nan")
        if not points >= 0:
            raise ValueError(f"--overrides {path}, line {line}: points must be a number >= 0, "
                             f"not {text!r}")
        if (student, item) in seen:
            raise ValueError(f"--overrides {path}, line {line}: {student} {item} is overridden "
                             f"twice")
        seen.add((student, item))
        out.append({"student": student, "item": item,
                    "points": int(points) if points == int(points) else points,
                    "comment": row.get("comment", "")})
    return out


def check_overrides(overrides, students) -> None:
    """Refuse an override of a student who is not in the run (``students``), before grading."""
    students = set(students)
    for o in overrides:
        if o["student"] not in students:
            raise ValueError(f"--overrides: no submission of student {o['student']!r} "
                             f"(for {o['item']}); the students are "
                             f"{', '.join(sorted(students)[:20]) or 'none'}")


def merge_overrides(old, new) -> list[dict]:
    """``old`` overrides with ``new`` ones added; a new one replaces an old one of its item."""
    keys = {(o["student"], o["item"]) for o in new}
    return [dict(o) for o in old if (o["student"], o["item"]) not in keys] + [dict(o) for o in new]


def _restore(result) -> None:
    if result.override is not None:
        result.status = result.override["status"]
        result.points = result.override["graded_points"]
        result.override = None


def apply_overrides(report, overrides) -> None:
    """Apply ``overrides`` to ``report`` (in place) and record them in ``report.overrides``.

    Every earlier override is undone first. Each override goes to the student's counted copy
    of the exercise notebook that holds the item; one whose student has no such copy, or whose
    points exceed the item's, is kept in the list with the reason it was not applied.
    """
    for nb in report.notebooks:
        for result in nb.items().values():
            _restore(result)
    counted = report.counted()
    recorded = []
    for o in overrides:
        o = {k: o[k] for k in _COLUMNS if k in o}
        target = next((nb for (s, _), nb in counted.items()
                       if s == o["student"] and o["item"] in nb.items()), None)
        if target is None:
            o["applied"] = False
            o["reason"] = f"no graded copy of {o['student']} holds {o['item']}"
        else:
            result = target.items()[o["item"]]
            if o["points"] > result.max_points:
                o["applied"] = False
                o["reason"] = f"{o['points']} points is more than the item's {result.max_points}"
            else:
                result.override = {"points": o["points"], "comment": o.get("comment", ""),
                                   "status": result.status, "graded_points": result.points}
                result.status, result.points = "overridden", o["points"]
                o["applied"] = True
        recorded.append(o)
    report.overrides = recorded
