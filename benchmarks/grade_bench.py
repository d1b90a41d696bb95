"""The grader's throughput: submissions graded per minute, sandbox on, on every core.

100 submissions, half the instructor notebooks (every exercise passes), half their student
versions (every exercise not attempted), spread over the exercise notebooks and over 50
students. Goal: at least 30 submissions a minute on a 2-core machine. Without a sandbox on this
machine the benchmark says so and grades without one (the number is then not the goal's).

Throughput on a shared machine varies from day to day, so the number that means something is a
ratio measured in one run: the same submissions graded by this checkout and by the commit before
the grader ran only the kernel in the sandbox (:data:`BASELINE`, checked out in a temporary git
worktree), alternately, best of three each, each in a fresh process.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import nbformat

from pdlib.exercises import sandbox
from pdlib.exercises.student import student_notebook

ROOT = Path(__file__).resolve().parents[1]
GOAL = 30.0  # submissions per minute
#: The commit the grader is compared with: the last one where client and kernel both ran in the
#: sandbox.
BASELINE = "0cb39ca"
#: Rounds of the comparison (each grades the submissions once with each version).
ROUNDS = 3

#: Grades the folder argv[1] in a fresh process and prints the seconds it took. For the baseline,
#: whose sandbox imports pdlib through the environment's install, pdlib's folder is put on the
#: sandbox's PYTHONPATH, as this checkout does itself.
_GRADE = """
import os, sys, time
from pdlib.exercises import grade, sandbox
root = os.path.dirname(os.path.dirname(sandbox.__file__))
if not hasattr(sandbox, "KERNEL_ENTRY"):  # the grader before the kernel ran alone
    original = sandbox._environment
    sandbox._environment = lambda w, e: {**original(w, e), "PYTHONPATH": os.path.dirname(root)}
ok, _ = sandbox.available()
start = time.perf_counter()
report = grade.grade(sys.argv[1], jobs=os.cpu_count(), progress=False, sandbox=ok, seed=1)
seconds = time.perf_counter() - start
print(len(report.notebooks), seconds, sum(n.points for n in report.notebooks))
"""


def _submissions(folder: Path, count: int) -> None:
    sources = sorted((ROOT / "exercises").glob("*.ipynb"))
    for i in range(count):
        source = sources[i % len(sources)]
        nb = nbformat.read(source, as_version=4)
        nb = nb if i % 2 == 0 else student_notebook(nb, source.stem)
        student = folder / f"student{i // 2:02d}"
        student.mkdir(exist_ok=True)
        nbformat.write(nb, student / f"{source.stem}_{i}.ipynb")


def _grade_with(checkout: Path, folder: Path) -> tuple[int, float, int]:
    """Grade ``folder`` with the pdlib of ``checkout``: (submissions, seconds, points)."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    out = subprocess.run([sys.executable, "-c", _GRADE, str(folder)], cwd=checkout, env=env,
                         capture_output=True, text=True, timeout=3600, check=True)
    graded, seconds, points = out.stdout.split()[-3:]
    return int(graded), float(seconds), int(points)


def run(count: int = 100, compare: bool = True) -> float:
    """Grade ``count`` submissions; print the rate and, with ``compare``, the same-run ratio."""
    ok, reason = sandbox.available()
    if not ok:
        print(f"grader: no sandbox here ({reason}); grading without one")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "submissions"
        folder.mkdir()
        _submissions(folder, count)
        old = Path(tmp) / "baseline"
        if compare:
            made = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach",
                                   str(old), BASELINE], capture_output=True, text=True)
            if made.returncode != 0:
                print(f"grader: no worktree of {BASELINE} ({made.stderr.strip()[-200:]}); "
                      "measuring this checkout alone")
                compare = False
        try:
            times = {"new": [], "old": []}
            points = {}
            for _ in range(ROUNDS if compare else 1):
                for name, checkout in (("old", old), ("new", ROOT)) if compare else [("new", ROOT)]:
                    graded, seconds, earned = _grade_with(checkout, folder)
                    times[name].append(seconds)
                    points[name] = earned
        finally:
            if compare:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                str(old)], capture_output=True)
    rate = graded / min(times["new"]) * 60.0
    print(f"grader ({'sandbox on' if ok else 'no sandbox'}, {os.cpu_count()} jobs): {graded} "
          f"submissions in {min(times['new']):.0f} s = {rate:.1f} per minute (goal >= {GOAL:g}: "
          f"{'met' if rate >= GOAL else 'NOT met'})")
    if compare:
        ratio = min(times["old"]) / min(times["new"])
        print(f"grader against {BASELINE}, same run, best of {ROUNDS}: "
              f"{min(times['old']):.0f} s before, {min(times['new']):.0f} s now: "
              f"{ratio:.2f}x as fast ({'no slower' if ratio >= 1 else 'SLOWER'}); points "
              f"{points['old']} before, {points['new']} now; times {json.dumps(times)}")
    return rate


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=100, help="submissions (default 100)")
    parser.add_argument("--no-compare", action="store_true",
                        help=f"measure this checkout alone, without {BASELINE}")
    args = parser.parse_args()
    run(args.count, not args.no_compare)
