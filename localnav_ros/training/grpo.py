"""E-RLVR: GRPO over closed-loop decision states, each completion run in its own forked world.

At every decision state of an episode the policy samples N completions (temperature 1.0).
Each is executed in its own `fork()` of the environment (simulator plus scene graph) and
scored there by the caller's `score(branch, completion)`; the group's rewards become
normalised advantages A_i = (r_i - mean) / (std + eps), and the loss per completion is
    -(1/|o_i|) sum_t [ A_i - beta * KL_t ],  KL_t = exp(ref_t - logp_t) - (ref_t - logp_t) - 1
(DeepSeekMath's per-token estimator; one update per sampled group, so the importance ratio
is 1 and only its gradient remains, written as exp(logp - logp.detach()) * A). The
reference policy is the same network with the RL adapter switched off, i.e. the SFT model.
The episode then goes on from the branch with the highest reward, so later states are
those a good policy reaches. TRL's GRPOTrainer scores completions of a fixed prompt set and
cannot fork an environment per completion, hence this small loop.

Two variants for a small scale, where one outcome term drowns the length term (GrpoConfig):
`advantage: per_term` normalises each reward term within its group before the weighted sum, and
the sums over the step's completions (GDPO), so a term that varies little still moves the
advantage; `loss_normaliser: max_new_tokens` divides every completion's sum by the same
constant instead of its own length (Dr. GRPO), which otherwise weighs each token of a short
answer more and so pushes a negative advantage toward longer answers.
A step trains on `states_per_step` groups, one from each of as many episodes run side by side:
the pool holds early and late states at once, and all their branches go to the executor together.
"""

from __future__ import annotations

import logging
import math
import re
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from localnav_ros.harness.executors import Executor, SerialExecutor
from localnav_ros.paths import git_revision
from localnav_ros.training.checkpoint import CheckpointMeta, write_meta
from localnav_ros.training.config import GrpoConfig, config_to_dict
from localnav_ros.training.errors import TrainingError
from localnav_ros.training.rewards import RewardComponents, RewardConfig, StepOutcome, group_rewards, score_outcome
from localnav_ros.vocab import ACTIONS

__all__ = [
    "BranchJob",
    "BranchingEnv",
    "Completion",
    "GrpoResult",
    "GrpoStepStats",
    "OutcomeScorer",
    "build_policy",
    "group_advantages",
    "outcome_scorer",
    "run_grpo",
    "score_branch",
    "step_advantages",
]

logger = logging.getLogger(__name__)

ANSWER_END = "</ACTION>"  # where the decider's grammar (decider.grammar) ends every answer
ACTION_NAME = re.compile(r"<ACTION>\s*([a-z_]+)\s*\(")
REWARD_TERMS = ("done", "nav", "exp", "brevity")


@dataclass(frozen=True)
class Completion:
    """One sampled response: its text and length in tokens."""

    text: str
    n_tokens: int


class BranchingEnv(Protocol):
    """A closed-loop episode that can be copied at a decision state.

    The simulator and scene graph implement it; `fork()` must copy all state that an action
    can change (agent pose, graph, history, RNG), so branches never see each other.
    """

    def prompt(self) -> str:
        """The decision prompt at the current state (the composer's text)."""

    def fork(self) -> BranchingEnv:
        """An independent copy at the current state."""

    def execute(self, completion: Completion) -> StepOutcome:
        """Parse and run the completion's action here; what it did."""

    def finished(self) -> bool:
        """The episode has ended (done, timeout or failure)."""


class Scorer(Protocol):
    """score(branch, completion): execute the completion in `branch` (a fresh fork) and score it.

    `config` is the reward's: the group's length terms (rewards.group_rewards) and the per-term
    advantages need its weights.
    """

    config: RewardConfig

    def __call__(self, branch: BranchingEnv, completion: Completion) -> RewardComponents:
        """The completion's reward terms in its branch."""


@dataclass(frozen=True)
class OutcomeScorer:
    """The paper's reward: execute in the branch, score its StepOutcome with rewards.score_outcome.

    A dataclass rather than a closure, so it travels to the worker processes that run branches.
    """

    config: RewardConfig

    def __call__(self, branch: BranchingEnv, completion: Completion) -> RewardComponents:
        return score_outcome(branch.execute(completion), self.config)


def outcome_scorer(config: RewardConfig) -> Scorer:
    """The paper's reward as a Scorer (OutcomeScorer)."""
    return OutcomeScorer(config)


@dataclass(frozen=True)
class BranchJob:
    """One completion to run in its own fork: what score_branch needs, picklable for other processes."""

    score: Scorer
    branch: BranchingEnv
    completion: Completion


