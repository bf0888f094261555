"""The up summary's resource figures: a child's resident memory and peak, and what is left running."""

from __future__ import annotations

import subprocess
import sys
import time

from services.launcher.resources import ProcessMemory, child_pids, rss_mib

HOLD_MIB = 40  # the child holds this much memory, so its resident set is clearly above it


def test_memory_of_a_child_and_a_grandchild_left_behind():
    code = (
        f"import subprocess, sys, time; b = bytearray({HOLD_MIB} * 2**20); "
        "subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)']); print('ok', flush=True); "
        "time.sleep(60)"
    )
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ok"
        memory = ProcessMemory()
        memory.sample({"worker": child.pid})
        report = memory.report()
        assert report["processes"]["worker"]["peak_rss_mib"] >= HOLD_MIB
        assert report["peak_rss_mib_total"] == report["processes"]["worker"]["peak_rss_mib"]
        (grandchild,) = child_pids(child.pid)
        assert memory.left_running({"worker": child.pid}) == [
            f"worker ({child.pid})",
            f"started by a child ({grandchild})",
        ]
    finally:
        child.kill()
        child.wait()
    deadline = time.monotonic() + 5.0
    while rss_mib(grandchild) is not None and time.monotonic() < deadline:
        left = memory.left_running({"worker": child.pid})
        assert left == [f"started by a child ({grandchild})"]  # the child is gone, its child is not
        subprocess.run(["kill", str(grandchild)], check=False)
        time.sleep(0.05)
    assert memory.left_running({"worker": child.pid}) == []
    assert rss_mib(child.pid) is None
