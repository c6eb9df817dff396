"""Every benchmark script runs (its --quick smoke run), so none can rot."""

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).resolve().parents[1] / "scripts").glob("bench_*.py"))


@pytest.mark.slow
@pytest.mark.parametrize("script", [s for s in SCRIPTS if s.name != "bench_all.py"], ids=lambda s: s.stem)
def test_benchmark_runs_quick_and_prints_its_bench_line(script):
    proc = subprocess.run([sys.executable, str(script), "--quick"], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert any(line.startswith("BENCH ") for line in proc.stdout.splitlines()), proc.stdout[-2000:]
