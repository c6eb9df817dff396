# E-RLVR at this machine's scale with the per-term advantages (GDPO) and a pool of episodes (ours,
# issue 42): rl_cpu.yaml's model, adapter and sampling; two episodes side by side, so a step trains
# on two groups; each reward term normalised within its group. Use with reward_short_success.yaml.
base_model: embedded
sft_adapter: ""
lora: {rank: 16, alpha: 32, dropout: 0.0, target_modules: all-linear}
group_size: 4
kl_beta: 0.04
temperature: 1.0
top_p: 1.0
max_new_tokens: 128
learning_rate: 1.0e-4        # session 24's rate: 5e-5 barely moves the answers, 2e-4 collapsed the action mix
max_grad_norm: 1.0
steps: 20
states_per_step: 2
max_episode_decisions: 6
seed: 0
dtype: float32
save_steps: 10
advantage: per_term
loss_normaliser: length
