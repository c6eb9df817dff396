"""The SRU point-goal network, all of it in this one file: the depth VAE, the SRU cell and the policy.

Pure torch: no file is read here (planner.model loads checkpoints, training.sru trains). Its
depth input comes from planner.depth (preprocess_depth) and its 16-value state from
planner.state, both torch-free, so the onnxruntime planner shares them.

The policy follows the deployed SRU planner: a frozen VAE encoder turns (40, 64) depth into a
64x5x8 spatial latent; queries built from the 16-value state attend over its 40 cells (so the goal
direction decides which parts of the view matter); the SRU cell carries memory across steps;
an MLP actor gives raw outputs squashed to commands by tanh(raw) * [1.5, 1.0, 1.0] for
(vx m/s, vy m/s, wz rad/s). Keeping the latent spatial (rather than a flat vector) is what lets
the attention and the SRU cell reason about where obstacles are.

The spatially-enhanced recurrent unit (SRU) cell of Yang et al. (2025) is an LSTM-shaped cell
with two changes: the candidate is modulated by a transform of the input (g_t = tanh(T * g),
T = W_T x), which lets spatial features gate what enters memory, and the forget gate is refined
by the input gate (f <- i (1 - (1 - f)^2) + (1 - i) f^2), which widens the range of effective
forget rates so that long-horizon memory trains without saturating. Equations, with sigmoid i, f, o:

    [i, f, o, g] = W [x; h] + b
    T   = W_T x
    g_t = tanh(T * g)
    f   = i (1 - (1 - f)^2) + (1 - i) f^2
    c'  = f c + (1 - f) g_t
    h'  = o tanh(c')
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from localnav_ros.planner.state import STATE_SIZE

LATENT_SHAPE = (64, 5, 8)


def build_encoder(width: int) -> nn.Sequential:
    """Encoder (B, 1, 40, 64) -> (B, 128, 5, 8): latent mean and log-variance stacked on channels."""
    return nn.Sequential(
        nn.Conv2d(1, width, 3, stride=2, padding=1), nn.ELU(),  # 20x32
        nn.Conv2d(width, 2 * width, 3, stride=2, padding=1), nn.ELU(),  # 10x16
        nn.Conv2d(2 * width, 2 * width, 3, stride=2, padding=1), nn.ELU(),  # 5x8
        nn.Conv2d(2 * width, 2 * LATENT_SHAPE[0], 1),
    )


class DepthVae(nn.Module):
    """VAE on (B, 1, 40, 64) normalised depth with a (B, 64, 5, 8) latent."""

    def __init__(self, width: int = 32) -> None:
        super().__init__()
        channels = LATENT_SHAPE[0]
        self.encoder = build_encoder(width)
        self.decoder = nn.Sequential(
            nn.Conv2d(channels, 2 * width, 3, padding=1), nn.ELU(),
            nn.ConvTranspose2d(2 * width, 2 * width, 4, stride=2, padding=1), nn.ELU(),  # 10x16
            nn.ConvTranspose2d(2 * width, width, 4, stride=2, padding=1), nn.ELU(),  # 20x32
            nn.ConvTranspose2d(width, 1, 4, stride=2, padding=1),  # 40x64
        )

    def encode(self, depth: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and log-variance of the latent, each (B, 64, 5, 8)."""
        mean, log_var = self.encoder(depth).chunk(2, dim=1)
        return mean, log_var.clamp(-10.0, 5.0)

    def decode(self, latent: torch.Tensor) -> torch.Tensor:
        """Reconstructed normalised depth (B, 1, 40, 64) from a latent."""
        return torch.sigmoid(self.decoder(latent))

    def forward(self, depth: torch.Tensor, generator: torch.Generator | None = None) -> tuple[torch.Tensor, ...]:
        """Reconstruction, mean and log-variance; the sample uses the given generator (seeded)."""
        mean, log_var = self.encode(depth)
        noise = torch.randn(mean.shape, generator=generator, dtype=mean.dtype)
        recon = self.decode(mean + noise * torch.exp(0.5 * log_var))
        return recon, mean, log_var


class SruCell(nn.Module):
    """One SRU step: (x, (h, c)) -> (h', c'), shapes (B, input_size), (B, hidden_size) x 2."""

    def __init__(self, input_size: int, hidden_size: int) -> None:
        super().__init__()
        self.input_size = input_size
        self.hidden_size = hidden_size
        self.gates = nn.Linear(input_size + hidden_size, 4 * hidden_size)
        self.transform = nn.Linear(input_size, hidden_size, bias=False)
        with torch.no_grad():
            # A forget bias of +1 starts the cell remembering, as is usual for LSTM-like cells.
            self.gates.bias[hidden_size : 2 * hidden_size].fill_(1.0)

    def forward(self, x: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """Advance the cell one step; returns the new (hidden, cell)."""
        h, c = state
        i, f, o, g = self.gates(torch.cat([x, h], dim=-1)).chunk(4, dim=-1)
        i, f, o = torch.sigmoid(i), torch.sigmoid(f), torch.sigmoid(o)
        g_t = torch.tanh(self.transform(x) * g)
        f = i * (1.0 - (1.0 - f) ** 2) + (1.0 - i) * f**2
        c_new = f * c + (1.0 - f) * g_t
        h_new = o * torch.tanh(c_new)
        return h_new, c_new


COMMAND_SCALE = (1.5, 1.0, 1.0)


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
