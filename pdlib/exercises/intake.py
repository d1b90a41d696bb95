"""Submissions as learning-management systems hand them over: folders, zips and file layouts.

:func:`collect` turns a download (a folder or a ``.zip``) into :class:`Submission` records: the
notebook file to grade and who handed it in. A zip is opened by :func:`extract_zip` into a
temporary folder only, entry by entry: absolute paths, ``..``, links and device files are refused,
and limits on the number of entries, the total uncompressed size and the compression ratio refuse
zip bombs; each refusal becomes a note and the rest of the zip is still graded.

Layouts (:data:`LAYOUTS`; ``auto`` picks one by :func:`detect_layout`):

``canvas``
    One flat folder of ``name[_LATE]_userid_submissionid_original[-N].ext``: the student is the
    user id, the display name the name part, ``late`` the ``_LATE`` mark and the attempt ``N``
    (0 for a file without ``-N``).
``moodle``
    One folder per student, ``Full Name_id_assignsubmission_file_/``: the student is the id, the
    display name the full name.
``folders`` and ``flat``
    One folder per student, named after the student, or files named
    ``student_<exercise notebook>.ipynb`` directly in the download (the student is the name
    without the exercise notebook's stem); both may be mixed, as
    :func:`identify` reads them.

``names`` (a regular expression with the named group ``student`` and optionally ``name``,
``late`` and ``attempt``) replaces the layout for any other system; it is searched in each
file's path relative to the download, with ``/`` between folders.
"""

from __future__ import annotations

import os
import re
import shutil
import stat
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from .. import checks

__all__ = ["LAYOUTS", "SEPARATORS", "Intake", "Submission", "ZipLimits", "collect",
           "compile_names", "detect_layout", "exercise_notebooks", "extract_zip", "identify",
           "parse_canvas", "parse_moodle_folder"]

LAYOUTS = ("auto", "canvas", "moodle", "folders", "flat")

#: Canvas's bulk-download file name.
CANVAS = re.compile(r"^(?P<name>[^_/]+?)(?P<late>_LATE)?_(?P<student>\d+)_(?P<submission>\d+)_"
                    r"(?P<original>.+?)(?:-(?P<attempt>\d+))?(?P<ext>\.[A-Za-z0-9]+)$")
#: Moodle's per-student folder name.
MOODLE = re.compile(r"^(?P<name>.+)_(?P<student>\d+)_assignsubmission_[a-z]+_?$")


#: Separators around the exercise notebook's stem in a submission's file name.
SEPARATORS = "_-. "

def exercise_notebooks() -> set[str]:
    """The stems of the course's exercise notebooks (from the catalogue)."""
    return {ex.notebook for ex in checks.CATALOGUE.values() if ex.notebook}


def identify(path, root, nb=None) -> tuple[str, str, str]:
    """The exercise notebook, how it was found, and the student of a submission.

    Parameters
    ----------
    path : path
        The submission.
    root : path
        The submissions folder.
    nb : nbformat.NotebookNode, optional
        The submission, read; its ``metadata.pdlib.exercise_notebook`` names its exercise
        notebook, and only without it is the file name searched for a notebook's stem.

    Returns
    -------
    notebook : str
        The exercise notebook's stem, ``""`` if none is recognised.
    matched_by : str
        ``"metadata"``, ``"file name"`` or ``""``.
    student : str
        The first folder under ``root``; for a file directly in ``root``, its name with the
        exercise notebook's stem and the separators around it removed (the whole file stem
        when that leaves nothing or no stem is recognised).

    Examples
    --------
    >>> identify("subs/alice_05_desired_velocity_exercises.ipynb", "subs")
    ('05_desired_velocity_exercises', 'file name', 'alice')
    >>> identify("subs/bob/hw5.ipynb", "subs")
    ('', '', 'bob')
    """
    path, root, stems = Path(path), Path(root), exercise_notebooks()
    notebook, matched_by = "", ""
    meta = (nb or {}).get("metadata", {}) if isinstance(nb, dict) else {}
    pdlib_meta = meta.get("pdlib") if isinstance(meta, dict) else None
    claimed = pdlib_meta.get("exercise_notebook") if isinstance(pdlib_meta, dict) else None
    if isinstance(claimed, str) and claimed in stems:
        notebook, matched_by = claimed, "metadata"
    else:
        found = sorted((s for s in stems if s in path.stem), key=len, reverse=True)
        if found:
            notebook, matched_by = found[0], "file name"
    parts = path.relative_to(root).parts
    if len(parts) > 1:
        return notebook, matched_by, parts[0]
    student = path.stem
    named = next((s for s in sorted(stems, key=len, reverse=True) if s in path.stem), "")
    if named:
        before, _, after = path.stem.partition(named)
        kept = (before.strip(SEPARATORS), after.strip(SEPARATORS))
        student = "_".join(p for p in kept if p) or path.stem
    return notebook, matched_by, student


