"""Run every benchmark script in scripts/ and print one table of their figures.

Each bench_<name>.py ends with a line `BENCH <name> key=value ...`; this collects those lines,
with the machine's core count, so runs on different machines can be compared.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parent


def run(script: Path, quick: bool) -> tuple[str, dict[str, str], float, int]:
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, str(script)] + (["--quick"] if quick else []), capture_output=True, text=True
    )
    seconds = time.perf_counter() - start
    figures: dict[str, str] = {}
    name = script.stem.removeprefix("bench_")
    for line in proc.stdout.splitlines():
        if line.startswith("BENCH "):
            _, name, *pairs = line.split()
            figures = dict(pair.split("=", 1) for pair in pairs if "=" in pair)
    if proc.returncode != 0:
        sys.stderr.write(f"--- {script.name} failed (exit {proc.returncode}):\n{proc.stderr[-2000:]}\n")
    return name, figures, seconds, proc.returncode


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="pass --quick to every benchmark")
    parser.add_argument("names", nargs="*", help="only these benchmarks (bench_<name>.py)")
    args = parser.parse_args()
    scripts = sorted(SCRIPTS.glob("bench_*.py"))
    scripts = [s for s in scripts if s.name != "bench_all.py" and (not args.names or s.stem[6:] in args.names)]
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    failures = 0
    for script in scripts:
        name, figures, seconds, code = run(script, args.quick)
        failures += code != 0
        status = "ok" if code == 0 else f"FAILED ({code})"
        print(f"{name:<14} {status:<11} {seconds:7.1f} s  " + "  ".join(f"{k}={v}" for k, v in figures.items()))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
