"""Training the SRU policy in the simulator: VAE on rendered depth, then DAgger imitation.

The recipe, top to bottom (scripts/train_sru.py runs it):
  1. expert rollouts in the training homes (round 0: the expert acts; DAgger's beta = 1);
  2. the VAE on every depth frame gathered so far; its encoder is copied into the policy and
     frozen, so latents of stored frames are computed once per round instead of every epoch;
  3. behaviour cloning of the expert labels over whole episodes (the SRU's memory is trained
     through time from the goal's first step);
  4. rounds 1..K: roll out the current policy with the expert acting with probability beta_k,
     label every visited state with the expert, aggregate, and continue training at a lower
     learning rate;
  5. after each round's cloning the policy alone drives validation-split episodes (the
     benchmark's rollout settings); the round with the highest success is the one returned.
     Cloning loss says little about closed-loop success (a policy one round later can be worse),
     so the choice is made on driving, in homes neither training nor the benchmark uses.
Every random draw comes from TrainConfig.seed, and an episode's seed depends only on its home,
round and index, so one command reproduces the shipped weights (bit-for-bit with the same torch
build and thread count) whatever the number of rollout workers. Rollouts dominate the wall time
and parallelise by home; the stored rows keep only the frozen encoder's latents (float16), which
is what lets the aggregated DAgger set grow to a few hundred thousand steps in memory.
"""

from __future__ import annotations

import copy
import logging
import multiprocessing
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import asdict, dataclass, field

import numpy as np
import torch

from localnav_ros.navigation.expert import ExpertConfig
from localnav_ros.navigation.sru_dagger import ImitationSource, Trajectory
from localnav_ros.navigation.sru_model import SruPlanner
from localnav_ros.navigation.sru_policy import SruPolicy, SruPolicyConfig
from localnav_ros.navigation.sru_rollout import RolloutConfig, SimWorld, run_episode, sample_episodes
from localnav_ros.navigation.vae import DepthVae, vae_loss

logger = logging.getLogger(__name__)

# State entries that echo the robot's own motion: body velocities (0:6) and last command (9:12).
_PROPRIO_MASK = torch.zeros(16)
_PROPRIO_MASK[0:6] = 1.0
_PROPRIO_MASK[9:12] = 1.0


@dataclass(frozen=True)
class TrainConfig:
    """Everything a training run depends on; stored inside the checkpoint."""

    seed: int = 0
    train_home_seeds: tuple[int, ...] = tuple(range(1000, 1080))
    episodes_per_home: int = 6
    dagger_betas: tuple[float, ...] = (1.0, 0.5, 0.2, 0.0, 0.0)
    max_steps: int = 150
    vae_epochs: int = 8
    vae_batch: int = 128
    vae_lr: float = 1e-3
    vae_kl_weight: float = 1e-3
    bc_epochs: tuple[int, ...] = (20, 4, 4, 4, 4)
    bc_batch: int = 32
    bc_lr: float = 1e-3
    bc_lr_decay: float = 0.5  # learning rate of round k: bc_lr * bc_lr_decay**k
    max_blocked_steps: int = 10  # training rollouts end after 2 s pinned against an obstacle
    val_home_seeds: tuple[int, ...] = tuple(range(100_000, 100_010))  # the sim validation split
    val_episodes_per_home: int = 3
    # Noise on the velocity and last-command entries of the state while cloning: expert commands
    # change slowly, so without it the policy learns to repeat its last command (the copycat
    # problem of behaviour cloning) instead of reading depth and goal.
    state_noise_std: float = 0.3
    # One torch thread per process: on a 2-core machine the rollout workers take the cores.
    torch_threads: int = 1
    rollout_workers: int = 2
    policy: SruPolicyConfig = field(default_factory=lambda: SruPolicyConfig(encoder_width=16))
    expert: ExpertConfig = field(default_factory=ExpertConfig)

    def to_dict(self) -> dict:
        """Plain dict (for the checkpoint and logs)."""
        d = asdict(self)
        d["policy"] = self.policy.to_dict()
        d["train_home_seeds"] = list(self.train_home_seeds)
        d["val_home_seeds"] = list(self.val_home_seeds)
        d["dagger_betas"] = list(self.dagger_betas)
        d["bc_epochs"] = list(self.bc_epochs)
        return d


@dataclass(frozen=True)
class TrainResult:
    """The chosen policy and the gradient steps that made it, per-round rollout and validation success,
    the round chosen and the rows trained on by the end."""

    policy: SruPolicy
    steps: int
    round_success: tuple[float, ...]
    val_success: tuple[float, ...]
    best_round: int
    frames: int