@dataclass(frozen=True)
class ZipLimits:
    """Bounds on what a zip may unpack to.

    Attributes
    ----------
    entries : int
        Most entries read (files and folders).
    total_bytes : int
        Most bytes unpacked in all.
    ratio : float
        Largest uncompressed / compressed size of one entry.
    entry_bytes : int
        Most bytes of one entry.
    """

    entries: int = 10_000
    total_bytes: int = 2 * 1024**3
    ratio: float = 200.0
    entry_bytes: int = 50 * 1024**2


@dataclass
class Submission:
    """One notebook file of a download and whom it belongs to.

    Attributes
    ----------
    path : Path
        The file to grade (inside the temporary folder for a zip).
    shown : str
        Where it was found, as the reports show it (``download.zip/<entry>`` for a zip).
    student : str
        The key of the student (the LMS user id where the layout has one).
    name : str
        The display name (``""`` when the layout has none).
    late : bool
        Marked late by the LMS.
    attempt : int or None
        The LMS attempt number, where the file name has one.
    mtime : float
        The file's modification time (the zip entry's time for a zip).
    """

    path: Path
    shown: str
    student: str
    name: str = ""
    late: bool = False
    attempt: int | None = None
    mtime: float = 0.0


@dataclass
class Intake:
    """What :func:`collect` found: the submissions, the layout used and every refusal."""

    submissions: list[Submission] = field(default_factory=list)
    layout: str = ""
    notes: list[str] = field(default_factory=list)


def parse_canvas(filename: str) -> dict | None:
    """The parts of a Canvas download's file name, or None if it is not one.

    Examples
    --------
    >>> p = parse_canvas("smithcarl_LATE_103_5003_hw-2.ipynb")
    >>> p["student"], p["name"], p["late"], p["attempt"], p["original"]
    ('103', 'smithcarl', True, 2, 'hw.ipynb')
    """
    match = CANVAS.match(filename)
    if not match:
        return None
    return {"student": match["student"], "name": match["name"], "late": bool(match["late"]),
            "attempt": int(match["attempt"] or 0), "original": match["original"] + match["ext"]}


def parse_moodle_folder(folder: str) -> dict | None:
    """The student id and full name of a Moodle download's folder, or None if it is not one.

    Examples
    --------
    >>> parse_moodle_folder("Ana García_12345_assignsubmission_file_")
    {'student': '12345', 'name': 'Ana García'}
    """
    match = MOODLE.match(folder)
    return {"student": match["student"], "name": match["name"]} if match else None


def compile_names(pattern: str) -> re.Pattern:
    """``--names``: a regular expression with a ``student`` group; a ValueError otherwise."""
    try:
        regex = re.compile(pattern)
    except re.error as exc:
        raise ValueError(f"--names is not a regular expression ({exc}): {pattern!r}") from None
    if "student" not in regex.groupindex:
        raise ValueError(f"--names needs a named group (?P<student>...), got {pattern!r}")
    unknown = set(regex.groupindex) - {"student", "name", "late", "attempt"}
    if unknown:
        raise ValueError(f"--names knows the groups student, name, late and attempt, "
                         f"not {', '.join(sorted(unknown))}")
    return regex


