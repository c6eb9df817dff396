"""GGUF export, then (with --traces) quantization with KL and throughput: export + quantize verbs.

Example: python scripts/train_export.py --adapter runs/sft/adapter --out runs/export --traces runs/traces
"""

import argparse
import sys

from localnav_ros.commands.train import main


def export_then_quantize(argv: list[str]) -> int:
    """Run `train export ARGV` and, when --traces is given, `train quantize` on its F16 model."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--traces")
    parser.add_argument("--out", required=True)
    parser.add_argument("--outtype", default="f16")
    known, rest = parser.parse_known_args(argv)
    code = main(["export", "--out", known.out, "--outtype", known.outtype, *rest])
    if code != 0 or not known.traces:
        return code
    model = f"{known.out}/model-{known.outtype.upper()}.gguf"
    return main(["quantize", "--model", model, "--traces", known.traces, "--out", f"{known.out}/quant"])


if __name__ == "__main__":
    sys.exit(export_then_quantize(sys.argv[1:]))
