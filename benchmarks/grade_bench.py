"""The grader's throughput: submissions graded per minute, sandbox on, on every core.

100 submissions, half the instructor notebooks (every exercise passes), half their student
versions (every exercise not attempted), spread over the exercise notebooks and over 50
students. Goal: at least 20 submissions a minute on a 2-core machine. Without a sandbox on this
machine the benchmark says so and grades without one (the number is then not the goal's).
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import nbformat

from pdlib.exercises import grade, sandbox
from pdlib.exercises.student import student_notebook

ROOT = Path(__file__).resolve().parents[1]
GOAL = 20.0  # submissions per minute


def _submissions(folder: Path, count: int) -> None:
    sources = sorted((ROOT / "exercises").glob("*.ipynb"))
    for i in range(count):
        source = sources[i % len(sources)]
        nb = nbformat.read(source, as_version=4)
        nb = nb if i % 2 == 0 else student_notebook(nb, source.stem)
        student = folder / f"student{i // 2:02d}"
        student.mkdir(exist_ok=True)
        nbformat.write(nb, student / f"{source.stem}_{i}.ipynb")


def run(count: int = 100) -> float:
    ok, reason = sandbox.available()
    if not ok:
        print(f"grader: no sandbox here ({reason}); grading without one")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "submissions"
        folder.mkdir()
        _submissions(folder, count)
        start = time.perf_counter()
        report = grade.grade(folder, jobs=os.cpu_count(), progress=False, sandbox=ok)
        seconds = time.perf_counter() - start
    graded = len(report.notebooks)
    rate = graded / seconds * 60.0
    print(f"grader ({'sandbox on' if ok else 'no sandbox'}, {os.cpu_count()} jobs): {graded} "
          f"submissions in {seconds:.0f} s = {rate:.1f} per minute (goal >= {GOAL:g}: "
          f"{'met' if rate >= GOAL else 'NOT met'})")
    return rate


if __name__ == "__main__":
    run()
