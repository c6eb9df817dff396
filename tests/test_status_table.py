"""The README's Status table is the one docs/bench_results.json gives, and `make bench` covers every benchmark."""

import importlib.util
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while the class is made
    spec.loader.exec_module(module)
    return module


status_table = _script("status_table")
bench_all = _script("bench_all")


def _results() -> dict:
    return json.loads(status_table.RESULTS.read_text())


def test_the_readme_holds_the_table_of_the_results_file():
    readme = status_table.README.read_text()
    assert status_table.replaced(readme, status_table.render(_results())) == readme, (
        "README.md's Status table is stale: run .venv/bin/python scripts/status_table.py")


def test_every_row_has_figures_from_a_benchmark_that_passed():
    results = _results()
    for row in status_table.ROWS:
        rendered = status_table.render_row(row, results)
        assert "not in docs/bench_results.json" not in rendered, row.part
    assert all(entry["exit"] == 0 and entry["figures"] for entry in results.values())


def test_every_figure_a_row_names_is_one_its_benchmark_prints():
    results = _results()
    for row in status_table.ROWS:
        for phrase in row.phrases:
            for benchmark, figure in status_table.fields(phrase):
                assert benchmark in {b.name for b in bench_all.BENCHMARKS}, (row.part, benchmark)
                if results.get(benchmark, {}).get("variant") == "full":
                    assert figure in results[benchmark]["figures"], (row.part, benchmark, figure)


def test_a_missing_figure_leaves_its_phrase_out_and_a_quick_entry_is_named():
    entry = {"command": "x", "variant": "quick", "commit": "0123456789abc", "date": "2026-12-24", "exit": 0,
             "machine": {"cpu": "CPU", "cores": 2}, "figures": {"fps": 50.0}}
    row = status_table.Row("renderer", ("{render[fps]} fps", "{render[fps_with_noise]} with noise"))
    assert status_table.render_row(row, {"render": entry}) == (
        "| renderer | 50.0 fps | `x` (quick variant), 0123456789, CPU 2 cores, 2026-12-24 |")
    failed = {**entry, "exit": 1, "figures": {}}
    assert "not in docs/bench_results.json" in status_table.render_row(row, {"render": failed})


def test_make_bench_runs_every_benchmark_script():
    scripts = {p.stem.removeprefix("bench_") for p in (ROOT / "scripts").glob("bench_*.py")} - {"all"}
    assert scripts == {b.script or b.name for b in bench_all.BENCHMARKS if not isinstance(b, bench_all.Evaluation)}


def test_bench_figures_are_the_last_bench_line_as_numbers():
    stdout = "warm-up\nBENCH x a=1 b=2.5\nmore\nBENCH x a=3 b=0.25 c=n/a rooms=5/4\n"
    assert bench_all.bench_figures(stdout) == {"a": 3, "b": 0.25, "c": "n/a", "rooms": "5/4"}


def test_an_evaluation_reads_its_summary_aggregate(tmp_path):
    (tmp_path / "summary.json").write_text(json.dumps(
        {"episodes": [], "aggregate": {"success": 0.91234, "episodes": 99.0, "started_at_goal": 1.0}}))
    evaluation = bench_all.Evaluation("teacher", ("eval", "objectnav"), quick=("eval", "objectnav", "--episodes", "2"))
    assert evaluation.figures("", tmp_path) == {"success": 0.912, "episodes": 99, "started_at_goal": 1}
    command = evaluation.command("quick", tmp_path)
    assert command[1:] == ["eval", "objectnav", "--episodes", "2", "--out", str(tmp_path)]
