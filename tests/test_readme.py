"""Every command the README shows exists and works: make's targets under ``make -n``, the
Python commands run as shown."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
BIN = Path(sys.executable).parent


def commands():
    blocks = re.findall(r"```bash\n(.*?)```", README, flags=re.S)
    lines = [line.split("#")[0].strip() for b in blocks for line in b.splitlines()]
    return [line for line in lines if line]


def make_commands():
    """The README's ``make ...`` commands, as argument lists without ``make``."""
    return [shlex.split(cmd)[1:] for cmd in commands() if cmd.startswith("make ")]


def dry_run(*args: str) -> subprocess.CompletedProcess:
    """``make -n ARGS`` in the repository: what make would run, without running it."""
    return subprocess.run(["make", "-n", "--no-print-directory", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_every_make_command_of_the_readme_is_a_target_that_runs():
    shown = make_commands()
    assert {"book", "serve", "test", "pdf", "publish", "install"} <= {a[0] for a in shown}
    for args in shown:
        out = dry_run(*args)
        assert out.returncode == 0, (args, out.stderr)
    assert dry_run("no-such-target").returncode != 0  # the check can fail


def test_make_test_runs_every_edition_and_test_the_readme_names():
    out = dry_run("test")
    assert out.returncode == 0, out.stderr
    ran = out.stdout
    for target in ("lint", "test-units", "test-js", "test-public", "publish", "book",
                   "test-browser"):
        assert re.search(rf"^make( -\S+)* ([\w-]+ )*{re.escape(target)}( |$)", ran,
                         flags=re.M), target
    # test-units is test-py and test-nb in one run: the same tests, the same notebooks
    units, py, nb = (dry_run(t).stdout.split() for t in ("test-units", "test-py", "test-nb"))
    assert py[0] == units[0] and set(py[1:]) | set(nb[1:]) == set(units[1:]), (units, py, nb)
    assert "pdlib.exercises check-site _build/public/html" in ran
    assert "pdlib.exercises publish _build/publish --site _build/public/html" in \
        dry_run("-W", "intro.md", "publish").stdout


def test_the_editions_build_into_their_own_folders():
    """``make book``, ``make book SOLUTIONS=0`` and ``make pdf`` after a change of ``intro.md``
    (``-W``: as if it were new): each rebuilds its own edition only."""
    full = dry_run("-W", "intro.md", "book").stdout
    public = dry_run("-W", "intro.md", "book", "SOLUTIONS=0").stdout
    pdf = dry_run("-W", "intro.md", "pdf").stdout
    assert "jupyter-book build . " in full and "_build/public" not in full
    assert "_build/pdf" not in full and "_build/pdf" not in public
    assert "jupyter-book build _build/public/src " in public
    assert "mv _build/public/src/_build/html _build/public/html" in public
    assert "--path-output _build/pdf-build --builder singlehtml" in pdf
    assert "_ext/print_pdf.py _build/pdf-build/_build/singlehtml/intro.html " \
        "_build/pdf/pd-control-course.pdf" in pdf
    for name, ran in (("full", full), ("public", public), ("pdf", pdf)):
        removed = re.findall(r"rm -rf (\S+)", ran)
        others = {"full": ["_build/public", "_build/pdf"], "public": ["_build/html", "_build/pdf"],
                  "pdf": ["_build/html", "_build/public/html"]}[name]
        assert not [r for r in removed if any(r.startswith(o) for o in others)], (name, removed)
        assert "_build/.site" not in ran, name


def test_the_python_commands_run_as_shown(tmp_path):
    student_dir = tmp_path / "my-exercises"
    for cmd in commands():
        if "pdlib.exercises" not in cmd and "jupyter lab" not in cmd:
            continue
        argv = shlex.split(cmd.replace(".venv/bin/", ""))
        if argv[0] == "python":
            argv[0] = sys.executable
        argv = [str(student_dir) if a == "my-exercises" else a for a in argv]
        if "grade" in argv:
            subs = tmp_path / "submissions"
            subs.mkdir()
            nb = nbformat.read(ROOT / "exercises" / "05_desired_velocity_exercises.ipynb",
                               as_version=4)
            nbformat.write(nb, subs / "a_05_desired_velocity_exercises.ipynb")
            argv = [str(subs) if a == "submissions/" else a for a in argv]
            argv = [str(tmp_path / a) if a.startswith("report.") else a for a in argv]
        if argv[0] == "jupyter":
            argv = [str(BIN / "jupyter"), "lab", "--version"]  # starting the server needs a person
        out = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, (cmd, out.stdout, out.stderr)
    assert len(list(student_dir.glob("*.ipynb"))) == len(list((ROOT / "exercises").glob("*.ipynb")))
    assert (tmp_path / "report.json").exists() and (tmp_path / "report.xml").exists()
    assert (tmp_path / "report.csv").read_text().startswith("student,")