def score_branch(job: BranchJob) -> tuple[RewardComponents, BranchingEnv]:
    """Run and score one completion in its fork; the fork comes back too, since the episode may go on from it."""
    return job.score(job.branch, job.completion), job.branch


@dataclass(frozen=True)
class GrpoStepStats:
    """One optimiser step.

    Attributes:
        step: 1-based optimiser step.
        mean_reward: Mean total reward over the step's completions.
        reward_std: Mean within-group standard deviation of the reward.
        mean_kl: Mean per-token KL to the reference.
        loss: The step's loss.
        mean_tokens: Mean completion length, in tokens.
        seconds: Wall time of the step (sampling, branching, update), in seconds.
        actions: Sampled answers by action name ("invalid" without one): a collapse onto one
            action shows here before any held-out evaluation.
    """

    step: int
    mean_reward: float
    reward_std: float
    mean_kl: float
    loss: float
    mean_tokens: float
    seconds: float
    actions: dict[str, int]


@dataclass(frozen=True)
class GrpoResult:
    """A GRPO run: where the adapter is, and the per-step figures."""

    adapter_dir: Path
    stats: tuple[GrpoStepStats, ...]
    episodes: int


def build_policy(model: Any, config: GrpoConfig, sft_adapter_dir: Path | None = None) -> Any:
    """The RL policy: base (with the SFT adapter merged in, if given) plus a fresh trainable adapter.

    Merging first makes the SFT model the reference: switching the RL adapter off gives it back.
    """
    import torch
    from peft import PeftModel, get_peft_model

    from localnav_ros.training.sft import lora_config

    if sft_adapter_dir is not None:
        model = PeftModel.from_pretrained(model, str(sft_adapter_dir)).merge_and_unload()
    torch.manual_seed(config.seed)
    return get_peft_model(model, lora_config(config.lora))


def group_advantages(rewards: list[float], eps: float = 1e-4) -> list[float]:
    """(r - mean) / (std + eps) within one group; all zero when every reward is equal."""
    mean = sum(rewards) / len(rewards)
    std = math.sqrt(sum((r - mean) ** 2 for r in rewards) / len(rewards))
    return [(r - mean) / (std + eps) for r in rewards]


def step_advantages(
    groups: list[list[RewardComponents]], reward: RewardConfig, mode: str, eps: float = 1e-4
) -> list[list[float]]:
    """Advantages of a step's groups: "group" normalises each group's totals; "per_term" (GDPO)
    normalises each term within its group, sums them with the reward's weights, and scales the
    sums to unit variance over all the step's completions."""
    if mode == "group":
        return [group_advantages([c.total for c in group]) for group in groups]
    weights = {"done": reward.w_done, "nav": reward.w_nav, "exp": reward.w_exp, "brevity": reward.w_brevity}
    sums = []
    for group in groups:
        parts = {term: group_advantages([getattr(c, term) for c in group]) for term in REWARD_TERMS}
        sums.append([sum(weights[term] * parts[term][i] for term in REWARD_TERMS) for i in range(len(group))])
    flat = [a for group in sums for a in group]
    std = math.sqrt(sum(a * a for a in flat) / len(flat))  # each group's sums have mean 0 already
    return [[a / (std + eps) for a in group] for group in sums]


def action_name(text: str) -> str:
    """The action an answer names, "invalid" where it names none of the allowed ones (for the step's action mix)."""
    match = ACTION_NAME.search(text)
    return match.group(1) if match and match.group(1) in ACTIONS else "invalid"


def prompt_ids(tokenizer: Any, prompt: str) -> Any:
    """Token ids (1, L) of the prompt under the tokenizer's chat template, generation turn open."""
    text = tokenizer.apply_chat_template(
        [{"role": "user", "content": prompt}], tokenize=False, add_generation_prompt=True,
    )
    return tokenizer(text, add_special_tokens=False, return_tensors="pt")["input_ids"]


def prompt_cache(model: Any, ids: Any, copies: int) -> Any:
    """The KV cache of the prompt but its last token, computed once and repeated for `copies` completions.

    The N completions of a group share one prompt of 500-900 tokens and add 60-130 each, so
    running the prompt once instead of N times removes most of a step's compute and the
    language-model head's logits over N copies of the prompt (scripts/bench_grpo.py measures the
    speed-up; docs/journal.md has the figures), with the same samples, rewards, KL and loss.
    The last token is left out so that every caller still feeds one token whose logits predict
    the first generated one. Under autograd the gradient of all copies flows back into the one
    prompt forward, as it would into N separate ones.
    """
    cache = model(input_ids=ids[:, :-1], use_cache=True).cache
    cache.batch_repeat_interleave(copies)
    return cache


