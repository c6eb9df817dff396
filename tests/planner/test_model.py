"""The policy wrapper on torch: shapes, output range, state reset, checkpoint contract and provenance."""

import numpy as np
import pytest
import torch

from localnav_ros.planner.errors import PlannerError
from localnav_ros.planner.model import SruPlanner, TorchPolicy, load_policy, save_checkpoint
from localnav_ros.planner.policy import COMMAND_SCALE, SruPolicy, SruPolicyConfig

SMALL = SruPolicyConfig(hidden_size=16, encoder_width=8, attention_dim=16, attention_heads=2,
                        attention_queries=2, actor_hidden=(16,))


def _planner(seed: int = 0) -> SruPlanner:
    torch.manual_seed(seed)
    return SruPlanner(TorchPolicy(SruPolicy(SMALL)))


def _inputs(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    depth = rng.uniform(0.3, 8.0, (360, 640)).astype(np.float32)
    depth[:10] = np.nan
    depth[-5:] = -np.inf
    return depth, rng.normal(size=16).astype(np.float32)


def test_a_step_gives_three_commands_within_the_published_scale():
    command = _planner().step(*_inputs(0))
    assert command.shape == (3,) and command.dtype == np.float32
    assert np.all(np.abs(command) <= np.array(COMMAND_SCALE))


def test_reset_restores_the_first_step_output_and_memory_changes_it_otherwise():
    planner = _planner()
    depth, state = _inputs(1)
    first = planner.step(depth, state)
    second = planner.step(depth, state)
    planner.reset()
    again = planner.step(depth, state)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, second)


def test_a_batch_rollout_matches_single_steps():
    torch.manual_seed(0)
    policy = SruPolicy(SMALL).eval()
    latents = torch.randn(2, 3, 64, 5, 8)
    states = torch.randn(2, 3, 16)
    with torch.no_grad():
        commands, _ = policy.rollout(latents, states, policy.initial_state(2))
        hc = policy.initial_state(1)
        for t in range(3):
            single, hc = policy.step(latents[1:2, t], states[1:2, t], hc)
            assert torch.allclose(commands[1, t], single[0], atol=1e-5)
    assert commands.shape == (2, 3, 3)


def test_a_wrong_state_length_is_refused_with_the_shape():
    with pytest.raises(PlannerError, match=r"\(15,\)"):
        _planner().step(_inputs(0)[0], np.zeros(15, np.float32))


def test_a_checkpoint_round_trips_with_its_provenance(tmp_path):
    torch.manual_seed(3)
    policy = SruPolicy(SMALL)
    path = tmp_path / "policy.pt"
    save_checkpoint(path, policy, seed=7, step=42, source_revision="abc123", train_config={"lr": 1e-3})
    planner = SruPlanner.load(path)
    assert planner.info.seed == 7 and planner.info.step == 42 and planner.info.source_revision == "abc123"
    assert planner.info.config == SMALL.to_dict() and planner.info.train_config == {"lr": 1e-3}
    reference = SruPlanner(TorchPolicy(policy))
    depth, state = _inputs(2)
    np.testing.assert_allclose(planner.step(depth, state), reference.step(depth, state), atol=1e-6)


def test_a_file_that_is_not_a_checkpoint_is_refused(tmp_path):
    path = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, path)
    with pytest.raises(PlannerError, match="not an SRU checkpoint"):
        load_policy(path)
    with pytest.raises(PlannerError, match="does not exist"):
        load_policy(tmp_path / "missing.pt")


def test_a_policy_file_of_another_suffix_is_refused_with_the_ones_it_takes(tmp_path):
    with pytest.raises(PlannerError, match=r"suffix '\.pth'; expected one of \['\.onnx', '\.pt'\]"):
        SruPlanner.load(tmp_path / "policy.pth")
