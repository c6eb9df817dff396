"""DAgger for the decider: SFT on the states the student visits itself, answered by the teacher.

SFT on teacher traces shows the student only the states the teacher reaches. Once the student
errs it is in states no trace holds, and errs again (Ross, Gordon and Bagnell 2011; the planner's
training does the same for the same reason). A round runs the current student in closed loop on
new train-split episodes (collect_traces with relabel: every prompt it got, failed episodes
included, answered by the scripted teacher, which reads only the prompt), adds those records to
the set, and goes on with SFT from the student's adapter on the whole set: the teacher's traces
and every round's records. Mixing schedule: the teacher alone acts in round 0 (its own traces,
beta = 1), the student alone in every later round (beta = 0), the schedule Ross et al. found
to work best in practice. A round that finished (its round.json) is not run again, so a stopped
run goes on from the next round.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from localnav_ros.training.config import SftConfig
from localnav_ros.training.errors import TrainingError

__all__ = ["DaggerConfig", "DaggerRound", "run_dagger"]

logger = logging.getLogger(__name__)

ROUND_FILE = "round.json"


@dataclass(frozen=True)
class DaggerConfig:
    """DAgger rounds (config/training/dagger_cpu.yaml).

    Attributes:
        rounds: Rounds of student episodes, each followed by SFT.
        episodes: Student episodes per round (train split).
        episodes_per_home: Episodes drawn per home.
        seed: Round r draws its episodes with seed + r, so no round repeats another's.
        max_leg_s: Sim seconds an episode may take.
        max_steps: SFT optimiser steps per round (0: the SFT config's max_steps).
    """

    rounds: int = 3
    episodes: int = 100
    episodes_per_home: int = 10
    seed: int = 1000
    max_leg_s: float = 400.0
    max_steps: int = 0


@dataclass(frozen=True)
class DaggerRound:
    """What one round made: its relabelled traces, the student's SR on them, the new adapter."""

    round: int
    traces: str
    student_success_rate: float
    records: int
    adapter_dir: str
    adapter_gguf: str


def run_dagger(
    config: DaggerConfig, sft: SftConfig, teacher_traces: list[Path], adapter_gguf: Path, out: Path, cache_dir: Path,
    executor: Any | None = None,
) -> list[DaggerRound]:
    """Run the rounds into out/round-<r>/ (traces/, sft/, adapter-F16.gguf, round.json).

    Args:
        config: The rounds.
        sft: The SFT configuration each round trains with (init_adapter is set per round).
        teacher_traces: Round 0: the teacher's trace folders.
        adapter_gguf: The student of round 1, an adapter GGUF for sft.base_model (e.g. the shipped one).
        out: The run folder.
        cache_dir: Materialised bases and the llama.cpp converter.
        executor: Where the student's episodes run (harness.executors; default this process).

    Raises:
        TrainingError: for no teacher traces, or rounds < 1.
    """
    from localnav_ros.training.converter import ensure_converter
    from localnav_ros.training.export import export_lora_gguf, import_lora_gguf
    from localnav_ros.training.models import resolve_base
    from localnav_ros.training.stages import sft_stage
    from localnav_ros.training.traces import collect_traces

    if not teacher_traces:
        raise TrainingError("DAgger starts from the teacher's traces: give at least one trace folder")
    if config.rounds < 1:
        raise TrainingError(f"rounds={config.rounds}: ask for at least one round")
    base_dir = resolve_base(sft.base_model, cache_dir)
    folders, rounds = list(teacher_traces), []
    adapter_dir = out / "round-0" / "adapter"
    if not adapter_dir.is_dir():
        import_lora_gguf(adapter_gguf, base_dir, adapter_dir)
    if config.max_steps:
        sft = dataclasses.replace(sft, max_steps=config.max_steps)
    for r in range(1, config.rounds + 1):
        folder = out / f"round-{r}"
        done = folder / ROUND_FILE
        if done.is_file():
            result = DaggerRound(**json.loads(done.read_text()))
        else:
            traces = folder / "traces"
            manifest = collect_traces(
                "train", config.episodes, config.seed + r, "llama_cpp", traces,
                episodes_per_home=config.episodes_per_home, max_leg_s=config.max_leg_s, relabel=True,
                decider_parameters={"llama_cpp.lora_path": str(adapter_gguf)}, executor=executor,
            )
            trained = sft_stage(dataclasses.replace(sft, init_adapter=str(adapter_dir)), [*folders, traces],
                                folder / "sft", cache_dir)
            gguf = export_lora_gguf(ensure_converter(cache_dir), trained.adapter_dir, base_dir,
                                    folder / "adapter-F16.gguf")
            result = DaggerRound(r, str(traces), manifest.success_rate, manifest.decisions_kept,
                                 str(trained.adapter_dir), str(gguf))
            done.write_text(json.dumps(dataclasses.asdict(result), indent=2) + "\n")
        logger.info("DAgger round %d: student SR %.2f on its episodes, %d relabelled records, adapter %s",
                    r, result.student_success_rate, result.records, result.adapter_gguf)
        folders.append(Path(result.traces))
        adapter_dir, adapter_gguf = Path(result.adapter_dir), Path(result.adapter_gguf)
        rounds.append(result)
    return rounds
