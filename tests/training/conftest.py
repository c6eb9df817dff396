"""Fixtures of the training tests: a tiny tokenizer and model, trace folders, the real tokenizer.

The tiny tokenizer is a ChatML BPE trained in a fraction of a second, so SFT and GRPO steps
run on a real transformers model without the 10 s load of the embedded tokenizer; the
export round trip needs a tokenizer llama.cpp's converter recognises and takes the real one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from localnav_ros.training import TraceRecord, write_traces

CHATML = (
    "{% for message in messages %}{{ '<|im_start|>' + message['role'] + '\n' + message['content'] + '<|im_end|>' + '\n' }}"
    "{% endfor %}{% if add_generation_prompt %}{{ '<|im_start|>assistant\n' }}{% endif %}"
)
CORPUS = [
    "You are at room 3. Objects: 1 chair, 2 sofa, 3 table, 4 bed. Find a sofa.",
    "navigate(2) explore(1) find_new_rooms() done() the goal is in the living room kitchen hallway",
    "a aa aaa b bb 0 1 2 3 4 5 6 7 8 9",
]


@pytest.fixture(scope="session")
def tiny_tokenizer():
    """A byte-level BPE with the ChatML template and special tokens (pad = eos = <|im_end|>)."""
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers
    from transformers import PreTrainedTokenizerFast

    bpe = Tokenizer(models.BPE())
    bpe.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False)
    bpe.decoder = decoders.ByteLevel()
    trainer = trainers.BpeTrainer(
        vocab_size=400, special_tokens=["<|endoftext|>", "<|im_start|>", "<|im_end|>"],
        initial_alphabet=pre_tokenizers.ByteLevel.alphabet(),
    )
    bpe.train_from_iterator(CORPUS, trainer)
    tokenizer = PreTrainedTokenizerFast(
        tokenizer_object=bpe, bos_token="<|im_start|>", eos_token="<|im_end|>", pad_token="<|im_end|>", unk_token="<|endoftext|>"
    )
    tokenizer.chat_template = CHATML
    return tokenizer


def make_tiny_llama(tokenizer, hidden: int = 32, layers: int = 2, seed: int = 0):
    """A randomly initialised llama-architecture model over the tokenizer's vocabulary."""
    import torch
    from transformers import LlamaConfig, LlamaForCausalLM

    torch.manual_seed(seed)
    config = LlamaConfig(
        vocab_size=len(tokenizer), hidden_size=hidden, intermediate_size=2 * hidden, num_hidden_layers=layers,
        num_attention_heads=4, num_key_value_heads=2, max_position_embeddings=512, tie_word_embeddings=True,
        bos_token_id=tokenizer.bos_token_id, eos_token_id=tokenizer.eos_token_id, pad_token_id=tokenizer.pad_token_id,
    )
    return LlamaForCausalLM(config)


@pytest.fixture
def tiny_model(tiny_tokenizer):
    """A fresh tiny llama (2 layers, width 32)."""
    return make_tiny_llama(tiny_tokenizer)


def write_png(path: Path, value: int) -> None:
    """A 16x16 grey PNG (a stand-in for a set-of-marks image)."""
    import cv2

    path.parent.mkdir(parents=True, exist_ok=True)
    assert cv2.imwrite(str(path), np.full((16, 16, 3), value, dtype=np.uint8))


def make_records(folder: Path, homes: int, steps: int, failed_homes: tuple[int, ...] = ()) -> list[TraceRecord]:
    """`steps` decisions in each of `homes` homes, one episode per home, images written."""
    records = []
    for home in range(homes):
        for step in range(steps):
            image = f"images/h{home}_s{step}.png"
            write_png(folder / image, (10 * home + step) % 256)
            records.append(TraceRecord(
                episode_id=f"ep{home}", home_id=f"home{home:02d}", split="train", step=step, goal="sofa",
                prompt_text=f"You are at room {step}. Objects: 1 chair, 2 sofa. Find a sofa.",
                response_text="navigate(2)", image_path=image, valid_object_ids=[1, 2], valid_room_ids=[0, step],
                outcome="failure" if home in failed_homes else "success",
            ))
    return records


@pytest.fixture
def trace_folder(tmp_path):
    """A trace folder: 6 homes x 3 decisions, home 5's episode failed."""
    folder = tmp_path / "traces"
    write_traces(make_records(folder, homes=6, steps=3, failed_homes=(5,)), folder)
    return folder


@pytest.fixture(scope="session")
def smollm_tokenizer():
    """The embedded SmolLM2-135M-Instruct tokenizer, read from its GGUF (about 10 s)."""
    from transformers import AutoTokenizer

    from localnav_ros.decider.llama_loading import default_model_path

    path = default_model_path()
    return AutoTokenizer.from_pretrained(str(path.parent), gguf_file=path.name)