@dataclass(frozen=True)
class Rows:
    """One episode's training rows with depth already encoded: latents (T, 64, 5, 8) float16."""

    latents: torch.Tensor
    states: np.ndarray
    labels: np.ndarray


def _collect_home(home_seed: int, w: int, config: TrainConfig, rollout: RolloutConfig, policy_state: dict | None,
                  beta: float, round_index: int) -> tuple[list[Trajectory], list[bool]]:
    """Labelled rollouts in one home (runs in a worker process); depth is returned as float16."""
    torch.set_num_threads(config.torch_threads)
    planner = None
    if policy_state is not None:
        policy = SruPolicy(config.policy)
        policy.load_state_dict(policy_state)
        planner = SruPlanner(policy, warmup_steps=0)
    world = SimWorld(home_seed)
    episode_seed = config.seed * 1_000_003 + round_index * 10_007 + w
    trajectories, successes = [], []
    for e, episode in enumerate(sample_episodes(world, config.episodes_per_home, episode_seed)):
        source = ImitationSource(config.expert, (*world.planning_grids, world.navgrid), episode.goal_xy, planner, beta,
                                 seed=episode_seed * 101 + e)
        result = run_episode(world, episode, source, rollout, pose_listener=source.observe_pose)
        t = source.trajectory()
        if len(t.states):
            trajectories.append(Trajectory(t.depth.astype(np.float16), t.states, t.labels))
        successes.append(result.success)
    return trajectories, successes


def collect(pool: Executor, config: TrainConfig, rollout: RolloutConfig, policy: SruPolicy | None, beta: float,
            round_index: int) -> tuple[list[Trajectory], float]:
    """One round of labelled rollouts over all training homes, in home order; returns them and the success rate."""
    state = None if policy is None else {k: v.detach().clone() for k, v in policy.state_dict().items()}
    seeds = config.train_home_seeds
    n = len(seeds)
    results = pool.map(_collect_home, seeds, range(n), [config] * n, [rollout] * n, [state] * n, [beta] * n,
                       [round_index] * n)
    trajectories, successes = [], []
    for home_trajectories, home_successes in results:
        trajectories += home_trajectories
        successes += home_successes
    return trajectories, float(np.mean(successes))


def _validate_home(home_seed: int, config: TrainConfig, rollout: RolloutConfig, policy_state: dict) -> list[bool]:
    """Successes of the policy alone in one validation home (runs in a worker process)."""
    torch.set_num_threads(config.torch_threads)
    policy = SruPolicy(config.policy)
    policy.load_state_dict(policy_state)
    planner = SruPlanner(policy, warmup_steps=0)
    world = SimWorld(home_seed)
    return [run_episode(world, episode, planner, rollout).success
            for episode in sample_episodes(world, config.val_episodes_per_home, seed=home_seed)]


def validate(pool: Executor, config: TrainConfig, policy: SruPolicy) -> float:
    """Success rate of the policy over the validation episodes, with the benchmark's rollout settings."""
    state = {k: v.detach().clone() for k, v in policy.state_dict().items()}
    n = len(config.val_home_seeds)
    results = pool.map(_validate_home, config.val_home_seeds, [config] * n, [RolloutConfig()] * n, [state] * n)
    return float(np.mean([s for home in results for s in home]))


def train_vae(frames: np.ndarray, config: TrainConfig, generator: torch.Generator) -> DepthVae:
    """VAE fit to normalised depth frames (N, 40, 64)."""
    vae = DepthVae(width=config.policy.encoder_width)
    optimiser = torch.optim.Adam(vae.parameters(), lr=config.vae_lr)
    data = torch.from_numpy(frames.astype(np.float32))[:, None]
    for epoch in range(config.vae_epochs):
        order = torch.randperm(len(data), generator=generator)
        total = 0.0
        for start in range(0, len(data), config.vae_batch):
            batch = data[order[start:start + config.vae_batch]]
            recon, mean, log_var = vae(batch, generator=generator)
            loss = vae_loss(batch, recon, mean, log_var, config.vae_kl_weight)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total += loss.item() * len(batch)
        logger.info("vae epoch %d: loss %.5f", epoch, total / len(data))
    return vae.eval()


