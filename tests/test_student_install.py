"""The student's install: the wheel without extras runs chapter 1's imports.

The wheel is built from this checkout as ``make publish`` builds it and installed (without its
dependencies) into a fresh virtual environment that sees no site packages. That environment then
gets exactly the distributions that the wheel's own requirements pull in, without any extra,
found by walking their ``Requires-Dist`` metadata in the test's environment and linking their
files (no download, a few seconds). IPython, the notebook runtime the chapters run in, is added
the same way, as Jupyter, Colab or Binder would have it. The grader's packages must then be
missing, and ``import pdlib`` plus every import of chapter 1 must work.
"""

from __future__ import annotations

import importlib.metadata as md
import json
import subprocess
import venv
import zipfile
from pathlib import Path

from packaging.requirements import Requirement

from pdlib.exercises.publish import build_wheel

ROOT = Path(__file__).resolve().parents[1]
STUDENT_DEPENDENCIES = {"numpy", "scipy", "sympy", "matplotlib"}
GRADER_MODULES = ("nbformat", "nbclient", "nbconvert", "yaml", "tqdm", "ipykernel")


def _norm(name: str) -> str:
    return name.lower().replace("_", "-").replace(".", "-")


def _closure(roots: set[str]) -> set[str]:
    """The distributions ``roots`` need (no extras, this interpreter's markers), roots included."""
    seen, todo = set(), [_norm(r) for r in roots]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        for line in md.distribution(name).requires or []:
            req = Requirement(line)
            if req.marker is None or req.marker.evaluate({"extra": ""}):
                todo.append(_norm(req.name))
    return seen


def _top_levels(dist_name: str) -> set[str]:
    """The entries a distribution puts directly into site-packages (packages, modules, .libs)."""
    dist = md.distribution(dist_name)
    tops = set()
    for f in dist.files or []:
        parts = Path(f).parts
        if parts and parts[0] != ".." and not parts[0].endswith(".pth"):
            tops.add(parts[0])
    return tops


def _requirements(wheel: Path) -> list[Requirement]:
    with zipfile.ZipFile(wheel) as z:
        meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        lines = z.read(meta).decode().splitlines()
    return [Requirement(line.split(":", 1)[1]) for line in lines
            if line.startswith("Requires-Dist:")]


def _chapter_imports(notebook: Path) -> list[str]:
    nb = json.loads(notebook.read_text())
    lines = []
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            src = "".join(cell["source"])
            lines += [ln for ln in src.splitlines() if ln.startswith(("import ", "from "))]
    return lines


def test_wheel_without_extras_runs_chapter_one_imports(tmp_path):
    wheel = build_wheel(ROOT, tmp_path / "dist")  # the wheel `make publish` publishes

    reqs = _requirements(wheel)
    plain = {_norm(r.name) for r in reqs if r.marker is None}
    assert plain == STUDENT_DEPENDENCIES, f"the student install brings {sorted(plain)}"
    grader = {_norm(r.name) for r in reqs if r.marker and r.marker.evaluate({"extra": "grader"})}
    assert {"nbformat", "nbclient", "pyyaml", "tqdm"} <= grader

    env = tmp_path / "env"
    venv.create(env, with_pip=False, system_site_packages=False)
    py = env / "bin" / "python"
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()"
                                "['purelib'])"], check=True, capture_output=True,
                               text=True).stdout.strip())
    with zipfile.ZipFile(wheel) as z:  # a wheel is unpacked into site-packages as it is
        z.extractall(site)
    linked = tmp_path / "linked"
    linked.mkdir()
    for name in sorted(_closure(STUDENT_DEPENDENCIES | {"ipython"})):
        for top in _top_levels(name):
            source = Path(md.distribution(name).locate_file(top))
            if source.exists() and not (linked / top).exists():
                (linked / top).symlink_to(source)
    (site / "linked.pth").write_text(f"{linked}\n")

    imports = _chapter_imports(next((ROOT / "chapters").glob("01_*.ipynb")))
    assert any("pdlib" in line for line in imports), imports
    probe = "\n".join([
        "import importlib.util, json",
        f"missing = [m for m in {GRADER_MODULES!r} if importlib.util.find_spec(m) is None]",
        "import pdlib",
        *imports,
        "import pdlib.checks",
        "print(json.dumps({'missing': missing, 'pdlib': pdlib.__file__}))",
    ])
    out = subprocess.run([str(py), "-c", probe], cwd=tmp_path, capture_output=True, text=True,
                         env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"}, timeout=300)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["pdlib"].startswith(str(site)), result
    assert result["missing"] == list(GRADER_MODULES), result
