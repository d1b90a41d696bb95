"""Grade a folder of submitted exercise notebooks: each in a kernel alone in a sandbox.

For each submission :func:`grade_submission` first checks its size (the raw file, before it is
parsed as a notebook: more than :data:`SUBMISSION_LIMIT` bytes or :data:`MAX_CELLS` cells is
``rejected``), draws its exercises' cases with the run's seed (which never leaves this process)
and hands them to :func:`pdlib.exercises.kernel.run_notebook`. That runs the notebook's cells
with nbclient here, in the grader's process, against a kernel that runs alone in a sandbox, then
asks that kernel to call each exercise's function on the cases and for the value of every
checked question's answer variable (:mod:`pdlib.protocol`). Back here the replies are judged
against the references by :meth:`pdlib.checks.engine.Exercise.judge` and
:meth:`pdlib.checks.questions.Question.judge`, the cells' sources are searched for copying
(:mod:`pdlib.exercises.copying`), and points are given: a notebook's items are its exercises
(in the catalogue's order), then its questions (:func:`items_of`). Nothing the notebook does in
its kernel can change a verdict, only the values it returns; a reply that reports the kernel's
reply machinery changed sends the submission to ``review``.

A notebook that crashes its kernel, loops, runs into a limit or cannot be read is reported as
such, with every item it should hold, and never stops the run.
"""

from __future__ import annotations

import json
import math
import os
import re
import secrets
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

import nbformat

from .. import checks, protocol
from ..checks import engine, questions
from . import copying
from . import sandbox as sandboxing
from .kernel import run_notebook
from .report import (
    SYMBOLS,
    ExerciseResult,
    NotebookResult,
    Report,
    check_output_paths,
    table,
    write_csv,
    write_feedback,
    write_json,
    write_junit,
)

__all__ = ["SYMBOLS", "ExerciseResult", "NotebookResult", "Report", "check_output_paths",
           "exercises_of", "grade", "grade_submission", "identify", "items_of", "parse_memory",
           "parse_notebook_limit", "questions_of", "sandbox_limits", "table", "write_csv",
           "write_feedback", "write_json", "write_junit"]

#: Largest submission graded, in bytes of its file; a larger one is rejected before it is parsed.
SUBMISSION_LIMIT = 20 * 1024**2
#: Most cells a submission may have; one with more is rejected before nbformat validates it.
MAX_CELLS = 1000
#: Seconds each cell may run, by default (``--cell-timeout``).
CELL_TIMEOUT = 60.0

#: Separators around the exercise notebook's stem in a submission's file name.
SEPARATORS = "_-. "
#: What reads the answers of a run that left none readable.
UNREADABLE_ANSWERS = "the submission's answers could not be read"


def _stems() -> set[str]:
    return {ex.notebook for ex in checks.CATALOGUE.values() if ex.notebook}


def exercises_of(notebook: str) -> list[str]:
    """The exercises of an exercise notebook (by its stem), in the catalogue's order."""
    return [name for name, ex in checks.CATALOGUE.items() if notebook and ex.notebook == notebook]


def questions_of(notebook: str) -> list[str]:
    """The checked questions of an exercise notebook (by its stem), in their order."""
    return questions.questions_of(notebook)


def items_of(notebook: str) -> list[str]:
    """Everything graded in an exercise notebook: its exercises, then its questions."""
    return exercises_of(notebook) + questions_of(notebook)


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
    path, root, stems = Path(path), Path(root), _stems()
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
        student = "_".join(p for p in (before.strip(SEPARATORS), after.strip(SEPARATORS)) if p) or path.stem
    return notebook, matched_by, student


def parse_memory(text) -> int:
    """Bytes from ``"2G"``, ``"512M"``, ``"1.5GiB"`` or ``"2147483648"`` (units of 1024).

    Raises
    ------
    ValueError
        If ``text`` is not such an amount, or is below 128 MiB.
    """
    match = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([kmgt]?)(?:i?b)?\s*", str(text), re.I)
    if not match:
        raise ValueError(f"--memory takes an amount like 2G or 512M, not {text!r}")
    value = float(match[1]) * 1024 ** " kmgt".index(match[2].lower() or " ")
    if value < 128 * 1024**2:
        raise ValueError(f"--memory must be at least 128M (a kernel needs that much), not {text!r}")
    return int(value)


