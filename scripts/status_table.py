"""Write the README's Status table from docs/bench_results.json, so the table cannot drift from the code.

    .venv/bin/python scripts/status_table.py          # rewrite the table in README.md
    .venv/bin/python scripts/status_table.py --check  # exit 1 when README.md's table is not the file's

Each row is a set of phrases over the figures of named benchmarks (scripts/bench_all.py's
entries); a phrase whose benchmark or figure is missing from the results file is left out, and a
row with none left says so. The last column is the command of each entry used, marked when it
was a quick variant, with the commit and machine it ran on.
"""

from __future__ import annotations

import argparse
import json
import string
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "bench_results.json"
README = ROOT / "README.md"
BEGIN = "<!-- status table: scripts/status_table.py writes it from docs/bench_results.json -->"
END = "<!-- end of status table -->"


@dataclass(frozen=True)
class Row:
    """One Status row: phrases over `{benchmark[figure]}` fields, joined by '; '."""

    part: str
    phrases: tuple[str, ...]


ROWS = (
    Row("renderer", ("{render[fps]} frames/s at 640x360 RGB-D + labels, {render[fps_with_noise]} with the ZED2i's "
                     "depth errors (target 20)",)),
    Row("scene-graph builder (ground-truth labels and poses)", (
        "{scene_graph[integration_fps]} fps integration, median frame (target 30; open3d's TSDF of the same "
        "{scene_graph[frames]} frames {scene_graph[tsdf_baseline_fps]} fps, median frame)",
        "{scene_graph[update_hz]} graph updates/s (target 5), {scene_graph[rss_mb]} MB peak",
        "object recall {scene_graph[recall]}, precision {scene_graph[precision]} from the renderer's labels and "
        "poses: the builder alone, not the segmenter or odometry drift; Hydra does not run here, so no ratio to it",
    )),
    Row("bag replay", (
        "the shipped compressed bags through image_republisher: {replay[compressed_fps]} RGB-D frames/s decoded, "
        "{replay[compressed_x_zed]}x the ZED's 15 Hz",
        "a raw 640x360 RGB-D bag: {replay[replay_x_realtime]}x real time ({replay[replay_mb_s]} MB/s)",
    )),
    Row("decider", ("{decider[parsed_pct]}% of {decider[prompts]} answers parse with the grammar",)),
    Row("decider on real prompts", (
        "embedded model, one val episode's prompts decided again in order: prefix reuse evaluates "
        "{eval[paper_evaluated_tokens]} of {eval[paper_prompt_tokens]} prompt tokens a decision and cuts prompt time "
        "{eval[paper_reuse_cut_pct]}% in the paper's section order, {eval[cache_friendly_evaluated_tokens]} of "
        "{eval[cache_friendly_prompt_tokens]} and {eval[cache_friendly_reuse_cut_pct]}% in the cache-friendly order",
        "{eval[generated_tokens_per_s]} generated tokens/s on one thread against the "
        "{eval[generation_limit_tokens_per_s]} tokens/s memory-bandwidth limit",
        "all cores against one: prompt {eval[all_cores_prompt_x]}x, generation {eval[all_cores_generation_x]}x "
        "(same answers: {eval[sweep_same_answers]})",
    )),
    Row("closed-loop evaluation", (
        "teacher: {eval[teacher_episodes_per_core_hour]} val episodes per core-hour, all cores "
        "{eval[teacher_worker_speedup]}x less wall time than one",
        "embedded model: {eval[llama_cpp_episodes_per_core_hour]} per core-hour, all cores "
        "{eval[llama_cpp_worker_speedup]}x",
    )),
    Row("SRU planner", (
        "{planner[episodes]} PointGoal episodes in unseen homes: success {planner[sr]}, SPL {planner[spl]}, "
        "{planner[collision_pct]}% of steps in collision (targets 0.90, 2%; expert {planner[expert_sr]}, "
        "{planner[expert_collision_pct]}%)",
        "with the ZED2i's depth errors: success {planner_noise[sr]}, {planner_noise[collision_pct]}% in collision",
        "{planner[step_ms]} ms a step of the 200 ms period",
        "the weights were chosen on {planner_val[episodes]} validation episodes (success {planner_val[sr]}, "
        "{planner_val[collision_pct]}% in collision), in other homes than these",
    )),
    Row("scripted teacher", (
        "{teacher[episodes]} held-out episodes ({teacher[started_at_goal]} more started at the goal and are left out): "
        "SR {teacher[success]}, SPL {teacher[spl]}, {teacher[queries]} queries an episode (target 0.8)",
        "target checks (on done() and on arrival): {teacher[checks]} questions an episode, done() away from the "
        "goal in {teacher[false_stop]} of the episodes",
    )),
    Row("embedded SmolLM2 + shipped SFT and check adapters", (
        "{embedded[episodes]} held-out episodes ({embedded[started_at_goal]} more started at the goal): "
        "SR {embedded[success]}, SPL {embedded[spl]}, {embedded[queries]} "
        "queries and {embedded[repeats]} repeats an episode, {embedded[generated_tokens_per_query]} generated tokens "
        "a decision; the SFT adapter, the check adapter and the check on arrival were chosen on val episodes "
        "(these homes are those of the SFT adapter's first choice; unseen homes below the table)",
        "target checks (on done() and on arrival): {embedded[checks]} questions an episode, done() away from the "
        "goal in {embedded[false_stop]} of the episodes (target 0.10)",
    )),
    Row("soak replay", (
        "{soak[recorded_min]} recorded minutes looped: memory {soak[rss_first_mb]} MB on the first loop, "
        "{soak[rss_last_mb]} MB on the last; per-frame time last/first loop {soak[frame_ms_ratio]}, "
        "{soak[callback_errors]} callback errors",
    )),
    Row("LoRA SFT", ("{sft[tok_s]} tokens/s on {sft[threads]} thread(s)",)),
    Row("GRPO group", ("one group's shared prompt {grpo[speedup]}x faster than the prompt repeated",)),
    Row("quantized SFT student", (
        "generation against F16 ({quant[reference_gen_tok_s]} tokens/s, {quant[threads]} thread): "
        "{quant[model_1]} {quant[gen_ratio_1]}x, {quant[model_2]} {quant[gen_ratio_2]}x",
        "on {quant_threads2[threads]} threads ({quant_threads2[reference_gen_tok_s]} tokens/s): "
        "{quant_threads2[model_1]} {quant_threads2[gen_ratio_1]}x, {quant_threads2[model_2]} "
        "{quant_threads2[gen_ratio_2]}x",
    )),
    Row("DDS transport", (
        "640x360 RGB-D frames between two processes: {dds[dds_latency_ms]} ms latency, {dds[dds_fps_w1]} frames/s "
        "(in-process {dds[inprocess_latency_ms]} ms)",
    )),
)


