"""Benchmark closed-loop evaluation: episodes per core-hour, before and after, worker scaling, profile.

One run on one machine, the same val episodes throughout:
1. Episodes per core-hour of the teacher and of the embedded model (SmolLM2-135M + shipped
   adapter), this checkout on one core (`--workers 1`, the process pinned to one CPU), and, with
   --baseline REV, the same command of revision REV (a temporary git worktree) on the same core.
   Their per-episode outcomes (everything but the wall-clock timings) must be identical; the
   script lists any difference and exits 1. Against a revision whose teacher rules differ, the
   wall-time ratio over the episodes both end the same way is given as well.
2. Worker scaling: the same episodes with --workers 1 and with --workers N (every core), wall time.
3. The embedded decider's prompt and generated tokens per second in those episodes (llama.cpp's
   own counters) against the memory-bandwidth limit of generation (bandwidth / model bytes), and
   the composer's real prompts: one episode recorded with each section order (the paper's, and
   config/prompt_cache_friendly.yaml), its prompts decided again in order as the node decides
   them, with the KV prefix kept and dropped (prompt tokens evaluated and seconds per decision),
   and on the paper's prompts a sweep of thread and batch settings (tokens/s, and whether every
   setting generates the same answers: the regression files pin n_threads and n_batch).
4. A profile (cProfile, one process) of one teacher and one embedded episode: the functions with
   the most cumulative time, written into the results file.
Ends with `BENCH eval key=value ...` (scripts/bench_all.py collects it).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_decider import memory_bandwidth_gb_s

from localnav_ros.decider.llama_loading import default_model_path
from localnav_ros.harness.evaluation import outcome
from localnav_ros.harness.executors import cores
from localnav_ros.paths import CONFIG_DIR, PROJECT_ROOT, git_revision

DECIDERS = ("teacher", "llama_cpp")


def eval_command(root: Path, decider: str, episodes: int, seed: int, out: Path, workers: int | None) -> list[str]:
    """`localnav eval objectnav` of the checkout at root (old revisions know no --workers)."""
    command = [sys.executable, "-m", "localnav_ros.cli", "eval", "objectnav", "--decider", decider, "--split", "val",
               "--episodes", str(episodes), "--seed", str(seed), "--out", str(out)]
    return command + (["--workers", str(workers)] if workers is not None else [])


def timed(command: list[str], root: Path, cpus: set[int] | None) -> float:
    """Wall seconds of command run from root (its package first on the path), on the given CPUs."""
    env = {**os.environ, "PYTHONPATH": str(root), "LOCALNAV_ROOT": str(root)}
    start = time.perf_counter()
    subprocess.run(command, cwd=root, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   preexec_fn=(lambda: os.sched_setaffinity(0, cpus)) if cpus else None)
    return time.perf_counter() - start


def episodes_of(out: Path) -> list[dict]:
    return json.loads((out / "summary.json").read_text())["episodes"]


def differing_fields(a: dict, b: dict) -> list[str]:
    """The outcome fields of one episode's two entries that differ, on the fields both report (an
    older revision reports fewer)."""
    a, b = outcome(a), outcome(b)
    return [k for k in sorted(set(a) & set(b)) if a[k] != b[k]]


def differences(ours: list[dict], theirs: list[dict]) -> list[str]:
    """Per-episode outcome fields that differ between two runs of the same episodes."""
    if [e["episode_id"] for e in ours] != [e["episode_id"] for e in theirs]:
        return ["the runs hold other episodes"]
    return [f"{a['episode_id']} {k}: {a[k]} != {b[k]}" for a, b in zip(ours, theirs) for k in differing_fields(a, b)]


def same_outcome_speedup(ours: list[dict], theirs: list[dict]) -> tuple[float, int]:
    """Their wall seconds over ours, summed over the episodes whose outcomes are the same in both
    runs (an episode the revisions end differently does other work), and how many those are."""
    same = [(a, b) for a, b in zip(ours, theirs) if a["episode_id"] == b["episode_id"] and not differing_fields(a, b)]
    return sum(b["runtime_s"] for _, b in same) / max(sum(a["runtime_s"] for a, _ in same), 1e-9), len(same)


def decider_sweep(bag: Path, settings: list[tuple[int, int, bool]]) -> list[dict]:
    """Decide the prompts of a recorded episode, in order, with each (n_threads, n_batch, reuse_prefix):
    prompt tokens evaluated (not reused from the KV cache) and seconds per decision, speeds, answers."""
    from localnav_ros.adapters.prompt_io import decision_input
    from localnav_ros.bags import read_bag
    from localnav_ros.decider import make_backend, seed_for_request
    from localnav_ros.harness.runner import decider_config, decider_overrides

    prompts = [m.decode() for m in read_bag(bag, topics={"/localnav/prompt"})]
    rows, reference = [], None
    for n_threads, n_batch, reuse in settings:
        overrides = {**decider_overrides("llama_cpp"), "llama_cpp.n_threads": n_threads, "llama_cpp.n_batch": n_batch,
                     "llama_cpp.reuse_prefix": reuse}
        config, seed = decider_config(CONFIG_DIR / "sim.yaml", overrides)
        backend = make_backend(config)
        results = [backend.decide(decision_input(p, seed_for_request(seed, p.request_id))) for p in prompts]
        backend.close()
        answers = [r.raw_text for r in results]
        reference = answers if reference is None else reference
        evaluated = sum(r.prompt_tokens - r.cached_prompt_tokens for r in results)
        rows.append({
            "n_threads": n_threads, "n_batch": n_batch, "reuse_prefix": reuse, "decisions": len(results),
            "prompt_tokens_per_decision": sum(r.prompt_tokens for r in results) / len(results),
            "evaluated_prompt_tokens_per_decision": evaluated / len(results),
            "prompt_seconds_per_decision": sum(r.prompt_seconds for r in results) / len(results),
            "prompt_tokens_per_s": evaluated / max(sum(r.prompt_seconds for r in results), 1e-9),
            "generated_tokens_per_s": sum(r.generated_tokens for r in results) / max(
                sum(r.generation_seconds for r in results), 1e-9),
            "same_answers_as_first": answers == reference,
        })
    return rows


def profile(decider: str, seed: int, top: int) -> list[str]:
    """The top functions by cumulative time of one val episode run in this process."""
    from localnav_ros.harness.evaluation import episode_jobs, run_job
    from localnav_ros.harness.runner import RunConfig, decider_overrides
    from localnav_ros.harness.scenarios import episode_tasks

    job = episode_jobs(episode_tasks("val", 1, seed), RunConfig(decider=decider_overrides(decider), seed=seed))[0]
    profiler = cProfile.Profile()
    profiler.runcall(run_job, job)
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("cumulative").print_stats(top)
    return [line for line in text.getvalue().splitlines() if line.strip()]


def prompt_figures(row: dict) -> list[str]:
    """The real-prompt figures of the embedded decider, for the BENCH line: per section order, prompt
    tokens and those evaluated a decision with reuse, and the prompt time reuse saves; generation
    against the bandwidth limit; two threads against one (the paper's order's sweep)."""
    figures = []
    for order, rows in row["settings"].items():
        reuse, full = rows[0], rows[1]  # (1 thread, 512, reuse) and (1 thread, 512, no reuse)
        figures += [
            f"{order}_prompt_tokens={reuse['prompt_tokens_per_decision']:.0f}",
            f"{order}_evaluated_tokens={reuse['evaluated_prompt_tokens_per_decision']:.0f}",
            f"{order}_reuse_cut_pct={100 * (1 - reuse['prompt_seconds_per_decision'] / full['prompt_seconds_per_decision']):.0f}",
        ]
    one, two = row["settings"]["paper"][0], row["settings"]["paper"][3]  # 1 and all cores, n_batch 512, reuse
    same = all(r["same_answers_as_first"] for rows in row["settings"].values() for r in rows)
    return figures + [
        f"generated_tokens_per_s={one['generated_tokens_per_s']:.0f}",
        f"generation_limit_tokens_per_s={row['generation_limit_tokens_per_s']:.0f}",
        f"all_cores_prompt_x={two['prompt_tokens_per_s'] / one['prompt_tokens_per_s']:.2f}",
        f"all_cores_generation_x={two['generated_tokens_per_s'] / one['generated_tokens_per_s']:.2f}",
        f"sweep_same_answers={int(same)}",
    ]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10, help="val episodes per teacher measurement")
    parser.add_argument("--embedded-episodes", type=int, default=4, help="val episodes per embedded-model measurement")
    parser.add_argument("--seed", type=int, default=4242)
    parser.add_argument("--baseline", metavar="REV", help="also measure this git revision's eval on the same core")
    parser.add_argument("--params", type=Path, action="append", default=[], metavar="FILE",
                        help="a parameter file for this checkout's episodes, not the baseline's (e.g. "
                             "config/no_target_check.yaml against a revision from before the target checks)")
    parser.add_argument("--deciders", nargs="+", choices=DECIDERS, default=list(DECIDERS))
    parser.add_argument("--top", type=int, default=25, help="profile lines per decider")
    parser.add_argument("--quick", action="store_true", help="2 episodes, teacher only, no profile")
    parser.add_argument("--results", type=Path, default=Path("out/bench_eval.json"))
    args = parser.parse_args()
    if args.quick:
        args.episodes, args.deciders, args.top = 3, ["teacher"], 0
    one_core = {sorted(os.sched_getaffinity(0))[0]}
    results: dict = {"revision": git_revision(), "cores": cores(), "seed": args.seed, "split": "val",
                     "baseline": args.baseline, "params": [str(path) for path in args.params], "deciders": {}}
    ours = [arg for path in args.params for arg in ("--params", str(path))]
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        baseline_root = None
        if args.baseline:
            baseline_root = tmp_path / "baseline"
            subprocess.run(["git", "-C", str(PROJECT_ROOT), "worktree", "add", "--detach", str(baseline_root),
                            args.baseline], check=True, capture_output=True)
        try:
            for decider in args.deciders:
                n = args.episodes if decider == "teacher" else args.embedded_episodes
                row: dict = {"episodes": n}
                out = tmp_path / decider
                row["seconds_one_core"] = timed(
                    eval_command(PROJECT_ROOT, decider, n, args.seed, out / "one", 1) + ours, PROJECT_ROOT, one_core)
                row["seconds_all_cores"] = timed(
                    eval_command(PROJECT_ROOT, decider, n, args.seed, out / "all", cores()) + ours, PROJECT_ROOT, None)
                episodes = episodes_of(out / "one")
                row["worker_differences"] = differences(episodes, episodes_of(out / "all"))
                row["episodes_per_core_hour"] = 3600 * len(episodes) / row["seconds_one_core"]
                row["worker_speedup"] = row["seconds_one_core"] / row["seconds_all_cores"]
                row["success_rate"] = sum(e["success"] for e in episodes) / len(episodes)
                if baseline_root is not None:
                    row["baseline_seconds_one_core"] = timed(
                        eval_command(baseline_root, decider, n, args.seed, out / "baseline", None), baseline_root, one_core)
                    row["baseline_episodes_per_core_hour"] = 3600 * len(episodes) / row["baseline_seconds_one_core"]
                    row["speedup_vs_baseline"] = row["baseline_seconds_one_core"] / row["seconds_one_core"]
                    baseline = episodes_of(out / "baseline")
                    row["baseline_differences"] = differences(episodes, baseline)
                    speedup, same = same_outcome_speedup(episodes, baseline)
                    row["speedup_on_same_outcomes"], row["same_outcome_episodes"] = speedup, same
                if decider == "llama_cpp":
                    prompt_tokens = sum(e["queries"] * (e["tokens_per_query"] - e["generated_tokens_per_query"])
                                        for e in episodes)
                    generated = sum(e["queries"] * e["generated_tokens_per_query"] for e in episodes)
                    row["prompt_tokens_per_s"] = prompt_tokens / max(sum(e["prompt_seconds"] for e in episodes), 1e-9)
                    row["generated_tokens_per_s"] = generated / max(sum(e["generation_seconds"] for e in episodes), 1e-9)
                    bandwidth = memory_bandwidth_gb_s(256 * 2**20, 5)
                    row["generation_limit_tokens_per_s"] = bandwidth * 1e9 / default_model_path().stat().st_size
                    row["memory_bandwidth_gb_s"] = bandwidth
                    row["settings"] = {}
                    for order in ("paper", "cache_friendly"):
                        recorded = tmp_path / f"recorded-{order}"
                        params = [] if order == "paper" else ["--params", str(CONFIG_DIR / "prompt_cache_friendly.yaml")]
                        subprocess.run([*eval_command(PROJECT_ROOT, decider, 1, args.seed, recorded, 1), "--record",
                                        *params], check=True, capture_output=True)
                        bag = next((recorded / "outputs").glob("*.mcap"))
                        sweep = [(1, 512, True), (1, 512, False)]
                        if order == "paper":
                            sweep += [(1, 64, True), (cores(), 512, True), (cores(), 64, True)]
                        row["settings"][order] = decider_sweep(bag, sweep)
                if args.top:
                    row["profile"] = profile(decider, args.seed, args.top)
                results["deciders"][decider] = row
                print(json.dumps({k: v for k, v in row.items() if k != "profile"}, indent=1), flush=True)
        finally:
            if baseline_root is not None:
                subprocess.run(["git", "-C", str(PROJECT_ROOT), "worktree", "remove", "--force", str(baseline_root)],
                               check=False, capture_output=True)
    args.results.parent.mkdir(parents=True, exist_ok=True)
    args.results.write_text(json.dumps(results, indent=1) + "\n")
    figures = []
    for decider, row in results["deciders"].items():
        figures.append(f"{decider}_episodes_per_core_hour={row['episodes_per_core_hour']:.0f}")
        figures.append(f"{decider}_worker_speedup={row['worker_speedup']:.2f}")
        if "speedup_vs_baseline" in row:
            figures.append(f"{decider}_speedup_vs_baseline={row['speedup_vs_baseline']:.2f}")
            figures.append(f"{decider}_speedup_on_same_outcomes={row['speedup_on_same_outcomes']:.2f}")
            figures.append(f"{decider}_same_outcome_episodes={row['same_outcome_episodes']}")
        if "settings" in row:
            figures += prompt_figures(row)
    print(f"wrote {args.results}")
    print("BENCH eval " + " ".join(figures))
    identical = not any(row["worker_differences"] or row.get("baseline_differences")
                        for row in results["deciders"].values())
    return 0 if identical else 1


if __name__ == "__main__":
    sys.exit(main())