def parse_notebook_limit(text) -> tuple[int, int]:
    """``(bytes, cells)`` from ``--max-notebook``: ``"20M,1000"``, ``"512K"`` or ``",5000"``.

    Raises
    ------
    ValueError
        If ``text`` is not a size and/or a cell count, each positive.
    """
    size_text, _, cells_text = str(text).partition(",")
    size, cells = SUBMISSION_LIMIT, MAX_CELLS
    try:
        if size_text.strip():
            match = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([kmg]?)(?:i?b)?\s*", size_text, re.I)
            if not match:
                raise ValueError
            size = int(float(match[1]) * 1024 ** " kmg".index(match[2].lower() or " "))
        if cells_text.strip():
            cells = int(cells_text)
    except ValueError:
        raise ValueError("--max-notebook takes a size and a cell count such as 20M,1000, "
                         f"not {text!r}") from None
    if size <= 0 or cells <= 0:
        raise ValueError(f"--max-notebook must give a size and a cell count above 0, not {text!r}")
    return size, cells


def _too_large(path: Path, max_bytes: int, max_cells: int) -> tuple[bytes | None, str]:
    """The raw submission, or None and why it is rejected (counted before nbformat reads it)."""
    size = path.stat().st_size
    if size > max_bytes:
        return None, (f"the file has {size} bytes, more than the {max_bytes} a submission may "
                      "have (--max-notebook)")
    with open(path, "rb") as fh:
        raw = fh.read(max_bytes + 1)
    if len(raw) > max_bytes:
        return None, f"the file has more than the {max_bytes} bytes a submission may have"
    try:
        data = json.loads(raw)
    except (ValueError, RecursionError):
        return raw, ""  # not JSON at all: reported as unreadable by nbformat
    cells = data.get("cells") if type(data) is dict else None
    if type(cells) is list and len(cells) > max_cells:
        return None, (f"the notebook has {len(cells)} cells, more than the {max_cells} a "
                      "submission may have (--max-notebook)")
    return raw, ""


def _cell_error(cells: dict, source: dict[int, str], name: str) -> str | None:
    """``"cell 4 raised NameError: ... (line 3)"`` for the first cell defining ``name`` that raised."""
    define = re.compile(rf"^[ \t]*(?:async[ \t]+)?def[ \t]+{re.escape(name)}[ \t]*\(", re.M)
    defining = [i for i, text in sorted(source.items()) if define.search(text)]
    for index in defining:
        err = cells.get(index)
        if err:
            line = f" (line {err['line']})" if err["line"] else ""
            return f"cell {index} raised {err['ename']}: {err['evalue']}{line}"
    return None if defining else ""


def _judge(name: str, cases, run, source: dict[int, str]) -> tuple[str, str]:
    """The status and message of one exercise from the reply its kernel sent."""
    ex = checks.CATALOGUE[name]
    reply = run.answers.get(name)
    if reply is None:
        return "error", f"no result for {name}: {run.why.get(name) or UNREADABLE_ANSWERS}"
    outcomes = reply.outcomes
    if all(o.kind == "missing" for o in outcomes):
        raised = _cell_error(run.cells, source, name)
        if raised:
            return "error", f"✘ {name}: {raised}"
        if run.status != "completed":
            return "error", (f"no result for {name}: the notebook {run.status} before it defined "
                             f"{name} ({run.note})")
        if raised == "":
            return "error", f"✘ {name}: no function named {name} is defined in the notebook"
    try:
        verdict = ex.judge(cases, outcomes)
    except Exception as exc:  # values no reference can be compared with
        return "error", f"✘ {name}: the answers could not be compared ({type(exc).__name__}: {exc})"
    message = verdict.message
    if reply.note:
        message += f"\n({reply.note})"
    return verdict.status, message


