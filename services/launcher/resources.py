"""What a fleet's processes cost while ``octofleet up`` runs: each child's resident memory (sampled at every
poll, with its peak) and, once stopped, any process left behind (a child, or a process it started).

Read from Linux's /proc (the fleet's platform); elsewhere the figures are simply absent."""

from __future__ import annotations

from pathlib import Path

PROC = Path("/proc")
KIB_PER_MIB = 1024.0


def rss_mib(pid: int) -> float | None:
    """Return the resident set of process ``pid`` in MiB (VmRSS), None if it is gone or unreadable."""
    try:
        for line in (PROC / str(pid) / "status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / KIB_PER_MIB
    except (OSError, ValueError, IndexError):
        return None
    return None


def child_pids(pid: int) -> list[int]:
    """Return the pids of the processes ``pid`` started, recursively (from /proc/*/stat's parent pid)."""
    parents: dict[int, int] = {}
    for d in PROC.iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            parents[int(d.name)] = int(stat[stat.rindex(")") + 2 :].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    out, frontier = [], [pid]
    while frontier:
        p = frontier.pop()
        kids = [c for c, pp in parents.items() if pp == p]
        out += kids
        frontier += kids
    return out


def running(pid: int) -> bool:
    """Return whether process ``pid`` exists and is not a zombie."""
    try:
        stat = (PROC / str(pid) / "stat").read_text()
        return stat[stat.rindex(")") + 2] != "Z"
    except (OSError, ValueError, IndexError):
        return False


class ProcessMemory:
    """Resident memory per named process (MiB): the last sample and the peak over the run."""

    def __init__(self) -> None:
        self.last_mib: dict[str, float] = {}
        self.peak_mib: dict[str, float] = {}
        self.descendants: set[int] = set()  # every process the children were seen to start

    def sample(self, children: dict[str, int]) -> None:
        """Sample the resident set of each child (name -> pid); a process that has exited is skipped."""
        for name, pid in children.items():
            mib = rss_mib(pid)
            if mib is None:
                continue
            self.last_mib[name] = mib
            self.peak_mib[name] = max(mib, self.peak_mib.get(name, 0.0))
            self.descendants.update(child_pids(pid))

    def report(self) -> dict:
        """Return {"processes": {name: {"rss_mib": last, "peak_rss_mib": peak}}, "peak_rss_mib_total"}."""
        per = {
            n: {"rss_mib": round(self.last_mib[n], 1), "peak_rss_mib": round(self.peak_mib[n], 1)}
            for n in sorted(self.peak_mib)
        }
        return {"processes": per, "peak_rss_mib_total": round(sum(self.peak_mib.values()), 1)}

    def left_running(self, children: dict[str, int]) -> list[str]:
        """Return "name (pid)" of every child, and every process a child started, still running now."""
        out = [f"{n} ({pid})" for n, pid in children.items() if running(pid)]
        return out + [f"started by a child ({pid})" for pid in sorted(self.descendants) if running(pid)]
