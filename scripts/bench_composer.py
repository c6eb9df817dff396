"""Benchmark the prompt composer: prompt tokens by the embedded model's tokenizer, compose time.

Three typical states (small: 2 rooms / 12 objects, text only; medium: 6 rooms / 60 objects with
a camera frame; large: 15 rooms / 300 objects with a camera frame and a 6-view look-around),
each in the three styles, budget counted with SmolLM2-135M's own tokenizer. Prints the token
counts, the caveman/no-CoT ratios to normal, how far the cheap estimate is from the tokenizer,
and the compose time split into text, marks and panorama.

Usage: python scripts/bench_composer.py [--quick] [--budget TOKENS]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from dataclasses import dataclass

import cv2
import numpy as np

from localnav_ros.geometry import R_BODY_OPTICAL, make_transform
from localnav_ros.navigator.history import HistoryEntry, Outcome
from localnav_ros.prompting import (
    CameraFrame,
    Composer,
    ComposerConfig,
    LlamaTokenCounter,
    MarksConfig,
    PanoramaConfig,
    PromptStyle,
    TextConfig,
    estimate_tokens,
    set_of_marks,
    smollm2_gguf_path,
    stitch_panorama,
)
from localnav_ros.scene_graph.types import ObjectNode, RoomNode, SceneGraph

LABELS = ("chair", "table", "sofa", "bed", "tv_monitor", "plant", "lamp", "cabinet", "sink", "toilet",
          "refrigerator", "shelving", "cushion", "picture", "counter", "stool", "towel", "chest_of_drawers")
K = np.array([[320.0, 0.0, 319.5], [0.0, 320.0, 179.5], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class State:
    """One typical decision state."""

    name: str
    rooms: int
    objects: int
    history: int
    camera: bool
    panorama_views: int


STATES = (State("small", 2, 12, 2, False, 0), State("medium", 6, 60, 6, True, 0), State("large", 15, 300, 8, True, 6))


def make_graph(state: State, seed: int) -> SceneGraph:
    """Rooms on a 5 m grid, objects scattered in them, the agent in the first room."""
    rng = np.random.default_rng(seed)
    rooms = {r: RoomNode(id=r, position_m=(5.0 * (r % 4), 5.0 * (r // 4), 0.0)) for r in range(state.rooms)}
    objects = {}
    for i in range(state.objects):
        room = int(rng.integers(state.rooms))
        cx, cy, _ = rooms[room].position_m
        centre = (cx + rng.uniform(-2, 2), cy + rng.uniform(-2, 2), rng.uniform(0.2, 1.8))
        half = rng.uniform(0.1, 0.6)
        objects[i] = ObjectNode(id=i, label=str(rng.choice(LABELS)), position_m=centre,
                                bbox_min_m=tuple(c - half for c in centre), bbox_max_m=tuple(c + half for c in centre),
                                room_id=room if rng.uniform() > 0.1 else None)
    return SceneGraph(objects=objects, rooms=rooms, agent_position_m=(0.3, 0.2, 0.0), current_room_id=0)


def make_frame(yaw_rad: float, seed: int, stamp_ns: int = 0) -> CameraFrame:
    """A textured 640x360 frame with a depth image, camera at the first room's centre."""
    rng = np.random.default_rng(seed)
    rgb = cv2.GaussianBlur(rng.integers(0, 255, (360, 640, 3), dtype=np.uint8), (15, 15), 5)
    depth = rng.uniform(1.0, 6.0, (360, 640)).astype(np.float32)
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ R_BODY_OPTICAL
    return CameraFrame(rgb=rgb, K=K, T_map_optical=make_transform(R, (0.3, 0.2, 1.0)), depth_m=depth, stamp_ns=stamp_ns)


def history(n: int) -> list[HistoryEntry]:
    kinds = [HistoryEntry("explore", "R(1)", Outcome.REACHED), HistoryEntry("navigate", "4", Outcome.FAILED, "unreachable"),
             HistoryEntry("find_new_rooms", "", Outcome.NEW_ROOM)]
    return [kinds[i % 3] for i in range(n)]


def median_ms(fn, reps: int) -> float:  # noqa: ANN001 - a no-argument callable
    times = []
    for _ in range(reps):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1000.0 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: few repetitions")
    parser.add_argument("--budget", type=int, default=TextConfig().token_budget, help="token budget (SmolLM2 tokens)")
    args = parser.parse_args()
    reps = 3 if args.quick else 20
    smollm2 = LlamaTokenCounter(smollm2_gguf_path())
    print(f"tokenizer: {smollm2.model_path.name}; budget {args.budget} tokens; {reps} repetitions")
    results: dict[str, float] = {}
    for state in STATES:
        graph = make_graph(state, seed=7)
        frame = make_frame(0.0, seed=1) if state.camera else None
        pano = [make_frame(-2 * math.pi * k / 12, seed=10 + k, stamp_ns=k) for k in range(12 if state.panorama_views else 0)]
        tokens = {}
        for style in PromptStyle:
            config = ComposerConfig(text=TextConfig(style=style, token_budget=args.budget))
            prompt = Composer(config, smollm2).compose(graph, "a sofa", history(state.history), frame, pano)
            tokens[style] = prompt.token_count
            estimate = estimate_tokens(prompt.text)
            print(f"{state.name:6s} {style.value:7s} tokens={prompt.token_count:5d} estimate={estimate:5d} "
                  f"(x{estimate / prompt.token_count:.3f}) listed={len(prompt.valid_object_ids):3d} "
                  f"omitted={prompt.omitted_objects:3d} marks={len(prompt.marks):3d} panorama_marks={len(prompt.panorama_marks)}")
            if style is PromptStyle.NORMAL:
                results[f"{state.name}_tokens"] = prompt.token_count
                results[f"{state.name}_omitted"] = prompt.omitted_objects
                results[f"{state.name}_estimate_ratio"] = round(estimate / prompt.token_count, 3)
        results[f"{state.name}_caveman_ratio"] = round(tokens[PromptStyle.CAVEMAN] / tokens[PromptStyle.NORMAL], 3)
        results[f"{state.name}_no_cot_ratio"] = round(tokens[PromptStyle.NO_COT] / tokens[PromptStyle.NORMAL], 3)
        # Steady state, as in the node: one composer, fed the same graph again (stable-id matching runs).
        config = ComposerConfig(text=TextConfig(token_budget=args.budget))
        exact, cheap = Composer(config, smollm2), Composer(config)
        exact_ms = median_ms(lambda: exact.compose(graph, "a sofa", history(state.history), frame, pano), reps)
        estimate_ms = median_ms(lambda: cheap.compose(graph, "a sofa", history(state.history), frame, pano), reps)
        marks_ms = median_ms(lambda: set_of_marks(graph, frame, 640, 360, MarksConfig()), reps) if frame else 0.0
        pano_ms = median_ms(lambda: stitch_panorama(graph, pano, PanoramaConfig(), MarksConfig()), reps) if pano else 0.0
        print(f"{state.name:6s} compose: {exact_ms:.2f} ms with the SmolLM2 tokenizer, {estimate_ms:.2f} ms with the "
              f"estimate (x{exact_ms / estimate_ms:.2f}); marks {marks_ms:.2f} ms, panorama {pano_ms:.2f} ms")
        results[f"{state.name}_compose_ms"] = round(exact_ms, 2)
        results[f"{state.name}_compose_estimate_ms"] = round(estimate_ms, 2)
    print("BENCH composer " + " ".join(f"{k}={v}" for k, v in results.items()))


if __name__ == "__main__":
    main()