def encode(policy: SruPolicy, trajectories: list[Trajectory]) -> list[Rows]:
    """Rows of trajectories through the policy's frozen encoder; the depth itself is not kept."""
    rows = []
    with torch.no_grad():
        for t in trajectories:
            latents = policy.encode(torch.from_numpy(t.depth.astype(np.float32))[:, None]).to(torch.float16)
            rows.append(Rows(latents, t.states, t.labels))
    return rows


def train_bc(policy: SruPolicy, data: list[Rows], epochs: int, config: TrainConfig,
             optimiser: torch.optim.Optimizer, generator: torch.Generator) -> int:
    """Behaviour cloning over whole episodes (padded, masked); returns gradient steps taken."""
    scale = policy.command_scale
    steps = 0
    policy.train()
    for epoch in range(epochs):
        order = torch.randperm(len(data), generator=generator).tolist()
        total, count = 0.0, 0
        for start in range(0, len(order), config.bc_batch):
            batch = [data[i] for i in order[start:start + config.bc_batch]]
            length = max(len(r.states) for r in batch)
            latents = torch.zeros(len(batch), length, *batch[0].latents.shape[1:])
            states = torch.zeros(len(batch), length, 16)
            labels = torch.zeros(len(batch), length, 3)
            mask = torch.zeros(len(batch), length, 1)
            for b, r in enumerate(batch):
                n = len(r.states)
                latents[b, :n], mask[b, :n] = r.latents.float(), 1.0
                states[b, :n], labels[b, :n] = torch.from_numpy(r.states), torch.from_numpy(r.labels)
            noise = torch.randn(states.shape, generator=generator) * config.state_noise_std * _PROPRIO_MASK
            commands, _ = policy.rollout(latents, states + noise, policy.initial_state(len(batch)))
            loss = (((commands - labels) / scale) ** 2 * mask).sum() / (mask.sum() * 3)
            optimiser.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(policy.parameters(), 1.0)
            optimiser.step()
            steps += 1
            total, count = total + loss.item() * float(mask.sum()), count + float(mask.sum())
        logger.info("bc epoch %d: loss %.5f over %d steps of %d episodes", epoch, total / count, int(count), len(data))
    policy.eval()
    return steps


def train(config: TrainConfig) -> TrainResult:
    """The whole recipe of the module docstring."""
    rollout = RolloutConfig(max_steps=config.max_steps, max_blocked_steps=config.max_blocked_steps)
    torch.manual_seed(config.seed)
    torch.set_num_threads(config.torch_threads)
    generator = torch.Generator().manual_seed(config.seed)
    t0 = time.monotonic()
    # spawn: workers start clean instead of inheriting torch's state through fork.
    with ProcessPoolExecutor(config.rollout_workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        trajectories, success = collect(pool, config, rollout, None, 1.0, 0)
        round_success = [success]
        logger.info("round 0 (expert): %d episodes, success %.2f, %.1f s", len(trajectories), success,
                    time.monotonic() - t0)
        vae = train_vae(np.concatenate([t.depth for t in trajectories]), config, generator)
        policy = SruPolicy(config.policy)
        policy.encoder.load_state_dict(vae.encoder.state_dict())
        policy.encoder.requires_grad_(False)
        optimiser = torch.optim.Adam([p for p in policy.parameters() if p.requires_grad], lr=config.bc_lr)
        data = encode(policy, trajectories)
        steps = train_bc(policy, data, config.bc_epochs[0], config, optimiser, generator)
        val_success = [validate(pool, config, policy)]
        best = (val_success[0], 0, copy.deepcopy(policy.state_dict()), steps)
        logger.info("round 0: validation success %.2f", val_success[0])
        for k, beta in enumerate(config.dagger_betas[1:], start=1):
            new, success = collect(pool, config, rollout, policy, beta, k)
            round_success.append(success)
            data += encode(policy, new)
            logger.info("round %d (beta %.2f): policy-mix success %.2f, %d episodes aggregated, %.1f s",
                        k, beta, success, len(data), time.monotonic() - t0)
            for group in optimiser.param_groups:
                group["lr"] = config.bc_lr * config.bc_lr_decay**k
            steps += train_bc(policy, data, config.bc_epochs[k], config, optimiser, generator)
            val_success.append(validate(pool, config, policy))
            logger.info("round %d: validation success %.2f", k, val_success[-1])
            if val_success[-1] > best[0]:
                best = (val_success[-1], k, copy.deepcopy(policy.state_dict()), steps)
    policy.load_state_dict(best[2])
    return TrainResult(policy, best[3], tuple(round_success), tuple(val_success), best[1],
                       sum(len(r.states) for r in data))
