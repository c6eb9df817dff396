"""Train the SRU point-goal policy in the simulator: `localnav train sru` as a script, same options.

    .venv/bin/python scripts/train_sru.py --out W.pt      # the shipped weights' recipe (15-30 min on one CPU core)
    .venv/bin/python scripts/train_sru.py --quick --out /tmp/sru.pt   # smoke run (a minute)

The checkpoint holds the policy config, the whole training config, the seed, the gradient
steps and the source revision (git HEAD, with '-dirty' when the tree had local changes).
"""

import sys

from localnav_ros.commands.train import main

if __name__ == "__main__":
    sys.exit(main(["sru", *sys.argv[1:]]))
