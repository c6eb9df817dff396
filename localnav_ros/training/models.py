"""Base models for training: the embedded GGUF, any GGUF, or a safetensors folder.

transformers loads a llama-family GGUF dequantized to fp32 but refuses to `save_pretrained`
it (the config still carries a GGUF quantization_config). The GGUF is therefore turned once
into a plain Hugging Face folder (config rebuilt without quantization_config, weights as
safetensors, tokenizer with its chat template) in a cache directory keyed by the file's
content hash; training, merging and conversion all start from that folder, and a GPU run
on Qwen3.5-4B starts from its own safetensors folder by config alone.
"""

from __future__ import annotations

import hashlib
import logging
import os
from pathlib import Path
from typing import Any

from localnav_ros.training.cache import publish_folder
from localnav_ros.training.config import EMBEDDED_MODEL
from localnav_ros.training.errors import TrainingError

__all__ = ["default_cache_dir", "load_model_and_tokenizer", "materialize_gguf", "resolve_base"]

logger = logging.getLogger(__name__)

DTYPES = ("float32", "bfloat16", "float16")


def default_cache_dir() -> Path:
    """$LOCALNAV_CACHE_DIR, else ~/.cache/localnav (for scripts and the CLI, not the library)."""
    return Path(os.environ.get("LOCALNAV_CACHE_DIR", Path.home() / ".cache" / "localnav"))


def file_digest(path: Path) -> str:
    """First 16 hex digits of the file's SHA-256."""
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for chunk in iter(lambda: stream.read(1 << 22), b""):
            digest.update(chunk)
    return digest.hexdigest()[:16]


def materialize_gguf(gguf_path: Path, out_dir: Path) -> Path:
    """Write a GGUF model as a Hugging Face folder (fp32 safetensors + tokenizer) at out_dir.

    Raises:
        TrainingError: when transformers cannot read the GGUF's architecture.
    """
    from transformers import AutoModelForCausalLM, AutoTokenizer

    folder, name = str(gguf_path.parent), gguf_path.name
    try:
        tokenizer = AutoTokenizer.from_pretrained(folder, gguf_file=name)
        loaded = AutoModelForCausalLM.from_pretrained(folder, gguf_file=name)
    except (ValueError, KeyError, OSError) as error:
        raise TrainingError(
            f"transformers cannot load {gguf_path} ({error}); it reads llama/gemma3/qwen2 GGUFs only, "
            "give a safetensors folder as base_model instead"
        ) from error
    values = loaded.config.to_dict()
    values.pop("quantization_config", None)
    plain = AutoModelForCausalLM.from_config(type(loaded.config).from_dict(values))
    plain.load_state_dict(loaded.state_dict(), strict=True)

    def write(staging: Path) -> None:
        plain.save_pretrained(staging, safe_serialization=True)
        tokenizer.save_pretrained(staging)

    publish_folder(out_dir, write)
    logger.info("materialised %s as %s", gguf_path, out_dir)
    return out_dir


def resolve_base(base_model: str, cache_dir: Path) -> Path:
    """The Hugging Face folder of `base_model` ("embedded", a .gguf file or a folder).

    Raises:
        TrainingError: for a path that does not exist or is neither a GGUF nor a folder.
    """
    if base_model == EMBEDDED_MODEL:
        from localnav_ros.decider.llama_loading import default_model_path

        gguf_path = default_model_path()
    else:
        gguf_path = Path(base_model)
    if gguf_path.is_dir():
        if not (gguf_path / "config.json").is_file():
            raise TrainingError(
                f"base_model folder {gguf_path} has no config.json; point at a Hugging Face model folder",
            )
        return gguf_path
    if not gguf_path.is_file() or gguf_path.suffix != ".gguf":
        raise TrainingError(f"base_model {base_model!r} is neither 'embedded', a .gguf file nor a model folder")
    out_dir = cache_dir / "bases" / f"{gguf_path.stem}-{file_digest(gguf_path)}"
    if out_dir.is_dir():
        return out_dir
    return materialize_gguf(gguf_path, out_dir)


def torch_dtype(name: str) -> Any:
    """The torch dtype named `name`.

    Raises:
        TrainingError: for a name outside DTYPES.
    """
    import torch

    if name not in DTYPES:
        raise TrainingError(f"dtype {name!r} not in {DTYPES}")
    return getattr(torch, name)


def load_model_and_tokenizer(model_dir: Path, dtype: str = "float32", vision: bool = False) -> tuple[Any, Any]:
    """Load a causal LM (or, with vision, an image-text-to-text model) and its tokenizer/processor."""
    from transformers import AutoModelForCausalLM, AutoModelForImageTextToText, AutoProcessor, AutoTokenizer

    if vision:
        model = AutoModelForImageTextToText.from_pretrained(model_dir, dtype=torch_dtype(dtype))
        return model, AutoProcessor.from_pretrained(model_dir)
    model = AutoModelForCausalLM.from_pretrained(model_dir, dtype=torch_dtype(dtype))
    tokenizer = AutoTokenizer.from_pretrained(model_dir)
    if tokenizer.chat_template is None:
        raise TrainingError(f"tokenizer of {model_dir} has no chat template; training needs the model's own template")
    if tokenizer.pad_token is None:
        tokenizer.pad_token = tokenizer.eos_token
    return model, tokenizer
