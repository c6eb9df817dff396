# Quantizations the paper compares (llama.cpp ftypes Q8_0=7, Q4_K_M=15, IQ4_XS=30) and the
# measurement sizes (ours).
types: [Q8_0, Q4_K_M, IQ4_XS]
n_threads: 2
kl_max_prompts: 4
kl_max_tokens: 128
gen_tokens: 32
n_ctx: 2048