def sample_group(model: Any, tokenizer: Any, ids: Any, config: GrpoConfig, seed: int) -> tuple[Any, list[Completion]]:
    """N completions of one prompt; returns their token ids (N, T, padded) and texts."""
    import torch

    torch.manual_seed(seed)
    with torch.no_grad():
        output = model.generate(
            input_ids=ids.repeat(config.group_size, 1),
            attention_mask=torch.ones_like(ids).repeat(config.group_size, 1),
            cache=prompt_cache(model, ids, config.group_size),
            do_sample=True,
            temperature=config.temperature,
            top_p=config.top_p,
            top_k=0,
            max_new_tokens=config.max_new_tokens,
            pad_token_id=tokenizer.pad_token_id,
            eos_token_id=tokenizer.eos_token_id,
        )
    generated = output[:, ids.shape[1]:]
    completions = []
    for row in generated:
        n_tokens = completion_length(tokenizer, row)
        completions.append(Completion(tokenizer.decode(row[:n_tokens], skip_special_tokens=True), n_tokens))
    return generated, completions


def completion_length(tokenizer: Any, row: Any) -> int:
    """Tokens of a sampled answer as the decider would take it: up to and including the first
    EOS, or the first ANSWER_END and an EOS right after it; all of them without either.

    The decider's grammar stops every answer at ANSWER_END, but sampling here is free, so a
    policy can run on past it. Counting (and training) those tokens would reward text the
    robot never generates: with a learning rate of 3e-4, whole groups then ran to
    max_new_tokens within 4 steps.
    """
    ids = row.tolist()
    for k, token in enumerate(ids, start=1):
        if token == tokenizer.eos_token_id:
            return k
        if ANSWER_END in tokenizer.decode(ids[:k], skip_special_tokens=True):
            return k + 1 if k < len(ids) and ids[k] == tokenizer.eos_token_id else k
    return len(ids)


def token_logprobs(model: Any, ids: Any, generated: Any) -> Any:
    """Log-probabilities (N, T) of the generated tokens given prompt and earlier tokens."""
    import torch

    copies = generated.shape[0]
    tail = torch.cat([ids[:, -1:].repeat(copies, 1), generated], dim=1)
    logits = model(input_ids=tail, cache=prompt_cache(model, ids, copies)).logits[:, :-1, :].float()
    return torch.log_softmax(logits, dim=-1).gather(-1, generated.unsqueeze(-1)).squeeze(-1)


def group_loss(
    model: Any, ids: Any, generated: Any, lengths: list[int], advantages: list[float], beta: float,
    normaliser: int | None = None,
) -> tuple[Any, float]:
    """GRPO loss of one group and its mean per-token KL to the reference (adapter off).

    Each completion's token terms are summed and divided by its own length, or by `normaliser`
    for all of them (Dr. GRPO: max_new_tokens).
    """
    import torch

    mask = torch.zeros(generated.shape, dtype=torch.float32)
    for i, n in enumerate(lengths):
        mask[i, :n] = 1.0
    logp = token_logprobs(model, ids, generated)
    with torch.no_grad(), model.disable_adapter():
        ref = token_logprobs(model, ids, generated)
    delta = ref - logp
    kl = torch.exp(delta) - delta - 1.0
    adv = torch.tensor(advantages, dtype=torch.float32).unsqueeze(1)
    per_token = torch.exp(logp - logp.detach()) * adv - beta * kl
    divisor = mask.sum(dim=1).clamp(min=1.0) if normaliser is None else float(normaliser)
    loss = -((per_token * mask).sum(dim=1) / divisor).mean()
    mean_kl = float((kl.detach() * mask).sum() / mask.sum().clamp(min=1.0))
    return loss, mean_kl