def detect_layout(relpaths: list[PurePosixPath]) -> str:
    """The layout of a download from its notebooks' paths (relative to it)."""
    if any(len(p.parts) > 1 and parse_moodle_folder(p.parts[0]) for p in relpaths):
        return "moodle"
    if any(len(p.parts) == 1 and parse_canvas(p.name) for p in relpaths):
        return "canvas"
    if any(len(p.parts) > 1 for p in relpaths):
        return "folders"
    return "flat"


def _refuse(info: zipfile.ZipInfo) -> str:
    """Why an entry may not be unpacked, or ``""``."""
    name = info.filename
    mode = info.external_attr >> 16
    if name.startswith(("/", "\\")) or re.match(r"^[A-Za-z]:", name):
        return "an absolute path"
    if ".." in re.split(r"[\\/]", name):
        return "a path that leaves the folder (..)"
    if "\x00" in name:
        return "a name with a NUL character"
    if stat.S_ISLNK(mode):
        return "a link"
    if mode and stat.S_IFMT(mode) and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        return "a device or special file"
    return ""


def extract_zip(archive, destination, limits: ZipLimits = ZipLimits()) -> list[str]:
    """Unpack the safe entries of ``archive`` into ``destination``; the notes of the refused ones.

    Each entry is checked before it is read (:func:`_refuse`, the entry-count limit, its
    compression ratio and the total declared size), then copied with a running count, so an entry
    whose header lies about its size is stopped at the limit and removed. The entries' times
    become the files' modification times.
    """
    archive, destination = Path(archive), Path(destination)
    notes, total = [], 0
    try:
        zf = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError) as exc:
        raise ValueError(f"{archive} is not a readable zip: {exc}") from None
    with zf:
        infos = zf.infolist()
        if len(infos) > limits.entries:
            notes.append(f"{archive.name}: {len(infos)} entries, more than the limit of "
                         f"{limits.entries}; only the first {limits.entries} were read")
            infos = infos[:limits.entries]
        for info in infos:
            why = _refuse(info)
            where = f"{archive.name}/{info.filename}"
            if why:
                notes.append(f"{where}: refused, {why}")
                continue
            if info.is_dir():
                continue
            if info.file_size > limits.entry_bytes:
                notes.append(f"{where}: refused, {info.file_size} bytes unpacked is more than the "
                             f"limit of {limits.entry_bytes} per file")
                continue
            ratio = info.file_size / max(info.compress_size, 1)
            if ratio > limits.ratio:
                notes.append(f"{where}: refused, compressed {ratio:.0f}:1 (more than "
                             f"{limits.ratio:g}:1 is taken for a zip bomb)")
                continue
            if total + info.file_size > limits.total_bytes:
                notes.append(f"{where}: refused, the zip would unpack to more than "
                             f"{limits.total_bytes} bytes")
                continue
            target = destination.joinpath(*PurePosixPath(info.filename.replace("\\", "/")).parts)
            if destination.resolve() not in target.resolve().parents:
                notes.append(f"{where}: refused, a path that leaves the folder")
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            written, budget = 0, min(limits.entry_bytes, limits.total_bytes - total)
            try:
                with zf.open(info) as src, open(target, "xb") as dst:
                    while chunk := src.read(1 << 16):
                        written += len(chunk)
                        if written > budget:
                            raise OverflowError
                        dst.write(chunk)
            except OverflowError:
                target.unlink()
                notes.append(f"{where}: refused, it unpacks to more than its header says")
                continue
            except FileExistsError:
                notes.append(f"{where}: refused, a second entry of the same name")
                continue
            except (zipfile.BadZipFile, OSError, EOFError, NotImplementedError) as exc:
                target.unlink(missing_ok=True)
                notes.append(f"{where}: could not be read ({exc})")
                continue
            total += written
            try:
                stamp = time.mktime((*info.date_time, 0, 0, -1))
                os.utime(target, (stamp, stamp))
            except (OverflowError, ValueError, OSError):
                pass
    return notes


