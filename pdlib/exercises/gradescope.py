"""Gradescope: an autograder bundle that grades one exercise notebook per submission.

``python -m pdlib.exercises gradescope NOTEBOOK -o autograder.zip`` (:func:`write_bundle`)
writes the zip Gradescope asks for: ``setup.sh`` (run once, as root, when Gradescope builds the
image: installs bubblewrap where the image can have it, makes a virtual environment with the
pdlib wheel of ``make publish``, its ``grader`` extra and the pinned versions of
``constraints.txt``, and creates the unprivileged user ``pdlib-student``) and
``run_autograder`` (run for each submission: :func:`run`).

:func:`run` grades the notebooks under ``$AUTOGRADER_ROOT/submission/`` (default root
``/autograder``) as the grader does on one machine, and writes
``$AUTOGRADER_ROOT/results/results.json`` in Gradescope's format: ``score``, ``output``,
``stdout_visibility``, ``execution_time`` and ``tests``, one per exercise and question, each with
``name``, ``score``, ``max_score``, ``status``, ``output`` and ``visibility``. Gradescope's
container is the outer isolation. Inside it the notebook runs in bubblewrap where bubblewrap
works, and otherwise as ``pdlib-student``, who cannot write ``results/``; every process of that
user is killed before ``results.json`` is written, so nothing the notebook started can write it
afterwards. The output says which of the two it was.
"""

from __future__ import annotations

import json
import os
import pwd
import shutil
import signal
import stat
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from . import sandbox as sandboxing
from .grade import grade, item_points, items_of
from .intake import exercise_notebooks
from .publish import build_wheel, package_version, wheel_name

__all__ = ["STUDENT_USER", "kill_user", "processes_of", "results", "run", "write_bundle"]

#: The unprivileged user ``setup.sh`` creates; ``PDLIB_GRADESCOPE_USER`` names another (a
#: name or a numeric id).
STUDENT_USER = "pdlib-student"

_SETUP = """\
#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder's image.
set -euo pipefail
cd "$(dirname "$0")"
apt-get install -y python3 python3-venv python3-pip
apt-get install -y bubblewrap || echo "no bubblewrap: submissions will run as {user}"
python3 -m venv /autograder/venv
/autograder/venv/bin/python -m pip install --quiet -c constraints.txt \\
    "pdlib[grader] @ file://$PWD/wheels/{wheel}"
id -u {user} >/dev/null 2>&1 || useradd --system --no-create-home --shell /usr/sbin/nologin {user}
"""

_RUN = """\
#!/usr/bin/env bash
# Gradescope runs this for every submission; it writes results/results.json.
ROOT="${{AUTOGRADER_ROOT:-/autograder}}"
PYTHON="${{PDLIB_PYTHON:-/autograder/venv/bin/python}}"
exec "$PYTHON" -m pdlib.exercises gradescope-run {notebook} --root "$ROOT"
"""


def _executable(info: zipfile.ZipInfo) -> zipfile.ZipInfo:
    info.external_attr = (stat.S_IFREG | 0o755) << 16
    return info


def write_bundle(notebook: str, output, *, root=".", wheel=None) -> Path:
    """Write the autograder zip for ``notebook`` (an exercise notebook's stem) to ``output``.

    Parameters
    ----------
    notebook : str
    output : path
        The zip to write.
    root : path
        The book (for ``constraints.txt`` and, without ``wheel``, the wheel).
    wheel : path, optional
        pdlib's wheel; by default the one ``make publish`` wrote under
        ``_build/publish/wheels/``, else one built now.

    Raises
    ------
    ValueError
        For a notebook that is not an exercise notebook of the course, or a missing wheel.
    """
    stems = sorted(exercise_notebooks())
    if notebook not in stems:
        raise ValueError(f"{notebook!r} is not an exercise notebook; they are {', '.join(stems)}")
    root, output = Path(root), Path(output)
    with tempfile.TemporaryDirectory() as scratch:
        if wheel is None:
            published = root / "_build" / "publish" / "wheels" / wheel_name(package_version(root))
            wheel = published if published.is_file() else build_wheel(root, scratch)
        wheel = Path(wheel)
        if not wheel.is_file() or wheel.suffix != ".whl":
            raise ValueError(f"--wheel must be a .whl file, got {wheel}")
        constraints = root / "constraints.txt"
        with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr(_executable(zipfile.ZipInfo("setup.sh", time.localtime()[:6])),
                        _SETUP.format(user=STUDENT_USER, wheel=wheel.name))
            zf.writestr(_executable(zipfile.ZipInfo("run_autograder", time.localtime()[:6])),
                        _RUN.format(notebook=notebook))
            zf.write(wheel, f"wheels/{wheel.name}")
            if constraints.is_file():
                zf.write(constraints, "constraints.txt")
            else:
                zf.writestr("constraints.txt", "")
    return output


def _uid(user: str) -> int:
    if user.isdigit():
        return int(user)
    return pwd.getpwnam(user).pw_uid


