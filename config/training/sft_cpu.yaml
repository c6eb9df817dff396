# LoRA SFT on the embedded SmolLM2-135M-Instruct, text only, on 2 CPU cores in under an hour.
# Paper adapter shape (rank 16, alpha 16); the learning rate is raised from the paper's 2e-5
# because 150 steps at 2e-5 barely move a 135M model (ours). Measured here: about 2-4 s per
# step at max_length 1024, batch 1 (see config/training/README.md), so 150 steps x 4 = 600 seqs
# take about 10-20 minutes on a quiet machine and well under an hour on a loaded one.
base_model: embedded
vision: false
lora:
  rank: 16
  alpha: 16
  dropout: 0.05
  target_modules: all-linear
learning_rate: 2.0e-4
max_steps: 150
batch_size: 1
grad_accum: 4
max_length: 1024
warmup_ratio: 0.05
seed: 0
dtype: float32
use_cpu: true
save_steps: 50
logging_steps: 10
validation_fraction: 0.1
