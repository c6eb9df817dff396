"""Train the SRU point-goal policy in the simulator and write the shipped weights.

    .venv/bin/python scripts/train_sru.py                 # reproduces the shipped weights (about 30 min on one CPU core)
    .venv/bin/python scripts/train_sru.py --quick --out /tmp/sru.pt   # smoke run (a minute)

The checkpoint holds the policy config, the whole training config, the seed, the gradient
steps and the source revision (git HEAD, with '+dirty' when the tree had local changes).
"""

from __future__ import annotations

import argparse
import logging
import subprocess
import time
from dataclasses import replace
from pathlib import Path

from localnav_ros.navigation.sru_model import DEFAULT_WEIGHTS, save_checkpoint
from localnav_ros.navigation.sru_train import TrainConfig, train

QUICK = dict(train_home_seeds=(1000, 1001), episodes_per_home=2, dagger_betas=(1.0, 0.5), vae_epochs=1,
             bc_epochs=(2, 1))


def source_revision() -> str:
    """git HEAD of the checkout (read-only), '+dirty' when there are local changes."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True).stdout.strip()
    except (subprocess.CalledProcessError, FileNotFoundError):
        return "no-commit"  # a checkout without a first commit (or without git)
    dirty = subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True).stdout.strip()
    return head + ("+dirty" if dirty else "")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=DEFAULT_WEIGHTS, help="checkpoint path (default: the shipped weights)")
    parser.add_argument("--seed", type=int, default=TrainConfig().seed)
    parser.add_argument("--quick", action="store_true", help="tiny smoke run; never overwrite the shipped weights with it")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    if args.quick and args.out == DEFAULT_WEIGHTS:
        parser.error("--quick needs --out elsewhere than the shipped weights")
    config = replace(TrainConfig(seed=args.seed), **(QUICK if args.quick else {}))
    t0 = time.monotonic()
    result = train(config)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    save_checkpoint(args.out, result.policy, seed=config.seed, step=result.steps, source_revision=source_revision(),
                    train_config=config.to_dict())
    print(f"wrote {args.out} ({args.out.stat().st_size / 1e6:.2f} MB): {result.steps} gradient steps on "
          f"{result.frames} frames, rollout success per round {[round(s, 2) for s in result.round_success]}, "
          f"{time.monotonic() - t0:.0f} s")


if __name__ == "__main__":
    main()
