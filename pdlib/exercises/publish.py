"""Publishing the course: where it lives (``publish.yml``) and the folder ``make publish`` writes.

``publish.yml``, beside the book's ``_config.yml``, is the one place that says where the course
is published (:func:`load_settings`):

``repository``
    The public GitHub repository, ``https://github.com/OWNER/NAME``. Its ``branch`` holds the
    published folder (without the site): the launch buttons open its notebooks there.
``branch``
    That branch.
``site_url``
    The address of the public site.

The public build takes its ``repository`` block (with ``path_to_book: notebooks``, so that a
launch button opens ``notebooks/<folder>/<name>.ipynb``) and ``html.baseurl`` from here
(:func:`book_config`). The wheel's address is derived from ``repository`` and ``branch``
(:func:`wheel_url`): the raw file on the published branch, the same commit as the notebooks that
install it, so a notebook and its wheel always match, whether or not the site hosts binaries.

:func:`publish` writes the published folder: ``site/`` (a copy of the built public site),
``notebooks/<folder>/`` (every notebook of the book, the exercises as student versions, each
with the install cell of :func:`install_cell` first), ``wheels/`` (pdlib's wheel), what Binder
reads (``requirements.txt``, ``runtime.txt``, ``postBuild``) and ``classroom/``, a GitHub
Classroom template (:func:`pdlib.exercises.classroom.write_template`).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
import zipfile
from dataclasses import dataclass
from pathlib import Path

import nbformat
import yaml

from .classroom import write_template
from .install import (  # noqa: F401  (the install cell is also published from here)
    INSTALL_CELL_ID,
    INSTALL_LINE,
    install_cell,
    is_install_cell,
    with_install_cell,
)
from .student import BEGIN, write_student_versions

SETTINGS_FILE = "publish.yml"
#: Where ``make book SOLUTIONS=0`` puts the public site, relative to the book: what is published.
PUBLIC_SITE = Path("_build") / "public" / "html"
#: Folders of the book whose notebooks are published as they are (the exercises go out as
#: student versions).
NOTEBOOK_FOLDERS = ("chapters", "appendix")
#: The package data the wheel must carry (pyproject's ``package-data``).
PACKAGE_DATA = ("pdlib/figures/pdlib.mplstyle",)
_REPOSITORY = re.compile(r"^https://github\.com/([A-Za-z0-9_.-]+)/([A-Za-z0-9_.-]+)$")
_BRANCH = re.compile(r"^[A-Za-z0-9._/-]+$")



@dataclass(frozen=True)
class Settings:
    """Where the course is published (the keys of ``publish.yml``)."""

    repository: str
    branch: str
    site_url: str

    @property
    def owner_repo(self) -> str:
        """``OWNER/NAME`` of :attr:`repository`."""
        return self.repository.removeprefix("https://github.com/")


def load_settings(root) -> Settings:
    """The settings of ``publish.yml`` in the book's folder ``root``, checked.

    Raises
    ------
    ValueError
        The file is missing or unreadable, or a key is missing or malformed; the message names
        the file, the key and the rule.

    Examples
    --------
    >>> from pathlib import Path
    >>> settings = load_settings(Path(__file__).resolve().parents[2])
    >>> settings.repository.startswith("https://github.com/") and bool(settings.branch)
    True
    """
    path = Path(root) / SETTINGS_FILE
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read {path}: {exc}") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{path} must be a mapping of repository, branch and site_url")
    values = {}
    for key in ("repository", "branch", "site_url"):
        value = data.get(key)
        if not isinstance(value, str) or not value.strip():
            raise ValueError(f"{path}: {key} must be a non-empty string, got {value!r}")
        values[key] = value.strip().rstrip("/") if key != "branch" else value.strip()
    if not _REPOSITORY.match(values["repository"]):
        raise ValueError(f"{path}: repository must be https://github.com/OWNER/NAME (the launch "
                         f"buttons open GitHub repositories), got {values['repository']!r}")
    if not _BRANCH.match(values["branch"]):
        raise ValueError(f"{path}: branch must be a branch name, got {values['branch']!r}")
    if not re.match(r"^https?://[^/\s]+", values["site_url"]):
        raise ValueError(f"{path}: site_url must start with https:// (or http://), "
                         f"got {values['site_url']!r}")
    return Settings(**values)


def find_settings(folder) -> tuple[Path, Settings] | None:
    """The root of the book at or above ``folder`` (where ``_config.yml`` is) and its settings,
    or None where that book has no ``publish.yml``."""
    folder = Path(folder).resolve()
    for root in (folder, *folder.parents):
        if (root / "_config.yml").is_file():
            return (root, load_settings(root)) if (root / SETTINGS_FILE).is_file() else None
    return None


def package_version(root) -> str:
    """The version of pdlib in ``root/pyproject.toml``."""
    with open(Path(root) / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["project"]["version"]


def wheel_name(version: str) -> str:
    """The file name of pdlib's wheel."""
    return f"pdlib-{version}-py3-none-any.whl"


def wheel_url(settings: Settings, version: str) -> str:
    """Where the published notebooks install pdlib from: the wheel on the published branch.

    Examples
    --------
    >>> wheel_url(Settings("https://github.com/o/r", "pub", "https://o.github.io/r"), "1.0")
    'https://raw.githubusercontent.com/o/r/pub/wheels/pdlib-1.0-py3-none-any.whl'
    """
    return (f"https://raw.githubusercontent.com/{settings.owner_repo}/{settings.branch}/"
            f"wheels/{wheel_name(version)}")


