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
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from localnav_ros.harness.executors import Executor, SerialExecutor
from localnav_ros.paths import git_revision
from localnav_ros.training.checkpoint import CheckpointMeta, write_meta
from localnav_ros.training.config import GrpoConfig, config_to_dict
from localnav_ros.training.errors import TrainingError
from localnav_ros.training.rewards import RewardComponents, RewardConfig, StepOutcome, score_outcome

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
]

logger = logging.getLogger(__name__)

ANSWER_END = "</ACTION>"  # where the decider's grammar (decider.grammar) ends every answer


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


Scorer = Callable[[BranchingEnv, Completion], RewardComponents]
"""score(branch, completion): execute the completion in `branch` (a fresh fork) and score it."""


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
    """

    step: int
    mean_reward: float
    reward_std: float
    mean_kl: float
    loss: float
    mean_tokens: float
    seconds: float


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
    model: Any, ids: Any, generated: Any, lengths: list[int], advantages: list[float], beta: float
) -> tuple[Any, float]:
    """GRPO loss of one group and its mean per-token KL to the reference (adapter off)."""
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
    loss = -((per_token * mask).sum(dim=1) / mask.sum(dim=1).clamp(min=1.0)).mean()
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

    A group's branches run on executor (default: this process), the same executors closed-loop
    evaluation uses; in worker processes each fork travels there pickled and comes back executed.

    Args:
        config: GRPO settings.
        model: The policy, a peft model whose active adapter is the one trained.
        tokenizer: Its tokenizer, with chat template.
        new_episode: seed -> a fresh episode (the runner's homes and goals).
        score: score(branch, completion) -> RewardComponents, called once per fresh fork.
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
    episode_seed = config.seed
    env = new_episode(episode_seed)
    decisions = 0
    stats: list[GrpoStepStats] = []
    for step in range(1, config.steps + 1):
        started = time.perf_counter()
        optimizer.zero_grad()
        rewards_all, stds, kls, losses, tokens = [], [], [], [], []
        for group in range(config.states_per_step):
            if env.finished() or decisions >= config.max_episode_decisions:
                episode_seed += 1
                env, decisions = new_episode(episode_seed), 0
            ids = prompt_ids(tokenizer, env.prompt())
            model.eval()
            generated, completions = sample_group(
                model, tokenizer, ids, config, seed=config.seed * 1_000_003 + step * 101 + group,
            )
            jobs = [BranchJob(score, env.fork(), completion) for completion in completions]
            scored = dict((executor or SerialExecutor()).map_unordered(score_branch, jobs))
            rewards = [scored[i][0].total for i in range(len(jobs))]
            branches = [scored[i][1] for i in range(len(jobs))]
            advantages = group_advantages(rewards)
            model.train()
            loss, mean_kl = group_loss(
                model, ids, generated, [c.n_tokens for c in completions], advantages, config.kl_beta
            )
            (loss / config.states_per_step).backward()
            best = max(range(len(rewards)), key=lambda i: rewards[i])
            env, decisions = branches[best], decisions + 1
            rewards_all += rewards
            stds.append(float(torch.tensor(rewards).std(unbiased=False)))
            kls.append(mean_kl)
            losses.append(float(loss.detach()))
            tokens += [c.n_tokens for c in completions]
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
        )
        stats.append(stat)
        logger.info(
            "GRPO step %d: reward %.3f (std %.3f), kl %.4f, loss %.4f, %.1f tokens, %.2f s",
            step, stat.mean_reward, stat.reward_std, stat.mean_kl, stat.loss, stat.mean_tokens, stat.seconds,
        )
        if config.save_steps and step % config.save_steps == 0 and step < config.steps:
            save_adapter(model, tokenizer, out_dir / f"checkpoint-{step}", config, step, stats)
    adapter_dir = save_adapter(model, tokenizer, out_dir / "adapter", config, config.steps, stats)
    return GrpoResult(adapter_dir, tuple(stats), episode_seed - config.seed + 1)


def save_adapter(
    model: Any, tokenizer: Any, folder: Path, config: GrpoConfig, step: int, stats: list[GrpoStepStats]
) -> Path:
    """The RL adapter, tokenizer and provenance (with the per-step figures) in folder."""
    model.save_pretrained(folder)
    tokenizer.save_pretrained(folder)
    extra = {"stats": [s.__dict__ for s in stats]}
    write_meta(folder, CheckpointMeta("rl", step, config.seed, git_revision(), config_to_dict(config), extra))
    return folder
