# Teach the embedded student the target check (issue 41): LoRA SFT from the shipped adapter on the
# target-check records only (records: checks) of teacher
# traces made with counterfactual checks (`localnav train traces --check-negatives 3`), each
# teacher yes three times against the three counterfactuals (mostly no) beside it. Step 300 answers
# 137 of 140 val checks as the teacher does, but the shared weights moved the decisions too: it stopped
# calling done() and found fewer goals in closed loop (config/training/README.md, session 29).
# So it answers the checks alone: step 300, exported, is the shipped check adapter
# (llama_cpp.check_lora_path: embedded; session 30), and the decisions keep the shipped adapter.
# init_adapter is the shipped adapter as a peft folder: `localnav train import-adapter --out runs/sft-shipped`.
# The rest is sft_cpu.yaml's, with 600 steps (about 1.5 passes over the checks; 150 steps at 1e-4 moved the
# val checks' answers little, session 29) and a checkpoint every 150 to choose from on val.
base_model: embedded
vision: false
lora:
  rank: 16
  alpha: 16
  dropout: 0.05
  target_modules: all-linear
init_adapter: runs/sft-shipped
records: checks
action_repeats: {"yes": 3}        # quoted: YAML reads a bare yes as true
learning_rate: 2.0e-4
max_steps: 600
batch_size: 1
grad_accum: 2
max_length: 1024
warmup_ratio: 0.05
seed: 0
dtype: float32
use_cpu: true
gradient_checkpointing: false
save_steps: 150
logging_steps: 10
validation_fraction: 0.1
