"""Command line: ``python -m pdlib.exercises {student,grade,gradescope,item-passed,stage-public,
check-site,publish} ...``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .publish import PUBLIC_SITE


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pdlib.exercises",
                                     description="Student versions of the exercises, and grading.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("student", help="write the student versions of the exercise notebooks")
    p.add_argument("source", type=Path, help="folder of instructor notebooks (e.g. exercises/)")
    p.add_argument("-o", "--output", type=Path, required=True, help="folder to write them to")

    p = sub.add_parser("grade", help="grade a folder or zip of submitted notebooks")
    p.add_argument("submissions", type=Path, nargs="+",
                   help="folders or zips of submissions: an LMS download, one folder per "
                        "student, or files named after them")
    p.add_argument("--layout", default="auto",
                   choices=["auto", "canvas", "moodle", "folders", "flat"],
                   help="how the download names its students (default: detected)")
    p.add_argument("--names", metavar="REGEX",
                   help="a regular expression for any other layout, with the named group "
                        "student and optionally name, late, attempt")
    p.add_argument("--copies", choices=["latest", "best"], default=None,
                   help="which of several copies of a notebook counts (default latest)")
    p.add_argument("--json", type=Path, help="write the JSON report here")
    p.add_argument("--junit", type=Path, help="write a JUnit XML report here")
    p.add_argument("--csv", type=Path, help="write the gradebook (one row per student) here")
    p.add_argument("--canvas", type=Path, help="write a Canvas gradebook import here")
    p.add_argument("--roster", type=Path,
                   help="a gradebook export from Canvas: its students and assignment columns")
    p.add_argument("--assignment", action="append", default=[], metavar='NOTEBOOK="NAME (ID)"',
                   help="the Canvas column of an exercise notebook (repeatable)")
    p.add_argument("--missing", metavar="POINTS", default=None,
                   help="points for a roster student without a submission (default: empty)")
    p.add_argument("--moodle", type=Path,
                   help="write Moodle's grading worksheet here (one per exercise notebook)")
    p.add_argument("--overrides", type=Path, metavar="FILE.csv",
                   help="points set by hand: columns student, item, points, comment")
    p.add_argument("--only", metavar="STUDENT[,STUDENT...]",
                   help="grade only these students (with --update: merge them into a report)")
    p.add_argument("--update", type=Path, metavar="REPORT.json",
                   help="an earlier --json report to merge into (its seed, unless --seed)")
    p.add_argument("--feedback", type=Path, metavar="DIR",
                   help="write each executed notebook and an HTML feedback page "
                        "into DIR/<student>/")
    p.add_argument("--timeout", type=float, default=120.0,
                   help="seconds for each notebook's cells (default 120)")
    p.add_argument("--jobs", type=int, default=None,
                   help="notebooks graded at once (default: all cores)")
    p.add_argument("--no-sandbox", action="store_true",
                   help="run the submissions without a sandbox, with your own rights")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of the random cases, to repeat a run (default: a fresh one)")
    p.add_argument("--memory", default="2G",
                   help="memory of each sandbox, e.g. 2G or 512M (default 2G)")
    p.add_argument("--cell-timeout", type=float, default=60.0,
                   help="seconds for each cell; a cell past it is interrupted (default 60)")
    p.add_argument("--disk", default="256M",
                   help="size of each sandbox's working folder and /tmp together, held in "
                        "memory (default 256M)")
    p.add_argument("--max-notebook", default="20M,1000",
                   help="largest submission, as size,cells; a larger one is rejected "
                        "(default 20M,1000)")

    p = sub.add_parser("gradescope", help="write a Gradescope autograder for one exercise "
                                          "notebook")
    p.add_argument("notebook", help="the exercise notebook, e.g. 05_desired_velocity_exercises")
    p.add_argument("-o", "--output", type=Path, required=True, help="the zip to write")
    p.add_argument("--wheel", type=Path, default=None,
                   help="pdlib's wheel (default: the one `make publish` wrote, else built)")

    p = sub.add_parser("gradescope-run", help=argparse.SUPPRESS)
    p.add_argument("notebook")
    p.add_argument("--root", type=Path, default=None)

    p = sub.add_parser("item-passed", help="exit 0 if an item scored full points in a --json "
                                           "report's counted copies, else 1")
    p.add_argument("report", type=Path)
    p.add_argument("item")

    p = sub.add_parser("stage-public", help="copy the book's sources with student exercises, "
                                            "for a site without solutions")
    p.add_argument("destination", type=Path)

    p = sub.add_parser("check-site", help="fail if any solution line appears in a built site")
    p.add_argument("site", type=Path, nargs="?", default=PUBLIC_SITE,
                   help=f"the built site (default {PUBLIC_SITE}, the public one)")
    p.add_argument("--exercises", type=Path, default=Path("exercises"))

    p = sub.add_parser("publish", help="write the published course (site, student notebooks, "
                                       "wheel, Binder files) as publish.yml says")
    p.add_argument("destination", type=Path, help="folder to write, e.g. _build/publish")
    p.add_argument("--site", type=Path, default=PUBLIC_SITE,
                   help=f"the built public site to publish (default {PUBLIC_SITE})")

    p = sub.add_parser("publish-setting", help="print one setting of publish.yml")
    p.add_argument("key", choices=["repository", "branch", "site_url", "owner_repo", "wheel_url"])

    args = parser.parse_args(argv)
    if args.command == "student":
        from .publish import student_options
        from .student import MarkerError, write_student_versions

        try:  # with publish.yml: the notebooks install pdlib first and link the public site
            written = write_student_versions(args.source, args.output,
                                             **student_options(args.source))
        except (MarkerError, ValueError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        print(f"wrote {len(written)} student notebooks to {args.output}")
        return 0
    if args.command in ("publish", "publish-setting"):
        return _publish(args)
    if args.command == "grade":
        return _grade(args)
    if args.command in ("gradescope", "gradescope-run"):
        from .gradescope import main as gradescope_main

        return gradescope_main(args)
    if args.command == "item-passed":
        from .classroom import item_passed

        return item_passed(args.report, args.item)
    if args.command == "stage-public":
        from .public import stage_public

        stage_public(Path.cwd(), args.destination)
        print(f"staged the book without solutions in {args.destination}")
        return 0
    if args.command == "check-site":
        from .public import find_solutions_in_site, solution_text

        if not args.site.is_dir():
            print(f"error: {args.site} is not a built site", file=sys.stderr)
            return 2
        found = find_solutions_in_site(args.site, args.exercises)
        for path, line in found:
            print(f"solution text in {path}: {line}")
        if found:
            return 1
        print(f"no solution text in {args.site} "
              f"({len(solution_text(args.exercises))} solution lines looked for)")
        return 0
    return 2  # pragma: no cover


def _publish(args) -> int:
    """``publish`` and ``publish-setting``, for the book in the current folder."""
    from .publish import load_settings, package_version, publish, wheel_url

    try:
        if args.command == "publish-setting":
            settings = load_settings(Path.cwd())
            print(wheel_url(settings, package_version(Path.cwd())) if args.key == "wheel_url"
                  else getattr(settings, args.key))
            return 0
        out = publish(Path.cwd(), args.destination, args.site)
    except (ValueError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"published the course into {out}: site/ from {args.site}, notebooks/, wheels/, "
          f"requirements.txt, runtime.txt, postBuild, classroom/")
    return 0


def _grade(args) -> int:
    """``grade``: check the arguments and every output path, grade, print and write the reports."""
    from .feedback import write_feedback
    from .grade import grade, parse_disk, parse_memory, parse_notebook_limit
    from .gradebooks import parse_assignment, write_canvas, write_csv, write_moodle
    from .overrides import apply_overrides, check_overrides, merge_overrides, read_overrides
    from .report import Report, check_output_paths, table, write_json, write_junit
    from .sandbox import SandboxUnavailable

    try:
        for source in args.submissions:
            if not (source.is_dir() or source.is_file()):
                raise ValueError(f"submissions must be a folder or a .zip, got {source}")
        if not args.timeout > 0:
            raise ValueError("--timeout must be a positive number of seconds, "
                             f"not {args.timeout:g}")
        if args.jobs is not None and args.jobs < 1:
            raise ValueError(f"--jobs must be at least 1, not {args.jobs}")
        if args.seed is not None and args.seed < 0:
            raise ValueError(f"--seed must be a whole number >= 0, not {args.seed}")
        if args.names is not None and args.layout != "auto":
            raise ValueError("--names replaces --layout: give one of them")
        if (args.roster or args.assignment or args.missing is not None) and not args.canvas:
            raise ValueError("--roster, --assignment and --missing go with --canvas FILE")
        if args.missing is not None:
            try:
                float(args.missing)
            except ValueError:
                raise ValueError(f"--missing takes points (e.g. 0), not {args.missing!r}") from None
        assignments = dict(parse_assignment(a) for a in args.assignment)
        roster = None
        if args.roster:
            from .gradebooks import read_roster

            roster = read_roster(args.roster)
        if not args.cell_timeout > 0:
            raise ValueError(f"--cell-timeout must be a positive number of seconds, "
                             f"not {args.cell_timeout:g}")
        memory = parse_memory(args.memory)
        disk = parse_disk(args.disk)
        max_notebook = parse_notebook_limit(args.max_notebook)
        old = None
        if args.update:
            try:
                old = Report.from_dict(json.loads(args.update.read_text(encoding="utf-8")))
            except (OSError, json.JSONDecodeError) as exc:
                raise ValueError(f"--update {args.update}: {exc}") from None
        only = None
        if args.only is not None:
            only = [s.strip() for s in args.only.split(",") if s.strip()]
            if not only:
                raise ValueError("--only takes students separated by commas")
        overrides = read_overrides(args.overrides) if args.overrides else []
        json_path = args.json or args.update
        check_output_paths([json_path, args.junit, args.csv, args.canvas, args.moodle],
                           [args.feedback])
        copies = args.copies or (old.copies if old else "latest")
        seed = args.seed if args.seed is not None else (old.seed if old else None)
        known = {nb.student for nb in old.notebooks} if old else set()

        def found(students):
            check_overrides(overrides, students | known)

        report = grade(args.submissions, timeout=args.timeout, jobs=args.jobs,
                       sandbox=not args.no_sandbox, seed=seed, memory=memory,
                       exclude=[args.feedback, json_path, args.junit, args.csv, args.canvas,
                                args.moodle, args.overrides, args.roster],
                       layout=args.layout, names=args.names, copies=copies, only=only,
                       students_found=found, cell_timeout=args.cell_timeout, disk=disk,
                       max_notebook=max_notebook)
        if old is not None:
            regraded = set(only) if only is not None else {nb.student for nb in old.notebooks}
            report.notebooks = sorted([nb for nb in old.notebooks if nb.student not in regraded]
                                      + report.notebooks, key=lambda nb: nb.path)
            overrides = merge_overrides(old.overrides, overrides)
        apply_overrides(report, overrides)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SandboxUnavailable as exc:
        print(f"error: cannot create a sandbox for the submissions: {exc}. "
              f"--no-sandbox grades without one (the notebooks then run with your own rights).",
              file=sys.stderr)
        return 2
    print(table(report))
    if json_path:
        write_json(report, json_path)
    if args.junit:
        write_junit(report, args.junit)
    if args.csv:
        write_csv(report, args.csv)
    if args.feedback:
        write_feedback(report, args.feedback)
    try:
        if args.canvas:
            absent, unknown = write_canvas(report, args.canvas, roster, assignments,
                                           args.missing)
            if absent:
                left = f"at {args.missing}" if args.missing else "empty"
                print(f"no submission (cells left {left}): {', '.join(absent)}")
            if unknown:
                print(f"graded but not in the roster (left out of {args.canvas}): "
                      f"{', '.join(unknown)}")
        if args.moodle:
            for path in write_moodle(report, args.moodle):
                print(f"wrote the Moodle worksheet {path}")
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
