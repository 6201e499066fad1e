"""Whole-process start-up times of the command line: medians over fresh interpreters.

    python benchmarks/bench_startup.py [--runs 7] [--src PATH ...]

Times ``granucol --help``, ``granucol janssen --json``, ``python -c "import granucol.cli"``
and, as floors, ``python -c "pass"`` and ``python -c "import typer"``: each a new process,
wall clock, the runs of all commands interleaved so that a busy machine slows them alike.
``--src`` adds the same commands for another source tree (its ``src`` folder, put first on
``PYTHONPATH``), e.g. an older checkout, for paired before/after numbers. Measures;
asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

CLI = "import sys; from granucol.cli import main; sys.argv[0] = 'granucol'; main()"
COMMANDS = {
    "granucol --help": [sys.executable, "-c", CLI, "--help"],
    "granucol janssen --json": [sys.executable, "-c", CLI, "janssen", "--json"],
    "import granucol.cli": [sys.executable, "-c", "import granucol.cli"],
}
FLOORS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "import typer": [sys.executable, "-c", "import typer"],
}


def _time(argv: list[str], env: dict[str, str]) -> float:
    start = time.perf_counter()
    subprocess.run(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   check=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--src", action="append", default=[],
                        help="another tree's src folder to time the same commands with")
    args = parser.parse_args()
    trees = {"this tree": None, **{path: path for path in args.src}}
    jobs = [(label, "", argv, None) for label, argv in FLOORS.items()]
    for tree, src in trees.items():
        jobs += [(label, tree, argv, src) for label, argv in COMMANDS.items()]
    times: dict[tuple[str, str], list[float]] = {(label, tree): [] for label, tree, _, _ in jobs}
    for run in range(args.runs + 1):  # run 0 warms the file system caches, not counted
        for label, tree, argv, src in jobs:
            env = dict(os.environ)
            if src is not None:
                env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")]).rstrip(
                    os.pathsep)
            seconds = _time(argv, env)
            if run:
                times[(label, tree)].append(seconds)
    print(f"start-up, median of {args.runs} runs (min-max), {os.cpu_count()} CPUs, "
          f"python {sys.version.split()[0]}")
    for (label, tree), values in times.items():
        where = f"  [{tree}]" if tree else ""
        print(f"  {label:<26} {statistics.median(values):6.3f} s "
              f"({min(values):.3f}-{max(values):.3f}){where}")


if __name__ == "__main__":
    main()
