"""Model and LoRA files that llama.cpp would crash on or misapply are refused before it sees them.

The bad adapters are built in tmp_path with gguf.GGUFWriter, either copies of the shipped adapter
with one thing changed or small ones for the embedded SmolLM2-135M, and the truncated files are
cut from the real ones. `llama_cpp.Llama` is replaced by a stub that fails the test, so a check
that lets a bad file through shows up as that failure, not as a segfault at the first decision.
"""

import re
from pathlib import Path

import numpy as np
import pytest

from localnav_ros.decider import DeciderError, LlamaCppConfig
from localnav_ros.decider.llama_loading import (
    EMBEDDED_ADAPTER_PATH,
    check_gguf_file,
    check_lora_fits,
    default_model_path,
    load_llama,
)

gguf = pytest.importorskip("gguf", reason="the gguf package (training extra) is missing")
llama_cpp = pytest.importorskip("llama_cpp", reason="llama-cpp-python is not installed")

RANK = 8


@pytest.fixture
def llama_unreached(monkeypatch: pytest.MonkeyPatch) -> None:
    """llama.cpp must not be handed the file: the check refuses it first."""

    def unreached(**kwargs: object) -> None:
        pytest.fail(f"llama.cpp was handed model {kwargs['model_path']}, lora {kwargs['lora_path']}")

    monkeypatch.setattr(llama_cpp, "Llama", unreached)


def write_adapter(path: Path, tensors: dict[str, np.ndarray], architecture: str = "llama",
                  general_type: str = "adapter") -> Path:
    """A LoRA GGUF holding `tensors` (numpy shapes: rows first, the reverse of ggml's order)."""
    writer = gguf.GGUFWriter(str(path), architecture)
    writer.add_type(general_type)
    writer.add_string(gguf.Keys.Adapter.TYPE, "lora")
    writer.add_float32(gguf.Keys.Adapter.LORA_ALPHA, 16.0)
    for name, data in tensors.items():
        writer.add_tensor(name, data)
    writer.write_header_to_file()
    writer.write_kv_data_to_file()
    writer.write_tensors_to_file()
    writer.close()
    return path


def shipped_tensors() -> dict[str, np.ndarray]:
    """The shipped adapter's tensors, as numpy arrays."""
    return {t.name: np.array(t.data) for t in gguf.GGUFReader(str(EMBEDDED_ADAPTER_PATH)).tensors}


def lora(width_in: int, width_out: int, rank: int = RANK) -> tuple[np.ndarray, np.ndarray]:
    """A lora_a/lora_b pair adapting a width_in -> width_out weight."""
    return np.zeros((rank, width_in), np.float32), np.zeros((width_out, rank), np.float32)


def _pair(name: str, lora_a: np.ndarray, lora_b: np.ndarray) -> dict[str, np.ndarray]:
    return {f"{name}.lora_a": lora_a, f"{name}.lora_b": lora_b}


def truncated_copy(source: Path, path: Path, size: int) -> Path:
    """The first `size` bytes of `source`, as a download cut short leaves them."""
    with source.open("rb") as whole, path.open("wb") as cut:
        cut.write(whole.read(size))
    return path


def test_the_shipped_adapter_and_a_written_one_pass_the_checks(tmp_path):
    model = check_gguf_file(default_model_path(), "model")
    assert model.metadata["general.architecture"] == "llama"
    assert model.shapes["blk.0.ffn_down.weight"] == (1536, 576)  # ggml order: input width first
    check_lora_fits(check_gguf_file(EMBEDDED_ADAPTER_PATH, "LoRA adapter"), model)
    down_a, down_b = lora(1536, 576)
    written = write_adapter(tmp_path / "down.gguf", {"blk.3.ffn_down.weight.lora_a": down_a,
                                                    "blk.3.ffn_down.weight.lora_b": down_b})
    check_lora_fits(check_gguf_file(written, "LoRA adapter"), model)


@pytest.mark.parametrize(("cut", "problem"), [
    (-1000, r"is truncated: tensor 'blk\.\d+\.[a-z_]+\.weight\.lora_[ab]' ends at byte 9798368 but the file has "
            r"9797368 bytes; re-download or re-export it"),
    (20_000, r"has a truncated or corrupt GGUF header: it ends at byte 20000, inside the header; "
             r"re-create or re-download it"),
], ids=["in the data", "in the tensor table"])
def test_a_truncated_lora_adapter_is_refused_before_llama_cpp(tmp_path, llama_unreached, cut, problem):
    size = EMBEDDED_ADAPTER_PATH.stat().st_size
    path = truncated_copy(EMBEDDED_ADAPTER_PATH, tmp_path / "cut.gguf", cut % size)
    with pytest.raises(DeciderError, match=f"^LoRA adapter file {re.escape(str(path))} {problem}$"):
        load_llama(LlamaCppConfig(lora_path=str(path)))


