"""Where evaluation work runs. Everything the suite farms out (playing a round, loading a
trace for the metrics) is a module-level function of one picklable task, handed to an
Executor; a cluster backend only has to implement `map_unordered` (ray_backend.py does), and
the metrics never know where their traces were played.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator
from typing import Protocol, TypeVar

T = TypeVar("T")
R = TypeVar("R")


class Executor(Protocol):
    workers: int
    shared_filesystem: bool  # workers write where the driver reads (else results ship back)

    def map_unordered(self, fn: Callable[[T], R], tasks: Iterable[T]) -> Iterator[R]:
        """fn(task) for every task, yielded as each finishes; a task's exception is raised
        here (and stops the rest)."""
        ...


def _single_threaded() -> None:
    """Worker start-up: one thread per process for numba and for any OpenMP library loaded
    later (torch), so N workers use N cores; the learned model's ONNX session is already
    single-threaded."""
    os.environ["OMP_NUM_THREADS"] = "1"
    import numba

    numba.set_num_threads(1)


class SerialExecutor:
    """In this process, in order: for one worker, tests and debugging."""

    workers = 1
    shared_filesystem = True

    def map_unordered(self, fn: Callable[[T], R], tasks: Iterable[T]) -> Iterator[R]:
        for task in tasks:
            yield fn(task)


class ProcessExecutor:
    """A pool of `workers` spawned processes (a clean interpreter each: no forked numba or
    ONNX state). Processes live for the whole map, so each loads the map and models once."""

    shared_filesystem = True

    def __init__(self, workers: int):
        if workers < 1:
            raise ValueError(f"workers must be at least 1, got {workers}")
        self.workers = workers

    def map_unordered(self, fn: Callable[[T], R], tasks: Iterable[T]) -> Iterator[R]:
        context = multiprocessing.get_context("spawn")
        with context.Pool(self.workers, initializer=_single_threaded) as pool:
            yield from pool.imap_unordered(fn, tasks, chunksize=1)


def local_executor(workers: int) -> Executor:
    """Serial for one worker (no process start-up), else a process pool."""
    return SerialExecutor() if workers == 1 else ProcessExecutor(workers)


def make_executor(kind: str, workers: int, address: str | None = None, shared: bool = False):
    """The executor a command's --executor names: `local` (this machine: serial or a process
    pool of `workers`) or `ray` (a local Ray instance of `workers` CPUs, or the cluster at
    `address`; `shared`: its workers write into the driver's output folder)."""
    if kind == "local":
        if address:
            raise ValueError("--address needs --executor ray")
        return local_executor(workers)
    if kind == "ray":
        from .ray_backend import RayExecutor

        return RayExecutor(None if address else workers, address, shared_filesystem=shared)
    raise ValueError(f"--executor must be local or ray, got {kind!r}")
