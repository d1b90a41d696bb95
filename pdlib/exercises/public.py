"""Stage the book's sources for a site without solutions (``make book SOLUTIONS=0``).

The staged copy is the book as it is, except that ``exercises/`` holds the student versions
(as site pages, which keep their MyST links) and the exercise pages are not executed, so no
solution (and no output computed from one) reaches the built site. Where the book has a
``publish.yml`` (:mod:`pdlib.exercises.publish`), the staged ``_config.yml`` takes its
``repository`` block and ``html.baseurl`` from it, so the launch buttons open the published
notebooks, and the student versions the exercise pages offer for download are the published
ones (with the install cell first).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import yaml

from .publish import SETTINGS_FILE, apply_settings, load_settings, student_options
from .student import BEGIN, END, write_student_versions

#: Jupyter Book's execution cache, under the book's root: every edition of the book reads it.
EXECUTION_CACHE = Path("_build", ".jupyter_cache")

#: Top-level entries that are not part of the book's sources.
NOT_BOOK = {
    ".git",
    ".venv",
    "_build",
    ".jupyter_cache",
    ".pytest_cache",
    ".hypothesis",
    "pdlib",
    "tests",
    "benchmarks",
    "exercises",
    "__pycache__",
    ".ci",
    "pdlib.egg-info",
    "node_modules",
}


def stage_public(root, destination) -> Path:
    """Copy the book at ``root`` to ``destination`` with student exercise notebooks."""
    root, destination = Path(root).resolve(), Path(destination).resolve()
    if not (root / "_config.yml").is_file():
        raise ValueError(f"{root} is not the book's root (no _config.yml)")
    inside = destination == root or root in destination.parents
    if inside and destination.parts[len(root.parts) :][:1] != ("_build",):
        raise ValueError(
            f"destination must be outside the book's sources (or under _build/), got {destination}"
        )
    if destination.exists():
        shutil.rmtree(destination)
    shutil.copytree(
        root,
        destination,
        ignore=lambda d, names: [
            n
            for n in names
            if (Path(d) == root and n in NOT_BOOK) or n in ("__pycache__", ".ipynb_checkpoints")
        ],
    )
    settings = load_settings(root) if (root / SETTINGS_FILE).is_file() else None
    write_student_versions(root / "exercises", destination / "exercises", site=True)
    write_student_versions(
        root / "exercises", destination / "_build" / "student", **student_options(root)
    )
    config_path = destination / "_config.yml"
    config = yaml.safe_load(config_path.read_text())
    if settings is not None:
        apply_settings(config, settings)
    execute = config.setdefault("execute", {})
    execute["exclude_patterns"] = list(execute.get("exclude_patterns", [])) + ["exercises/*"]
    # one execution cache for every build of the book (full, public, PDF), wherever its output goes
    execute.setdefault("cache", str(root / EXECUTION_CACHE))
    config_path.write_text(yaml.safe_dump(config, sort_keys=False))
    return destination


def solution_text(exercises_dir) -> list[str]:
    """The lines of every solution region in the instructor notebooks that would give one away.

    Blank lines, comments-only lines, imports and very short lines are left out: they also
    occur in the chapters (``import numpy as np``) and reveal nothing.
    """
    import nbformat

    secret = []
    for path in sorted(Path(exercises_dir).glob("*.ipynb")):
        inside = False
        for cell in nbformat.read(path, as_version=4).cells:
            for line in cell.source.split("\n"):
                text = line.strip()
                if text == BEGIN:
                    inside = True
                elif text == END:
                    inside = False
                elif inside and len(text) >= 16 and not text.startswith(("#", "import ", "from ")):
                    secret.append(text)
    return secret


def _readable_text(path: Path) -> str:
    """What a reader could see in a built file: HTML without tags, notebook cell sources, text."""
    import html
    import json
    import re

    raw = path.read_text(encoding="utf-8", errors="replace")
    if path.suffix == ".html":
        return html.unescape(re.sub(r"<[^>]+>", "", raw))
    if path.suffix == ".ipynb":
        try:
            nb = json.loads(raw)
            return "\n".join("".join(c.get("source", "")) for c in nb.get("cells", []))
        except ValueError:
            return raw
    return raw


def find_solutions_in_site(site_dir, exercises_dir) -> list[tuple[str, str]]:
    """Every (file, solution line) pair where a solution line appears in the built site.

    The course's own scripts and styles (the book's ``_static/``, beside ``exercises/``: the
    in-page lab) are public by design and are skipped where the site holds them unchanged; a
    generic line such as ``return "critical"`` in the lab gives no exercise away.
    """
    secret = solution_text(exercises_dir)
    assets = Path(exercises_dir).resolve().parent / "_static"
    found = []
    for path in sorted(Path(site_dir).rglob("*")):
        rel = path.relative_to(site_dir)
        if (
            rel.parts[:1] == ("_static",)
            and (assets / Path(*rel.parts[1:])).is_file()
            and (assets / Path(*rel.parts[1:])).read_bytes() == path.read_bytes()
        ):
            continue
        if path.is_file() and path.suffix in {
            ".html",
            ".ipynb",
            ".txt",
            ".js",
            ".json",
            ".md",
            ".py",
        }:
            text = _readable_text(path)
            found += [(str(path), line) for line in secret if line in text]
    return found
