"""LoRA SFT on teacher traces: `localnav train sft` as a script, same options.

Example: python scripts/train_sft.py --traces runs/traces --config config/training/sft_cpu.yaml --out runs/sft
"""

import sys

from localnav_ros.commands.train import main

if __name__ == "__main__":
    sys.exit(main(["sft", *sys.argv[1:]]))
