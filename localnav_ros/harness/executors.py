"""Where independent pieces of work run: this process, N worker processes, or a Ray cluster.

One interface, `map_unordered(fn, items)`, yields (position, result) pairs as the pieces
finish, so a caller writes each result down the moment it exists. `fn` must be a module-level
function and items picklable (they travel to other processes). Worker processes are spawned,
not forked: a forked copy of a process whose OpenMP or llama.cpp thread pools have run can hang.
Each worker process imports the simulator and the models' libraries once and keeps them for
every piece it runs.

Ray (the optional `[cluster]` extra) runs one task per piece on any number of machines. Every
machine needs this package installed at the same revision, as the driver's; `ray start --head`
on one and `ray start --address HEAD:6379` on the others make the cluster, and `--ray HEAD:6379`
sends the work there; `--ray local` starts a Ray instance on this machine for the run.
"""

from __future__ import annotations

import ctypes
import functools
import multiprocessing
import multiprocessing.pool
import os
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol

from localnav_ros.sim.errors import SimError


class Executor(Protocol):
    """Runs fn on each item somewhere, yielding (position in items, result) as each finishes."""

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]: ...

    def close(self) -> None:
        """Release the workers (processes, or a Ray instance this executor started)."""


def cores() -> int:
    """The cores this process may run on (its CPU affinity, which containers and taskset narrow)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class SerialExecutor:
    """Everything in this process, in order."""

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        for index, item in enumerate(items):
            yield index, fn(item)

    def close(self) -> None:
        """Nothing to stop."""


_PR_SET_PDEATHSIG = 1  # prctl option (linux/prctl.h)


def _die_with_parent() -> None:
    """Worker start-up: on Linux, be killed when the process that started the workers dies, so a
    kill -9 of an evaluation leaves no worker running on."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


def _indexed(fn: Callable[[Any], Any], pair: tuple[int, Any]) -> tuple[int, Any]:
    index, item = pair
    return index, fn(item)


class ProcessExecutor:
    """N spawned worker processes on this machine, started at the first use and kept until close();
    an exception in fn is raised here."""

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise SimError(f"workers must be at least 1, got {workers}")
        self.workers = workers
        self._pool: multiprocessing.pool.Pool | None = None

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        if not items:
            return
        if self._pool is None:
            self._pool = multiprocessing.get_context("spawn").Pool(self.workers, initializer=_die_with_parent)
        yield from self._pool.imap_unordered(functools.partial(_indexed, fn), enumerate(items))

    def close(self) -> None:
        """Stop the worker processes (whatever they still run is abandoned)."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


class RayExecutor:
    """One Ray task per item (1 CPU each) on the cluster at address, or on a local instance ("local")."""

    def __init__(self, address: str) -> None:
        try:
            import ray
        except ImportError as error:
            raise SimError("--ray needs Ray: pip install -e '.[cluster]'") from error
        self._ray = ray
        self._started = not ray.is_initialized()
        if self._started:
            if address == "local":
                ray.init(num_cpus=cores(), include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        ray = self._ray
        remote = ray.remote(num_cpus=1, max_retries=0)(fn)
        pending = {remote.remote(item): index for index, item in enumerate(items)}
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    yield pending.pop(ref), ray.get(ref)
        finally:
            for ref in pending:
                ray.cancel(ref)

    def close(self) -> None:
        """Shut down the Ray connection (and the local instance) this executor started."""
        if self._started:
            self._ray.shutdown()
            self._started = False


def make_executor(workers: int, ray_address: str | None = None) -> Executor:
    """Ray when an address is given, else 1 worker in this process or N spawned processes."""
    if ray_address:
        return RayExecutor(ray_address)
    return SerialExecutor() if workers == 1 else ProcessExecutor(workers)
