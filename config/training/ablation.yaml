# The paper's ablation: every row on the same held-out ObjectNav episodes, privileged mode
# (`localnav eval ablation`; AblationConfig / AblationRow in localnav_ros/training/ablation.py).
# Paths are relative to where the command runs and are what config/training/README.md's typical
# run writes; a row whose files are not there yet is skipped and named.
episodes: 100          # the issue's minimum for the table
split: test
seed: 0
episodes_per_home: 10   # 100 episodes in 10 homes
mode: privileged
max_queries: 25        # config/handheld.yaml
max_leg_s: 400.0
rows:
  - name: teacher      # the scripted teacher that wrote the traces: the reference
    model: scripted teacher
    quant: "-"
    backend: teacher
  - name: untrained    # the embedded SmolLM2-135M-Instruct without an adapter (lora_path "")
    model: SmolLM2-135M
    quant: Q4_1
  - name: sft          # the SFT adapter on the embedded GGUF: what a robot would run
    model: SmolLM2-135M
    sft: true
    quant: Q4_1
    lora_path: runs/export/adapter-F16.gguf
  - name: sft-f16      # the merged SFT model, unquantized: the quantization reference
    model: SmolLM2-135M
    sft: true
    quant: F16
    model_path: runs/export/model-F16.gguf
  - name: sft-q8_0
    model: SmolLM2-135M
    sft: true
    quant: Q8_0
    model_path: runs/quant/model-F16-Q8_0.gguf
  - name: sft-q4_k_m
    model: SmolLM2-135M
    sft: true
    quant: Q4_K_M
    model_path: runs/quant/model-F16-Q4_K_M.gguf
  - name: sft-iq4_xs
    model: SmolLM2-135M
    sft: true
    quant: IQ4_XS
    model_path: runs/quant/model-F16-IQ4_XS.gguf
  - name: sft-rl       # SFT then E-RLVR, merged (localnav train export --adapter runs/sft/adapter runs/rl/adapter)
    model: SmolLM2-135M
    sft: true
    rl: true
    quant: F16
    model_path: runs/export-rl/model-F16.gguf
