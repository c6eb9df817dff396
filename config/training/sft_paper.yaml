# LoRA SFT at the LocalNav paper's settings: Qwen3.5-4B from safetensors on one GPU.
# Source: LocalNav (ETH Zurich, 2026), training section: LoRA rank 16, alpha 16, lr 2e-5,
# 500 steps, vision layers frozen. Fields not in the paper are marked "ours".
base_model: /models/Qwen3.5-4B          # a local safetensors folder (no hub access at run time)
vision: true                            # image + prompt in, AutoModelForImageTextToText
freeze_patterns: [visual, vision_tower, vision_model, multi_modal_projector]   # paper: vision frozen
lora:
  rank: 16                              # paper
  alpha: 16                             # paper
  dropout: 0.05                         # ours
  target_modules: all-linear            # ours (vision excluded by freeze_patterns)
learning_rate: 2.0e-5                   # paper
max_steps: 500                          # paper
batch_size: 4                           # ours
grad_accum: 4                           # ours
max_length: 4096                        # ours: set-of-marks prompt + image tokens
warmup_ratio: 0.03                      # ours
seed: 0
dtype: bfloat16
use_cpu: false
gradient_checkpointing: true    # ours: fits a 4B VLM with images in GPU memory
save_steps: 100
logging_steps: 10
validation_fraction: 0.1
