"""One LoRA SFT step with TRL on a tiny llama: loss on the response only, provenance saved."""

import dataclasses
import json

import pytest
import torch

from localnav_ros.training import (
    CHECKPOINT_META,
    LoraSettings,
    SftConfig,
    build_sft_trainer,
    load_traces,
    lora_config,
    run_sft,
    split_by_home,
)
from localnav_ros.training.errors import TrainingError

from .conftest import make_tiny_llama

CONFIG = SftConfig(
    max_steps=1, use_cpu=True, max_length=128, logging_steps=1, learning_rate=1e-2, warmup_ratio=0.0, seed=7,
)


def test_labels_cover_only_the_response_and_its_end_token(tiny_model, tiny_tokenizer, trace_folder, tmp_path):
    splits = split_by_home(load_traces(trace_folder), 0.2, 0)
    trainer = build_sft_trainer(CONFIG, tiny_model, tiny_tokenizer, splits["train"], None, tmp_path / "out")
    batch = next(iter(trainer.get_train_dataloader()))
    ids, labels = batch["input_ids"][0], batch["labels"][0]
    assert tiny_tokenizer.decode(ids[labels != -100]).startswith("navigate(2)<|im_end|>")
    assert "Find a sofa" in tiny_tokenizer.decode(ids)
    assert "Find a sofa" not in tiny_tokenizer.decode(ids[labels != -100])


def test_one_sft_step_trains_the_adapter_and_records_its_provenance(tiny_model, tiny_tokenizer, trace_folder, tmp_path):
    splits = split_by_home(load_traces(trace_folder), 0.2, 0)
    result = run_sft(
        CONFIG, tiny_model, tiny_tokenizer, splits["train"], splits["validation"], tmp_path / "out", tmp_path,
    )
    assert result.steps == 1
    assert result.train_loss > 0 and result.eval_loss == result.eval_loss
    from safetensors.torch import load_file

    weights = load_file(str(result.adapter_dir / "adapter_model.safetensors"))
    lora_b = [w for name, w in weights.items() if "lora_B" in name]
    assert lora_b and any(torch.count_nonzero(w) > 0 for w in lora_b)  # B starts at zero; one step moves it
    meta = json.loads((result.adapter_dir / CHECKPOINT_META).read_text())
    assert (meta["stage"], meta["step"], meta["seed"]) == ("sft", 1, 7)
    assert meta["config"]["lora"]["rank"] == 16
    assert meta["git_revision"]
    assert meta["extra"]["train_records"] == len(splits["train"])


def test_frozen_patterns_get_no_adapter(tiny_model):
    from peft import get_peft_model

    model = get_peft_model(tiny_model, lora_config(LoraSettings(), exclude_patterns=("self_attn",)))
    adapted = {name for name, _ in model.named_modules() if name.endswith("lora_A")}
    assert adapted and not any("self_attn" in name for name in adapted)
    assert any("mlp" in name for name in adapted)



def lora_weights(model):
    return {name.replace(".default", ""): p.detach().clone() for name, p in model.named_parameters() if "lora_" in name}


def test_training_goes_on_from_a_saved_adapter_and_refuses_one_of_another_shape(tiny_tokenizer, trace_folder, tmp_path):
    from safetensors.torch import load_file

    splits = split_by_home(load_traces(trace_folder), 0.2, 0)
    first = run_sft(CONFIG, make_tiny_llama(tiny_tokenizer), tiny_tokenizer, splits["train"], None, tmp_path / "a", tmp_path)
    saved = load_file(str(first.adapter_dir / "adapter_model.safetensors"))
    again = dataclasses.replace(CONFIG, init_adapter=str(first.adapter_dir))
    trainer = build_sft_trainer(again, make_tiny_llama(tiny_tokenizer), tiny_tokenizer, splits["train"], None, tmp_path / "b")
    start = lora_weights(trainer.model)
    assert start.keys() == saved.keys() and all(torch.equal(start[k], saved[k]) for k in saved)
    assert any(torch.count_nonzero(w) > 0 for k, w in start.items() if "lora_B" in k)  # not a fresh adapter
    trainer.train()
    moved = lora_weights(trainer.model)
    assert any(not torch.equal(moved[k], start[k]) for k in start)
    other = dataclasses.replace(again, lora=LoraSettings(rank=8, alpha=16))
    with pytest.raises(TrainingError, match="r 16"):
        build_sft_trainer(other, make_tiny_llama(tiny_tokenizer), tiny_tokenizer, splits["train"], None, tmp_path / "c")
