# Teach the embedded student the target check (issue 41) without training its decisions again:
# LoRA SFT from the shipped adapter on the target-check records only (records: checks) of teacher
# traces made with counterfactual checks (`localnav train traces --check-negatives 3`), each
# teacher yes three times against the three counterfactuals (mostly no) beside it.
# init_adapter is the shipped adapter as a peft folder: `localnav train import-adapter --out runs/sft-shipped`.
# The rest is sft_cpu.yaml's, at half its learning rate: the shared weights also decide the actions.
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
learning_rate: 1.0e-4
max_steps: 150
batch_size: 1
grad_accum: 2
max_length: 1024
warmup_ratio: 0.05
seed: 0
dtype: float32
use_cpu: true
gradient_checkpointing: false
save_steps: 50
logging_steps: 10
validation_fraction: 0.1