def processes_of(uid: int) -> list[int]:
    """The live processes of user ``uid`` (zombies, which can do nothing, left out)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if entry.stat().st_uid != uid:
                continue
            state = (entry / "stat").read_text().rpartition(")")[2].split()[0]
        except (OSError, IndexError):
            continue
        if state not in ("Z", "X"):
            found.append(int(entry.name))
    return found


def kill_user(uid: int) -> int:
    """Kill every process of user ``uid`` (SIGKILL, until none is left); how many were killed."""
    if uid == 0:
        raise ValueError("kill_user refuses to kill root's processes")
    killed = 0
    for _ in range(50):
        found = processes_of(uid)
        if not found:
            return killed
        for pid in found:
            try:
                os.kill(pid, signal.SIGKILL)
                killed += 1
            except ProcessLookupError:
                pass
        time.sleep(0.05)
    return killed


def results(report, notebook: str, isolation: str, seconds: float) -> dict:
    """Gradescope's ``results.json`` for ``notebook`` from a grading report."""
    counted = [nb for (_, stem), nb in report.counted().items() if stem == notebook]
    tests, lines = [], []
    if counted:
        nb = counted[0]
        copies = [c for c in report.notebooks if c.notebook == notebook]
        if len(copies) > 1:
            lines.append(f"{len(copies)} copies of {notebook} were handed in; the latest counts "
                         f"({Path(nb.path).name}).")
        if nb.status != "completed":
            lines.append(f"The notebook {nb.status}" + (f": {nb.note}" if nb.note else "."))
        for name, item in nb.items().items():
            tests.append({"name": name, "score": item.points, "max_score": item.max_points,
                          "status": "passed" if item.points >= item.max_points else "failed",
                          "output": item.message, "visibility": "visible"})
    else:
        others = sorted({nb.notebook or Path(nb.path).name for nb in report.notebooks})
        lines.append(f"No copy of {notebook}.ipynb was found in the submission"
                     + (f" (found: {', '.join(others)})" if others else " (no .ipynb file)")
                     + ". Upload the exercise notebook itself.")
        tests = [{"name": name, "score": 0, "max_score": item_points(name), "status": "failed",
                  "output": f"no submission of {notebook}", "visibility": "visible"}
                 for name in items_of(notebook)]
    lines.append(f"Graded with {isolation}.")
    return {"score": sum(t["score"] for t in tests), "execution_time": round(seconds, 1),
            "output": "\n".join(lines), "stdout_visibility": "hidden", "tests": tests}


def _write_results(folder: Path, data: dict) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".results-")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(data, fh, indent=2, ensure_ascii=False)
    os.chmod(tmp, 0o644)
    os.replace(tmp, folder / "results.json")
    return folder / "results.json"


def run(notebook: str, root=None, *, timeout: float = 300.0, force_user: bool = False) -> Path:
    """Grade ``$AUTOGRADER_ROOT/submission/`` and write ``results/results.json``; its path.

    Parameters
    ----------
    notebook : str
        The exercise notebook graded.
    root : path, optional
        The autograder's root (default ``$AUTOGRADER_ROOT``, else ``/autograder``).
    timeout : float
        Seconds for the notebook's cells.
    force_user : bool
        Run as the unprivileged user even where bubblewrap works (``PDLIB_GRADESCOPE_NO_BWRAP=1``
        sets it too).
    """
    start = time.monotonic()
    root = Path(root or os.environ.get("AUTOGRADER_ROOT") or "/autograder")
    out = root / "results"
    ok, why = sandboxing.available()
    force_user = force_user or os.environ.get("PDLIB_GRADESCOPE_NO_BWRAP") == "1"
    run_as = None
    if ok and not force_user:
        isolation = f"bubblewrap ({why})"
    else:
        user = os.environ.get("PDLIB_GRADESCOPE_USER", STUDENT_USER)
        if os.geteuid() != 0:
            raise SystemExit("run_autograder must run as root without bubblewrap (to run the "
                             "notebook as an unprivileged user)")
        run_as = _uid(user)
        reason = "PDLIB_GRADESCOPE_NO_BWRAP=1" if ok else why
        isolation = (f"no bubblewrap ({reason}); the notebook ran as the unprivileged user "
                     f"{user}, who cannot write results/")
    out.mkdir(parents=True, exist_ok=True)
    os.chown(out, 0, 0)
    os.chmod(out, 0o755)
    with tempfile.TemporaryDirectory(prefix="pdlib-gradescope-") as tmp:
        folder = Path(tmp) / "submission" / "student"
        folder.mkdir(parents=True)
        found = [p for p in sorted((root / "submission").rglob("*.ipynb"))
                 if ".ipynb_checkpoints" not in p.parts and p.is_file() and not p.is_symlink()]
        for i, path in enumerate(found):  # named after the notebook, unless its metadata says
            shutil.copy2(path, folder / f"{i + 1}_{notebook}.ipynb")
        try:
            report = grade(folder.parent, timeout=timeout, jobs=1, progress=False,
                           sandbox=run_as is None, layout="folders", run_as=run_as)
        finally:
            if run_as is not None:
                kill_user(run_as)
        for nb in report.notebooks:  # show the names the student uploaded
            index = int(Path(nb.path).name.split("_", 1)[0]) - 1
            nb.path = str(found[index].relative_to(root / "submission"))
        data = results(report, notebook, isolation, time.monotonic() - start)
    print(json.dumps({k: data[k] for k in ("score", "output")}, indent=2))
    return _write_results(out, data)


def main(args) -> int:
    """``gradescope`` and ``gradescope-run`` of the command line."""
    if args.command == "gradescope":
        try:
            path = write_bundle(args.notebook, args.output, wheel=args.wheel)
        except (ValueError, RuntimeError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        print(f"wrote the Gradescope autograder {path}: upload it as the assignment's "
              f"autograder (setup.sh, run_autograder, the pdlib wheel)")
        return 0
    run(args.notebook, args.root)
    return 0

