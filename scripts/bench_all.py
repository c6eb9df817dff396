"""Run every benchmark and write their figures into one results file (`make bench`).

    .venv/bin/python scripts/bench_all.py                 # every benchmark; the quick variant where the full one takes > 10 min
    .venv/bin/python scripts/bench_all.py planner --full  # one benchmark, its full variant
    .venv/bin/python scripts/bench_all.py --quick         # every benchmark's smoke run

Each benchmark ends with a line `BENCH <name> key=value ...`. Its figures go into
docs/bench_results.json under its name, with the exact command, the variant (full or quick),
the commit, the machine (CPU model, cores) and the date, replacing that benchmark's previous
entry and keeping the others: a full run that takes an hour can be made on its own and stays
next to the quick ones. scripts/status_table.py writes the README's Status table from this file.
Exits 1 when a benchmark fails (its entry then records the exit code and no figures).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from localnav_ros.harness.executors import cores  # noqa: E402
from localnav_ros.paths import git_revision, staged  # noqa: E402

RESULTS = ROOT / "docs" / "bench_results.json"


@dataclass(frozen=True)
class Benchmark:
    """One benchmark script: the arguments of its full run (the quick one adds --quick), and
    whether the full run takes longer than 10 minutes on two cores (then `make bench` runs the
    quick one)."""

    name: str
    full: tuple[str, ...] = ()
    full_over_10_min: bool = False
    script: str = ""  # bench_<script>.py; default: the name

    def command(self, variant: str, out: Path) -> list[str]:
        quick = ("--quick",) if variant == "quick" else ()
        return [sys.executable, f"scripts/bench_{self.script or self.name}.py", *self.full, *quick]

    def figures(self, stdout: str, out: Path) -> dict[str, int | float | str]:
        return bench_figures(stdout)


@dataclass(frozen=True)
class Evaluation(Benchmark):
    """A closed-loop evaluation (`localnav eval objectnav`): its figures are the aggregate of the
    summary.json it writes into its --out, rounded."""

    quick: tuple[str, ...] = ()

    def command(self, variant: str, out: Path) -> list[str]:
        localnav = str(Path(sys.executable).with_name("localnav"))
        return [localnav, *(self.quick if variant == "quick" else self.full), "--out", str(out)]

    def figures(self, stdout: str, out: Path) -> dict[str, int | float | str]:
        aggregate = json.loads((out / "summary.json").read_text())["aggregate"]
        return {key: int(value) if key in COUNTS else round(value, 3) for key, value in aggregate.items()}


COUNTS = ("episodes", "started_at_goal")  # the aggregate's counts; the rest are means
# The ablation's held-out episodes and limits (config/training/ablation.yaml): 100 test episodes in
# 10 homes; the quick variant: the first 2 of each home's 10, 20 of the same episodes.
HELD_OUT = ("eval", "objectnav", "--split", "test", "--seed", "0", "--max-queries", "25", "--max-leg-s", "400")
HELD_OUT_FULL = (*HELD_OUT, "--episodes", "100", "--episodes-per-home", "10")
HELD_OUT_QUICK = (*HELD_OUT, "--episodes", "20", "--episodes-per-home", "2")


BENCHMARKS = (
    Benchmark("composer"),
    Benchmark("dds"),
    Benchmark("decider", full_over_10_min=True),
    Benchmark("eval", full_over_10_min=True),
    Benchmark("grpo"),
    Benchmark("planner"),
    Benchmark("planner_noise", ("--depth-noise",), script="planner"),
    Benchmark("planner_val", ("--split", "val"), script="planner"),
    Benchmark("quant"),
    Benchmark("quant_threads2", ("--threads", "2"), script="quant"),
    Benchmark("render"),
    Benchmark("replay"),
    Benchmark("scene_graph"),
    Benchmark("sft"),
    Benchmark("soak"),
    Evaluation("teacher", (*HELD_OUT_FULL, "--decider", "teacher"), True,
               quick=(*HELD_OUT_QUICK, "--decider", "teacher")),
    Evaluation("embedded", HELD_OUT_FULL, True, quick=HELD_OUT_QUICK),
)


def machine() -> dict[str, object]:
    """CPU model and cores, so figures from different machines are not compared unawares."""
    model = platform.processor() or platform.machine()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return {"cpu": model, "cores": cores(), "arch": platform.machine(), "python": platform.python_version()}


def parse_value(text: str) -> int | float | str:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def bench_figures(stdout: str) -> dict[str, int | float | str]:
    """The key=value pairs of the last `BENCH` line."""
    figures: dict[str, int | float | str] = {}
    for line in stdout.splitlines():
        if line.startswith("BENCH "):
            pairs = line.split()[2:]
            figures = {key: parse_value(value) for key, value in (pair.split("=", 1) for pair in pairs if "=" in pair)}
    return figures


def run(benchmark: Benchmark, variant: str, commit: str, keep: Path | None = None) -> dict[str, object]:
    """Run one benchmark in this interpreter's environment; its results-file entry. With keep, an
    evaluation's --out is keep/<name> (its summary.json, for a paired comparison), else a temporary one."""
    with tempfile.TemporaryDirectory() as tmp:
        out = keep / benchmark.name if keep is not None else Path(tmp) / "out"
        argv = benchmark.command(variant, out)
        started = time.perf_counter()
        proc = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True)
        seconds = time.perf_counter() - started
        if proc.returncode != 0:
            sys.stderr.write(f"--- {benchmark.name} failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}\n")
        figures = benchmark.figures(proc.stdout, out) if proc.returncode == 0 else {}
    shown = [os.path.relpath(arg, ROOT) if arg.startswith(sys.prefix) else arg for arg in argv]
    shown = ["OUT" if arg == str(out) else arg for arg in shown]
    return {
        "command": shlex.join(shown),
        "variant": variant,
        "commit": commit,
        "date": time.strftime("%Y-%m-%d", time.gmtime()),
        "machine": machine(),
        "seconds": round(seconds, 1),
        "exit": proc.returncode,
        "figures": figures,
    }