def run_grpo(
    config: GrpoConfig,
    model: Any,
    tokenizer: Any,
    new_episode: Callable[[int], BranchingEnv],
    score: Scorer,
    out_dir: Path,
    executor: Executor | None = None,
) -> GrpoResult:
    """Train `model` (a peft model with a trainable RL adapter) for config.steps optimiser steps.

    A step's branches (all its groups') run on executor (default: this process), the same executors
    closed-loop evaluation uses; in worker processes each fork travels there pickled and comes back executed.

    Args:
        config: GRPO settings.
        model: The policy, a peft model whose active adapter is the one trained.
        tokenizer: Its tokenizer, with chat template.
        new_episode: seed -> a fresh episode (the runner's homes and goals).
        score: score(branch, completion) -> RewardComponents, called once per fresh fork; its
            config (the reward's) shapes the group's length terms and the per-term advantages.
        out_dir: Where out_dir/adapter and its provenance go.
        executor: Where the branches run (harness.executors; SerialExecutor when None).

    Raises:
        TrainingError: when the model has no trainable parameters.
    """
    import torch

    trainable = [p for p in model.parameters() if p.requires_grad]
    if not trainable:
        raise TrainingError(
            "the policy has no trainable parameters; wrap it with peft.get_peft_model(model, lora_config(...))",
        )
    optimizer = torch.optim.AdamW(trainable, lr=config.learning_rate)
    pool = config.states_per_step
    envs = [new_episode(config.seed + k) for k in range(pool)]
    decisions = [0] * pool
    next_seed = config.seed + pool
    normaliser = config.max_new_tokens if config.loss_normaliser == "max_new_tokens" else None
    stats: list[GrpoStepStats] = []
    for step in range(1, config.steps + 1):
        started = time.perf_counter()
        optimizer.zero_grad()
        for k in range(pool):
            if envs[k].finished() or decisions[k] >= config.max_episode_decisions:
                envs[k], decisions[k], next_seed = new_episode(next_seed), 0, next_seed + 1
        model.eval()
        sampled = []
        for k, env in enumerate(envs):
            ids = prompt_ids(tokenizer, env.prompt())
            generated, completions = sample_group(
                model, tokenizer, ids, config, seed=config.seed * 1_000_003 + step * 101 + k,
            )
            sampled.append((ids, generated, completions))
        n = config.group_size
        jobs = [BranchJob(score, env.fork(), c) for env, (_, _, completions) in zip(envs, sampled) for c in completions]
        scored = dict((executor or SerialExecutor()).map_unordered(score_branch, jobs))
        groups = [group_rewards([scored[k * n + i][0] for i in range(n)], score.config) for k in range(pool)]
        advantages = step_advantages(groups, score.config, config.advantage)
        model.train()
        kls, losses = [], []
        for k, (ids, generated, completions) in enumerate(sampled):
            loss, mean_kl = group_loss(
                model, ids, generated, [c.n_tokens for c in completions], advantages[k], config.kl_beta, normaliser,
            )
            (loss / pool).backward()
            rewards = [c.total for c in groups[k]]
            best = max(range(n), key=lambda i: rewards[i])
            envs[k], decisions[k] = scored[k * n + best][1], decisions[k] + 1
            kls.append(mean_kl)
            losses.append(float(loss.detach()))
        rewards_all = [c.total for group in groups for c in group]
        stds = [float(torch.tensor([c.total for c in group]).std(unbiased=False)) for group in groups]
        tokens = [c.n_tokens for _, _, completions in sampled for c in completions]
        torch.nn.utils.clip_grad_norm_(trainable, config.max_grad_norm)
        optimizer.step()
        stat = GrpoStepStats(
            step=step,
            mean_reward=sum(rewards_all) / len(rewards_all),
            reward_std=sum(stds) / len(stds),
            mean_kl=sum(kls) / len(kls),
            loss=sum(losses) / len(losses),
            mean_tokens=sum(tokens) / len(tokens),
            seconds=time.perf_counter() - started,
            actions=dict(Counter(action_name(c.text) for _, _, completions in sampled for c in completions)),
        )
        stats.append(stat)
        logger.info(
            "GRPO step %d: reward %.3f (std %.3f), kl %.4f, loss %.4f, %.1f tokens, %.2f s, actions %s",
            step, stat.mean_reward, stat.reward_std, stat.mean_kl, stat.loss, stat.mean_tokens, stat.seconds,
            stat.actions,
        )
        if config.save_steps and step % config.save_steps == 0 and step < config.steps:
            save_adapter(model, tokenizer, out_dir / f"checkpoint-{step}", config, step, stats)
    adapter_dir = save_adapter(model, tokenizer, out_dir / "adapter", config, config.steps, stats)
    return GrpoResult(adapter_dir, tuple(stats), next_seed - config.seed)


def save_adapter(
    model: Any, tokenizer: Any, folder: Path, config: GrpoConfig, step: int, stats: list[GrpoStepStats]
) -> Path:
    """The RL adapter, tokenizer and provenance (with the per-step figures) in folder."""
    model.save_pretrained(folder)
    tokenizer.save_pretrained(folder)
    extra = {"stats": [s.__dict__ for s in stats]}
    write_meta(folder, CheckpointMeta("rl", step, config.seed, git_revision(), config_to_dict(config), extra))
    return folder
