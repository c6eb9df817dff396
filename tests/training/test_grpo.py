"""One GRPO step on a tiny llama in a toy branching environment."""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import pytest

from localnav_ros.training import (
    CHECKPOINT_META,
    Completion,
    GrpoConfig,
    RewardComponents,
    RewardConfig,
    StepOutcome,
    TrainingError,
    build_policy,
    group_advantages,
    outcome_scorer,
    run_grpo,
)
from localnav_ros.training.grpo import OutcomeScorer, action_name, step_advantages


@dataclass
class LineWorld:
    """An agent on a line, goal at 5; a completion moves it by its count of 'a' (at most 3)."""

    position: int = 0
    decisions: int = 0
    journal: list = field(default_factory=list)
    name: str = "root"

    def prompt(self) -> str:
        return f"You are at {self.position}. The goal is at 5."

    def fork(self) -> LineWorld:
        child = LineWorld(self.position, self.decisions, self.journal, f"{self.name}.{len(self.journal)}")
        self.journal.append(("fork", self.name, child.name))
        return child

    def execute(self, completion: Completion) -> StepOutcome:
        self.journal.append(("execute", self.name, completion.text))
        before = abs(5 - self.position)
        self.position += min(completion.text.count("a"), 3)
        self.decisions += 1
        state = "success" if self.position == 5 else "failure" if self.decisions >= 6 else "running"
        return StepOutcome(state, True, True, float(before), float(abs(5 - self.position)), 0, completion.n_tokens)

    def finished(self) -> bool:
        return self.position == 5 or self.decisions >= 6


@dataclass(frozen=True)
class RecordingScorer(OutcomeScorer):
    """The paper's scorer, noting each branch's name and total."""

    scored: list = field(default_factory=list)

    def __call__(self, branch, completion):
        components = super().__call__(branch, completion)
        self.scored.append((branch.name, components.total))
        return components


def test_advantages_are_group_normalised():
    advantages = group_advantages([1.0, 2.0, 3.0, 6.0])
    assert sum(advantages) == pytest.approx(0.0, abs=1e-9)
    assert sum(a * a for a in advantages) / 4 == pytest.approx(1.0, rel=1e-3)
    assert group_advantages([0.5] * 4) == [0.0] * 4


def test_one_grpo_step_forks_each_completion_and_continues_from_the_best(tiny_model, tiny_tokenizer, tmp_path):
    config = GrpoConfig(steps=2, max_new_tokens=6, learning_rate=1e-2, seed=3)
    policy = build_policy(tiny_model, config)
    initial = {n: p.detach().clone() for n, p in policy.named_parameters() if p.requires_grad}
    journal: list = []
    score = RecordingScorer(RewardConfig())
    scored = score.scored

    result = run_grpo(config, policy, tiny_tokenizer, lambda seed: LineWorld(journal=journal), score, tmp_path / "rl")

    forks = [entry for entry in journal if entry[0] == "fork"]
    executed = [entry[1] for entry in journal if entry[0] == "execute"]
    assert len(forks) == 8 and len(executed) == 8
    assert len(set(executed)) == 8  # every completion ran in its own branch
    assert "root" not in executed  # never in the state it was forked from
    best_first = max(scored[:4], key=lambda s: s[1])[0]
    assert {parent for _, parent, _ in forks[4:]} == {best_first}  # step 2 forks the best branch of step 1
    assert all(s.mean_kl >= 0 for s in result.stats)
    assert result.stats[0].mean_kl == pytest.approx(0.0, abs=1e-6)  # LoRA B starts at 0: policy == reference
    changed = sum(float((p.detach() - initial[n]).abs().sum()) for n, p in policy.named_parameters() if p.requires_grad)
    assert changed > 0
    meta = json.loads((result.adapter_dir / CHECKPOINT_META).read_text())
    assert (meta["stage"], meta["step"], meta["seed"]) == ("rl", 2, 3)
    assert meta["config"]["kl_beta"] == 0.04 and len(meta["extra"]["stats"]) == 2
    assert all(sum(s.actions.values()) == 4 for s in result.stats)


