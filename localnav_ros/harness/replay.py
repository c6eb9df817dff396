"""A recorded bag through the node graph in-process, on the bag's clock, and the checks on it.

`replay_pass` replays one bag through the named nodes into outputs.mcap and summary.json; the
expected-file helpers decide which nodes and parameter files a check runs with (those stored in
the file unless the caller names others) and compare or rewrite the digest (harness.regression).
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from localnav_ros.bags import BagWriter, Recorder, read_bag, replay
from localnav_ros.bags.reader import declared_topics, storage_files
from localnav_ros.decider import DeciderError
from localnav_ros.decider.config import LlamaCppConfig
from localnav_ros.decider.llama_loading import build_fingerprint
from localnav_ros.decider.replay_backend import read_bag_decisions, write_trace
from localnav_ros.harness.regression import ExpectedFile, Outputs, Setup, compare, portable_differences, write_expected
from localnav_ros.harness.runner import OUTPUT_TOPICS
from localnav_ros.paths import CONFIG_DIR, PROJECT_ROOT, staged
from localnav_ros.runtime import InProcessRuntime
from localnav_ros.runtime.parameters import load_parameter_file, parameters_for
from nodes.registry import REPLAY_NODES, build_nodes

__all__ = ["TRACE_NAME", "ReplayPass", "check_expected", "parameter_files", "relative_to_root", "replay_build",
           "replay_pass", "replay_setup", "write_teacher_trace"]

logger = logging.getLogger(__name__)

TRACE_NAME = "decisions.jsonl"
"""The teacher's answers (by request id) that the replay decider gives, in BAG/expected/."""


@dataclass(frozen=True)
class ReplayPass:
    """One replay's summary.json content, the input bag's start time, the outputs bag and the
    number of callback errors."""

    summary: dict[str, Any]
    start_ns: int
    outputs: Path
    callback_errors: int

    def problems(self) -> list[str]:
        """Why this replay cannot stand for the bag: it stopped early, or callbacks failed."""
        found = [f"the replay stopped early: {self.summary['stopped_early']}"] if self.summary["stopped_early"] else []
        if self.callback_errors:
            found.append(f"{self.callback_errors} callback errors: {self.summary['callback_errors']}")
        return found


def relative_to_root(path: Path) -> str:
    """path relative to the project root when it lies inside it (as expected files store them)."""
    resolved = path.resolve()
    return str(resolved.relative_to(PROJECT_ROOT)) if resolved.is_relative_to(PROJECT_ROOT) else str(resolved)


def parameter_files(setup: Setup) -> list[Path]:
    """The parameter files a replay of setup runs with: config/replay.yaml, then the setup's own."""
    return [CONFIG_DIR / "replay.yaml", *(PROJECT_ROOT / c for c in setup["config"])]


def replay_pass(bag: Path, out: Path, setup: Setup, decider: dict[str, Any], rerun_path: Path | None,
                tail_s: float, rerun_connect: str | None = None) -> ReplayPass:
    """Replay bag through setup's nodes into out/outputs.mcap and out/summary.json (replaced only
    when the replay ran); decider holds vlm_decider overrides; a rerun recording goes to
    rerun_path, the viewer at rerun_connect (viz.viewer_url), or both."""
    compressed = sorted(topic for file in storage_files(Path(bag)) for topic, typename in declared_topics(file)
                        if typename == "sensor_msgs/msg/CompressedImage")
    if compressed and "image_republisher" not in setup["nodes"]:
        logger.warning("the bag's images are compressed (%s) and image_republisher is not among the nodes: "
                       "the nodes that read raw images receive none", ", ".join(compressed))
    runtime = InProcessRuntime(parameter_files=parameter_files(setup))
    rerun = None
    with staged(out / "summary.json") as summary_path, staged(out / "outputs.mcap") as bag_out:
        with BagWriter(bag_out) as writer:
            Recorder(runtime, writer, OUTPUT_TOPICS)
            if rerun_path is not None or rerun_connect is not None:
                from localnav_ros.viz import attach_rerun

                rerun = attach_rerun(runtime, rerun_path, connect=rerun_connect)
            nodes = build_nodes(runtime, setup["nodes"], {"vlm_decider": decider} if decider else {})
            runtime.check_parameters()
            result = replay(tqdm(read_bag(bag), desc="replay", unit="msg"), runtime, tail_s=tail_s)
        if rerun is not None:
            rerun.close()
        stats = runtime.stats()
        navigator = nodes.get("navigator")
        summary = {
            "bag": str(bag),
            "published_from_bag": result.published,
            "undecodable": result.undecodable,
            "stopped_early": result.stopped_early,
            "duration_s": (result.end_ns - result.start_ns) / 1e9,
            "graph_published": {t: n for t, n in sorted(stats.published.items()) if t in OUTPUT_TOPICS},
            "dropped": stats.dropped,
            "callback_errors": {k: v.last_error for k, v in stats.callbacks.items() if v.errors},
            "tasks": [vars(r) | {"history": list(r.history)} for r in navigator.navigator.results] if navigator else [],
        }
        summary_path.write_text(json.dumps(summary, indent=2) + "\n")
    return ReplayPass(summary, result.start_ns, out / "outputs.mcap", sum(v.errors for v in stats.callbacks.values()))


