"""`localnav`: the command line. One module per subcommand in localnav_ros/commands/."""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

SUBCOMMANDS = ("bag", "bench", "eval", "prompt", "record", "replay", "run", "train")
"""Subcommand modules; each has add_parser(subparsers) and run(args) -> exit code."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="localnav", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="log at debug level")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in SUBCOMMANDS:
        importlib.import_module(f"localnav_ros.commands.{name}").add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO, format="%(levelname)s %(name)s: %(message)s"
    )
    return int(args.run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
