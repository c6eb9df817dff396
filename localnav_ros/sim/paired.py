"""Paired comparison of two evaluations on the same episodes: the difference and its uncertainty.

Two rows of the ablation differ by far less than the spread between episodes (one home is easy,
the next is not), so comparing their means alone needs many more episodes than comparing them
episode by episode. `paired_difference` pairs the episodes by id and gives the mean difference
with a percentile bootstrap interval over episodes (seeded, so it reproduces), and for a yes/no
field (success, false_stop: booleans in summary.json) the discordant pairs and the exact two-sided McNemar p-value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from localnav_ros.sim.errors import SimError

__all__ = ["PairedDifference", "paired_difference"]


@dataclass(frozen=True)
class PairedDifference:
    """B minus A on the episodes both ran.

    Attributes:
        field: the per-episode field compared (a summary.json episode key).
        episodes: episodes paired.
        mean_a: A's mean of the field.
        mean_b: B's mean.
        difference: mean of B - A.
        low: lower end of the bootstrap interval of the difference.
        high: upper end.
        confidence: the interval's level (0.95).
        only_a: episodes where the yes/no field held for A only (None for a numeric field).
        only_b: episodes where it held for B only.
        mcnemar_p: exact two-sided McNemar p-value of only_a against only_b (None for numeric).
    """

    field: str
    episodes: int
    mean_a: float
    mean_b: float
    difference: float
    low: float
    high: float
    confidence: float
    only_a: int | None = None
    only_b: int | None = None
    mcnemar_p: float | None = None


def _mcnemar_p(only_a: int, only_b: int) -> float:
    """Exact two-sided binomial test of the discordant pairs (1.0 when there are none)."""
    n = only_a + only_b
    if n == 0:
        return 1.0
    k = min(only_a, only_b)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2**n
    return min(1.0, 2 * tail)


def paired_difference(
    a: Sequence[Mapping], b: Sequence[Mapping], field: str, *, resamples: int = 10_000,
    confidence: float = 0.95, seed: int = 0,
) -> PairedDifference:
    """The difference B - A of field over the episodes (summary.json entries) both hold, by episode_id;
    as in the aggregate, episodes that started inside the success zone are left out.

    Raises:
        SimError: when no episode is in both, or an episode lacks the field.
    """
    by_id = {e["episode_id"]: e for e in a if not e.get("started_at_goal")}
    pairs = [(by_id[e["episode_id"]], e) for e in b if e["episode_id"] in by_id and not e.get("started_at_goal")]
    if not pairs:
        raise SimError("the two evaluations share no episode; run them with the same --split, --seed and --episodes")
    try:
        values_a = np.array([float(x[field]) for x, _ in pairs])
        values_b = np.array([float(y[field]) for _, y in pairs])
    except KeyError as missing:
        raise SimError(f"an episode has no field {missing}; compare a field both summaries hold") from None
    diffs = values_b - values_a
    rng = np.random.default_rng(seed)
    means = diffs[rng.integers(0, len(diffs), size=(resamples, len(diffs)))].mean(axis=1)
    tail = (1 - confidence) / 2 * 100
    low, high = np.percentile(means, [tail, 100 - tail])
    binary = all(isinstance(x[field], bool) and isinstance(y[field], bool) for x, y in pairs)
    only_a = int(((values_a == 1) & (values_b == 0)).sum()) if binary else None
    only_b = int(((values_a == 0) & (values_b == 1)).sum()) if binary else None
    return PairedDifference(
        field=field, episodes=len(pairs), mean_a=float(values_a.mean()), mean_b=float(values_b.mean()),
        difference=float(diffs.mean()), low=float(low), high=float(high), confidence=confidence,
        only_a=only_a, only_b=only_b, mcnemar_p=_mcnemar_p(only_a, only_b) if binary else None,
    )
