"""The E-RLVR reward of the LocalNav paper: done, navigation, exploration and brevity terms.

R = w_done * R_done + w_nav * R_nav + w_exp * R_exp + w_brevity * R_brevity, with
  R_done    +1 when the action ends the episode in success, -1 in failure, 0 while it runs;
  R_nav     (d_before - d_after) / d_before clipped to [-1, 1], only when the goal object was
            already in the scene graph before the action (progress toward a known goal);
  R_exp     when the goal was not yet in the graph: `found_bonus` if the action brings it in,
            else new scene-graph nodes / `exp_norm_nodes` clipped to [0, 1];
  R_brevity 1 for a response of at most `target_tokens`, falling linearly to -1 at
            `max_tokens` and staying there (the term that teaches the short answers); -1
            for an answer that does not parse into an allowed action, whatever its length.
            The deployed decider's grammar never lets such an answer out, and without this
            a short broken answer outscores a long valid one whose action gains little, so
            GRPO can teach the student to stop before its action (docs/journal.md).
The nav and exp terms are exclusive by design: a known goal is to be approached, an unknown
one searched for; rewarding new nodes while the goal is in view would pay for wandering.

`length_term: short_success` replaces R_brevity by a group-relative term (`group_rewards`): only
answers whose task reward (done, nav and exp weighted) is positive are paid for being short,
1 - sigmoid((tokens - mean) / std) over the group's positive answers (Arora & Zanette's
correct-only, per-prompt normalised length penalty); 0 for the others, -1 for an invalid answer.
With R_brevity the length of a failed answer counts as much as that of a good one, and a
10-30-token spread moves the reward by 0.02-0.07 against outcome spreads of 0.4
(config/training/README.md, session 24).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from localnav_ros.training.errors import TrainingError

__all__ = [
    "RewardComponents",
    "RewardConfig",
    "StepOutcome",
    "brevity_reward",
    "done_reward",
    "exploration_reward",
    "group_rewards",
    "navigation_reward",
    "score_outcome",
    "short_success_terms",
]

EPISODE_STATES = ("running", "success", "failure")
LENGTH_TERMS = ("brevity", "short_success")


@dataclass(frozen=True)
class RewardConfig:
    """Weights (paper: 2.0 / 1.0 / 1.0 / 0.25) and the normalisers of the terms.

    Attributes:
        w_done: Weight of R_done (paper 2.0).
        w_nav: Weight of R_nav (paper 1.0).
        w_exp: Weight of R_exp (paper 1.0).
        w_brevity: Weight of R_brevity (paper 0.25).
        target_tokens: Response length, in tokens, at or below which R_brevity is 1.
        max_tokens: Response length, in tokens, at or above which R_brevity is -1.
        exp_norm_nodes: New scene-graph nodes that count as a full exploration reward.
        found_bonus: R_exp when the goal object enters the graph.
        length_term: "brevity" (the paper's R_brevity, weighted by w_brevity) or "short_success"
            (the group-relative term of `group_rewards`, weighted by w_brevity too).
    """

    w_done: float = 2.0
    w_nav: float = 1.0
    w_exp: float = 1.0
    w_brevity: float = 0.25
    target_tokens: int = 32
    max_tokens: int = 256
    exp_norm_nodes: int = 20
    found_bonus: float = 1.0
    length_term: str = "brevity"

    def __post_init__(self) -> None:
        if self.length_term not in LENGTH_TERMS:
            raise TrainingError(f"length_term {self.length_term!r} not in {LENGTH_TERMS}")
        if not 0 <= self.target_tokens < self.max_tokens:
            raise TrainingError(
                f"brevity needs 0 <= target_tokens < max_tokens, got {self.target_tokens} and {self.max_tokens}"
            )
        if self.exp_norm_nodes <= 0:
            raise TrainingError(f"exp_norm_nodes must be positive, got {self.exp_norm_nodes}")


@dataclass(frozen=True)
class StepOutcome:
    """What one executed decision did to its (forked) environment.

    Attributes:
        episode_state: "running", "success" or "failure" after the action.
        goal_in_graph_before: The goal object was in the scene graph before the action.
        goal_in_graph_after: It is in the graph after the action.
        distance_before_m: Path distance to the goal before the action, in metres.
        distance_after_m: Path distance to the goal after the action, in metres.
        new_nodes: Scene-graph nodes (objects, rooms, places) the action added.
        response_tokens: Length of the model's response, in tokens.
        valid_answer: The response parsed into an allowed action (decider.parse_answer).
    """

    episode_state: str
    goal_in_graph_before: bool
    goal_in_graph_after: bool
    distance_before_m: float
    distance_after_m: float
    new_nodes: int
    response_tokens: int
    valid_answer: bool = True

    def __post_init__(self) -> None:
        if self.episode_state not in EPISODE_STATES:
            raise TrainingError(f"episode_state {self.episode_state!r} not in {EPISODE_STATES}")


@dataclass(frozen=True)
class RewardComponents:
    """The four terms of one decision and their weighted sum.

    `brevity` is the length term: R_brevity, or the short-success term once `group_rewards` has
    seen the group. `tokens` and `valid` are the answer's, which that term needs.
    """

    done: float
    nav: float
    exp: float
    brevity: float
    total: float
    tokens: int = 0
    valid: bool = True


def done_reward(episode_state: str) -> float:
    """R_done: +1 success, -1 failure, 0 while the episode runs."""
    return {"success": 1.0, "failure": -1.0, "running": 0.0}[episode_state]


def navigation_reward(goal_in_graph_before: bool, distance_before_m: float, distance_after_m: float) -> float:
    """R_nav: normalised progress toward a goal already in the graph, in [-1, 1]; else 0.

    At the goal already (d_before = 0) there is no progress to make, so the term is 0.
    """
    if not goal_in_graph_before or distance_before_m <= 0.0:
        return 0.0
    progress = (distance_before_m - distance_after_m) / distance_before_m
    return max(-1.0, min(1.0, progress))


def exploration_reward(
    goal_in_graph_before: bool, goal_in_graph_after: bool, new_nodes: int, config: RewardConfig
) -> float:
    """R_exp: the found bonus, or new nodes normalised to [0, 1]; 0 once the goal is known."""
    if goal_in_graph_before:
        return 0.0
    if goal_in_graph_after:
        return config.found_bonus
    return max(0.0, min(1.0, new_nodes / config.exp_norm_nodes))


def brevity_reward(response_tokens: int, config: RewardConfig, valid_answer: bool = True) -> float:
    """R_brevity: 1 up to target_tokens, linear to -1 at max_tokens, -1 beyond or for an invalid answer."""
    if not valid_answer:
        return -1.0
    if response_tokens <= config.target_tokens:
        return 1.0
    if response_tokens >= config.max_tokens:
        return -1.0
    span = config.max_tokens - config.target_tokens
    return 1.0 - 2.0 * (response_tokens - config.target_tokens) / span


def score_outcome(outcome: StepOutcome, config: RewardConfig) -> RewardComponents:
    """All four terms of one decision and their weighted total."""
    done = done_reward(outcome.episode_state)
    nav = navigation_reward(outcome.goal_in_graph_before, outcome.distance_before_m, outcome.distance_after_m)
    exp = exploration_reward(outcome.goal_in_graph_before, outcome.goal_in_graph_after, outcome.new_nodes, config)
    brevity = brevity_reward(outcome.response_tokens, config, outcome.valid_answer)
    total = task_reward(done, nav, exp, config) + config.w_brevity * brevity
    return RewardComponents(done, nav, exp, brevity, total, outcome.response_tokens, outcome.valid_answer)


def task_reward(done: float, nav: float, exp: float, config: RewardConfig) -> float:
    """What the action did for the task: the weighted done, nav and exp terms."""
    return config.w_done * done + config.w_nav * nav + config.w_exp * exp


def short_success_terms(tasks: list[float], tokens: list[int], valid: list[bool]) -> list[float]:
    """The short-success term of each answer of a group, in [-1, 1].

    Valid answers with a positive task reward get 1 - sigmoid(z), z their length standardised
    over those answers alone (0.5 each when their lengths are equal or there is one); other
    valid answers 0, so a long success still beats any failure; invalid answers -1, so a short
    broken answer never beats a valid one (the loophole R_brevity's -1 closes).
    """
    good = [i for i, (task, ok) in enumerate(zip(tasks, valid)) if ok and task > 0.0]
    terms = [0.0 if ok else -1.0 for ok in valid]
    if not good:
        return terms
    mean = sum(tokens[i] for i in good) / len(good)
    std = math.sqrt(sum((tokens[i] - mean) ** 2 for i in good) / len(good))
    for i in good:
        z = (tokens[i] - mean) / std if std > 0.0 else 0.0
        terms[i] = 1.0 - 1.0 / (1.0 + math.exp(-z))
    return terms


def group_rewards(group: list[RewardComponents], config: RewardConfig) -> list[RewardComponents]:
    """The group's rewards under config.length_term: unchanged for "brevity"; for "short_success"
    each length term replaced by `short_success_terms` and the total recomputed."""
    if config.length_term == "brevity":
        return list(group)
    tasks = [task_reward(c.done, c.nav, c.exp, config) for c in group]
    terms = short_success_terms(tasks, [c.tokens for c in group], [c.valid for c in group])
    return [
        replace(c, brevity=term, total=task + config.w_brevity * term) for c, task, term in zip(group, tasks, terms)
    ]
