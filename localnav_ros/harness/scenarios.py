"""Named scenarios (config/scenarios.yaml) and episode sets as closed-loop tasks."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from localnav_ros.paths import CONFIG_DIR
from localnav_ros.sim.episodes import SequentialTask, episode_set, sample_start, sequential_task
from localnav_ros.sim.errors import SimError
from localnav_ros.sim.home import Home, generate_home
from localnav_ros.sim.routes import floor_grids

SCENARIO_FILE = CONFIG_DIR / "scenarios.yaml"


@dataclass(frozen=True)
class Scenario:
    """A home from a seed, a start room and the goals to find in order."""

    name: str
    description: str
    platform: str
    home_seed: int
    n_rooms: int | None
    start_room: str
    goals: tuple[str, ...]

    def build(self, seed: int = 0) -> tuple[Home, SequentialTask]:
        """The home (holding every goal) and the sequential task, start drawn in the start room."""
        home = generate_home(self.home_seed, n_rooms=self.n_rooms, required=self.goals)
        start = sample_start(np.random.default_rng(seed), home, floor_grids(home), room_label=self.start_room)
        return home, sequential_task(home, self.goals, start, self.name)


def load_scenarios(path: Path = SCENARIO_FILE) -> dict[str, Scenario]:
    """Every scenario of a scenarios YAML file, by name."""
    data = yaml.safe_load(Path(path).read_text()) or {}
    return {
        name: Scenario(
            name=name, description=str(entry.get("description", "")), platform=str(entry.get("platform", "handheld")),
            home_seed=int(entry["home_seed"]), n_rooms=entry.get("n_rooms"), start_room=str(entry["start_room"]),
            goals=tuple(str(g) for g in entry["goals"]),
        )
        for name, entry in data.items()
    }


def scenario(name: str, path: Path = SCENARIO_FILE) -> Scenario:
    """One named scenario; raises SimError listing the names that exist."""
    scenarios = load_scenarios(path)
    if name not in scenarios:
        raise SimError(f"no scenario {name!r} in {path}; choose one of {sorted(scenarios)}")
    return scenarios[name]


def episode_tasks(
    split: str, n_episodes: int, seed: int, episodes_per_home: int = 10
) -> list[tuple[Home, SequentialTask]]:
    """An ObjectNav episode set as one-goal tasks, homes generated once each."""
    homes: dict[int, Home] = {}
    tasks = []
    for episode in episode_set(split, n_episodes, seed, episodes_per_home):
        if episode.home_seed not in homes:
            homes[episode.home_seed] = generate_home(episode.home_seed, two_floors=episode.two_floors)
        home = homes[episode.home_seed]
        tasks.append((home, SequentialTask(episode.episode_id, split, episode.home_seed, episode.two_floors,
                                           episode.start, (episode,))))
    return tasks
