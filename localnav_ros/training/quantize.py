"""GGUF quantization with llama.cpp, and what it costs: KL divergence and throughput.

The KL divergence is that of each quantized model's next-token distribution from the
unquantized (F16) model's, averaged over every position of held-out prompts, computed from
llama.cpp's own logits (`logits_all`), i.e. from the runtime that deploys the model.
Throughput comes from llama.cpp's performance counters: prompt tokens per second (batched
evaluation) and generated tokens per second (one token per decode), the two shares of a
decision's time in the paper's profile table. Models are loaded with use_extra_bufts off,
without which quantized GGUFs crash in llama_decode on these CPUs.
"""

from __future__ import annotations

import ctypes
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from localnav_ros.training.config import QuantizeConfig
from localnav_ros.training.errors import TrainingError

__all__ = [
    "QUANT_TYPES",
    "QuantReport",
    "kl_divergence",
    "load_gguf",
    "measure_quantizations",
    "measure_throughput",
    "quantize_gguf",
    "quant_table",
]

logger = logging.getLogger(__name__)

QUANT_TYPES = {"Q8_0": 7, "Q4_K_M": 15, "IQ4_XS": 30}
"""llama.cpp ftype ids (LLAMA_FTYPE_MOSTLY_*) of the quantizations the paper compares."""


@dataclass(frozen=True)
class QuantReport:
    """One model file measured.

    Attributes:
        name: "F16" or the quantization name.
        path: The GGUF file.
        size_mb: File size, in MB (1e6 bytes).
        kl_mean: Mean KL(F16 || this) per token, in nats (0 for the reference itself).
        top1_agreement: Share of positions whose argmax token matches the reference's.
        prompt_tok_s: Prompt evaluation throughput, tokens per second.
        gen_tok_s: Generation throughput, tokens per second.
    """

    name: str
    path: Path
    size_mb: float
    kl_mean: float
    top1_agreement: float
    prompt_tok_s: float
    gen_tok_s: float


def quantize_gguf(in_path: Path, out_path: Path, type_name: str, n_threads: int = 0) -> Path:
    """Quantize a GGUF with llama_model_quantize.

    Raises:
        TrainingError: for an unknown type name or a non-zero return code.
    """
    import llama_cpp

    if type_name not in QUANT_TYPES:
        raise TrainingError(f"quantization {type_name!r} not in {sorted(QUANT_TYPES)}")
    if not in_path.is_file():
        raise TrainingError(f"GGUF {in_path} does not exist; export the model first")
    params = llama_cpp.llama_model_quantize_default_params()
    params.ftype = QUANT_TYPES[type_name]
    params.nthread = n_threads
    out_path.parent.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    code = llama_cpp.llama_model_quantize(str(in_path).encode(), str(out_path).encode(), ctypes.byref(params))
    if code != 0:
        raise TrainingError(f"llama_model_quantize({in_path} -> {type_name}) returned {code}")
    logger.info("quantized %s to %s in %.1f s", in_path.name, type_name, time.perf_counter() - started)
    return out_path


def load_gguf(
    path: Path, n_ctx: int, logits_all: bool = False, n_threads: int = 0, lora_path: Path | None = None
) -> Any:
    """A llama_cpp.Llama for measurement (use_extra_bufts off; see the module docstring)."""
    import llama_cpp

    from localnav_ros.decider.llama_loading import check_gguf_file, model_params_patch

    check_gguf_file(path, "model")
    with model_params_patch(False):
        return llama_cpp.Llama(
            model_path=str(path),
            n_ctx=n_ctx,
            logits_all=logits_all,
            n_threads=n_threads or None,
            n_threads_batch=n_threads or None,
            lora_path=str(lora_path) if lora_path else None,
            verbose=False,
        )


def tokenize(llm: Any, text: str, max_tokens: int) -> list[int]:
    """Tokens of a chat-formatted text (special tokens parsed), truncated to max_tokens."""
    return list(llm.tokenize(text.encode(), add_bos=False, special=True))[:max_tokens]


def position_logprobs(llm: Any, tokens: list[int]) -> np.ndarray:
    """Log-softmax of llama.cpp's logits at every position of tokens, (n, vocab) float32."""
    llm.reset()
    llm.eval(tokens)
    logits = np.asarray(llm.scores[: len(tokens)], dtype=np.float32)
    shifted = logits - logits.max(axis=1, keepdims=True)
    return shifted - np.log(np.exp(shifted).sum(axis=1, keepdims=True))


