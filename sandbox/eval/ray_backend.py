"""The cluster backend: the same module-level task functions as Ray tasks, on a local Ray
instance (this machine's cores) or a Ray cluster (`address`). Ray is the optional `cluster`
extra (`pip install -e '.[cluster]'`).

- Tasks are the executors' usual batches (eval: a lockstep group of rounds; data generate: a
  few rounds), so Ray's per-task cost (~ms) is small against a batch's seconds.
- Each Ray worker process keeps what it loaded (the map, the models: module-level caches) for
  the tasks that follow, as a process-pool worker does (`mlmove bench cluster`'s map_load_s:
  seconds in a worker's first task, ~0 after), so plain tasks need no actors, and a dead
  worker's task is simply retried on another.
- Faults: a task whose worker or node dies is retried (Ray's task retries, `retries` times);
  an exception raised by the task itself is not retried and stops the run, as in the pool.
- Results come back to the driver through the object store: nothing needs a filesystem the
  workers share with the driver (see `shared_filesystem`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import TypeVar

from .executor import _single_threaded

T = TypeVar("T")
R = TypeVar("R")
RETRIES = 3  # attempts after a worker or node failure
IN_FLIGHT_PER_WORKER = 2  # tasks queued per worker: no idle gap between a worker's tasks


class ClusterError(RuntimeError):
    """The Ray backend cannot run: the extra is missing or the cluster is unreachable."""


def _ray():
    try:
        import ray
    except ImportError as exc:
        raise ClusterError(
            "the Ray backend needs the cluster extra: pip install -e '.[cluster]'"
        ) from exc
    return ray


_prepared = False


def _call(fn: Callable[[T], R], task: T) -> R:
    """A task in a Ray worker: single-threaded numerics once per process, then fn(task)."""
    global _prepared
    if not _prepared:
        _single_threaded()
        _prepared = True
    return fn(task)


class RayExecutor:
    """workers: CPUs of the local instance this starts (None: all of this machine's), or, with
    `address`, taken from the cluster. shared_filesystem: whether the workers can write to the
    driver's output folder (a path every node mounts); False (the default) ships results
    back to the driver, which writes them."""

    def __init__(
        self,
        workers: int | None = None,
        address: str | None = None,
        shared_filesystem: bool = False,
        retries: int = RETRIES,
    ):
        ray = _ray()
        self.started = not ray.is_initialized()
        if self.started:
            try:
                if address:
                    ray.init(address=address, log_to_driver=False)
                else:
                    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ClusterError(
                    f"cannot start or reach Ray at {address or 'local'}: {exc}"
                ) from exc
        self.workers = int(ray.cluster_resources().get("CPU", 1))
        self.shared_filesystem = shared_filesystem
        self._remote = ray.remote(num_cpus=1, max_retries=retries, retry_exceptions=False)(_call)

    def map_unordered(self, fn: Callable[[T], R], tasks: Iterable[T]) -> Iterator[R]:
        ray = _ray()
        queue = iter(tasks)
        pending = []

        def submit() -> None:
            for task in queue:
                pending.append(self._remote.remote(fn, task))
                if len(pending) >= self.workers * IN_FLIGHT_PER_WORKER:
                    return

        submit()
        try:
            while pending:
                (done,), _ = ray.wait(pending, num_returns=1)
                pending.remove(done)
                yield ray.get(done)
                submit()
        finally:
            for ref in pending:  # a failed or abandoned map leaves no work behind
                ray.cancel(ref, force=True)

    def close(self) -> None:
        """Stop the local instance this executor started (a cluster stays up)."""
        if self.started:
            _ray().shutdown()
