# reward.yaml with the length term paid only to answers whose action gained something, relative to
# the group's other such answers (rewards.short_success_terms; issue 42). Weights: the paper's.
w_done: 2.0
w_nav: 1.0
w_exp: 1.0
w_brevity: 0.25
target_tokens: 32            # unused by short_success; kept so the file loads as RewardConfig
max_tokens: 256
exp_norm_nodes: 20
found_bonus: 1.0
length_term: short_success
