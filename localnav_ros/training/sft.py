"""LoRA supervised fine-tuning on teacher traces with transformers + peft + TRL.

The records become TRL conversational prompt-completion rows, so the chat template is the
tokenizer's own (the one llama.cpp applies at deployment) and the loss falls on the response
tokens only. Vision layers stay frozen by excluding them from the LoRA targets: with
"all-linear" peft would otherwise put adapters into the vision tower too.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from localnav_ros.paths import git_revision
from localnav_ros.training.checkpoint import CheckpointMeta, write_meta
from localnav_ros.training.config import LoraSettings, SftConfig, config_to_dict
from localnav_ros.training.dataset import to_chat_examples
from localnav_ros.training.errors import TrainingError

__all__ = ["SftResult", "build_sft_trainer", "lora_config", "run_sft"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class SftResult:
    """What an SFT run produced.

    Attributes:
        adapter_dir: The final LoRA adapter (peft format, with tokenizer and provenance).
        steps: Optimiser steps done.
        train_loss: Mean training loss over the run.
        eval_loss: Validation loss at the end (nan without a validation set).
        seconds_per_step: Wall time per optimiser step, in seconds.
    """

    adapter_dir: Path
    steps: int
    train_loss: float
    eval_loss: float
    seconds_per_step: float


def lora_config(settings: LoraSettings, exclude_patterns: tuple[str, ...] = ()) -> Any:
    """peft LoraConfig for a causal LM; modules whose name holds an exclude pattern get no adapter."""
    from peft import LoraConfig

    exclude = "|".join(f".*{pattern}.*" for pattern in exclude_patterns) or None
    target = settings.target_modules if isinstance(settings.target_modules, str) else list(settings.target_modules)
    return LoraConfig(
        r=settings.rank,
        lora_alpha=settings.alpha,
        lora_dropout=settings.dropout,
        target_modules=target,
        exclude_modules=exclude,
        task_type="CAUSAL_LM",
    )


def build_sft_trainer(
    config: SftConfig, model: Any, tokenizer: Any, train_dataset: Any, eval_dataset: Any, out_dir: Path
) -> Any:
    """A TRL SFTTrainer over trace datasets (as loaded by dataset.load_traces)."""
    from transformers import TrainerCallback
    from trl import SFTConfig as TrlSftConfig
    from trl import SFTTrainer

    class ProvenanceCallback(TrainerCallback):  # type: ignore[misc]
        """Writes the provenance file into every intermediate checkpoint folder."""

        def on_save(self, args: Any, state: Any, control: Any, **kwargs: Any) -> None:
            folder = Path(args.output_dir) / f"checkpoint-{state.global_step}"
            meta = CheckpointMeta("sft", state.global_step, config.seed, git_revision(), config_to_dict(config), {})
            write_meta(folder, meta)

    args = TrlSftConfig(
        output_dir=str(out_dir / "trainer"),
        max_steps=config.max_steps,
        learning_rate=config.learning_rate,
        per_device_train_batch_size=config.batch_size,
        per_device_eval_batch_size=config.batch_size,
        gradient_accumulation_steps=config.grad_accum,
        max_length=config.max_length,
        warmup_steps=config.warmup_ratio,  # a float below 1 is a ratio of max_steps
        seed=config.seed,
        data_seed=config.seed,
        use_cpu=config.use_cpu,
        gradient_checkpointing=config.gradient_checkpointing,
        bf16=config.dtype == "bfloat16",
        fp16=config.dtype == "float16",
        save_strategy="steps" if config.save_steps else "no",
        save_steps=config.save_steps or 500,
        logging_steps=config.logging_steps,
        eval_strategy="no",
        completion_only_loss=True,
        report_to="none",
        disable_tqdm=True,
    )
    with_images = config.vision
    has_eval = eval_dataset is not None and len(eval_dataset) > 0
    peft_config = lora_config(config.lora, config.freeze_patterns if config.vision else ())
    if config.init_adapter:
        model = load_trainable_adapter(model, Path(config.init_adapter), peft_config)
        peft_config = None
    return SFTTrainer(
        model=model,
        args=args,
        train_dataset=to_chat_examples(train_dataset, with_images),
        eval_dataset=to_chat_examples(eval_dataset, with_images) if has_eval else None,
        processing_class=tokenizer,
        peft_config=peft_config,
        callbacks=[ProvenanceCallback()],
    )


def load_trainable_adapter(model: Any, adapter_dir: Path, expected: Any) -> Any:
    """The base with a saved adapter attached for further training.

    Raises:
        TrainingError: for a folder without an adapter, or one of another rank or alpha than
            expected (the run's provenance would name settings the adapter does not have). The
            adapter keeps the modules it was saved with.
    """
    from peft import PeftConfig, PeftModel

    try:
        saved = PeftConfig.from_pretrained(str(adapter_dir))
    except ValueError as error:
        raise TrainingError(f"init_adapter {adapter_dir} holds no peft adapter: {error}") from error
    mismatched = [
        f"{name} {getattr(saved, name)!r} (config: {getattr(expected, name)!r})"
        for name in ("r", "lora_alpha")
        if getattr(saved, name) != getattr(expected, name)
    ]
    if mismatched:
        raise TrainingError(f"init_adapter {adapter_dir} differs from the config's lora: {', '.join(mismatched)}")
    return PeftModel.from_pretrained(model, str(adapter_dir), is_trainable=True)


def run_sft(
    config: SftConfig, model: Any, tokenizer: Any, train_dataset: Any, eval_dataset: Any, out_dir: Path, base_dir: Path
) -> SftResult:
    """Train the LoRA adapter and save it to out_dir/adapter with its provenance."""
    trainer = build_sft_trainer(config, model, tokenizer, train_dataset, eval_dataset, out_dir)
    started = time.perf_counter()
    output = trainer.train()
    seconds = time.perf_counter() - started
    eval_loss = float("nan")
    if trainer.eval_dataset is not None:
        eval_loss = float(trainer.evaluate()["eval_loss"])
    adapter_dir = out_dir / "adapter"
    trainer.model.save_pretrained(adapter_dir)
    tokenizer.save_pretrained(adapter_dir)
    steps = int(output.global_step)
    result = SftResult(adapter_dir, steps, float(output.training_loss), eval_loss, seconds / max(steps, 1))
    extra = {
        "base_model_dir": str(base_dir),
        "train_records": len(train_dataset),
        "validation_records": len(eval_dataset) if eval_dataset is not None else 0,
        "train_loss": result.train_loss,
        "eval_loss": result.eval_loss,
        "seconds_per_step": result.seconds_per_step,
    }
    write_meta(adapter_dir, CheckpointMeta("sft", steps, config.seed, git_revision(), config_to_dict(config), extra))
    logger.info(
        "SFT: %d steps, loss %.4f, eval %.4f, %.2f s/step", steps, result.train_loss, eval_loss,
        result.seconds_per_step,
    )
    return result
