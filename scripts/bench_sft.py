"""Benchmark LoRA SFT throughput on the embedded SmolLM2-135M: tokens per second of one training step.

    .venv/bin/python scripts/bench_sft.py              # 6 steps of a 630-token sequence, 1 torch thread
    .venv/bin/python scripts/bench_sft.py --threads 2
    .venv/bin/python scripts/bench_sft.py --quick      # 2 steps (CI smoke run)

A step is what config/training/sft_cpu.yaml trains: the adapter of its `lora` block on all linear
layers, fp32, forward + backward + AdamW update, on a sequence as long as a 24-object set-of-marks
prompt with its answer. The first step (allocation, warm-up) is left out of the median. The figure
says how long the CPU profile takes: its max_steps x batch_size x grad_accum sequences.
Last line: `BENCH sft key=value ...`.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch
from peft import get_peft_model

from localnav_ros.paths import CONFIG_DIR
from localnav_ros.training.config import SftConfig, config_from_yaml
from localnav_ros.training.models import default_cache_dir, load_model_and_tokenizer, resolve_base
from localnav_ros.training.sft import lora_config

PROFILE = CONFIG_DIR / "training" / "sft_cpu.yaml"
SEQUENCE_TOKENS = 630


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="2 steps")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    config = config_from_yaml(SftConfig, PROFILE)
    model, _ = load_model_and_tokenizer(resolve_base(config.base_model, default_cache_dir()), config.dtype)
    model = get_peft_model(model, lora_config(config.lora))
    optimiser = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=config.learning_rate)
    ids = torch.randint(100, 20_000, (1, SEQUENCE_TOKENS))
    seconds = []
    for _ in range(2 if args.quick else 6):
        start = time.perf_counter()
        model(input_ids=ids, labels=ids).loss.backward()
        optimiser.step()
        optimiser.zero_grad()
        seconds.append(time.perf_counter() - start)
    tok_s = SEQUENCE_TOKENS / statistics.median(seconds[1:])
    profile_tokens = config.max_steps * config.batch_size * config.grad_accum * SEQUENCE_TOKENS
    print(f"LoRA r{config.lora.rank} SFT step on {SEQUENCE_TOKENS} tokens, {args.threads} thread(s): {tok_s:.1f} tok/s")
    print(f"  {PROFILE.name} ({profile_tokens} tokens): about {profile_tokens / tok_s / 60:.0f} min")
    print(f"BENCH sft tok_s={tok_s:.1f} threads={args.threads} profile_min={profile_tokens / tok_s / 60:.1f}")


if __name__ == "__main__":
    main()
