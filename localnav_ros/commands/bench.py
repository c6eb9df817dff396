"""`localnav bench [NAME ...]`: run the benchmark scripts in scripts/ and print their table."""

from __future__ import annotations

import argparse
import subprocess
import sys

from localnav_ros.paths import PROJECT_ROOT

SCRIPTS = PROJECT_ROOT / "scripts"


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("bench", help="run the benchmarks (scripts/bench_*.py)")
    parser.add_argument("names", nargs="*", help="only these benchmarks (bench_<name>.py)")
    parser.add_argument("--quick", action="store_true", help="smoke-size runs")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if not (SCRIPTS / "bench_all.py").is_file():
        print(f"error: no benchmark scripts at {SCRIPTS}; run from a project checkout", file=sys.stderr)
        return 1
    command = [sys.executable, str(SCRIPTS / "bench_all.py"), *(["--quick"] if args.quick else []), *args.names]
    return subprocess.call(command)
