"""The SRU cell against a step computed by hand from the published equations."""

import math

import pytest
import torch

from localnav_ros.planner.policy import SruCell


def _sigmoid(v: float) -> float:
    return 1.0 / (1.0 + math.exp(-v))


def test_one_step_matches_the_hand_computed_equations():
    cell = SruCell(input_size=1, hidden_size=1)
    with torch.no_grad():
        # rows: i, f, o, g; columns: x, h
        cell.gates.weight.copy_(torch.tensor([[0.5, -0.3], [0.2, 0.4], [-0.7, 0.1], [0.9, 0.6]]))
        cell.gates.bias.copy_(torch.tensor([0.1, 1.0, -0.2, 0.05]))
        cell.transform.weight.copy_(torch.tensor([[1.5]]))
    x, h, c = 0.8, -0.4, 0.3
    i = _sigmoid(0.5 * x - 0.3 * h + 0.1)
    f = _sigmoid(0.2 * x + 0.4 * h + 1.0)
    o = _sigmoid(-0.7 * x + 0.1 * h - 0.2)
    g = 0.9 * x + 0.6 * h + 0.05
    g_t = math.tanh(1.5 * x * g)
    f = i * (1 - (1 - f) ** 2) + (1 - i) * f**2
    c_expected = f * c + (1 - f) * g_t
    h_expected = o * math.tanh(c_expected)

    h_new, c_new = cell(torch.tensor([[x]]), (torch.tensor([[h]]), torch.tensor([[c]])))

    assert c_new.item() == pytest.approx(c_expected, abs=1e-6)
    assert h_new.item() == pytest.approx(h_expected, abs=1e-6)


def test_a_batch_keeps_its_shapes_and_rows_stay_independent():
    torch.manual_seed(0)
    cell = SruCell(input_size=5, hidden_size=7)
    x = torch.randn(3, 5)
    state = (torch.randn(3, 7), torch.randn(3, 7))
    h, c = cell(x, state)
    h1, c1 = cell(x[1:2], (state[0][1:2], state[1][1:2]))
    assert h.shape == (3, 7) and c.shape == (3, 7)
    assert torch.allclose(h[1:2], h1, atol=1e-6) and torch.allclose(c[1:2], c1, atol=1e-6)
