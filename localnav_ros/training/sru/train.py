"""Training the SRU policy in the simulator: VAE on rendered depth, then DAgger imitation.

The recipe, top to bottom (`localnav train sru` runs it):
  1. expert rollouts in the training homes (round 0: the expert acts; DAgger's beta = 1);
  2. the VAE on every depth frame gathered so far; its encoder is copied into the policy and
     frozen, so latents of stored frames are computed once per round instead of every epoch;
  3. behaviour cloning of the expert labels over whole episodes (the SRU's memory is trained
     through time from the goal's first step);
  4. rounds 1..K: roll out the current policy with the expert acting with probability beta_k,
     label every visited state with the expert, aggregate, and continue training.
Every random draw comes from TrainConfig.seed, so one command gives the same weights bit for bit
with the same code, torch build and thread count. The shipped weights came from 1ae40ce; the
simulator code the rollouts use (the renderer and routes among it) has changed since, and today's
code trains other weights (docs/journal.md, "The choice of weights made again on val400").
"""

from __future__ import annotations

import logging
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from localnav_ros.paths import git_revision
from localnav_ros.planner.model import SruPlanner, TorchPolicy, save_checkpoint
from localnav_ros.planner.policy import DepthVae, SruPolicy, SruPolicyConfig
from localnav_ros.training.sru.dagger import ImitationSource, Trajectory
from localnav_ros.training.sru.expert import ExpertConfig
from localnav_ros.training.sru.rollout import RolloutConfig, SimWorld, run_episode, sample_episodes

logger = logging.getLogger(__name__)

# State entries that echo the robot's own motion: body velocities (0:6) and last command (9:12).
_PROPRIO_MASK = torch.zeros(16)
_PROPRIO_MASK[0:6] = 1.0
_PROPRIO_MASK[9:12] = 1.0


def vae_loss(depth: torch.Tensor, recon: torch.Tensor, mean: torch.Tensor, log_var: torch.Tensor,
             kl_weight: float) -> torch.Tensor:
    """Mean squared reconstruction error plus kl_weight times the KL term, per pixel / latent unit."""
    recon_term = torch.mean((recon - depth) ** 2)
    kl_term = -0.5 * torch.mean(1.0 + log_var - mean**2 - torch.exp(log_var))
    return recon_term + kl_weight * kl_term


@dataclass(frozen=True)
class TrainConfig:
    """Everything a training run depends on; stored inside the checkpoint."""

    # The recipe's result depends on the seed by more than most recipe changes; seed 1 was the
    # better of seeds 0-1 with waypoint labels, and the recipe is trained with it only
    # (docs/journal.md, "SRU point-goal planner").
    seed: int = 1
    train_home_seeds: tuple[int, ...] = tuple(range(1000, 1020))
    episodes_per_home: int = 5
    dagger_betas: tuple[float, ...] = (1.0, 0.5, 0.2, 0.0)
    # Training rollouts as long as the benchmark's episodes, so the later states of a long detour
    # are labelled too: with 100-step rollouts the planner's failures were timeouts, most after
    # detours (figures in docs/journal.md).
    max_steps: int = RolloutConfig.max_steps
    vae_epochs: int = 12
    vae_batch: int = 128
    vae_lr: float = 1e-3
    vae_kl_weight: float = 1e-3
    bc_epochs: tuple[int, ...] = (120, 25, 25, 25)
    # Episodes per gradient step: 8 gives several times the gradient steps of 32 for a smaller
    # rise in time, and fits the training homes better (docs/journal.md).
    bc_batch: int = 8
    bc_lr: float = 1e-3
    # Noise on the velocity and last-command entries of the state while cloning: expert commands
    # change slowly, so without it the policy learns to repeat its last command (the copycat
    # problem of behaviour cloning) instead of reading depth and goal.
    state_noise_std: float = 0.3
    # One thread: on a shared 2-core machine a second thread mostly waits and slows everything.
    torch_threads: int = 1
    # The safety layer's deflection in the training rollouts; 0: blocked moves stop, so the states
    # visited (and labelled) follow from the policy's own commands.
    rollout_deflection_rad: float = 0.0
    # The controller's recovery in the training rollouts; 0 turns it off, because while it runs
    # the policy is not asked, so its stuck states would go unlabelled and uncorrected.
    rollout_recovery_window_s: float = 0.0
    # The controller's route in the training rollouts (0 turns it off: the goal itself in the
    # state), and labels toward its waypoint: the policy is then taught to follow the route as
    # the node uses it, not to turn for a door it cannot see (ImitationSource's toward_waypoint).
    # Both on trained better than the goal and goal labels (docs/journal.md).
    rollout_route_lookahead_m: float = 1.5
    waypoint_labels: bool = True
    policy: SruPolicyConfig = field(default_factory=lambda: SruPolicyConfig(encoder_width=16))
    expert: ExpertConfig = field(default_factory=ExpertConfig)

    def to_dict(self) -> dict:
        """Plain dict (for the checkpoint and logs)."""
        d = asdict(self)
        d["policy"] = self.policy.to_dict()
        d["train_home_seeds"] = list(self.train_home_seeds)
        d["dagger_betas"] = list(self.dagger_betas)
        d["bc_epochs"] = list(self.bc_epochs)
        return d


@dataclass(frozen=True)
class TrainResult:
    """The trained policy, the gradient steps taken, and per-round rollout success rates."""

    policy: SruPolicy
    steps: int
    round_success: tuple[float, ...]
    frames: int