def _judge_question(qid: str, run) -> tuple[str, str]:
    """The status and message of one question from the value its kernel sent."""
    if run.values is None:
        return "error", f"no result for {qid}: {run.why.get('values') or UNREADABLE_ANSWERS}"
    defined, value = run.values.values[qid]
    if not defined:
        return "error", f"✘ {qid}: the notebook defines no answer {qid}"
    try:
        verdict = questions.QUESTIONS[qid].judge(value)
    except Exception as exc:  # a value no reference can be compared with
        return "error", f"✘ {qid}: the answer could not be compared ({type(exc).__name__}: {exc})"
    return verdict.status, verdict.message


def _scored(name: str, status: str, message: str, points: int, reasons: list[str],
            review: list[str] = ()) -> ExerciseResult:
    """The result of one item: a flag makes it ``flagged`` and worth 0 points; a changed reply
    machinery makes it ``review`` (scored as judged, listed for the instructor)."""
    if reasons:
        message = (f"⚑ {name}: flagged as copied; 0 points until an instructor overrides it.\n"
                   + "\n".join(reasons) + f"\nThe check's own verdict was: {status}\n{message}")
        status = "flagged"
    earned = points if status == "passed" else 0
    if review and status != "flagged":
        message = (f"{name}: to review: the kernel's reply machinery was changed by the "
                   f"notebook ({', '.join(review)}).\nThe check's own verdict was: {status}\n"
                   f"{message}")
        status = "review"
    return ExerciseResult(status, message, earned, points, reasons)


def _points(name: str) -> int:
    """The points of an item: an exercise of the catalogue or a question."""
    item = checks.CATALOGUE.get(name) or questions.QUESTIONS[name]
    return item.points


def _not_graded(path, root, status: str, reason: str, start: float) -> NotebookResult:
    """A submission none of whose items could be graded: each an error, with ``reason``."""
    notebook, matched_by, student = identify(path, root)
    why = {"unreadable": "the notebook could not be read",
           "rejected": "the notebook was rejected"}.get(status, "the grader failed on it")
    graded = {n: ExerciseResult("error", f"{why}: {reason}", 0, _points(n))
              for n in items_of(notebook)}
    names = exercises_of(notebook)
    return NotebookResult(str(path), student, notebook, matched_by, status,
                          time.perf_counter() - start, reason,
                          {n: graded[n] for n in names},
                          questions={n: e for n, e in graded.items() if n not in names})


def grade_submission(path, root, *, seed: int, timeout: float = 120.0, limits=None,
                     use_sandbox: bool = True, mpl_cache=None, cell_timeout: float = CELL_TIMEOUT,
                     max_bytes: int = SUBMISSION_LIMIT, max_cells: int = MAX_CELLS
                     ) -> NotebookResult:
    """Grade one submission (see the module docstring).

    Parameters
    ----------
    path, root : path
        The submission and the submissions folder it was found in.
    seed : int
        Seed of the random cases.
    timeout : float
        Seconds for the notebook's cells together; the calls of its functions get their own time.
    limits : pdlib.exercises.sandbox.Limits, optional
    use_sandbox : bool
    mpl_cache : path, optional
        From :func:`pdlib.exercises.sandbox.prepare_matplotlib_cache`.
    cell_timeout : float
        Seconds for each cell.
    max_bytes, max_cells : int
        A larger submission is ``rejected`` before it runs.

    Returns
    -------
    NotebookResult
    """
    start = time.perf_counter()
    path, root = Path(path), Path(root)
    try:
        raw, rejected = _too_large(path, max_bytes, max_cells)
        if raw is None:
            return _not_graded(path, root, "rejected", rejected, start)
        nb = nbformat.reads(raw.decode("utf-8"), as_version=4)
        source = dict(copying.code_cells(nb))
    except Exception as exc:
        return _not_graded(path, root, "unreadable", f"{type(exc).__name__}: {str(exc)[:300]}", start)
    notebook, matched_by, student = identify(path, root, nb)
    result = NotebookResult(str(path), student, notebook, matched_by, "completed")
    names = exercises_of(notebook)
    if not names:
        result.status = "unknown notebook"
        result.note = ("neither its metadata (pdlib.exercise_notebook) nor its file name names an "
                       "exercise notebook of the course")
        result.seconds = time.perf_counter() - start
        return result
    cases = {n: checks.CATALOGUE[n].cases(seed) for n in names}
    try:
        flags = copying.find_copying(sorted(source.items()), copying.forbidden_names(names), sorted(_stems()))
    except Exception as exc:  # never lose a grade to the copying check
        flags, result.note = [], f"the copying check failed: {type(exc).__name__}: {exc}"
    try:
        encoded = {n: [protocol.encode(c.args()) for c in cs] for n, cs in cases.items()}
        run = run_notebook(nb, encoded,
                           questions_of(notebook), limits=limits or sandboxing.Limits(),
                           use_sandbox=use_sandbox, mpl_cache=mpl_cache, timeout=timeout,
                           cell_timeout=cell_timeout, case_timeout=engine.CASE_TIMEOUT)
    except (sandboxing.SandboxUnavailable, OSError) as exc:
        return _not_graded(path, root, "error", f"the submission could not be run: {exc}", start)
    result.status = run.status
    review = list(run.tampered)
    result.note = "; ".join(p for p in (run.note, result.note) if p)
    if review:
        changed = f"to review: the kernel's reply machinery was changed ({', '.join(review)})"
        result.note = "; ".join(p for p in (result.note, changed) if p)
    for n in names:
        status, message = _judge(n, cases[n], run, source)
        reasons = [f.reason for f in flags if f.exercise in (n, None)]
        result.exercises[n] = _scored(n, status, message, checks.CATALOGUE[n].points, reasons,
                                      review)
    for qid in questions_of(notebook):
        status, message = _judge_question(qid, run)
        reasons = [f.reason for f in flags if f.exercise is None]
        result.questions[qid] = _scored(qid, status, message, questions.QUESTIONS[qid].points,
                                        reasons, review)
    result.executed = run.executed or nbformat.writes(nb)
    result.seconds = time.perf_counter() - start
    return result


