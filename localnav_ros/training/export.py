"""Export: LoRA adapters merged into the base and written as GGUF, and adapters as GGUF.

Both go through llama.cpp's own converters (see converter.py), so the files are what
llama.cpp expects for any architecture it supports, the embedded SmolLM2 and Qwen3.5 alike.
The merged model is written at F16 (the unquantized reference for quantize.py); the adapter
GGUF loads at run time with `Llama(model_path=base, lora_path=adapter)`, which is how the
decider ships a student without shipping a whole model.
"""

from __future__ import annotations

import logging
from pathlib import Path

from localnav_ros.training.checkpoint import CheckpointMeta, git_revision, write_meta
from localnav_ros.training.converter import Converter, run_converter
from localnav_ros.training.errors import TrainingError

__all__ = ["OUTTYPES", "export_lora_gguf", "export_model_gguf", "merge_adapters"]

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
