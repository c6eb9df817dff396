"""The SRU training recipe runs end to end and reproduces itself whatever the worker count.

A tiny configuration (two homes, two episodes each, one DAgger round) goes through every stage:
expert rollouts, the VAE, behaviour cloning, a policy-mixed DAgger round. The shipped weights'
claim of reproducibility rests on the same seeds, so two runs with 1 and 2 rollout workers must
give identical weights.
"""

from dataclasses import replace

import pytest
import torch

from localnav_ros.navigation.sru_model import SruPlanner, load_policy, save_checkpoint
from localnav_ros.navigation.sru_train import TrainConfig, train

TINY = replace(TrainConfig(), train_home_seeds=(1000, 1001), episodes_per_home=2, dagger_betas=(1.0, 0.5),
               vae_epochs=1, bc_epochs=(2, 1), max_steps=40,
               val_home_seeds=(100_000,), val_episodes_per_home=1)


@pytest.mark.slow
def test_training_is_identical_with_one_and_two_rollout_workers_and_its_checkpoint_loads(tmp_path):
    one = train(replace(TINY, rollout_workers=1))
    two = train(replace(TINY, rollout_workers=2))
    assert one.round_success[0] == 1.0  # round 0 is the expert
    assert len(one.round_success) == len(one.val_success) == 2 and one.best_round in (0, 1)
    assert one.steps == two.steps > 0 and one.frames == two.frames > 0 and one.val_success == two.val_success
    for (name, a), (_, b) in zip(one.policy.state_dict().items(), two.policy.state_dict().items()):
        assert torch.equal(a, b), name
    path = tmp_path / "sru.pt"
    save_checkpoint(path, one.policy, seed=TINY.seed, step=one.steps, source_revision="test",
                    train_config=TINY.to_dict())
    policy, info = load_policy(path)
    assert info.step == one.steps and info.train_config["rollout_workers"] == 1
    SruPlanner(policy, info)  # the contract check passes on the trained module
