"""The sandbox's overhead: ``python -c pass`` with and without bubblewrap around it.

The median of seven runs each way; the difference is what every graded submission pays once
per process it starts in the sandbox. Without a sandbox on this machine the benchmark says so.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

from pdlib.exercises import sandbox


def _wall(folder: Path, in_sandbox: bool) -> float:
    start = time.perf_counter()
    sandbox.run([sys.executable, "-c", "pass"], folder, timeout=30, sandbox=in_sandbox)
    return time.perf_counter() - start


def run(repeat: int = 7) -> float | None:
    ok, reason = sandbox.available()
    if not ok:
        print(f"sandbox overhead: no sandbox here ({reason})")
        return None
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        plain = statistics.median(_wall(folder, False) for _ in range(repeat))
        boxed = statistics.median(_wall(folder, True) for _ in range(repeat))
    print(f"sandbox overhead: python -c pass {plain * 1000:.0f} ms plain, {boxed * 1000:.0f} ms "
          f"sandboxed (+{(boxed - plain) * 1000:.0f} ms, x{boxed / plain:.1f})")
    return boxed - plain


if __name__ == "__main__":
    run()