def collect(worlds: list[SimWorld], config: TrainConfig, rollout: RolloutConfig, policy: SruPolicy | None,
            beta: float, round_index: int) -> tuple[list[Trajectory], float]:
    """One round of labelled rollouts over all training homes; returns trajectories and success rate."""
    planner = SruPlanner(TorchPolicy(policy), warmup_steps=0) if policy is not None else None
    trajectories, successes = [], []
    for w, world in enumerate(worlds):
        episode_seed = config.seed * 1_000_003 + round_index * 10_007 + w
        for e, episode in enumerate(sample_episodes(world, config.episodes_per_home, episode_seed)):
            source = ImitationSource(config.expert, (*world.planning_grids, world.navgrid), episode.goal_xy, planner, beta,
                                     seed=episode_seed * 101 + e, toward_waypoint=config.waypoint_labels)
            result = run_episode(world, episode, source, rollout, pose_listener=source.observe_pose)
            trajectory = source.trajectory()
            if len(trajectory.states):
                trajectories.append(trajectory)
            successes.append(result.success)
    return trajectories, float(np.mean(successes))


def train_vae(frames: np.ndarray, config: TrainConfig, generator: torch.Generator) -> DepthVae:
    """VAE fit to normalised depth frames (N, 40, 64)."""
    vae = DepthVae(width=config.policy.encoder_width)
    optimiser = torch.optim.Adam(vae.parameters(), lr=config.vae_lr)
    data = torch.from_numpy(frames)[:, None]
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


def _latents(policy: SruPolicy, trajectory: Trajectory) -> torch.Tensor:
    with torch.no_grad():
        return policy.encode(torch.from_numpy(trajectory.depth)[:, None])


def train_bc(policy: SruPolicy, data: list[tuple[torch.Tensor, Trajectory]], epochs: int, config: TrainConfig,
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
            length = max(len(t.states) for _, t in batch)
            latents = torch.zeros(len(batch), length, *batch[0][0].shape[1:])
            states = torch.zeros(len(batch), length, 16)
            labels = torch.zeros(len(batch), length, 3)
            mask = torch.zeros(len(batch), length, 1)
            for b, (latent, t) in enumerate(batch):
                n = len(t.states)
                latents[b, :n], mask[b, :n] = latent, 1.0
                states[b, :n], labels[b, :n] = torch.from_numpy(t.states), torch.from_numpy(t.labels)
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


def train(config: TrainConfig, rollout: RolloutConfig | None = None) -> TrainResult:
    """The whole recipe of the module docstring."""
    if rollout is None:
        rollout = RolloutConfig(max_steps=config.max_steps)
        safety = replace(rollout.controller.safety, max_deflection_rad=config.rollout_deflection_rad)
        recovery = replace(rollout.controller.recovery, window_s=config.rollout_recovery_window_s)
        route = replace(rollout.controller.route, lookahead_m=config.rollout_route_lookahead_m)
        rollout = replace(rollout, controller=replace(rollout.controller, safety=safety, recovery=recovery,
                                                      route=route))
    torch.manual_seed(config.seed)
    torch.set_num_threads(config.torch_threads)
    generator = torch.Generator().manual_seed(config.seed)
    t0 = time.monotonic()
    worlds = [SimWorld(seed) for seed in config.train_home_seeds]
    logger.info("built %d training homes in %.1f s", len(worlds), time.monotonic() - t0)
    trajectories, success = collect(worlds, config, rollout, None, 1.0, 0)
    round_success = [success]
    logger.info("round 0 (expert): %d episodes, success %.2f, %.1f s", len(trajectories), success, time.monotonic() - t0)
    vae = train_vae(np.concatenate([t.depth for t in trajectories]), config, generator)
    policy = SruPolicy(config.policy)
    policy.encoder.load_state_dict(vae.encoder.state_dict())
    policy.encoder.requires_grad_(False)
    optimiser = torch.optim.Adam([p for p in policy.parameters() if p.requires_grad], lr=config.bc_lr)
    data = [(_latents(policy, t), t) for t in trajectories]
    steps = train_bc(policy, data, config.bc_epochs[0], config, optimiser, generator)
    for k, beta in enumerate(config.dagger_betas[1:], start=1):
        new, success = collect(worlds, config, rollout, policy, beta, k)
        round_success.append(success)
        data += [(_latents(policy, t), t) for t in new]
        logger.info("round %d (beta %.2f): policy-mix success %.2f, %d episodes aggregated, %.1f s",
                    k, beta, success, len(data), time.monotonic() - t0)
        steps += train_bc(policy, data, config.bc_epochs[k], config, optimiser, generator)
    return TrainResult(policy, steps, tuple(round_success), sum(len(t.states) for _, t in data))


QUICK = dict(train_home_seeds=(1000, 1001), episodes_per_home=2, dagger_betas=(1.0, 0.5), vae_epochs=1,
             bc_epochs=(2, 1))
"""TrainConfig overrides of the smoke run (`localnav train sru --quick`, about a minute)."""


def train_to_checkpoint(config: TrainConfig, out: Path) -> TrainResult:
    """Train and write the checkpoint with its config, seed, steps and the source revision."""
    result = train(config)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_checkpoint(out, result.policy, seed=config.seed, step=result.steps, source_revision=git_revision(),
                    train_config=config.to_dict())
    return result