def test_a_lora_adapter_for_another_architecture_is_refused_before_llama_cpp(tmp_path, llama_unreached):
    path = write_adapter(tmp_path / "qwen.gguf", shipped_tensors(), architecture="qwen2")
    with pytest.raises(DeciderError, match=rf"^LoRA adapter {re.escape(str(path))} is for architecture 'qwen2' but "
                                           r"model .*SmolLM2-135M-Instruct.Q4_1.gguf is 'llama'; use an adapter"):
        load_llama(LlamaCppConfig(lora_path=str(path)))


def test_a_file_that_is_not_a_lora_adapter_is_refused_as_one(tmp_path, llama_unreached):
    path = write_adapter(tmp_path / "model.gguf", _pair("blk.0.attn_q.weight", *lora(576, 576)), general_type="model")
    with pytest.raises(DeciderError, match=r"is not a LoRA adapter \(general.type 'model', adapter.type 'lora'\)"):
        load_llama(LlamaCppConfig(lora_path=str(path)))


def _narrower_down_proj() -> dict[str, np.ndarray]:
    """The shipped adapter with blk.7.ffn_down's lora_a taking 1024 inputs instead of 1536."""
    tensors = shipped_tensors()
    tensors["blk.7.ffn_down.weight.lora_a"] = np.zeros((16, 1024), np.float16)
    return tensors


SHAPE_FAULTS = {
    "lora_a of another input width": (
        _narrower_down_proj,
        r"blk\.7\.ffn_down\.weight\.lora_a is \[1024, 16\], \.lora_b \[16, 576\], the model's blk\.7\.ffn_down\.weight "
        r"\[1536, 576\]: lora_a needs the input width 1536, not 1024"),
    "lora_b of another output width": (
        lambda: _pair("blk.0.ffn_up.weight", *lora(576, 2048)),
        r"blk\.0\.ffn_up\.weight\.lora_a is \[576, 8\], \.lora_b \[8, 2048\], the model's blk\.0\.ffn_up\.weight "
        r"\[576, 1536\]: lora_b needs the output width 1536, not 2048"),
    "a and b transposed": (
        lambda: _pair("blk.0.ffn_down.weight", *lora(576, 1536)),
        r"blk\.0\.ffn_down\.weight\.lora_a is \[576, 8\].*: lora_a needs the input width 1536, not 576"),
    "ranks that differ": (
        lambda: _pair("blk.0.attn_q.weight", lora(576, 576)[0], lora(576, 576, rank=4)[1]),
        r"lora_a has rank 8 but lora_b rank 4"),
    "a tensor the model lacks": (
        lambda: _pair("blk.30.attn_q.weight", *lora(576, 576)),
        r"it adapts blk\.30\.attn_q\.weight, which the model does not have"),
    "an unpaired lora_a": (
        lambda: {"blk.0.attn_q.weight.lora_a": lora(576, 576)[0]},
        r"blk\.0\.attn_q\.weight has only its \.lora_a"),
    "an embedding of another vocabulary": (
        lambda: _pair("token_embd.weight", np.zeros((32000, RANK), np.float32), np.zeros((576, RANK), np.float32)),
        r"the model's token_embd\.weight \[576, 49152\]: for the embedding, lora_b's ne\[1\] must be 576 and "
        r"lora_a's 49152"),
}


@pytest.mark.parametrize(("tensors", "problem"), SHAPE_FAULTS.values(), ids=SHAPE_FAULTS.keys())
def test_a_lora_adapter_of_other_shapes_is_refused_before_llama_cpp(tmp_path, llama_unreached, tensors, problem):
    path = write_adapter(tmp_path / "adapter.gguf", tensors())
    with pytest.raises(DeciderError) as refused:
        load_llama(LlamaCppConfig(lora_path=str(path)))
    message = str(refused.value)
    assert message.startswith(f"LoRA adapter {path} does not fit model {default_model_path()}: ")
    assert re.search(problem, message), message
    assert message.endswith("; use an adapter trained on this base model") and "\n" not in message


@pytest.mark.parametrize(("cut", "problem"), [
    (1_000_000, "has a truncated or corrupt GGUF header: it ends at byte 1000000, inside the header"),
    (3_000_000, r"is truncated: tensor '[a-z0-9_.]+' ends at byte \d+ but the file has 3000000 bytes"),
    (-1, r"is truncated: tensor 'output_norm\.weight' ends at byte 98362432 but the file has 98362431 bytes"),
], ids=["in the tokenizer", "in the data", "by one byte"])
def test_a_truncated_model_file_is_refused_before_llama_cpp(tmp_path, llama_unreached, cut, problem):
    source = default_model_path()
    path = truncated_copy(source, tmp_path / "model.gguf", cut % source.stat().st_size)
    with pytest.raises(DeciderError, match=f"^model file {re.escape(str(path))} {problem}; re-"):
        load_llama(LlamaCppConfig(model_path=str(path), lora_path=""))
