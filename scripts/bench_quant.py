"""Benchmark llama.cpp throughput of quantized GGUFs against their F16 reference, interleaved.

    .venv/bin/python scripts/bench_quant.py            # the shipped SFT student: F16, IQ4_XS, Q4_K_M, built here
    .venv/bin/python scripts/bench_quant.py runs/export/model-F16.gguf runs/quant/model-F16-*.gguf
    .venv/bin/python scripts/bench_quant.py --quick    # the embedded GGUF against itself, one short round

Without models it builds them as the training pipeline does, in a temporary folder: the shipped
adapter merged into the embedded SmolLM2-135M (`train import-adapter`, `train export`: F16
GGUF), then quantized to IQ4_XS and Q4_K_M (`train quantize`'s quantize_gguf). That fetches
llama.cpp's converter scripts once, into the training cache (see training/converter.py).

`localnav train quantize` measures each model once, one after the other, so on a machine that
other jobs share, any model can land in a busy or a quiet minute. Here every round measures
every model in turn on the same prompt (greedy, EOS suppressed, llama.cpp's own counters, as
`train quantize` does), and the figures are medians over rounds. The first model is the
reference of the ratios, which is what the issue's target reads: generation at least 1.5x the
F16 model's. Last line: `BENCH quant key=value ...`.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from localnav_ros.decider.llama_loading import EMBEDDED_ADAPTER_PATH, default_model_path
from localnav_ros.training import (
    default_cache_dir,
    ensure_converter,
    export_stage,
    import_lora_gguf,
    quantize_gguf,
    resolve_base,
)
from localnav_ros.training.quantize import measure_throughput

BUILT_TYPES = ("IQ4_XS", "Q4_K_M")

PROMPT = (
    "<|im_start|>user\nYou are a robot searching a home for a sofa. Scene graph: R(0) kitchen with "
    "O(1) fridge, O(2) oven, O(3) sink; R(1) living room with O(4) chair, O(5) table, O(6) lamp. "
    "History: explore(R(0)) found no sofa. Choose one action: navigate(object_id), explore(room_id), "
    "find_new_rooms() or done(). Answer in <HISTORY>, <REASONING> and <ACTION> tags.<|im_end|>\n"
    "<|im_start|>assistant\n"
)


def build_models(work: Path) -> list[Path]:
    """The shipped SFT student as an F16 GGUF, then quantized to BUILT_TYPES: the F16 first."""
    cache = default_cache_dir()
    base = resolve_base("embedded", cache)
    adapter = import_lora_gguf(EMBEDDED_ADAPTER_PATH, base, work / "adapter")
    f16 = export_stage(ensure_converter(cache), base, [adapter], work / "export").model_gguf
    return [f16] + [quantize_gguf(f16, work / f"model-{kind}.gguf", kind) for kind in BUILT_TYPES]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("models", nargs="*", type=Path, help="GGUFs, the F16 reference first")
    parser.add_argument("--quick", action="store_true", help="the embedded GGUF twice, 1 round of 4 tokens")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--gen-tokens", type=int, default=64)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    if len(args.models) == 1:
        parser.error("give the F16 reference and at least one quantized GGUF, or no models")
    with tempfile.TemporaryDirectory() as work:
        models = [default_model_path()] * 2 if args.quick else args.models or build_models(Path(work))
        measure(models, args)


def measure(models: list[Path], args: argparse.Namespace) -> None:
    """Every model in turn, each round; medians; the first model is the reference."""
    rounds, gen_tokens = (1, 4) if args.quick else (args.rounds, args.gen_tokens)
    prompt_rates: list[list[float]] = [[] for _ in models]
    gen_rates: list[list[float]] = [[] for _ in models]
    for _ in range(rounds):
        for i, path in enumerate(models):
            prompt_tok_s, gen_tok_s = measure_throughput(path, PROMPT, gen_tokens, n_ctx=512, n_threads=args.threads)
            prompt_rates[i].append(prompt_tok_s)
            gen_rates[i].append(gen_tok_s)
    reference = statistics.median(gen_rates[0])
    print(f"{rounds} rounds, {gen_tokens} generated tokens, {args.threads} thread(s); medians:")
    print(f"{'model':<40} {'size MB':>8} {'prompt tok/s':>12} {'gen tok/s':>10} {'gen vs first':>12}")
    figures = []
    for i, path in enumerate(models):
        gen = statistics.median(gen_rates[i])
        print(f"{path.name:<40} {path.stat().st_size / 1e6:8.1f} {statistics.median(prompt_rates[i]):12.1f} "
              f"{gen:10.1f} {gen / reference:11.2f}x")
        figures.append(f"gen_ratio_{i}={gen / reference:.2f}")
    names = " ".join(f"model_{i}={path.stem}" for i, path in enumerate(models))
    print(f"BENCH quant rounds={rounds} threads={args.threads} reference_gen_tok_s={reference:.1f} "
          + " ".join(figures) + " " + names)


if __name__ == "__main__":
    main()
