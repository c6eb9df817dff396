# E-RLVR (GRPO) at the LocalNav paper's settings. Source: LocalNav (ETH Zurich, 2026):
# N=4 completions per decision state, KL beta 0.04, LoRA rank 16 alpha 32, rollout
# temperature 1.0; reward weights 2.0/1.0/1.0/0.25 are in `reward:` below. Others: ours.
base_model: /models/Qwen3.5-4B
sft_adapter: runs/sft/adapter
lora: {rank: 16, alpha: 32, dropout: 0.0, target_modules: all-linear}
group_size: 4                 # paper
kl_beta: 0.04                 # paper
temperature: 1.0              # paper
top_p: 1.0
max_new_tokens: 256
learning_rate: 1.0e-5
max_grad_norm: 1.0
steps: 300
states_per_step: 4
max_episode_decisions: 30
seed: 0
dtype: bfloat16
save_steps: 50