def fields(phrase: str) -> list[tuple[str, str]]:
    """The (benchmark, figure) pairs a phrase refers to."""
    pairs = []
    for _, field, _, _ in string.Formatter().parse(phrase):
        if field:
            benchmark, figure = field.rstrip("]").split("[")
            pairs.append((benchmark, figure))
    return pairs


def figure_maps(results: dict[str, dict]) -> dict[str, dict]:
    return {name: entry["figures"] for name, entry in results.items() if entry.get("exit") == 0}


def reproduce(entry: dict) -> str:
    machine = entry["machine"]
    variant = " (quick variant)" if entry["variant"] == "quick" else ""
    return (f"`{entry['command']}`{variant}, {entry['commit'][:10]}, {machine['cpu']} {machine['cores']} cores, "
            f"{entry['date']}")


def render_row(row: Row, results: dict[str, dict]) -> str:
    figures = figure_maps(results)
    kept = [p for p in row.phrases if all(b in figures and f in figures[b] for b, f in fields(p))]
    used = sorted({b for p in kept for b, _ in fields(p)})
    text = "; ".join(p.format(**figures) for p in kept) or "not in docs/bench_results.json"
    commands = "<br>".join(reproduce(results[b]) for b in used) or "`scripts/bench_all.py`"
    return f"| {row.part} | {text} | {commands} |"


def render(results: dict[str, dict]) -> str:
    """The table, between its markers."""
    lines = [BEGIN, "| part | figure | reproduce with (commit, machine, date) |", "|---|---|---|"]
    lines += [render_row(row, results) for row in ROWS]
    return "\n".join(lines + [END])


def replaced(readme: str, table: str) -> str:
    """readme with the text between the markers (markers included) replaced by table."""
    start, end = readme.find(BEGIN), readme.find(END)
    if start < 0 or end < start:
        raise SystemExit(f"{README.name} has no status-table markers ({BEGIN!r} ... {END!r})")
    return readme[:start] + table + readme[end + len(END):]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="only check that README.md holds the file's table")
    parser.add_argument("--results", type=Path, default=RESULTS)
    args = parser.parse_args()
    readme = README.read_text()
    updated = replaced(readme, render(json.loads(args.results.read_text())))
    if args.check:
        if updated != readme:
            print(f"README.md's Status table is not {args.results}'s: run scripts/status_table.py", file=sys.stderr)
            return 1
        return 0
    README.write_text(updated)
    return 0


if __name__ == "__main__":
    sys.exit(main())
