"""The SRU point-goal policy: depth latent -> state-conditioned attention -> SRU cell -> actor.

Follows the deployed SRU planner: a frozen VAE encoder turns (40, 64) depth into a 64x5x8
spatial latent; queries built from the 16-value state attend over its 40 cells (so the goal
direction decides which parts of the view matter); the SRU cell carries memory across steps;
an MLP actor gives raw outputs squashed to commands by tanh(raw) * [1.5, 1.0, 1.0] for
(vx m/s, vy m/s, wz rad/s).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from localnav_ros.navigation.sru_cell import SruCell
from localnav_ros.navigation.vae import LATENT_SHAPE, build_encoder

COMMAND_SCALE = (1.5, 1.0, 1.0)
STATE_SIZE = 16


@dataclass(frozen=True)
class SruPolicyConfig:
    """Sizes of the policy; hidden_size 512 is the published value, 128 trains on 2 CPU cores."""

    hidden_size: int = 128
    encoder_width: int = 32
    attention_dim: int = 64
    attention_heads: int = 4
    attention_queries: int = 4
    actor_hidden: tuple[int, ...] = (128, 64)

    def to_dict(self) -> dict:
        """Plain dict for checkpoints (tuples as lists)."""
        d = asdict(self)
        d["actor_hidden"] = list(self.actor_hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "SruPolicyConfig":
        """Inverse of to_dict."""
        return cls(**{**d, "actor_hidden": tuple(d["actor_hidden"])})


class SruPolicy(nn.Module):
    """Torch module; batch-first, recurrent state (h, c) each (B, hidden_size)."""

    def __init__(self, config: SruPolicyConfig) -> None:
        super().__init__()
        self.config = config
        channels, rows, cols = LATENT_SHAPE
        d = config.attention_dim
        self.encoder = build_encoder(config.encoder_width)
        self.position = nn.Parameter(torch.zeros(rows * cols, channels))
        self.queries = nn.Parameter(torch.randn(config.attention_queries, d) * 0.1)
        self.query_from_state = nn.Linear(STATE_SIZE, config.attention_queries * d)
        self.attention = nn.MultiheadAttention(d, config.attention_heads, kdim=channels, vdim=channels,
                                               batch_first=True)
        self.state_embed = nn.Sequential(nn.Linear(STATE_SIZE, d), nn.ELU())
        self.cell = SruCell(config.attention_queries * d + d, config.hidden_size)
        layers: list[nn.Module] = []
        width = config.hidden_size
        for hidden in config.actor_hidden:
            layers += [nn.Linear(width, hidden), nn.ELU()]
            width = hidden
        layers.append(nn.Linear(width, 3))
        self.actor = nn.Sequential(*layers)
        self.register_buffer("command_scale", torch.tensor(COMMAND_SCALE))

    def encode(self, depth: torch.Tensor) -> torch.Tensor:
        """Latent mean (B, 64, 5, 8) of normalised depth (B, 1, 40, 64)."""
        return self.encoder(depth)[:, : LATENT_SHAPE[0]]

    def initial_state(self, batch: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Zero hidden and cell state for a batch, as on a new goal."""
        zeros = torch.zeros(batch, self.config.hidden_size)
        return zeros, zeros.clone()

    def step(self, latent: torch.Tensor, state: torch.Tensor,
             hc: tuple[torch.Tensor, torch.Tensor]) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """One control step: latent (B, 64, 5, 8), state (B, 16) -> command (B, 3), new (h, c)."""
        batch = latent.shape[0]
        tokens = latent.flatten(2).transpose(1, 2) + self.position  # (B, 40, 64)
        queries = self.queries + self.query_from_state(state).view(batch, self.config.attention_queries, -1)
        attended, _ = self.attention(queries, tokens, tokens, need_weights=False)
        x = torch.cat([attended.flatten(1), self.state_embed(state)], dim=-1)
        h, c = self.cell(x, hc)
        return torch.tanh(self.actor(h)) * self.command_scale, (h, c)

    def rollout(self, latents: torch.Tensor, states: torch.Tensor,
                hc: tuple[torch.Tensor, torch.Tensor]) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """Steps over a sequence: latents (B, T, 64, 5, 8), states (B, T, 16) -> commands (B, T, 3)."""
        commands = []
        for t in range(latents.shape[1]):
            command, hc = self.step(latents[:, t], states[:, t], hc)
            commands.append(command)
        return torch.stack(commands, dim=1), hc
