"""Benchmark the llama.cpp decider: parse rate, prefix reuse, generation speed vs bandwidth.

Three figures from one run on one machine:
1. Parse rate: varied prompts (goals, room and object ids, histories) decided with the grammar
   on; the share that parses into an allowed action (target 100%).
2. Prefix reuse: episodes whose prompts grow as a composer's do (fixed instructions and goal,
   then a scene graph that gains rooms and objects, then the history); prompt-evaluation time
   of each episode's second and later decisions with the KV prefix kept vs dropped (target a
   cut of at least 60%).
3. Generation speed against the memory-bandwidth limit: decoding one token streams every
   weight once, so tokens/s <= bandwidth / model bytes; bandwidth is measured here with a
   numpy copy of a large array (read + write bytes over time).
Prompt and generation seconds per decision are llama.cpp's own perf counters.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import time
from pathlib import Path

import numpy as np

from localnav_ros.decider import DecisionInput, LlamaCppConfig, ResponseFormat, SamplingConfig
from localnav_ros.decider.llama_cpp_backend import LlamaCppBackend
from localnav_ros.decider.llama_loading import default_model_path

GOALS = ["a sofa", "a bed", "a toilet", "a tv monitor", "a chair", "a plant", "a fridge",
         "a chair with a person sitting on it", "a bathtub", "a sink", "a dining table", "a lamp"]
ROOM_NAMES = ["kitchen", "living room", "bedroom", "bathroom", "hallway", "office", "dining room"]
OBJECT_NAMES = ["sofa", "chair", "table", "bed", "toilet", "sink", "fridge", "oven", "lamp",
                "plant", "tv monitor", "cabinet", "shelf", "bathtub", "mirror", "door", "stairs"]
INSTRUCTIONS = (
    "You are a quadruped robot searching a home for an object described by the user. You see "
    "a 3D scene graph of rooms (R) and objects (O), a camera frame with object ids drawn on it, "
    "and the history of your previous actions. Choose exactly ONE action:\n"
    "navigate(object_id): go to an object you can see in the scene graph.\n"
    "explore(room_id): go to a room and look around it.\n"
    "find_new_rooms(): go to the frontier of the known map to discover new rooms.\n"
    "done(): stop, when the goal object is reached.\n"
    "First summarise the history in <HISTORY></HISTORY>, then think in <REASONING></REASONING>, "
    "then answer in <ACTION></ACTION>.\n"
)


def memory_bandwidth_gb_s(array_bytes: int, repeats: int) -> float:
    """Copy bandwidth (bytes read plus written per second) of a large float64 array, best run."""
    source = np.ones(array_bytes // 8)
    target = np.empty_like(source)
    best_s = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        np.copyto(target, source)
        best_s = min(best_s, time.perf_counter() - start)
    return 2 * source.nbytes / best_s / 1e9


def scene_prompt(goal: str, rooms: dict[int, str], objects: dict[int, tuple[str, int]],
                 history: list[str]) -> str:
    """A composer-shaped prompt: stable parts first, growing parts after."""
    lines = [INSTRUCTIONS, f"Goal: find {goal}.", "Scene graph:"]
    for room_id, name in rooms.items():
        inside = [f"{label}_O({object_id})" for object_id, (label, room) in objects.items() if room == room_id]
        lines.append(f"R({room_id}) {name}: " + (", ".join(inside) or "no objects yet"))
    lines.append("History:")
    lines += history or ["(none)"]
    return "\n".join(lines)


def varied_prompts(count: int, rng: np.random.Generator) -> list[DecisionInput]:
    """Prompts with varied goals, id sets (including none) and histories."""
    prompts = []
    for index in range(count):
        room_ids = sorted(rng.choice(40, size=int(rng.integers(0, 6)), replace=False).tolist())
        rooms = {r: str(rng.choice(ROOM_NAMES)) for r in room_ids}
        objects = {}
        if rooms:
            for object_id in rng.choice(400, size=int(rng.integers(0, 14)), replace=False).tolist():
                objects[object_id] = (str(rng.choice(OBJECT_NAMES)), int(rng.choice(room_ids)))
        history = [f"{a}: {o}" for a, o in zip(
            rng.choice(["navigate(O(3))", "explore(R(1))", "find_new_rooms()"], size=int(rng.integers(0, 4))),
            rng.choice(["reached", "invalid id", "no new room"], size=4))]
        prompts.append(DecisionInput(
            text=scene_prompt(str(rng.choice(GOALS)), rooms, objects, history),
            valid_object_ids=frozenset(objects), valid_room_ids=frozenset(rooms),
            request_id=f"varied-{index}", seed=int(rng.integers(1, 2**31 - 1)),
        ))
    return prompts


def episode_prompts(decisions: int, rng: np.random.Generator, episode: int) -> list[DecisionInput]:
    """One episode: the graph gains a room and objects per decision, the history a line."""
    goal = str(rng.choice(GOALS))
    rooms: dict[int, str] = {}
    objects: dict[int, tuple[str, int]] = {}
    history: list[str] = []
    prompts = []
    for step in range(decisions):
        rooms[step + 1] = ROOM_NAMES[step % len(ROOM_NAMES)]
        for _ in range(4):
            objects[len(objects) + 1] = (str(rng.choice(OBJECT_NAMES)), step + 1)
        prompts.append(DecisionInput(
            text=scene_prompt(goal, rooms, objects, history),
            valid_object_ids=frozenset(objects), valid_room_ids=frozenset(rooms),
            request_id=f"ep{episode}-q{step}", seed=1000 * episode + step + 1,
        ))
        history.append(f"explore(R({step + 1})): reached, looked around")
    return prompts


def run_episodes(backend: LlamaCppBackend, episodes: list[list[DecisionInput]]) -> tuple[list[float], list[int]]:
    """Prompt seconds and evaluated tokens of every decision after the first of each episode."""
    seconds, evaluated = [], []
    for prompts in episodes:
        backend.reset()
        for index, inp in enumerate(prompts):
            result = backend.decide(inp)
            if index > 0:
                seconds.append(result.prompt_seconds)
                evaluated.append(result.prompt_tokens - result.cached_prompt_tokens)
    return seconds, evaluated


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: few prompts, one episode")
    parser.add_argument("--model", default="", help="GGUF (default: the embedded SmolLM2-135M)")
    parser.add_argument("--prompts", type=int, default=0, help="varied prompts (default 200, quick 6)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    rng = np.random.default_rng(args.seed)
    n_prompts = args.prompts or (6 if args.quick else 200)
    n_episodes, n_decisions = (1, 3) if args.quick else (3, 5)
    model_path = Path(args.model) if args.model else default_model_path()
    model_bytes = model_path.stat().st_size

    bandwidth_gb_s = memory_bandwidth_gb_s((128 if args.quick else 512) * 2**20, 5)
    limit_tok_s = bandwidth_gb_s * 1e9 / model_bytes
    print(f"memory bandwidth (numpy copy): {bandwidth_gb_s:.2f} GB/s; model {model_bytes / 1e6:.1f} MB "
          f"-> generation limit {limit_tok_s:.1f} tok/s", flush=True)

    llama = LlamaCppConfig(model_path=str(model_path), n_ctx=2048)
    cot = ResponseFormat(history_max_chars=40, reasoning_max_chars=80)
    backend = LlamaCppBackend(llama, SamplingConfig(), cot)
    results = []
    for inp in varied_prompts(n_prompts, rng):
        results.append(backend.decide(inp))
        if len(results) % 20 == 0:
            print(f"  {len(results)}/{n_prompts} decided, {sum(r.valid for r in results)} valid", flush=True)
    backend.close()
    valid = sum(r.valid for r in results)
    for r in results:
        if not r.valid:
            print(f"  INVALID: {r.invalid_reason} <- {r.raw_text[:120]!r}")
    prompt_s = [r.prompt_seconds for r in results]
    generation_s = [r.generation_seconds for r in results]
    generated = sum(r.generated_tokens for r in results)
    gen_tok_s = generated / max(sum(generation_s), 1e-9)
    prompt_tok_s = sum(r.prompt_tokens - r.cached_prompt_tokens for r in results) / max(sum(prompt_s), 1e-9)
    print(f"parse rate with grammar: {valid}/{len(results)} = {100 * valid / len(results):.1f}%")
    print(f"per decision: prompt {statistics.mean(prompt_s):.3f} s (median {statistics.median(prompt_s):.3f}), "
          f"generation {statistics.mean(generation_s):.3f} s (median {statistics.median(generation_s):.3f}), "
          f"{generated / len(results):.1f} tokens generated, "
          f"{statistics.mean(r.prompt_tokens for r in results):.0f} prompt tokens")
    print(f"prompt eval {prompt_tok_s:.1f} tok/s; generation {gen_tok_s:.1f} tok/s = "
          f"{100 * gen_tok_s / limit_tok_s:.1f}% of the bandwidth limit")

    episodes = [episode_prompts(n_decisions, rng, e) for e in range(n_episodes)]
    no_cot = ResponseFormat(chain_of_thought=False)
    timings = {}
    for reuse in (True, False):
        backend = LlamaCppBackend(LlamaCppConfig(model_path=str(model_path), n_ctx=2048, reuse_prefix=reuse),
                                  SamplingConfig(), no_cot)
        timings[reuse] = run_episodes(backend, episodes)
        backend.close()
    reuse_s, full_s = statistics.mean(timings[True][0]), statistics.mean(timings[False][0])
    cut_pct = 100 * (1 - reuse_s / full_s)
    print(f"prefix reuse, decisions 2+ of {n_episodes} episode(s) x {n_decisions}: prompt eval "
          f"{reuse_s:.3f} s ({statistics.mean(timings[True][1]):.0f} tokens evaluated) with reuse vs "
          f"{full_s:.3f} s ({statistics.mean(timings[False][1]):.0f} tokens) without: {cut_pct:.1f}% cut")
    print(
        f"BENCH decider prompts={len(results)} parsed_pct={100 * valid / len(results):.1f} "
        f"reuse_cut_pct={cut_pct:.1f} prompt_s_reuse={reuse_s:.3f} prompt_s_no_reuse={full_s:.3f} "
        f"prompt_s_per_decision={statistics.mean(prompt_s):.3f} "
        f"generation_s_per_decision={statistics.mean(generation_s):.3f} "
        f"gen_tok_s={gen_tok_s:.1f} bandwidth_gb_s={bandwidth_gb_s:.2f} "
        f"gen_limit_tok_s={limit_tok_s:.1f} gen_vs_limit_pct={100 * gen_tok_s / limit_tok_s:.1f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
