# The E-RLVR reward. Weights: LocalNav paper (2.0 / 1.0 / 1.0 / 0.25). The normalisers
# (brevity target/max tokens, nodes for a full exploration reward, found bonus) are ours.
w_done: 2.0
w_nav: 1.0
w_exp: 1.0
w_brevity: 0.25
target_tokens: 32
max_tokens: 256
exp_norm_nodes: 20
found_bonus: 1.0
