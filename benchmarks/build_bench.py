"""How long `make book` takes: cold (no cache), warm (nothing changed), one chapter touched.

Targets on a 2-core machine: cold at most 120 s, warm at most 10 s, one touched chapter at most
30 s. Runs in the working tree and leaves a fresh full build in _build/html (the cold run
deletes _build first, execution cache included).
"""

from __future__ import annotations

import shutil
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"cold": 120.0, "warm": 10.0, "one chapter touched": 30.0}


def _make_book() -> float:
    start = time.perf_counter()
    subprocess.run(
        ["make", "--no-print-directory", "book"],
        cwd=ROOT,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return time.perf_counter() - start


def run() -> dict:
    shutil.rmtree(ROOT / "_build", ignore_errors=True)
    times = {"cold": _make_book(), "warm": _make_book()}
    chapter = sorted((ROOT / "chapters").glob("*.ipynb"))[0]
    chapter.touch()
    times["one chapter touched"] = _make_book()
    for name, seconds in times.items():
        target = TARGETS[name]
        print(
            f"make book, {name}: {seconds:.1f} s (target <= {target:g} s: "
            f"{'met' if seconds <= target else 'NOT met'})"
        )
    return times


if __name__ == "__main__":
    run()
