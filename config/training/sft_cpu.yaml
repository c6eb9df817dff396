# LoRA SFT on the embedded SmolLM2-135M-Instruct, text only, on 2 CPU cores in under an hour.
# Paper adapter shape (rank 16, alpha 16); the learning rate is raised from the paper's 2e-5
# because 100 steps at 2e-5 barely move a 135M model (ours). Budget: 100 steps x 2 sequences
# of about 630 tokens (a 24-object set-of-marks prompt) = 126k tokens; at the 120 tok/s that
# LoRA r16 fp32 reaches on 2 idle cores (team toolchain notes) that is about 18 minutes. Measured on
# a machine shared by 7 jobs (load 7-9 on 2 cores): 3 steps of 4 sequences, 7548 tokens, in
# 1534 s (4.9 tok/s): on such a machine no CPU profile finishes in an hour.
# scripts/bench_sft.py on the idle machine: 34.8 tok/s with 1 torch thread, 45.6 with 2, so the
# 100 steps take about 60 or 46 minutes.
base_model: embedded
vision: false
lora:
  rank: 16
  alpha: 16
  dropout: 0.05
  target_modules: all-linear
learning_rate: 2.0e-4
max_steps: 100
batch_size: 1
grad_accum: 2
max_length: 1024
warmup_ratio: 0.05
seed: 0
dtype: float32
use_cpu: true
gradient_checkpointing: false   # memory is no concern at 135M; saves a recomputed forward
save_steps: 25
logging_steps: 10
validation_fraction: 0.1
