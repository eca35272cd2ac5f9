"""Where the CPU went while a process ran late: the machine's busy and stolen time (a virtual
machine's host running someone else) and each of the process's threads' CPU time, read from
/proc. Sampled from another process, since a sampler thread inside would take the GIL that
the threads it watches wait for."""

from __future__ import annotations

import bisect
import os
import time
from dataclasses import dataclass, field

TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")  # /proc counts CPU time in these ticks


def machine_seconds() -> tuple[float, float]:
    """(busy, stolen) CPU seconds of all cores since boot."""
    with open("/proc/stat") as f:
        user, nice, system, _idle, _iowait, irq, softirq, steal = map(
            int, f.readline().split()[1:9]
        )
    return (user + nice + system + irq + softirq) * TICK_S, steal * TICK_S


def _cpu_seconds(stat_path: str) -> float:
    """CPU seconds (user + system) in a /proc stat file of a process or thread."""
    with open(stat_path) as f:
        after_name = f.read().rsplit(")", 1)[1].split()  # a name may hold spaces
    return (int(after_name[11]) + int(after_name[12])) * TICK_S


def thread_seconds(pid: int) -> dict[int, float]:
    """CPU seconds of each living thread of `pid`, by native thread id."""
    seconds = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            seconds[int(tid)] = _cpu_seconds(f"/proc/{pid}/task/{tid}/stat")
        except OSError:  # the thread ended
            continue
    return seconds


def process_seconds(pid: int) -> float:
    """CPU seconds of a whole process."""
    return _cpu_seconds(f"/proc/{pid}/stat")


def rss_mib(*pids: int) -> float:
    """Resident memory of some processes, together."""
    kib = 0
    for pid in pids:
        with open(f"/proc/{pid}/status") as f:
            kib += next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
    return kib / 1024


@dataclass
class Samples:
    """Cumulative CPU seconds at each sample time (time.time()): the machine's, each thread's
    of a process, and the whole of its helper processes (a session's viewer); the resident
    memory of the process and its helpers then."""

    times: list[float] = field(default_factory=list)
    busy: list[float] = field(default_factory=list)
    steal: list[float] = field(default_factory=list)
    threads: list[dict[int, float]] = field(default_factory=list)
    helpers: list[float] = field(default_factory=list)
    rss_mib: list[float] = field(default_factory=list)

    def take(self, pid: int, helpers: tuple[int, ...] = ()) -> None:
        busy, steal = machine_seconds()
        self.times.append(time.time())
        self.busy.append(busy)
        self.steal.append(steal)
        self.threads.append(thread_seconds(pid))
        self.helpers.append(sum(process_seconds(h) for h in helpers))
        self.rss_mib.append(rss_mib(pid, *helpers))

    def between(self, start: float, end: float, names: dict[int, str]) -> dict | None:
        """CPU milliseconds spent from the last sample before `start` to the first after
        `end`: the machine's (all cores), stolen, the process's, its busiest threads' and
        its helper processes'."""
        a = max(bisect.bisect_right(self.times, start) - 1, 0)
        b = min(bisect.bisect_left(self.times, end), len(self.times) - 1)
        if b <= a:
            return None
        used: dict[str, float] = {}
        for tid, seconds in self.threads[b].items():  # a thread started since: from 0
            name = names.get(tid, "other")
            used[name] = used.get(name, 0.0) + (seconds - self.threads[a].get(tid, 0.0)) * 1e3
        busiest = sorted(used.items(), key=lambda kv: -kv[1])[:3]
        return {
            "window_ms": round((self.times[b] - self.times[a]) * 1e3),
            "machine_busy_ms": round((self.busy[b] - self.busy[a]) * 1e3),
            "stolen_ms": round((self.steal[b] - self.steal[a]) * 1e3),
            "process_ms": round(sum(used.values())),
            "threads_ms": {name: round(ms) for name, ms in busiest if ms > 0},
            "helpers_ms": round((self.helpers[b] - self.helpers[a]) * 1e3),
        }
