"""Export: LoRA adapters merged into the base and written as GGUF, and adapters as GGUF.

Both go through llama.cpp's own converters (see converter.py), so the files are what
llama.cpp expects for any architecture it supports, the embedded SmolLM2 and Qwen3.5 alike.
The merged model is written at F16 (the unquantized reference for quantize.py); the adapter
GGUF loads at run time with `Llama(model_path=base, lora_path=adapter)`, which is how the
decider ships a student without shipping a whole model.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from localnav_ros.paths import git_revision
from localnav_ros.training.checkpoint import CheckpointMeta, write_meta
from localnav_ros.training.converter import Converter, run_converter
from localnav_ros.training.errors import TrainingError

__all__ = ["OUTTYPES", "export_lora_gguf", "export_model_gguf", "import_lora_gguf", "merge_adapters"]

logger = logging.getLogger(__name__)

OUTTYPES = ("f32", "f16", "bf16", "q8_0")
"""Converter output types (llama.cpp names); finer quantization is quantize.py's job."""


def check_adapter_dir(adapter_dir: Path) -> None:
    """Raise TrainingError unless adapter_dir is a peft adapter folder."""
    if not (adapter_dir / "adapter_config.json").is_file():
        raise TrainingError(
            f"{adapter_dir} is not a peft adapter folder (no adapter_config.json); pass an SFT/RL output's adapter/",
        )


def merge_adapters(base_dir: Path, adapter_dirs: list[Path], out_dir: Path, dtype: str = "float32") -> Path:
    """Merge the adapters, in order, into the base and save a Hugging Face folder at out_dir.

    Order matters for an RL adapter trained on top of a merged SFT model: pass [sft, rl].
    """
    from peft import PeftModel
    from transformers import AutoTokenizer

    from localnav_ros.training.models import load_model_and_tokenizer

    for adapter_dir in adapter_dirs:
        check_adapter_dir(adapter_dir)
    model, _ = load_model_and_tokenizer(base_dir, dtype)
    for adapter_dir in adapter_dirs:
        model = PeftModel.from_pretrained(model, str(adapter_dir)).merge_and_unload()
    model.save_pretrained(out_dir, safe_serialization=True)
    AutoTokenizer.from_pretrained(base_dir).save_pretrained(out_dir)
    extra = {"base_model_dir": str(base_dir), "adapters": [str(a) for a in adapter_dirs]}
    write_meta(out_dir, CheckpointMeta("export", 0, 0, git_revision(), {}, extra))
    logger.info("merged %s into %s -> %s", [a.name for a in adapter_dirs], base_dir, out_dir)
    return out_dir


def check_outtype(outtype: str) -> None:
    """Raise TrainingError for a converter output type outside OUTTYPES."""
    if outtype not in OUTTYPES:
        raise TrainingError(f"outtype {outtype!r} not in {OUTTYPES}; quantize further with quantize.quantize_gguf")


def export_model_gguf(converter: Converter, model_dir: Path, out_path: Path, outtype: str = "f16") -> Path:
    """A Hugging Face model folder (merged or base) as one GGUF file."""
    check_outtype(outtype)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    run_converter(converter, converter.convert_hf, [str(model_dir), "--outfile", str(out_path), "--outtype", outtype])
    return out_path


def export_lora_gguf(
    converter: Converter, adapter_dir: Path, base_dir: Path, out_path: Path, outtype: str = "f16"
) -> Path:
    """A peft LoRA adapter as a llama.cpp adapter GGUF for the base model in base_dir."""
    check_outtype(outtype)
    check_adapter_dir(adapter_dir)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    arguments = [str(adapter_dir), "--base", str(base_dir), "--outfile", str(out_path), "--outtype", outtype]
    run_converter(converter, converter.convert_lora, arguments)
    return out_path


def import_lora_gguf(adapter_gguf: Path, base_dir: Path, out_dir: Path) -> Path:
    """A llama.cpp adapter GGUF as a peft LoRA folder on the llama-family base in base_dir.

    export_lora_gguf's inverse, so SFT (`init_adapter`) and RL (`sft_adapter`) can go on from a
    shipped adapter whose peft folder is gone. Tensor names map back through gguf-py's table
    for the llama architecture; llama.cpp stores a llama's q and k rows permuted for its rotary
    layout (LlamaModel.permute in the converter), which is undone on lora_B. Values are kept
    as float32; alpha comes from the GGUF's adapter.lora.alpha.

    Raises:
        TrainingError: when the base is not a llama, or the GGUF is not a LoRA adapter for it.
    """
    import gguf
    import numpy as np
    import torch
    from peft import LoraConfig
    from safetensors import safe_open
    from safetensors.torch import save_file

    hparams = json.loads((base_dir / "config.json").read_text())
    if hparams.get("architectures") != ["LlamaForCausalLM"]:
        raise TrainingError(f"{base_dir} is a {hparams.get('architectures')}; only llama-family adapters are imported")
    reader = gguf.GGUFReader(str(adapter_gguf))
    if "adapter.lora.alpha" not in reader.fields:
        raise TrainingError(f"{adapter_gguf} has no adapter.lora.alpha; pass a llama.cpp LoRA adapter GGUF")
    alpha = float(reader.fields["adapter.lora.alpha"].parts[-1][0])
    tensors = {t.name: np.asarray(t.data, dtype=np.float32) for t in reader.tensors}
    names = gguf.get_tensor_name_map(gguf.MODEL_ARCH.LLAMA, int(hparams["num_hidden_layers"]))
    heads = {"q_proj": hparams["num_attention_heads"],
             "k_proj": hparams.get("num_key_value_heads", hparams["num_attention_heads"])}
    with safe_open(str(base_dir / "model.safetensors"), "pt") as base:
        weights = [k for k in base.keys() if k.endswith(".weight")]
    state, modules = {}, set()
    for key in weights:
        name = names.get_name(key, try_suffixes=(".weight",))
        if name is None or f"{name}.lora_a" not in tensors:
            continue
        module = key.removesuffix(".weight")
        lora_b = tensors.pop(f"{name}.lora_b")
        leaf = module.rsplit(".", 1)[-1]
        if leaf in heads:
            lora_b = _unpermute_rows(lora_b, int(heads[leaf]))
        state[f"base_model.model.{module}.lora_A.weight"] = torch.tensor(tensors.pop(f"{name}.lora_a"))
        state[f"base_model.model.{module}.lora_B.weight"] = torch.tensor(lora_b)
        modules.add(leaf)
    if not state or tensors:
        raise TrainingError(f"{adapter_gguf}: {len(tensors)} tensors match no module of {base_dir}; is it this base's adapter?")
    rank = next(iter(state.values())).shape[0]
    out_dir.mkdir(parents=True, exist_ok=True)
    LoraConfig(r=rank, lora_alpha=alpha, target_modules=sorted(modules), task_type="CAUSAL_LM",
               base_model_name_or_path=str(base_dir)).save_pretrained(str(out_dir))
    save_file(state, str(out_dir / "adapter_model.safetensors"))
    logger.info("imported %s: %d modules, rank %d, alpha %g -> %s", adapter_gguf.name, len(state) // 2, rank, alpha, out_dir)
    return out_dir


def _unpermute_rows(rows: Any, n_head: int) -> Any:
    """Rows (out, r) back from llama.cpp's rotary layout: the inverse of LlamaModel.permute."""
    return rows.reshape(n_head, rows.shape[0] // n_head // 2, 2, *rows.shape[1:]).swapaxes(1, 2).reshape(rows.shape)