def kl_divergence(
    reference: Path, candidate: Path, prompts: Sequence[str], max_tokens: int, n_threads: int = 0
) -> tuple[float, float]:
    """Mean per-token KL(reference || candidate) in nats and top-1 agreement over the prompts.

    Raises:
        TrainingError: when no prompt yields a token.
    """
    n_ctx = max_tokens + 8
    ref_llm = load_gguf(reference, n_ctx, logits_all=True, n_threads=n_threads)
    token_lists = [t for t in (tokenize(ref_llm, p, max_tokens) for p in prompts) if t]
    if not token_lists:
        raise TrainingError("no held-out prompt produced a token; pass non-empty prompts")
    ref_logprobs = [position_logprobs(ref_llm, tokens) for tokens in token_lists]
    ref_llm.close()
    cand_llm = load_gguf(candidate, n_ctx, logits_all=True, n_threads=n_threads)
    kl_sum, agree, count = 0.0, 0, 0
    for tokens, ref in zip(token_lists, ref_logprobs):
        cand = position_logprobs(cand_llm, tokens)
        kl_sum += float((np.exp(ref) * (ref - cand)).sum())
        agree += int((ref.argmax(axis=1) == cand.argmax(axis=1)).sum())
        count += len(tokens)
    cand_llm.close()
    return kl_sum / count, agree / count


def measure_throughput(path: Path, prompt: str, gen_tokens: int, n_ctx: int, n_threads: int = 0) -> tuple[float, float]:
    """(prompt tokens/s, generated tokens/s) of one greedy completion, from llama.cpp's counters.

    EOS is suppressed so exactly gen_tokens are generated whatever the model says.
    """
    import llama_cpp

    llm = load_gguf(path, n_ctx, n_threads=n_threads)
    llama_cpp.llama_perf_context_reset(llm.ctx)
    eos = llama_cpp.llama_vocab_eos(llama_cpp.llama_model_get_vocab(llm.model))
    llm.create_completion(prompt, max_tokens=gen_tokens, temperature=0.0, seed=0, logit_bias={eos: -1e9})
    perf = llama_cpp.llama_perf_context(llm.ctx)
    llm.close()
    if perf.n_p_eval == 0 or perf.n_eval == 0 or perf.t_p_eval_ms <= 0 or perf.t_eval_ms <= 0:
        raise TrainingError(
            f"llama.cpp counted no work for {path} (prompt {perf.n_p_eval}, generated {perf.n_eval} tokens)",
        )
    return perf.n_p_eval / (perf.t_p_eval_ms / 1e3), perf.n_eval / (perf.t_eval_ms / 1e3)


def measure_quantizations(
    reference: Path, out_dir: Path, prompts: Sequence[str], config: QuantizeConfig
) -> list[QuantReport]:
    """Quantize the F16 reference to each configured type and measure all of them.

    The first report is the reference itself (KL 0, agreement 1).
    """
    if not prompts:
        raise TrainingError("measuring quantizations needs held-out prompts; pass the validation split's")
    prompts = list(prompts)[: config.kl_max_prompts]
    throughput_prompt = prompts[0]
    reports = []
    for name in ("F16", *config.types):
        path = reference if name == "F16" else out_dir / f"{reference.stem}-{name}.gguf"
        if name != "F16":
            quantize_gguf(reference, path, name, config.n_threads)
            kl, agree = kl_divergence(reference, path, prompts, config.kl_max_tokens, config.n_threads)
        else:
            kl, agree = 0.0, 1.0
        prompt_tok_s, gen_tok_s = measure_throughput(
            path, throughput_prompt, config.gen_tokens, config.n_ctx, config.n_threads,
        )
        report = QuantReport(name, path, path.stat().st_size / 1e6, kl, agree, prompt_tok_s, gen_tok_s)
        logger.info(
            "%s: %.1f MB, KL %.4f, agree %.3f, %.1f prompt tok/s, %.1f gen tok/s", name, report.size_mb, kl, agree,
            prompt_tok_s, gen_tok_s,
        )
        reports.append(report)
    return reports


def quant_table(reports: Sequence[QuantReport]) -> str:
    """Markdown table of the reports, with speed-ups against the first (the F16 reference)."""
    reference = reports[0]
    lines = [
        "| model | size MB | KL (nats/token) | top-1 agree | prompt tok/s | gen tok/s | gen speed-up |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in reports:
        lines.append(
            f"| {r.name} | {r.size_mb:.1f} | {r.kl_mean:.4f} | {r.top1_agreement:.3f} | {r.prompt_tok_s:.1f} | "
            f"{r.gen_tok_s:.1f} | {r.gen_tok_s / reference.gen_tok_s:.2f}x |"
        )
    return "\n".join(lines) + "\n"
