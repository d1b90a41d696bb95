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
and for constructs that send the notebook to review (:mod:`pdlib.exercises.copying`, read as
IPython runs them: :mod:`pdlib.exercises.review`), and points are given: a notebook's items are
its exercises (in the catalogue's order), then its questions (:func:`items_of`). Nothing the
notebook does in its kernel can change a verdict, only the values it returns; a reply that
reports the kernel's reply machinery changed sends the submission to ``review``.

A notebook that crashes its kernel, loops, runs into a limit or cannot be read is reported as
such, with every item it should hold, and never stops the run.
"""

from __future__ import annotations

import dataclasses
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
from . import copying, intake
from . import sandbox as sandboxing
from .feedback import write_feedback
from .gradebooks import write_csv
from .intake import exercise_notebooks, identify
from .kernel import run_notebook
from .report import (
    SYMBOLS,
    ExerciseResult,
    NotebookResult,
    Report,
    check_output_paths,
    table,
    write_json,
    write_junit,
)

__all__ = ["SYMBOLS", "ExerciseResult", "NotebookResult", "Report", "check_output_paths",
           "exercises_of", "grade", "grade_submission", "identify", "item_points", "items_of",
           "parse_memory",
           "parse_notebook_limit", "questions_of", "sandbox_limits", "table", "write_csv",
           "write_feedback", "write_json", "write_junit"]

#: Largest submission graded, in bytes of its file; a larger one is rejected before it is parsed.
SUBMISSION_LIMIT = 20 * 1024**2
#: Most cells a submission may have; one with more is rejected before nbformat validates it.
MAX_CELLS = 1000
#: Seconds each cell may run, by default (``--cell-timeout``).
CELL_TIMEOUT = 60.0

#: What reads the answers of a run that left none readable.
UNREADABLE_ANSWERS = "the submission's answers could not be read"


def exercises_of(notebook: str) -> list[str]:
    """The exercises of an exercise notebook (by its stem), in the catalogue's order."""
    return [name for name, ex in checks.CATALOGUE.items() if notebook and ex.notebook == notebook]


def questions_of(notebook: str) -> list[str]:
    """The checked questions of an exercise notebook (by its stem), in their order."""
    return questions.questions_of(notebook)


def items_of(notebook: str) -> list[str]:
    """Everything graded in an exercise notebook: its exercises, then its questions."""
    return exercises_of(notebook) + questions_of(notebook)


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
    """``"cell 4 raised NameError: ... (line 3)"`` for the first cell defining ``name``
    that raised."""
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


#: Reasons for review written out in one item's message; the rest are counted.
REVIEW_SHOWN = 20


def _scored(name: str, status: str, message: str, points: int, reasons: list[str],
            concerns: list[str] = ()) -> ExerciseResult:
    """The result of one exercise or question.

    A flag makes it ``flagged`` and worth 0 points; otherwise a reason for review (``concerns``)
    makes it ``review``, scored as the check judged it. Either way the check's own verdict ends
    the message.
    """
    earned = points if status == "passed" else 0
    concerns = list(concerns)
    shown = concerns[:REVIEW_SHOWN] + ([f"... and {len(concerns) - REVIEW_SHOWN} more"]
                                       if len(concerns) > REVIEW_SHOWN else [])
    if reasons:
        message = (f"⚑ {name}: flagged as copied; 0 points until an instructor overrides it.\n"
                   + "\n".join(reasons + shown)
                   + f"\nThe check's own verdict was: {status}\n{message}")
        status, earned = "flagged", 0
    elif concerns:
        message = (f"⚠ {name}: listed for review; scored as the check judged it "
                   f"({earned}/{points}) until an instructor has read it.\n" + "\n".join(shown)
                   + f"\nThe check's own verdict was: {status}\n{message}")
        status = "review"
    return ExerciseResult(status, message, earned, points, reasons, review=shown)


def item_points(name: str) -> int:
    """The points of an item: an exercise of the catalogue or a question."""
    item = checks.CATALOGUE.get(name) or questions.QUESTIONS[name]
    return item.points


def _not_graded(path, root, status: str, reason: str, start: float) -> NotebookResult:
    """A submission none of whose items could be graded: each an error, with ``reason``."""
    notebook, matched_by, student = identify(path, root)
    why = {"unreadable": "the notebook could not be read",
           "rejected": "the notebook was rejected"}.get(status, "the grader failed on it")
    graded = {n: ExerciseResult("error", f"{why}: {reason}", 0, item_points(n))
              for n in items_of(notebook)}
    names = exercises_of(notebook)
    return NotebookResult(str(path), student, notebook, matched_by, status,
                          time.perf_counter() - start, reason,
                          {n: graded[n] for n in names},
                          questions={n: e for n, e in graded.items() if n not in names})


def grade_submission(path, root, *, seed: int, timeout: float = 120.0, limits=None,
                     use_sandbox: bool = True, mpl_cache=None, cell_timeout: float = CELL_TIMEOUT,
                     max_bytes: int = SUBMISSION_LIMIT, max_cells: int = MAX_CELLS,
                     run_as: int | None = None) -> NotebookResult:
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
    run_as : int, optional
        A user id to run the notebook as (the grader must be root); for a grader without
        bubblewrap on a machine of its own (Gradescope's container).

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
        return _not_graded(path, root, "unreadable", f"{type(exc).__name__}: {str(exc)[:300]}",
                           start)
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
        flags, concerns = copying.examine(sorted(source.items()), copying.forbidden_names(names),
                                          sorted(exercise_notebooks()))
    except Exception as exc:  # never lose a grade to the copying check; have it read instead
        flags, concerns = [], []
        result.note = f"the copying check failed: {type(exc).__name__}: {exc}"
        result.review.append(f"the source could not be read for copying ({type(exc).__name__})")
    result.review += [c.reason for c in concerns]
    try:
        encoded = {n: [protocol.encode(c.args()) for c in cs] for n, cs in cases.items()}
        limits = limits or sandboxing.Limits()
        if run_as is not None:
            limits = dataclasses.replace(limits, user=int(run_as))
        run = run_notebook(nb, encoded, questions_of(notebook), limits=limits,
                           use_sandbox=use_sandbox, mpl_cache=mpl_cache, timeout=timeout,
                           cell_timeout=cell_timeout, case_timeout=engine.CASE_TIMEOUT)
    except (sandboxing.SandboxUnavailable, OSError) as exc:
        return _not_graded(path, root, "error", f"the submission could not be run: {exc}", start)
    result.status = run.status
    result.note = "; ".join(p for p in (run.note, result.note) if p)
    if run.tampered:
        changed = (f"the kernel's reply machinery was changed by the notebook "
                   f"({', '.join(run.tampered)})")
        result.review.append(changed)
        result.note = "; ".join(p for p in (result.note, f"to review: {changed}") if p)
    for n in names:
        status, message = _judge(n, cases[n], run, source)
        reasons = [f.reason for f in flags if f.exercise in (n, None)]
        result.exercises[n] = _scored(n, status, message, checks.CATALOGUE[n].points, reasons,
                                      result.review)
    for qid in questions_of(notebook):
        status, message = _judge_question(qid, run)
        reasons = [f.reason for f in flags if f.exercise is None]
        result.questions[qid] = _scored(qid, status, message, questions.QUESTIONS[qid].points,
                                        reasons, result.review)
    result.executed = run.executed or nbformat.writes(nb)
    result.seconds = time.perf_counter() - start
    return result


def _placed(result: NotebookResult, sub: "intake.Submission") -> NotebookResult:
    """``result`` with the student, name, place and attempt the download gives it."""
    result.path, result.student, result.name = sub.shown, sub.student, sub.name
    result.late, result.attempt, result.mtime = sub.late, sub.attempt, sub.mtime
    return result


def grade(submissions, timeout: float = 120.0, jobs: int | None = None, progress: bool = True,
          sandbox: bool = True, seed: int | None = None, memory: int | str = 2 * 1024**3,
          exclude=(), layout: str = "auto", names: str | None = None, copies: str = "latest",
          only=None, zip_limits: "intake.ZipLimits" = intake.ZipLimits(),
          students_found=None, run_as: int | None = None, cell_timeout: float = CELL_TIMEOUT,
          disk: int | str = 256 * 1024**2,
          max_notebook: tuple[int, int] = (SUBMISSION_LIMIT, MAX_CELLS)) -> Report:
    """Grade every ``.ipynb`` of ``submissions`` (a folder, recursively, or a zip), in parallel.

    Parameters
    ----------
    submissions : path or list of path
        Downloads, each a folder or a ``.zip`` (:func:`pdlib.exercises.intake.collect`):
        one folder per student, files named after the student, or an LMS's layout.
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
    layout : str
        One of :data:`pdlib.exercises.intake.LAYOUTS`.
    names : str, optional
        ``--names``: a regular expression that replaces the layout.
    copies : str
        Which copy of a student's exercise notebook counts: ``"latest"`` or ``"best"``.
    only : iterable of str, optional
        Grade only these students (every one must have a submission).
    zip_limits : pdlib.exercises.intake.ZipLimits
    students_found : callable, optional
        Called with the set of every student found, before anything is graded (and before
        ``only`` selects); an exception it raises stops the run.
    run_as : int, optional
        Run the notebooks as this user id (see :func:`grade_submission`).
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
    sources = [Path(s) for s in (submissions if isinstance(submissions, (list, tuple))
                                 else [submissions])]
    for source in sources:
        if not (source.is_dir() or source.is_file()):
            raise ValueError(f"submissions must be a folder or a .zip, got {source}")
    if copies not in ("latest", "best"):
        raise ValueError(f"--copies must be latest or best, not {copies!r}")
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
    report = Report(seed, {"enabled": bool(sandbox), "detail": detail},
                    str(sources[0]) if len(sources) == 1 else ", ".join(map(str, sources)),
                    copies=copies)
    jobs = jobs or os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="pdlib-grade-run-") as tmp:
        subs = []
        for i, source in enumerate(sources):
            found = intake.collect(source, Path(tmp) / f"source-{i}", layout=layout, names=names,
                                   exclude=exclude, zip_limits=zip_limits)
            subs += found.submissions
            report.notes += found.notes
        if students_found is not None:
            students_found({s.student for s in subs})
        if only is not None:
            wanted = set(only)
            unknown = wanted - {s.student for s in subs}
            if unknown:
                raise ValueError(f"--only: no submission of {', '.join(sorted(unknown))}")
            subs = [s for s in subs if s.student in wanted]
        paths = subs
        try:
            mpl_cache = sandboxing.prepare_matplotlib_cache(Path(tmp) / "matplotlib")
        except Exception:  # without the cache each run builds its own: slower, not wrong
            mpl_cache = None
        bar = _progress_bar(len(paths), progress)
        lock = threading.Lock()

        def one(sub: "intake.Submission") -> NotebookResult:
            path, root = sub.path, sub.path.parent
            if bar is not None:
                with lock:
                    name = sub.shown
                    bar.set_postfix_str(name if len(name) <= 60 else "…" + name[-59:])
            start = time.perf_counter()
            try:
                return _placed(grade_submission(path, root, seed=seed, timeout=timeout,
                                                limits=limits, use_sandbox=sandbox,
                                                mpl_cache=mpl_cache, cell_timeout=cell_timeout,
                                                max_bytes=int(max_bytes),
                                                max_cells=int(max_cells), run_as=run_as), sub)
            except Exception as exc:  # one submission must never stop the run
                return _placed(_not_graded(path, root, "error",
                                           f"{type(exc).__name__}: {str(exc)[:300]}", start), sub)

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
    report.count()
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
                bar_format="{desc}: {n}/{total} |{bar}| {elapsed} elapsed, "
                           "{remaining} left{postfix}")
