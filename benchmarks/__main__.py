"""Run every benchmark once and print its ratio against the obvious alternative."""

from . import build_bench, bvp_bench, grade_bench, sandbox_bench, simulate_bench


def main() -> None:
    for bench in (simulate_bench, bvp_bench, sandbox_bench, grade_bench, build_bench):
        bench.run()


if __name__ == "__main__":
    main()