def _find(root: Path, exclude) -> list[Path]:
    skip = [Path(p).resolve() for p in exclude if p is not None]
    found = []
    for p in sorted(root.rglob("*.ipynb")):
        if ".ipynb_checkpoints" in p.parts or not p.is_file():
            continue
        if any(s == p.resolve() or s in p.resolve().parents for s in skip):
            continue
        found.append(p)
    return found


def grade(submissions, timeout: float = 120.0, jobs: int | None = None, progress: bool = True,
          sandbox: bool = True, seed: int | None = None, memory: int | str = 2 * 1024**3,
          exclude=(), cell_timeout: float = CELL_TIMEOUT, disk: int | str = 256 * 1024**2,
          max_notebook: tuple[int, int] = (SUBMISSION_LIMIT, MAX_CELLS)) -> Report:
    """Grade every ``.ipynb`` under ``submissions`` (recursively), in parallel.

    Parameters
    ----------
    submissions : path
        The submissions folder: one folder per student, or files named after the student.
    timeout : float
        Seconds each notebook's cells may run (> 0).
    jobs : int, optional
        Submissions graded at once (>= 1); all cores by default.
    progress : bool
        Show a progress bar on stderr.
    sandbox : bool
        Run each submission in a sandbox (:mod:`pdlib.exercises.sandbox`); False runs them with
        the grader's own rights.
    seed : int, optional
        Seed of the random cases (>= 0); a fresh one for every run by default. The report
        records it, and passing it again repeats the run.
    memory : int or str
        Memory of each sandbox, in bytes or as ``"2G"``.
    exclude : iterable of path
        Files or folders under ``submissions`` not to grade (e.g. the feedback folder).
    cell_timeout : float
        Seconds each cell may run (> 0); a cell past it is interrupted and the run goes on.
    disk : int or str
        Size of the tmpfs that holds each kernel's working folder and ``/tmp``.
    max_notebook : (int, int)
        Bytes and cells a submission may have; a larger one is ``rejected``.

    Returns
    -------
    Report

    Raises
    ------
    ValueError
        For a missing folder or an argument out of range.
    pdlib.exercises.sandbox.SandboxUnavailable
        If ``sandbox`` is true and no sandbox can be made here.
    """
    root = Path(submissions)
    if not root.is_dir():
        raise ValueError(f"submissions must be a directory, got {root}")
    if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
        raise ValueError(f"--timeout must be a positive number of seconds, not {timeout}")
    if jobs is not None and jobs < 1:
        raise ValueError(f"--jobs must be at least 1, not {jobs}")
    if seed is not None and not 0 <= seed < 2**63:
        raise ValueError(f"--seed must be a whole number >= 0, not {seed}")
    if not (isinstance(cell_timeout, (int, float)) and math.isfinite(cell_timeout)
            and cell_timeout > 0):
        raise ValueError(f"--cell-timeout must be a positive number of seconds, not {cell_timeout}")
    max_bytes, max_cells = max_notebook
    if not (int(max_bytes) > 0 and int(max_cells) > 0):
        raise ValueError(f"--max-notebook must give a size and a cell count above 0, "
                         f"not {max_notebook}")
    limits = sandbox_limits(memory, disk)
    if sandbox:
        ok, why = sandboxing.available()
        if not ok:
            raise sandboxing.SandboxUnavailable(why)
        detail = why
    else:
        detail = "--no-sandbox: the submissions ran with the grader's own rights"
    seed = secrets.randbits(32) if seed is None else int(seed)
    report = Report(seed, {"enabled": bool(sandbox), "detail": detail}, str(root))
    paths = _find(root, exclude)
    jobs = jobs or os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="pdlib-grade-run-") as tmp:
        try:
            mpl_cache = sandboxing.prepare_matplotlib_cache(Path(tmp) / "matplotlib")
        except Exception:  # without the cache each run builds its own: slower, not wrong
            mpl_cache = None
        bar = _progress_bar(len(paths), progress)
        lock = threading.Lock()

        def one(path: Path) -> NotebookResult:
            if bar is not None:
                with lock:
                    name = str(path.relative_to(root))
                    bar.set_postfix_str(name if len(name) <= 60 else "…" + name[-59:])
            start = time.perf_counter()
            try:
                return grade_submission(path, root, seed=seed, timeout=timeout, limits=limits,
                                        use_sandbox=sandbox, mpl_cache=mpl_cache,
                                        cell_timeout=cell_timeout, max_bytes=int(max_bytes),
                                        max_cells=int(max_cells))
            except Exception as exc:  # one submission must never stop the run
                return _not_graded(path, root, "error", f"{type(exc).__name__}: {str(exc)[:300]}", start)

        try:
            with ThreadPoolExecutor(max_workers=jobs) as pool:
                for fut in as_completed([pool.submit(one, p) for p in paths]):
                    report.notebooks.append(fut.result())
                    if bar is not None:
                        bar.update(1)
        finally:
            if bar is not None:
                bar.close()
    report.notebooks.sort(key=lambda r: r.path)
    return report


