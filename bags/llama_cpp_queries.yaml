# Added to the llama.cpp regression replays of every bag (bags/<bag>/expected/llama_cpp.json): an
# embedded-model decision costs 6 to 12 s on 2 CPU cores, and the untrained SmolLM2 spends all 25
# queries of a task (paper default) on the quadruped bag, over 10 minutes. Four queries per task keep
# each pass near a minute and still check prompts, grammar-constrained answers and their effects.
navigator:
  ros__parameters:
    max_queries: 4
# Threads, batch and the CPU path pinned (with the Makefile's portable llama.cpp build): the
# expected files record them with the build's fingerprint, and a machine with the same fingerprint
# must match exactly. A GPU or flash attention would draw other tokens.
vlm_decider:
  ros__parameters:
    llama_cpp:
      n_threads: 2
      n_batch: 512
      n_gpu_layers: 0
      flash_attn: false
