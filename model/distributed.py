"""Data-parallel training with torch.distributed (DDP): gloo on CPUs, nccl on GPUs.

A run is one process (`world` 1), N local processes started by `spawn` (`mlmove model train
--nproc N`), or N processes started by `torchrun`, which sets RANK and WORLD_SIZE (one
machine or several). Every rank reads its own share of the dataset's shards and takes
batch_size / world samples per step, so the global batch is the configured one; DDP averages
the gradients. Rank 0 alone evaluates and writes the run folder.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Callable
from dataclasses import dataclass

import torch
import torch.distributed as dist


@dataclass(frozen=True)
class Ranks:
    rank: int = 0
    world: int = 1

    @property
    def main(self) -> bool:
        return self.rank == 0

    @property
    def share(self) -> tuple[int, int]:
        return self.rank, self.world


def current() -> Ranks:
    """This process's place: from an initialised process group, or from torchrun's
    environment (initialising the group), else a single process."""
    if dist.is_available() and dist.is_initialized():
        return Ranks(dist.get_rank(), dist.get_world_size())
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1:
        dist.init_process_group(backend())
        return Ranks(dist.get_rank(), world)
    return Ranks()


def backend() -> str:
    return "nccl" if torch.cuda.is_available() else "gloo"


def mean(value: float, ranks: Ranks) -> float:
    """The mean of a number over the ranks."""
    if ranks.world == 1:
        return value
    tensor = torch.tensor([value], dtype=torch.float64)
    dist.all_reduce(tensor)
    return float(tensor.item()) / ranks.world


def barrier(ranks: Ranks) -> None:
    if ranks.world > 1:
        dist.barrier()


def spawn(nproc: int, fn: Callable, *args) -> None:
    """Run fn(*args) in `nproc` local processes joined in one process group (threads split
    between them), and wait for all; an error in any is raised here."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    torch.multiprocessing.spawn(_entry, args=(nproc, port, fn, args), nprocs=nproc, join=True)


def _entry(rank: int, nproc: int, port: int, fn: Callable, args: tuple) -> None:
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    torch.set_num_threads(max(1, (os.cpu_count() or 1) // nproc))
    dist.init_process_group(backend(), rank=rank, world_size=nproc)
    try:
        fn(*args)
    finally:
        dist.destroy_process_group()