def sandbox_limits(memory, disk=256 * 1024**2) -> sandboxing.Limits:
    """The sandbox's limits with ``memory`` and ``disk`` (bytes, or amounts such as ``"2G"``)."""
    memory_bytes = memory if isinstance(memory, int) else parse_memory(memory)
    if memory_bytes < 128 * 1024**2:
        raise ValueError(f"--memory must be at least 128M, not {memory_bytes} bytes")
    disk_bytes = disk if isinstance(disk, int) else parse_disk(disk)
    if disk_bytes < 16 * 1024**2:
        raise ValueError(f"--disk must be at least 16M, not {disk_bytes} bytes")
    return sandboxing.Limits(memory_bytes=memory_bytes, disk_bytes=disk_bytes)


def parse_disk(text) -> int:
    """Bytes from ``--disk``: ``"256M"``, ``"1G"`` (units of 1024); a ValueError otherwise."""
    match = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([kmgt]?)(?:i?b)?\s*", str(text), re.I)
    if not match:
        raise ValueError(f"--disk takes an amount like 256M or 1G, not {text!r}")
    value = int(float(match[1]) * 1024 ** " kmgt".index(match[2].lower() or " "))
    if value < 16 * 1024**2:
        raise ValueError(f"--disk must be at least 16M, not {text!r}")
    return value


def _progress_bar(total: int, show: bool):
    if not show:
        return None
    from tqdm import tqdm  # only for the command line

    return tqdm(total=total, file=sys.stderr, unit="notebook", desc="grading", dynamic_ncols=True,
                bar_format="{desc}: {n}/{total} |{bar}| {elapsed} elapsed, {remaining} left{postfix}")
