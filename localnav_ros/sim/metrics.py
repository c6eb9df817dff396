"""ObjectNav metrics per episode and aggregated: SR, SPL, queries, repeats, tokens, latency, path, collisions.

Queries, tokens and latency are the paper's: those of the action decisions. A target check
before done() is a VLM call too; the episode counts them in `checks` (its time is in runtime_s).
`false_stop` marks an episode the navigator ended with done() away from any goal object (its
mean is the share of such stops, the failure a target check is there to prevent).

SPL follows Anderson et al. 2018, "On Evaluation of Embodied Navigation Agents": for an episode
with success S, shortest-path length l and the agent's path length p, SPL = S * l / max(p, l);
the aggregate is the mean over episodes. An episode that starts inside the success zone (a leg of
a sequential task that begins where the previous goal was found, next to the next one) proves
nothing: as Habitat leaves such episodes out of its datasets, the aggregate leaves them out and
counts them apart (`started_at_goal`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from localnav_ros.sim.errors import SimError

AT_GOAL_M = 0.1
"""A start this close (geodesic) to the nearest success view point lies inside the success zone."""

AGGREGATED = (
    "success", "spl", "queries", "repeats", "tokens_per_query", "generated_tokens_per_query", "decision_seconds",
    "path_length_m", "collisions", "runtime_s", "checks", "false_stop",
)


def spl(success: bool, shortest_m: float, path_m: float) -> float:
    """Success weighted by path length: S * l / max(p, l) (0 on failure)."""
    if shortest_m < 0 or path_m < 0 or not np.isfinite(shortest_m) or not np.isfinite(path_m):
        raise SimError(f"SPL needs finite non-negative lengths, got shortest {shortest_m} m and path {path_m} m")
    if not success:
        return 0.0
    if max(path_m, shortest_m) == 0.0:
        return 1.0
    return shortest_m / max(path_m, shortest_m)


def count_repeats(navigated_object_ids: Sequence[int]) -> int:
    """Navigations to an object that was already navigated to earlier in the episode."""
    seen: set[int] = set()
    repeats = 0
    for oid in navigated_object_ids:
        repeats += oid in seen
        seen.add(oid)
    return repeats


def polyline_length_m(points_m: Sequence[Sequence[float]]) -> float:
    """Length of a trajectory of 2D or 3D points in metres."""
    p = np.asarray(points_m, dtype=float)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


@dataclass(frozen=True)
class EpisodeMetrics:
    """One episode's outcome in the summary.json layout (goal first, then the aggregated fields)."""

    episode_id: str
    goal: str
    success: bool
    spl: float
    queries: int
    repeats: int
    tokens_per_query: float
    generated_tokens_per_query: float
    decision_seconds: float
    path_length_m: float
    collisions: int
    geodesic_m: float
    prompt_seconds: float
    generation_seconds: float
    runtime_s: float
    started_at_goal: bool = False
    checks: int = 0
    false_stop: bool = False

    def to_dict(self) -> dict:
        """A JSON-ready dict."""
        return asdict(self)


def episode_metrics(
    episode_id: str,
    goal: str,
    success: bool,
    geodesic_m: float,
    path_length_m: float,
    *,
    query_prompt_tokens: Sequence[int] = (),
    query_generated_tokens: Sequence[int] = (),
    query_prompt_seconds: Sequence[float] = (),
    query_generation_seconds: Sequence[float] = (),
    navigated_object_ids: Sequence[int] = (),
    collisions: int = 0,
    runtime_s: float = 0.0,
    checks: int = 0,
    false_stop: bool = False,
) -> EpisodeMetrics:
    """Metrics of one episode from its raw record: one entry of the prompt and generated token
    counts and of query_prompt_seconds and query_generation_seconds per VLM query, the objects
    navigate() was called on, in order, and the episode's wall-clock runtime (the paper's runtime
    per episode and the prompt / generation shares of it).

    tokens_per_query counts prompt and answer; generated_tokens_per_query only the answer, the
    part E-RLVR's brevity reward shortens (the prompt is the composer's and the same for every model).
    """
    n = len(query_generated_tokens)
    lengths = (len(query_prompt_tokens), len(query_prompt_seconds), len(query_generation_seconds))
    if lengths != (n, n, n):
        raise SimError(
            f"{n} generated token counts but {lengths[0]} prompt token counts, {lengths[1]} prompt and "
            f"{lengths[2]} generation times; give one of each per query",
        )
    seconds = np.add(query_prompt_seconds, query_generation_seconds)
    return EpisodeMetrics(
        episode_id=episode_id,
        goal=goal,
        success=bool(success),
        spl=spl(success, geodesic_m, path_length_m),
        queries=n,
        repeats=count_repeats(navigated_object_ids),
        tokens_per_query=float(np.mean(np.add(query_prompt_tokens, query_generated_tokens))) if n else 0.0,
        generated_tokens_per_query=float(np.mean(query_generated_tokens)) if n else 0.0,
        decision_seconds=float(np.mean(seconds)) if n else 0.0,
        path_length_m=float(path_length_m),
        collisions=int(collisions),
        geodesic_m=float(geodesic_m),
        prompt_seconds=float(np.sum(query_prompt_seconds)),
        generation_seconds=float(np.sum(query_generation_seconds)),
        runtime_s=float(runtime_s),
        started_at_goal=bool(geodesic_m < AT_GOAL_M),
        checks=int(checks),
        false_stop=bool(false_stop),
    )


def aggregate(results: Sequence[EpisodeMetrics]) -> dict[str, float]:
    """Means of the aggregated fields over the episodes that did not start at the goal (success as
    the success rate), their count, and the count of those left out."""
    if not results:
        raise SimError("no episode results to aggregate; run at least one episode")
    scored = [r for r in results if not r.started_at_goal]
    if not scored:
        raise SimError(f"all {len(results)} episodes started inside the success zone; there is nothing to score")
    out = {k: float(np.mean([float(getattr(r, k)) for r in scored])) for k in AGGREGATED}
    out["episodes"] = float(len(scored))
    out["started_at_goal"] = float(len(results) - len(scored))
    return out


def summary(results: Sequence[EpisodeMetrics]) -> dict:
    """The summary.json content: one entry per episode and an 'aggregate' entry with the means."""
    return {"episodes": [r.to_dict() for r in results], "aggregate": aggregate(results)}
