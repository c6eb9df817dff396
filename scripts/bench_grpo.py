"""Benchmark one GRPO group on the embedded SmolLM2-135M: the shared prompt against N copies of it.

    .venv/bin/python scripts/bench_grpo.py             # 3 rounds, 600-token prompt, 80-token answers
    .venv/bin/python scripts/bench_grpo.py --quick     # 1 round, 200-token prompt, 8-token answers (CI smoke run)

A group is what `localnav train rl` does per decision state with config/training/rl_cpu.yaml:
sample N completions, then the loss forward (policy and reference) and backward. The library
runs the prompt once and repeats its KV cache for the N completions (training.grpo.prompt_cache);
the baseline here is the plain way, the prompt repeated N times in the batch. Both sample the
same tokens (same seed), so the rounds time the same work; they alternate, and the medians are
compared. Last line: `BENCH grpo key=value ...`.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import torch

from localnav_ros.paths import CONFIG_DIR
from localnav_ros.training.config import GrpoConfig, config_from_yaml
from localnav_ros.training.grpo import build_policy, group_advantages, group_loss, sample_group
from localnav_ros.training.models import default_cache_dir, load_model_and_tokenizer, resolve_base

PROFILE = CONFIG_DIR / "training" / "rl_cpu.yaml"
PROMPT_TOKENS = 600
ANSWER_TOKENS = 80


def repeated_group(model, tokenizer, ids, config: GrpoConfig, seed: int, advantages: list[float]) -> float:
    """The baseline: the same sampling and loss with the prompt repeated N times; seconds."""
    start = time.perf_counter()
    torch.manual_seed(seed)
    batch = ids.repeat(config.group_size, 1)
    with torch.no_grad():
        output = model.generate(
            input_ids=batch, attention_mask=torch.ones_like(batch), do_sample=True, temperature=config.temperature,
            top_p=config.top_p, top_k=0, max_new_tokens=config.max_new_tokens,
            pad_token_id=tokenizer.pad_token_id, eos_token_id=tokenizer.eos_token_id,
        )
    generated = output[:, ids.shape[1]:]

    def logprobs():
        logits = model(input_ids=output).logits[:, ids.shape[1] - 1 : -1, :].float()
        return torch.log_softmax(logits, dim=-1).gather(-1, generated.unsqueeze(-1)).squeeze(-1)

    logp = logprobs()
    with torch.no_grad(), model.disable_adapter():
        ref = logprobs()
    delta = ref - logp
    adv = torch.tensor(advantages).unsqueeze(1)
    per_token = torch.exp(logp - logp.detach()) * adv - config.kl_beta * (torch.exp(delta) - delta - 1.0)
    (-per_token.mean(dim=1).mean()).backward()
    return time.perf_counter() - start


def shared_group(model, tokenizer, ids, config: GrpoConfig, seed: int, advantages: list[float]) -> float:
    """The library's group: sample_group, then group_loss over the full rows as the baseline; seconds."""
    start = time.perf_counter()
    generated, _ = sample_group(model, tokenizer, ids, config, seed)
    loss, _ = group_loss(model, ids, generated, [generated.shape[1]] * len(generated), advantages, config.kl_beta)
    loss.backward()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="1 round, 200-token prompt, 8-token answers")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    prompt_tokens, answer_tokens = (200, 8) if args.quick else (PROMPT_TOKENS, ANSWER_TOKENS)
    config = dataclasses.replace(config_from_yaml(GrpoConfig, PROFILE), max_new_tokens=answer_tokens)
    model, tokenizer = load_model_and_tokenizer(resolve_base(config.base_model, default_cache_dir()), config.dtype)
    policy = build_policy(model, config)
    ids = torch.randint(100, 20_000, (1, prompt_tokens), generator=torch.Generator().manual_seed(0))
    advantages = group_advantages([float(i) for i in range(config.group_size)])
    times: dict[str, list[float]] = {"repeated": [], "shared": []}
    for round_ in range(1 if args.quick else 3):
        for name, group in (("repeated", repeated_group), ("shared", shared_group)):
            times[name].append(group(policy, tokenizer, ids, config, round_, advantages))
            policy.zero_grad()
    repeated, shared = statistics.median(times["repeated"]), statistics.median(times["shared"])
    print(
        f"GRPO group, N={config.group_size}, {prompt_tokens}-token prompt, {answer_tokens}-token answers, "
        f"{args.threads} thread(s): prompt repeated {repeated:.1f} s, shared {shared:.1f} s, {repeated / shared:.2f}x"
    )
    print(f"BENCH grpo repeated_s={repeated:.2f} shared_s={shared:.2f} speedup={repeated / shared:.2f} threads={args.threads}")


if __name__ == "__main__":
    main()
