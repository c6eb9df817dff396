"""Builds the configured decider backend by name.

Backends register a constructor taking the whole DeciderConfig; heavy ones are imported only
when chosen, so a replay run does not need llama-cpp-python.
"""

from __future__ import annotations

from collections.abc import Callable

from localnav_ros.decider.config import DeciderConfig
from localnav_ros.decider.errors import DeciderError
from localnav_ros.decider.types import Backend

__all__ = ["BACKEND_FACTORIES", "make_backend"]


def _llama_cpp(config: DeciderConfig) -> Backend:
    from localnav_ros.decider.llama_cpp_backend import LlamaCppBackend

    return LlamaCppBackend(config.llama_cpp, config.sampling, config.response)


def _openai(config: DeciderConfig) -> Backend:
    from localnav_ros.decider.openai_backend import OpenAIBackend

    return OpenAIBackend(config.openai, config.sampling, config.response)


def _replay(config: DeciderConfig) -> Backend:
    from localnav_ros.decider.replay_backend import ReplayBackend

    return ReplayBackend(config.replay)


def _teacher(config: DeciderConfig) -> Backend:
    from localnav_ros.decider.teacher import TeacherBackend

    return TeacherBackend(config.teacher)


#: Backend name -> constructor. Other backends (the teacher) add their entry here.
BACKEND_FACTORIES: dict[str, Callable[[DeciderConfig], Backend]] = {
    "llama_cpp": _llama_cpp,
    "openai": _openai,
    "replay": _replay,
    "teacher": _teacher,
}


def make_backend(config: DeciderConfig) -> Backend:
    """The backend `config.backend` names, built from its options.

    Raises:
        DeciderError: for an unknown backend name, or whatever the backend raises at start-up.
    """
    factory = BACKEND_FACTORIES.get(config.backend)
    if factory is None:
        raise DeciderError(
            f"unknown decider backend {config.backend!r}; choose one of {sorted(BACKEND_FACTORIES)}"
        )
    return factory(config)
