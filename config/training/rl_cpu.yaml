# E-RLVR on the embedded SmolLM2-135M on CPU: paper GRPO settings, few short steps (ours).
base_model: embedded
sft_adapter: ""
lora: {rank: 16, alpha: 32, dropout: 0.0, target_modules: all-linear}
group_size: 4
kl_beta: 0.04
temperature: 1.0
top_p: 1.0
max_new_tokens: 128          # the SFT model's answers average 62 tokens, 42% of them 64 or more
learning_rate: 1.0e-5
max_grad_norm: 1.0
steps: 50
states_per_step: 1
max_episode_decisions: 6     # a short run sees several episodes (at 30, 20 steps stayed in one)
seed: 0
dtype: float32
save_steps: 25
