"""E-RLVR (GRPO with the brevity reward) in forked episodes: `localnav train rl` as a script.

Example: python scripts/train_rl.py --env my_runner:new_episode --config config/training/rl_cpu.yaml --out runs/rl
"""

import sys

from localnav_ros.commands.train import main

if __name__ == "__main__":
    sys.exit(main(["rl", *sys.argv[1:]]))