def write_teacher_trace(bag: Path, out: Path, setup: Setup, trace: Path, tail_s: float) -> int:
    """A teacher pass over the bag; its answers become the replay decider's trace. Returns their count."""
    teacher = replay_pass(bag, out / "teacher", {**setup, "decider": "teacher"}, {"backend": "teacher"}, None, tail_s)
    try:
        answers = read_bag_decisions(teacher.outputs, "/localnav/decision")
    except DeciderError:  # the graph asked nothing (a bag without a task): nothing to answer either
        answers = {}
    trace.parent.mkdir(parents=True, exist_ok=True)
    write_trace(trace, list(answers.values()))
    return len(answers)


def replay_setup(decider: str, nodes: list[str], config: list[Path], stored: ExpectedFile | None) -> Setup:
    """The given nodes and parameter files, else the stored file's, else the defaults."""
    chosen_nodes = nodes or (stored["setup"]["nodes"] if stored else list(REPLAY_NODES))
    chosen_config = [relative_to_root(c) for c in config] if config else (stored["setup"]["config"] if stored else [])
    return {"decider": decider, "nodes": chosen_nodes, "config": chosen_config}


def replay_build(setup: Setup) -> dict[str, Any]:
    """The build an expected file of this setup records: for llama.cpp its fingerprint and the
    thread, batch, GPU-layer and flash-attention settings of the setup's parameter files; {} for
    deciders that do not depend on the machine."""
    if setup["decider"] != "llama_cpp":
        return {}
    values: dict[str, Any] = {}
    for path in parameter_files(setup):
        values.update(parameters_for(load_parameter_file(path), "vlm_decider"))
    defaults = LlamaCppConfig()
    pinned = ("n_threads", "n_batch", "n_gpu_layers", "flash_attn")
    settings = {name: values.get(f"llama_cpp.{name}", getattr(defaults, name)) for name in pinned}
    return {**build_fingerprint(), **settings}


def check_expected(target: Path, stored: ExpectedFile | None, setup: Setup, actual: Outputs, update: bool,
                   build: dict[str, Any], run_problems: list[str]) -> tuple[int, list[str]]:
    """Compare with the stored file (code 1 if they differ) or rewrite it; returns the code and the lines to print.

    The comparison has two tiers. Where the stored file's build is this machine's (or it records
    none), every output is compared within tolerances. Where another build made it (another
    instruction set, aarch64 + CUDA), sampled tokens may differ, so only what holds on any machine
    is checked: decisions parse to allowed actions, the prompts up to the first decision are
    identical, no callback failed and the replay ran to its end. An update refuses to write from
    a replay that stopped early or had callback errors.
    """
    if update and run_problems:
        return 1, [f"not writing {target}: " + "; ".join(run_problems)]
    if stored is None:  # only an update gets here without a stored file
        write_expected(target, setup, actual, build)
        return 0, [f"created {target}"]
    setup_change = f"setup {stored['setup']} -> {setup}" if stored["setup"] != setup else ""
    if update:
        differences = compare(stored["outputs"], actual)
        differences = [setup_change, *differences] if setup_change else differences
        if stored.get("build", {}) != build:
            differences.insert(0, f"build {stored.get('build', {})} -> {build}")
        write_expected(target, setup, actual, build)
        return 0, [f"updated {target}: " + (f"{len(differences)} changes" if differences else "no changes"),
                   *(f"  {line}" for line in differences)]
    lines = [f"note: {setup_change}"] if setup_change else []  # a deliberate --nodes/--config: still compared
    stored_build = stored.get("build", {})
    other = {k: (v, build.get(k)) for k, v in stored_build.items() if build.get(k) != v}
    if other:
        lines.append("tier: portable (this machine's build differs from the one that wrote the file: "
                     + "; ".join(f"{k} {want!r} there, {got!r} here" for k, (want, got) in other.items())
                     + "): checking that decisions parse to allowed actions, the prompts up to the first "
                       "decision, no callback errors and that the replay ran to its end")
        differences = [*portable_differences(stored["outputs"], actual), *run_problems]
    else:
        lines.append("tier: exact (same build)" if stored_build else "tier: exact")
        differences = compare(stored["outputs"], actual)
    lines += [f"  {line}" for line in differences]
    lines.append(f"{len(differences)} differences from {target}" if differences else f"outputs match {target}")
    return (1 if differences else 0), lines
