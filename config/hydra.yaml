# Real Hydra builds the scene graph (launch/hydra.launch.py); our builder does not run. Hydra's
# hydra/backend/dsg is remapped to /localnav/dsg by the launch file, so these topics stay ours.
# Hydra names objects by label id: the launch file passes its label space as labelspace_path.
segmenter:
  ros__parameters:
    model_path: /models/segmenter          # Hydra reads our labels from /localnav/semantics
    device: cuda
    max_rate_hz: 2.0
prompt_composer:
  ros__parameters:
    dsg_topic: localnav/dsg
    tokenizer_gguf_path: smollm2
vlm_decider:
  ros__parameters:
    backend: llama_cpp
navigator:
  ros__parameters:
    mode: handheld
    dsg_topic: localnav/dsg
    stable_ids: true                       # Hydra renumbers rooms on every update