def load(path: Path) -> dict[str, dict]:
    return json.loads(path.read_text()) if path.is_file() else {}


def save(path: Path, results: dict[str, dict]) -> None:
    with staged(path) as partial:
        partial.write_text(json.dumps(dict(sorted(results.items())), indent=1) + "\n")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("names", nargs="*", help=f"only these benchmarks: {', '.join(b.name for b in BENCHMARKS)}")
    variant = parser.add_mutually_exclusive_group()
    variant.add_argument("--quick", action="store_true", help="every benchmark's quick variant")
    variant.add_argument("--full", action="store_true", help="every benchmark's full variant")
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--keep", type=Path, help="keep each evaluation's output folder as KEEP/<name>")
    args = parser.parse_args()
    unknown = set(args.names) - {b.name for b in BENCHMARKS}
    if unknown:
        parser.error(f"no benchmark named {', '.join(sorted(unknown))}")
    # The commit of the code measured: the results file and the README this run feeds do not count.
    commit = git_revision(ROOT, ignore=(str(RESULTS.relative_to(ROOT)), "README.md"))
    chosen = [b for b in BENCHMARKS if not args.names or b.name in args.names]
    print(f"machine: {machine()}; results into {args.results}")
    failures = 0
    for benchmark in chosen:
        variant = "quick" if args.quick or (benchmark.full_over_10_min and not args.full) else "full"
        entry = run(benchmark, variant, commit, args.keep.resolve() if args.keep else None)
        results = load(args.results)
        results[benchmark.name] = entry
        save(args.results, results)
        failures += entry["exit"] != 0
        status = "ok" if entry["exit"] == 0 else f"FAILED ({entry['exit']})"
        print(f"{benchmark.name:<14} {variant:<5} {status:<11} {entry['seconds']:7.1f} s  "
              + "  ".join(f"{k}={v}" for k, v in entry["figures"].items()), flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
