"""The spatially-enhanced recurrent unit (SRU) cell of Yang et al. (2025).

An LSTM-shaped cell with two changes from the paper: the candidate is modulated by a
transform of the input (g_t = tanh(T * g), T = W_T x), which lets spatial features gate
what enters memory, and the forget gate is refined by the input gate
(f <- i (1 - (1 - f)^2) + (1 - i) f^2), which widens the range of effective forget rates
so that long-horizon memory trains without saturating. Equations, with sigmoid i, f, o:

    [i, f, o, g] = W [x; h] + b
    T   = W_T x
    g_t = tanh(T * g)
    f   = i (1 - (1 - f)^2) + (1 - i) f^2
    c'  = f c + (1 - f) g_t
    h'  = o tanh(c')
"""

from __future__ import annotations

import torch
from torch import nn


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
