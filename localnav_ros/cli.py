"""`localnav`: the command line. One module per subcommand in localnav_ros/commands/."""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

SUBCOMMANDS = ("bag", "bench", "eval", "launch", "prompt", "record", "replay", "run", "train")
"""Subcommand modules; each has add_parser(subparsers) and run(args) -> exit code."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="localnav", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="log at debug level")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in SUBCOMMANDS:
        importlib.import_module(f"localnav_ros.commands.{name}").add_parser(subparsers)
    return parser


def one_line(error: BaseException) -> str:
    """An error as one line: its type when the message alone would not say what failed."""
    message = " ".join(str(error).split())
    if isinstance(error, (KeyError, IndexError, TypeError, AttributeError)) or not message:
        return f"{type(error).__name__}: {message}" if message else type(error).__name__
    return message


def main(argv: list[str] | None = None) -> int:
    """Run a subcommand; an error ends it with one line on stderr and exit code 1 (2: bad usage).

    This is the outermost layer, so it is where a broad except belongs: every library error
    already carries the offending value and the remedy, and --debug shows the traceback.
    """
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO, format="%(levelname)s %(name)s: %(message)s"
    )
    try:
        return int(args.run(args) or 0)
    except KeyboardInterrupt:
        print(f"localnav {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as error:  # noqa: BLE001 - the outermost layer, see the docstring
        if args.debug:
            raise
        print(f"localnav {args.command}: error: {one_line(error)} (--debug shows the traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
