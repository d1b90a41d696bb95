"""Command line: ``python -m pdlib.exercises {student,grade,stage-public,check-site,publish} ...``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pdlib.exercises",
                                     description="Student versions of the exercises, and grading.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("student", help="write the student versions of the exercise notebooks")
    p.add_argument("source", type=Path, help="folder of instructor notebooks (e.g. exercises/)")
    p.add_argument("-o", "--output", type=Path, required=True, help="folder to write them to")

    p = sub.add_parser("grade", help="grade a folder of submitted notebooks")
    p.add_argument("submissions", type=Path,
                   help="folder of submissions: one folder per student, or files named after them")
    p.add_argument("--json", type=Path, help="write the JSON report here")
    p.add_argument("--junit", type=Path, help="write a JUnit XML report here")
    p.add_argument("--csv", type=Path, help="write the gradebook (one row per student) here")
    p.add_argument("--feedback", type=Path, metavar="DIR",
                   help="write each executed notebook and an HTML feedback page into DIR/<student>/")
    p.add_argument("--timeout", type=float, default=120.0,
                   help="seconds for each notebook's cells (default 120)")
    p.add_argument("--jobs", type=int, default=None, help="notebooks graded at once (default: all cores)")
    p.add_argument("--no-sandbox", action="store_true",
                   help="run the submissions without a sandbox, with your own rights")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of the random cases, to repeat a run (default: a fresh one)")
    p.add_argument("--memory", default="2G", help="memory of each sandbox, e.g. 2G or 512M (default 2G)")
    p.add_argument("--cell-timeout", type=float, default=60.0,
                   help="seconds for each cell; a cell past it is interrupted (default 60)")
    p.add_argument("--disk", default="256M",
                   help="size of each sandbox's working folder and /tmp together, held in "
                        "memory (default 256M)")
    p.add_argument("--max-notebook", default="20M,1000",
                   help="largest submission, as size,cells; a larger one is rejected "
                        "(default 20M,1000)")

    p = sub.add_parser("stage-public", help="copy the book's sources with student exercises, "
                                            "for a site without solutions")
    p.add_argument("destination", type=Path)

    p = sub.add_parser("check-site", help="fail if any solution line appears in a built site")
    p.add_argument("site", type=Path, help="the built site, e.g. _build/html")
    p.add_argument("--exercises", type=Path, default=Path("exercises"))

    p = sub.add_parser("publish", help="write the published course (site, student notebooks, "
                                       "wheel, Binder files) as publish.yml says")
    p.add_argument("destination", type=Path, help="folder to write, e.g. _build/publish")
    p.add_argument("--site", type=Path, default=Path("_build/html"),
                   help="the built public site to publish (default _build/html)")

    p = sub.add_parser("publish-setting", help="print one setting of publish.yml")
    p.add_argument("key", choices=["repository", "branch", "site_url", "owner_repo", "wheel_url"])

    args = parser.parse_args(argv)
    if args.command == "student":
        from .publish import student_options
        from .student import MarkerError, write_student_versions

        try:  # with publish.yml: the notebooks install pdlib first and link the public site
            written = write_student_versions(args.source, args.output, **student_options(args.source))
        except (MarkerError, ValueError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        print(f"wrote {len(written)} student notebooks to {args.output}")
        return 0
    if args.command in ("publish", "publish-setting"):
        return _publish(args)
    if args.command == "grade":
        return _grade(args)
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
        print(f"no solution text in {args.site} ({len(solution_text(args.exercises))} solution lines looked for)")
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
          f"requirements.txt, runtime.txt, postBuild")
    return 0


def _grade(args) -> int:
    """``grade``: check the arguments and every output path, grade, print and write the reports."""
    from .grade import grade, parse_disk, parse_memory, parse_notebook_limit
    from .report import check_output_paths, table, write_csv, write_feedback, write_json, write_junit
    from .sandbox import SandboxUnavailable

    try:
        if not args.submissions.is_dir():
            raise ValueError(f"submissions must be a directory, got {args.submissions}")
        if not args.timeout > 0:
            raise ValueError(f"--timeout must be a positive number of seconds, not {args.timeout:g}")
        if args.jobs is not None and args.jobs < 1:
            raise ValueError(f"--jobs must be at least 1, not {args.jobs}")
        if args.seed is not None and args.seed < 0:
            raise ValueError(f"--seed must be a whole number >= 0, not {args.seed}")
        if not args.cell_timeout > 0:
            raise ValueError(f"--cell-timeout must be a positive number of seconds, "
                             f"not {args.cell_timeout:g}")
        memory = parse_memory(args.memory)
        disk = parse_disk(args.disk)
        max_notebook = parse_notebook_limit(args.max_notebook)
        check_output_paths([args.json, args.junit, args.csv], [args.feedback])
        report = grade(args.submissions, timeout=args.timeout, jobs=args.jobs,
                       sandbox=not args.no_sandbox, seed=args.seed, memory=memory,
                       exclude=[args.feedback, args.json, args.junit, args.csv],
                       cell_timeout=args.cell_timeout, disk=disk, max_notebook=max_notebook)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SandboxUnavailable as exc:
        print(f"error: cannot create a sandbox for the submissions: {exc}. "
              f"--no-sandbox grades without one (the notebooks then run with your own rights).",
              file=sys.stderr)
        return 2
    print(table(report))
    if args.json:
        write_json(report, args.json)
    if args.junit:
        write_junit(report, args.junit)
    if args.csv:
        write_csv(report, args.csv)
    if args.feedback:
        write_feedback(report, args.feedback)
    return 0


if __name__ == "__main__":
    sys.exit(main())
