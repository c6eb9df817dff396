"""`localnav prompt --dsg FILE --goal TEXT`: print the prompt the VLM would get for a saved graph.

The graph goes through the same reader and composer as on the robot, so this is the quickest way
to see what a Hydra graph or one of our recorded graphs looks like to the decider.
"""

from __future__ import annotations

import argparse
import sys

from localnav_ros.prompting import (
    Composer,
    ComposerConfig,
    LlamaTokenCounter,
    PromptError,
    PromptStyle,
    TextConfig,
    estimate_tokens,
    parse_style,
    smollm2_gguf_path,
)
from localnav_ros.scene_graph.errors import SceneGraphError
from localnav_ros.scene_graph.spark_io import load_scene_graph
from localnav_ros.vocab import load_labelspace


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `prompt` and its options."""
    parser = subparsers.add_parser("prompt", help="print the prompt for a saved scene graph")
    parser.add_argument("--dsg", required=True, help="Spark-DSG graph file (JSON, or binary as a DsgUpdate holds)")
    parser.add_argument("--goal", required=True, help="the object to find, e.g. 'a sofa'")
    parser.add_argument("--labelspace", help="Hydra label-space YAML naming the objects' semantic labels")
    parser.add_argument("--style", default=PromptStyle.NORMAL.value, choices=[s.value for s in PromptStyle])
    parser.add_argument("--token-budget", type=int, default=TextConfig().token_budget, help="prompt length bound")
    parser.add_argument("--history", action="append", default=[], help="a past action line, oldest first (repeatable)")
    parser.add_argument("--exact-tokens", action="store_true", help="count tokens with the embedded SmolLM2 tokenizer")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Print the prompt text on stdout and its token count and valid ids on stderr; 1 on bad input."""
    try:
        labelspace = load_labelspace(args.labelspace) if args.labelspace else None
        graph = load_scene_graph(args.dsg, labelspace)
        counter = LlamaTokenCounter(smollm2_gguf_path()) if args.exact_tokens else estimate_tokens
        config = ComposerConfig(text=TextConfig(style=parse_style(args.style), token_budget=args.token_budget))
        prompt = Composer(config, counter).compose(graph, args.goal, args.history)
    except (OSError, SceneGraphError, PromptError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    sys.stdout.write(prompt.text)
    counted = "tokens (SmolLM2)" if args.exact_tokens else "tokens (estimate)"
    print(
        f"{prompt.token_count} {counted}; objects {list(prompt.valid_object_ids)}; rooms {list(prompt.valid_room_ids)}"
        + (f"; {prompt.omitted_objects} left out" if prompt.omitted_objects else ""),
        file=sys.stderr,
    )
    return 0