def _notebooks(root: Path, exclude) -> list[Path]:
    skip = [Path(p).resolve() for p in exclude if p is not None]
    found = []
    for p in sorted(root.rglob("*.ipynb")):
        if ".ipynb_checkpoints" in p.parts or "__MACOSX" in p.parts or p.name.startswith("._"):
            continue
        if p.is_symlink() or not p.is_file():
            continue
        if any(s == p.resolve() or s in p.resolve().parents for s in skip):
            continue
        found.append(p)
    return found


def _unwrap(root: Path) -> Path:
    """A zip that holds one folder and nothing else: that folder."""
    entries = [p for p in root.iterdir() if p.name != "__MACOSX"]
    if len(entries) == 1 and entries[0].is_dir() and not entries[0].is_symlink():
        return _unwrap(entries[0])
    return root


def _flat_student(path: Path, root: Path) -> str:
    return identify(path, root)[2]


def _describe(path: Path, rel: PurePosixPath, root: Path, layout: str, names) -> dict | None:
    if names is not None:
        match = names.search(str(rel))
        if not match or not match["student"]:
            return None
        groups = match.groupdict()
        attempt = groups.get("attempt")
        return {"student": match["student"], "name": groups.get("name") or "",
                "late": bool(groups.get("late")),
                "attempt": int(attempt) if attempt and attempt.isdigit() else None}
    if layout == "canvas":
        parts = parse_canvas(rel.name) if len(rel.parts) == 1 else None
        if parts is None:
            return None
        return {k: parts[k] for k in ("student", "name", "late", "attempt")}
    if layout == "moodle":
        parts = parse_moodle_folder(rel.parts[0]) if len(rel.parts) > 1 else None
        return None if parts is None else {**parts, "late": False, "attempt": None}
    return {"student": _flat_student(path, root), "name": "", "late": False, "attempt": None}


def collect(source, workdir, *, layout: str = "auto", names: str | None = None, exclude=(),
            zip_limits: ZipLimits = ZipLimits()) -> Intake:
    """The submissions of a download (a folder or a ``.zip``).

    Parameters
    ----------
    source : path
        The download: a folder, or a zip (unpacked into ``workdir``).
    workdir : path
        An empty temporary folder, kept while the submissions are graded.
    layout : str
        One of :data:`LAYOUTS`.
    names : str, optional
        A regular expression that replaces the layout (see the module docstring).
    exclude : iterable of path
        Files or folders of the download not to read (e.g. the reports being written there).
    zip_limits : ZipLimits

    Returns
    -------
    Intake
        Its notes name each refused zip entry and each notebook the layout does not place.

    Raises
    ------
    ValueError
        For a source that is neither a folder nor a zip, an unknown layout or a bad ``names``.
    """
    source, workdir = Path(source), Path(workdir)
    if layout not in LAYOUTS:
        raise ValueError(f"--layout must be one of {', '.join(LAYOUTS)}, not {layout!r}")
    regex = compile_names(names) if names is not None else None
    intake = Intake()
    if source.is_dir():
        root, shown_root = source, str(source)
    elif source.is_file() and zipfile.is_zipfile(source):
        root = workdir / "unzipped"
        root.mkdir(parents=True)
        intake.notes += extract_zip(source, root, zip_limits)
        root, shown_root = _unwrap(root), str(source)
    else:
        raise ValueError(f"submissions must be a folder or a .zip, got {source}")
    paths = _notebooks(root, exclude if source.is_dir() else ())
    rels = [PurePosixPath(p.relative_to(root).as_posix()) for p in paths]
    chosen = "names" if regex is not None else (detect_layout(rels) if layout == "auto" else layout)
    intake.layout = chosen
    for path, rel in zip(paths, rels):
        shown = f"{shown_root}/{rel}"
        who = _describe(path, rel, root, chosen, regex)
        if who is None:
            intake.notes.append(f"{shown}: not graded, its name does not follow the "
                                f"{chosen} layout" + (" (--names)" if regex is not None else ""))
            continue
        intake.submissions.append(Submission(path, shown, str(who["student"]), who["name"],
                                             who["late"], who["attempt"], path.stat().st_mtime))
    return intake


def remove(folder) -> None:
    """Remove a temporary folder of :func:`collect` (files unpacked read-only included)."""
    shutil.rmtree(folder, ignore_errors=True)
