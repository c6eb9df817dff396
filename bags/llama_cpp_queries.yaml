# Added to the llama.cpp regression replays of every bag (bags/<bag>/expected/llama_cpp.json): an
# embedded-model decision costs 6 to 12 s on 2 CPU cores, and the untrained SmolLM2 spends all 25
# queries of a task (paper default) on the quadruped bag, over 10 minutes. Four queries per task keep
# each pass near a minute and still check prompts, grammar-constrained answers and their effects.
navigator:
  ros__parameters:
    max_queries: 4