def test_a_step_trains_on_one_group_from_each_episode_of_the_pool(tiny_model, tiny_tokenizer, tmp_path):
    config = GrpoConfig(steps=2, max_new_tokens=6, learning_rate=1e-2, seed=3, states_per_step=2)
    journal: list = []
    seeds: list = []

    def new_episode(seed):
        seeds.append(seed)
        return LineWorld(journal=journal, name=f"episode{seed}")

    score = RecordingScorer(RewardConfig())
    result = run_grpo(config, build_policy(tiny_model, config), tiny_tokenizer, new_episode, score, tmp_path / "rl")

    assert seeds == [3, 4]  # two episodes side by side; neither ended in two decisions
    forks = [entry for entry in journal if entry[0] == "fork"]
    assert len(forks) == 16
    assert [parent for _, parent, _ in forks[:8]] == ["episode3"] * 4 + ["episode4"] * 4
    best = [max(score.scored[4 * k:4 * k + 4], key=lambda s: s[1])[0] for k in range(2)]
    assert [parent for _, parent, _ in forks[8:]] == [best[0]] * 4 + [best[1]] * 4  # each goes on from its best
    assert [sum(s.actions.values()) for s in result.stats] == [8, 8]
    assert result.episodes == 2


def test_per_term_advantages_give_a_small_term_its_own_weight():
    """In a group where done() decides, a 0.1 spread of the length term barely moves the paper's
    advantages; normalised on its own (GDPO) it separates the short success from the long one."""

    def components(done, brevity):
        return RewardComponents(done, 0.0, 0.0, brevity, 2.0 * done + 0.25 * brevity)

    group = [components(1.0, 0.6), components(1.0, 0.5), components(-1.0, 0.6), components(-1.0, 0.5)]
    reward = RewardConfig()
    (paper,) = step_advantages([group], reward, "group")
    (per_term,) = step_advantages([group], reward, "per_term")
    assert paper == pytest.approx(group_advantages([c.total for c in group]))
    assert paper[0] - paper[1] < 0.02
    assert per_term[0] - per_term[1] > 0.2
    assert per_term[1] > per_term[2]  # a long success still beats a short failure
    assert sum(per_term) == pytest.approx(0.0, abs=1e-9)


def test_per_term_advantages_are_normalised_over_the_whole_step():
    def components(done):
        return RewardComponents(done, 0.0, 0.0, 1.0, 2.0 * done + 0.25)

    groups = [[components(d) for d in (1.0, -1.0, 1.0, 1.0)], [components(0.0)] * 4]
    advantages = step_advantages(groups, RewardConfig(), "per_term")
    flat = [a for group in advantages for a in group]
    assert sum(flat) == pytest.approx(0.0, abs=1e-9)
    assert sum(a * a for a in flat) / len(flat) == pytest.approx(1.0, rel=1e-3)
    assert advantages[1] == [0.0] * 4  # a tied group teaches nothing


def test_dr_grpo_divides_every_completion_by_the_same_constant(tiny_model, tiny_tokenizer):
    import torch

    from localnav_ros.training.grpo import group_loss, prompt_ids, sample_group

    config = GrpoConfig(max_new_tokens=6, seed=3)
    policy = build_policy(tiny_model, config)
    ids = prompt_ids(tiny_tokenizer, LineWorld().prompt())
    generated, _ = sample_group(policy, tiny_tokenizer, ids, config, seed=11)
    width = generated.shape[1]
    advantages = group_advantages([1.0, 0.0, -1.0, 0.5])
    short = [1, width, width, width]  # a short answer with a positive advantage weighs less under the constant
    with torch.no_grad():
        own, _ = group_loss(policy, ids, generated, [width] * 4, advantages, 0.04)
        constant, _ = group_loss(policy, ids, generated, [width] * 4, advantages, 0.04, normaliser=2 * width)
        per_length, _ = group_loss(policy, ids, generated, short, advantages, 0.0)
        summed, _ = group_loss(policy, ids, generated, short, advantages, 0.0, normaliser=width)
    assert float(constant) == pytest.approx(float(own) / 2, rel=1e-5)
    assert float(per_length) != pytest.approx(float(summed))


def test_the_action_mix_reads_the_action_tag():
    assert action_name("<HISTORY>x</HISTORY><ACTION> navigate(O(3))</ACTION>") == "navigate"
    assert action_name("<ACTION>find_new_rooms()</ACTION>") == "find_new_rooms"
    assert action_name("<HISTORY>So far: explored R(1).</HISTORY>") == "invalid"
    assert action_name("<ACTION>searching_new_rooms()</ACTION>") == "invalid"  # sampled in a run, not an action


@pytest.mark.parametrize(
    "field_name, value", [("advantage", "gdpo"), ("loss_normaliser", "sum"), ("states_per_step", 0)]
)
def test_unknown_grpo_variants_are_refused(field_name, value):
    with pytest.raises(TrainingError):
        GrpoConfig(**{field_name: value})


def test_a_policy_without_trainable_parameters_is_refused(tiny_model, tiny_tokenizer, tmp_path):
    for parameter in tiny_model.parameters():
        parameter.requires_grad_(False)
    with pytest.raises(TrainingError, match="no trainable parameters"):
        run_grpo(
            GrpoConfig(steps=1), tiny_model, tiny_tokenizer, lambda seed: LineWorld(),
            outcome_scorer(RewardConfig()), tmp_path,
        )