def book_config(settings: Settings) -> dict:
    """The ``_config.yml`` entries taken from the settings (``repository``, ``html.baseurl``)."""
    return {"repository": {"url": settings.repository, "branch": settings.branch,
                           "path_to_book": "notebooks"},
            "html": {"baseurl": settings.site_url + "/"}}


def apply_settings(config: dict, settings: Settings) -> dict:
    """``config`` (a parsed ``_config.yml``, changed in place) with :func:`book_config` in it."""
    entries = book_config(settings)
    config["repository"] = entries["repository"]
    config.setdefault("html", {}).update(entries["html"])
    return config


def student_options(folder) -> dict:
    """What the student versions of the book at or above ``folder`` get from its ``publish.yml``.

    The keyword arguments of :func:`pdlib.exercises.student.write_student_versions`: the install
    cell as ``first_cell`` and the site's address as ``site_url``; ``{}`` without ``publish.yml``.
    """
    found = find_settings(folder)
    if found is None:
        return {}
    root, settings = found
    return {"first_cell": install_cell(wheel_url(settings, package_version(root))),
            "site_url": settings.site_url}


def build_wheel(root, out_dir) -> Path:
    """Build pdlib's wheel from the book at ``root`` into ``out_dir``; check its package data.

    The package is copied to a scratch folder first, so that the build leaves nothing (``build/``,
    ``*.egg-info``) in the sources. Uses the running environment's setuptools (no download).
    """
    root, out_dir = Path(root).resolve(), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as scratch:
        for name in ("pyproject.toml", "README.md"):
            shutil.copy2(root / name, scratch)
        shutil.copytree(root / "pdlib", Path(scratch) / "pdlib",
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        run = subprocess.run([sys.executable, "-m", "pip", "wheel", scratch, "--no-deps",
                              "--no-build-isolation", "--quiet", "-w", str(out_dir)],
                             capture_output=True, text=True)
        if run.returncode:
            raise RuntimeError(f"pip wheel failed:\n{run.stdout}{run.stderr}")
    wheel = out_dir / wheel_name(package_version(root))
    if not wheel.is_file():
        raise RuntimeError(f"pip wheel wrote no {wheel.name} into {out_dir}")
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = [name for name in PACKAGE_DATA if name not in names]
    if missing:
        raise RuntimeError(f"{wheel.name} lacks its package data {missing}: check "
                           f"[tool.setuptools.package-data] in pyproject.toml")
    return wheel


def requirements(root) -> list[str]:
    """pdlib's dependencies with their minimum versions, from ``root/pyproject.toml``."""
    with open(Path(root) / "pyproject.toml", "rb") as f:
        return list(tomllib.load(f)["project"]["dependencies"])


def _check_site(site: Path) -> None:
    if not (site / "index.html").is_file():
        raise ValueError(
            f"no built site in {site}: build the public one with `make book SOLUTIONS=0`")
    pages = sorted(site.rglob("*.html"))
    shown = next((p for p in pages if BEGIN in p.read_text(errors="replace")), None)
    if shown is not None:
        raise ValueError(f"{site} shows solutions ({shown.relative_to(site)}): it is the full "
                         f"site; publish the public one (`make book SOLUTIONS=0`)")


def publish(root, destination, site) -> Path:
    """Write the published folder of the book at ``root`` into ``destination`` (see the module).

    ``site`` is the built public site (``make book SOLUTIONS=0``, in :data:`PUBLIC_SITE`),
    copied as it is; a site that
    shows solutions is refused. Everything is written beside ``destination`` first and moved
    into place at the end, so a failure leaves the previous folder as it was.
    """
    root, destination, site = (Path(p).resolve() for p in (root, destination, site))
    if destination == root or destination in root.parents or (
            root in destination.parents and destination.parts[len(root.parts)] != "_build"):
        raise ValueError(f"destination must be outside the book's sources (or under _build/), "
                         f"got {destination}")
    settings = load_settings(root)
    _check_site(site)
    version = package_version(root)
    url = wheel_url(settings, version)
    work = destination.with_name(destination.name + ".new")
    shutil.rmtree(work, ignore_errors=True)
    for folder in NOTEBOOK_FOLDERS:
        for path in sorted((root / folder).glob("*.ipynb")):
            nb = with_install_cell(nbformat.read(path, as_version=4), url)
            (work / "notebooks" / folder).mkdir(parents=True, exist_ok=True)
            nbformat.write(nb, work / "notebooks" / folder / path.name)
    write_student_versions(root / "exercises", work / "notebooks" / "exercises",
                           **student_options(root))
    write_template(work / "notebooks" / "exercises", work / "classroom", url)
    wheel = build_wheel(root, work / "wheels")
    (work / "requirements.txt").write_text(
        "# The minimum versions pdlib needs (Binder installs them; postBuild then adds pdlib).\n"
        + "\n".join(requirements(root)) + "\n")
    (work / "runtime.txt").write_text("python-3.11\n")
    post_build = work / "postBuild"
    post_build.write_text(
        f"#!/bin/bash\nset -euo pipefail\npip install --no-deps wheels/{wheel.name}\n")
    post_build.chmod(0o755)
    (work / "README.md").write_text(
        f"# Published course\n\nWritten by `make publish`; do not edit by hand. The site: "
        f"{settings.site_url}/. `notebooks/` holds the notebooks its launch buttons open (the "
        f"exercises as student versions), `wheels/` the wheel of pdlib they install.\n")
    shutil.copytree(site, work / "site")
    (work / "site" / ".nojekyll").touch()  # a site served from a branch keeps its _static/
    shutil.rmtree(destination, ignore_errors=True)
    work.rename(destination)
    return destination