def test_a_sampled_answer_ends_where_the_deciders_grammar_ends_it(tiny_tokenizer):
    import torch

    from localnav_ros.training.grpo import completion_length

    eos = tiny_tokenizer.eos_token_id

    def row(text: str, *tail: int) -> torch.Tensor:
        return torch.tensor(tiny_tokenizer(text, add_special_tokens=False)["input_ids"] + list(tail))

    answer = "<ACTION>done()</ACTION>"
    stopped = row(answer, eos, eos)
    assert completion_length(tiny_tokenizer, stopped) == len(stopped) - 1  # the answer and its EOS
    ran_on = row(answer + " the goal is at 5 and")
    n = completion_length(tiny_tokenizer, ran_on)
    assert n < len(ran_on) and tiny_tokenizer.decode(ran_on[:n]).endswith("</ACTION>")
    cut = row("<ACTION>navig")
    assert completion_length(tiny_tokenizer, cut) == len(cut)  # cut off by max_new_tokens
    early = row("<HISTORY>", eos)
    assert completion_length(tiny_tokenizer, torch.cat([early, row(answer)])) == len(early)


def test_an_update_climbs_the_advantage_weighted_likelihood(tiny_model, tiny_tokenizer):
    """The loss's sign: a small step raises sum_i A_i * mean_t log p(o_i) (first order; the KL
    term's gradient is 0 at the reference), the best completion gains and the worst loses.
    A flipped sign fails here, where the run-level test above only sees the parameters move."""
    import torch

    from localnav_ros.training.grpo import group_loss, prompt_ids, sample_group, token_logprobs

    config = GrpoConfig(max_new_tokens=6, seed=3)
    policy = build_policy(tiny_model, config)
    ids = prompt_ids(tiny_tokenizer, LineWorld().prompt())
    generated, completions = sample_group(policy, tiny_tokenizer, ids, config, seed=11)
    lengths = [c.n_tokens for c in completions]
    advantages = group_advantages([1.0, 0.0, -1.0, 0.5])

    def mean_logps() -> list[float]:
        with torch.no_grad():
            logp = token_logprobs(policy, ids, generated)
        return [float(logp[i, :n].mean()) for i, n in enumerate(lengths)]

    before = mean_logps()
    loss, _ = group_loss(policy, ids, generated, lengths, advantages, beta=0.04)
    loss.backward()
    with torch.no_grad():
        for parameter in policy.parameters():
            if parameter.grad is not None:
                parameter -= 1e-3 * parameter.grad
    moved = [after - b for after, b in zip(mean_logps(), before)]
    assert sum(a * m for a, m in zip(advantages, moved)) > 0
    assert moved[0] > 0 > moved[2]  # advantages +1.18 and -1.52, the group's extremes


def test_the_shared_prompt_gives_each_completion_its_own_forwards_log_probs_and_gradient(tiny_model, tiny_tokenizer):
    """token_logprobs runs the prompt once for the whole group; each completion must still get
    the log-probabilities, and the loss the gradient, of prompt + completion run on their own."""
    import torch

    from localnav_ros.training.grpo import prompt_ids, sample_group, token_logprobs

    config = GrpoConfig(max_new_tokens=6, seed=3)
    policy = build_policy(tiny_model, config)
    with torch.no_grad():  # LoRA B starts at 0; make the adapter's gradient path non-trivial
        for name, parameter in policy.named_parameters():
            if "lora_B" in name:
                parameter.normal_(std=0.1)
    ids = prompt_ids(tiny_tokenizer, LineWorld().prompt())
    generated, _ = sample_group(policy, tiny_tokenizer, ids, config, seed=11)
    trainable = [p for p in policy.parameters() if p.requires_grad]

    def gradient(loss):
        return torch.cat([g.flatten() for g in torch.autograd.grad(loss, trainable)])

    shared = token_logprobs(policy, ids, generated)
    own = []
    for row in generated:
        logits = policy(input_ids=torch.cat([ids[0], row]).unsqueeze(0)).logits[0, ids.shape[1] - 1 : -1]
        own.append(torch.log_softmax(logits, dim=-1).gather(-1, row.unsqueeze(-1)).squeeze(-1))
    own = torch.stack(own)
    assert torch.allclose(shared, own, atol=1e-5)
    weights = torch.tensor([[1.0], [-2.0], [0.5], [3.0]])
    assert torch.allclose(gradient((shared * weights).sum()), gradient((own * weights).sum()), atol=1e-5)
